"""Symbolic derivations of gearrattle (sympy). ``python -m derive`` writes generated/."""
