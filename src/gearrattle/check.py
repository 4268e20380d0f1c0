"""Measure every asymptotic claim: expansion errors against exact roots, with fitted orders.

For a family, m and phase, the exact gluing equations are solved with
``mpmath.findroot`` at 40 digits at a sequence of δ with ε = ε₁δ, β = β₁δ (and
κ = κ₁/δ²), eqs. (26)-(28). The error of the expansion truncated after δⁿ is then fitted
on a log-log scale: its slope is the order the truncation actually achieves, which
should be n + 1 (or more, where the next coefficient vanishes).
"""

from __future__ import annotations

import math

import mpmath
import numpy as np

from . import families
from .orbits import NoOrbit, solve_exact
from .params import Params, positive, whole

DEFAULT_DELTAS = (4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4)


def fitted_slope(deltas, errors) -> float:
    """Least-squares slope of log|error| against log δ (NaN if any error is zero)."""
    e = np.abs(np.asarray(errors, float))
    d = np.asarray(deltas, float)
    ok = e > 0
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(d[ok]), np.log(e[ok]), 1)[0])


def check(family="P10", m=1, phase="out", *, eps1=2.0, beta1=12.0, kappa1=None, deltas=DEFAULT_DELTAS,
          digits=40) -> dict:
    """Error table of each unknown's expansion, truncated at every order, with fitted slopes."""
    m = whole("m", m, 1, 64)
    eps1, beta1 = positive("eps1", eps1), positive("beta1", beta1)
    kappa1 = positive("kappa1", kappa1, allow_none=True)
    deltas = [positive("delta", d) for d in deltas]
    if len(deltas) < 3:
        from .errors import GearRattleError
        raise GearRattleError("deltas needs at least 3 values to fit an order")
    fam = families.get(family, "impact" if kappa1 is None else "pwl")
    if not fam.has_expansion(phase, m):
        from .errors import GearRattleError
        raise GearRattleError(f"no δ-expansion is generated for {fam.family} with the {fam.model} model yet: "
                              "nothing to check (its orbits are solved exactly by `orbits`)")
    rows = {u: {n: [] for n in range(fam.order + 1)} for u in fam.unknowns}
    exact = []
    for d in deltas:
        p = Params(d, eps1 * d, beta1 * d, None if kappa1 is None else kappa1 / d**2)
        with mpmath.workdps(digits + 10):
            try:
                x = solve_exact(fam, m, phase, p, digits=digits)
            except NoOrbit as exc:
                from .errors import GearRattleError
                raise GearRattleError(f"no exact {fam.label(m)} {phase}-phase orbit at δ = {d:g}: {exc}") from None
            exact.append({u: float(v) for u, v in x.items()})
            for u in fam.unknowns:
                cs = fam.coefficients(u, phase, m, p, flavour="mp")
                dd = mpmath.mpf(d)
                partial = mpmath.mpf(0)
                for n in range(fam.order + 1):
                    partial += cs[n] * dd**n if n < len(cs) else 0
                    rows[u][n].append(float(abs(x[u] - partial)))
    table = []
    for u in fam.unknowns:
        for n in range(fam.order + 1):
            errs = rows[u][n]
            if max(errs) < 1e-25:
                continue  # exact at this order (e.g. v = 2πδm, eq. 63)
            table.append({"unknown": u, "truncation": n, "errors": errs,
                          "fitted_order": fitted_slope(deltas, errs)})
    return {"family": fam.family, "model": fam.model, "type": fam.label(m), "phase": phase,
            "scaling": {"eps1": eps1, "beta1": beta1, "kappa1": kappa1}, "deltas": list(deltas),
            "digits": digits, "rows": table, "exact": exact}
