"""gearrattle: rattling orbits of a gear pair with backlash, from eq. (14) of the paper."""


def simulate(*args, **kwargs):
    """Exact event-driven integration of eq. (14): see :func:`gearrattle.simulation.simulate`."""
    from .simulation import simulate as _simulate
    return _simulate(*args, **kwargs)
