"""gearrattle: rattling orbits of a gear pair with backlash, from eq. (14) of the paper."""
