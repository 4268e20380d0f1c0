"""Bifurcation loci: fold, grazing and period-doubling lines (sections 6.1.3, 7.1.3).

Asymptotic lines come from the generated δ-expansions; exact points from
``mpmath.findroot`` on the exact gluing equations augmented by the bifurcation
condition — multiplier +1 (fold, eq. 78), multiplier −1 (period doubling, eq. 76), or
a freeplay turning point on the far boundary y(t̂) = −β, y'(t̂) = 0 (grazing,
eqs. 69-71). Lines are drawn in the (ε, 4πδ − ε) plane of Fig. 6 at fixed β.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np

from . import families
from .errors import GearRattleError
from .generated import model_mpmath as flow_mp
from .params import Params, positive, whole

EVENTS = ("fold", "graze", "pd")


# -- asymptotic lines ----------------------------------------------------------------

def _series(coeffs, d):
    return sum(c * d**k for k, c in enumerate(coeffs))


def _call(fn, **avail):
    """Call a generated function with the arguments it names (its signature is the contract)."""
    import inspect
    return fn(*[avail[a] for a in inspect.signature(fn).parameters])


def asymptotic_condition(fam, m, phase, event, delta, eps, beta):
    """g(δ, ε, β) whose zero is the asymptotic locus (vectorised over numpy arrays)."""
    try:
        return _asymptotic_condition(fam, m, phase, event, delta, eps, beta)
    except GearRattleError:
        if fam.model != "pwl":
            raise
        # The PWL and impacting loci agree to leading order (sections 6.2.3, 7.2): use the
        # impacting line where the PWL module emits none; the exact solve is the PWL one.
        return _asymptotic_condition(families.get(fam.family, "impact"), m, phase, event, delta, eps, beta)


def _asymptotic_condition(fam, m, phase, event, delta, eps, beta):
    mod = fam.np
    parity = "odd" if m % 2 else "even"
    avail = dict(epsilon1=eps / delta, beta1=beta / delta, kappa1=0, m=m, delta=delta, beta=beta, epsilon=eps)
    if event == "fold":
        if hasattr(mod, "fold_eps_coeffs"):
            return eps - _series(mod.fold_eps_coeffs(m), delta)
        if hasattr(mod, f"fold_eps_{parity}"):  # ε ~ δ² existence bound, eqs. (139)-(140)
            return eps - _call(getattr(mod, f"fold_eps_{parity}"), **avail)
        raise GearRattleError(f"no asymptotic fold line for {fam.family} ({fam.model}) yet")
    if event == "graze":
        fn = getattr(mod, f"graze_beta_{phase}_{parity}_coeffs", None)
        if fn is None:
            raise GearRattleError(f"no asymptotic grazing line for {fam.family} ({fam.model}) yet")
        c = _call(fn, **avail)
        # P(m,1,0) modules emit β(δ) = Σ c_k δᵏ; P(m,1,1) modules emit β₁ = β/δ = Σ c_k δᵏ.
        return beta - (delta * _series(c, delta) if "β₁ = β/δ" in (fn.__doc__ or "") else _series(c, delta))
    if event == "pd":
        if fam.family == "P10":
            raise GearRattleError("P(m,1,0) orbits have no period doubling while ε < 4πδ (eq. 77): "
                                  "cos 2πφ = −4πδ/ε needs ε > 4πδ, outside the paper's regime")
        fn = getattr(mod, f"pd_eps1_{phase}_{parity}", None)
        if fn is None:
            raise GearRattleError(f"no asymptotic period-doubling line for {fam.family} ({fam.model}) yet")
        roots = _call(fn, **avail)
        roots = roots if isinstance(roots, tuple) else (roots,)
        # The product over the leading-order roots (eqs. 142-145) vanishes on each −1 line.
        return np.prod([eps / delta - r for r in roots], axis=0)
    raise GearRattleError(f"event must be one of {', '.join(EVENTS)} (got {event!r})")


def solve_free(g, lo, hi, n=200, scan=64):
    """Smallest root of g(q) = 0 on [lo, hi] (vectorised over arrays); NaN if none.

    A scan on a geometric grid finds the first sign change, then bisection refines it:
    truncated expansions have poles at the edge of their regime (ε₁ = 4π, where the
    freeplay turning-point expansion (69) breaks down), so the end points alone cannot
    be trusted to bracket the root.
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        lo, hi = np.broadcast_arrays(np.asarray(lo, float), np.asarray(hi, float))
        grid = np.geomspace(lo, hi, scan)  # shape (scan, ...)
        vals = np.stack([np.asarray(g(q), float) * np.ones_like(lo) for q in grid])
        finite = np.isfinite(vals[:-1]) & np.isfinite(vals[1:])
        change = finite & (np.sign(vals[:-1]) * np.sign(vals[1:]) < 0)
        has = change.any(axis=0)
        first = np.argmax(change, axis=0)
        a = np.take_along_axis(grid, first[None], 0)[0]
        b = np.take_along_axis(grid, first[None] + 1, 0)[0]
        ga = np.asarray(g(a), float) * np.ones_like(lo)
        for _ in range(n):
            mid = 0.5 * (a + b)
            gm = np.asarray(g(mid), float) * np.ones_like(lo)
            left = np.sign(gm) == np.sign(ga)
            a, ga = np.where(left, mid, a), np.where(left, gm, ga)
            b = np.where(left, b, mid)
            if np.all(b - a <= 1e-15 * np.abs(b)):
                break
        return np.where(has, 0.5 * (a + b), np.nan)


def asymptotic_line(fam, m, phase, event, beta, deltas):
    """ε on the asymptotic locus for each δ (β fixed); NaN where the line leaves 0 < ε < 4πδ."""
    deltas = np.asarray(deltas, float)
    g = lambda e: asymptotic_condition(fam, m, phase, event, deltas, e, beta)
    # ε = ε₁δ with ε₁ = O(1) is where the ε ~ δ expansions hold (eq. 27): search there;
    # the fold lives at ε ~ δ² (eq. 68).
    # Near ε₁ = 4π the expansions have poles (the regime ends there, eq. 23): stop short.
    lo = (1e-12 if event == "fold" else 1e-3) * deltas
    return solve_free(g, lo, 0.97 * 4 * math.pi * deltas)


# -- exact points ------------------------------------------------------------------

def _orbit_seed(fam, m, phase, event, p: Params):
    """Unknowns near the bifurcation, to start the augmented Newton iteration."""
    if event == "fold" and fam.family == "P10":
        # At the fold the two roots of eq. (65) meet where the arcsin argument is 1:
        # the ε ~ δ expansions diverge there, the closed form does not.
        imp = families.get("P10", "impact").np
        phi = (math.pi / 2 - float(imp.exact_theta(p.delta))) / (2 * math.pi)
        v = float(imp.exact_v(p.delta, m))
        if fam.model == "impact":
            return dict(phi=phi, v=v)
        sig = math.pi / math.sqrt(2 * p.kappa)
        return dict(phi=phi - sig / 2, sigma=sig, va=v, vb=v)
    if not fam.has_expansion(phase, m):
        return fam.seed_from_impact(phase, m, p)
    return {u: float(fam.expansion(u, phase, m, p)) for u in fam.unknowns}


def _extra(fam, event, x, p_mp, m, tau=None):
    """The bifurcation condition(s) appended to the gluing equations."""
    if event == "fold":
        return [fam.mp.fold_condition(*x, *p_mp)]
    if event == "pd":
        return [fam.mp.pd_condition(*x, *p_mp)]
    if hasattr(fam.mp, "graze_condition"):
        return [fam.mp.graze_condition(*x, *p_mp)]
    # Grazing of y = −β at the turning point of the freeplay leg (eqs. 69-71).
    legs = fam.mp.legs(*x, *p_mp)
    i = list(fam.mp.LEG_REGIMES).index("freeplay")
    t0, y0, v0, _ = legs[4 * i: 4 * i + 4]
    delta, eps, beta = p_mp[0], p_mp[1], p_mp[2]
    y, v = flow_mp.freeplay_state(t0, tau, y0, v0, delta, eps)
    return [v, y + beta]


def locate(family: str, m: int, phase: str, event: str, *, delta=None, eps=None, beta=None, kappa=None,
           digits: int = 30) -> dict:
    """Solve the exact bifurcation conditions for the one of (δ, ε, β) not given."""
    m = whole("m", m, 1, 64)
    digits = whole("digits", digits, 15, 500)
    if phase not in ("in", "out"):
        raise GearRattleError(f"phase must be 'in' or 'out' (got {phase!r})")
    if event not in EVENTS:
        raise GearRattleError(f"event must be one of {', '.join(EVENTS)} (got {event!r})")
    given = {k: v for k, v in (("delta", delta), ("eps", eps), ("beta", beta)) if v is not None}
    if len(given) != 2:
        raise GearRattleError("give exactly two of --delta, --eps, --beta; the third is solved for "
                              f"(got {', '.join(given) or 'none'})")
    given = {k: positive(k, v) for k, v in given.items()}
    kappa = positive("kappa", kappa, allow_none=True)
    fam = families.get(family, "impact" if kappa is None else "pwl")
    free = ({"delta", "eps", "beta"} - set(given)).pop()
    if event == "fold" and fam.family == "P10" and free == "beta":
        raise GearRattleError("β does not enter the fold of P(m,1,0) (eqs. 67-68): give --beta with "
                              "--delta or --eps and solve for the other")
    # Asymptotic value of the free parameter: a 1-D root of the asymptotic condition.
    def g(q):
        vals = {**given, free: q}
        return asymptotic_condition(fam, m, phase, event, vals["delta"], vals["eps"], vals["beta"])
    if free == "eps":
        d = given["delta"]
        lo = (1e-6 if event == "fold" else 1e-3) * d  # the fold lives at ε ~ δ² (eq. 68)
        q0 = float(solve_free(g, lo, 4 * math.pi * d * (1 - 1e-9))[()])
    elif free == "beta":
        q0 = float(solve_free(g, 1e-12, 1.0)[()])
    else:
        q0 = float(solve_free(g, given["eps"] / (4 * math.pi) * (1 + 1e-9), 1.0)[()])
    if not math.isfinite(q0):
        raise GearRattleError(f"no {event} of {fam.label(m)} {phase}-phase near these parameters "
                              f"(the asymptotic line does not cross 0 < ε < 4πδ here)")
    vals = {**given, free: q0}
    p0 = Params(vals["delta"], vals["eps"], vals["beta"], kappa)
    seed = _orbit_seed(fam, m, phase, event, p0)
    n = len(fam.unknowns)
    graze_tau = event == "graze" and not hasattr(fam.mp, "graze_condition")
    with mpmath.workdps(digits + 10):
        def F(*z):
            x, q = list(z[:n]), z[n]
            pv = {k: mpmath.mpf(v) for k, v in given.items()}
            pv[free] = q
            p_mp = [pv["delta"], pv["eps"], pv["beta"]] + ([mpmath.mpf(kappa)] if kappa else []) + [m]
            res = list(fam.mp.residuals(*x, *p_mp))
            return res + _extra(fam, event, x, p_mp, m, z[n + 1] if graze_tau else None)
        z0 = [mpmath.mpf(seed[u]) for u in fam.unknowns] + [mpmath.mpf(q0)]
        if graze_tau:
            z0.append(mpmath.mpf(m) / 2)
        try:
            z = mpmath.findroot(F, z0, tol=mpmath.mpf(10) ** (-2 * digits), maxsteps=80)
        except (ValueError, ZeroDivisionError) as exc:
            raise GearRattleError(f"the exact {event} conditions did not converge from the asymptotic "
                                  f"seed ({exc}); the point may be outside the asymptotic regime") from None
        z = [z[i] for i in range(len(z0))]
    x = {u: z[i] for i, u in enumerate(fam.unknowns)}
    for u in fam.unknowns:
        if u.startswith(("phi", "psi")) and abs(float(x[u]) - seed[u]) > 0.25:
            raise GearRattleError(f"the exact {event} conditions converged to another solution "
                                  f"({u} = {float(x[u]):.6g}, seed {seed[u]:.6g}); no {event} of this orbit here")
    if not float(z[n]) > 0:
        raise GearRattleError(f"the exact {event} conditions give {free} = {float(z[n]):.6g} ≤ 0: no {event} here")
    out = {free: float(z[n]), "asymptotic": q0, "event": event, "family": fam.family, "model": fam.model,
           "type": fam.label(m), "m": m, "phase": phase, "given": given,
           "orbit": {u: float(z[i]) for i, u in enumerate(fam.unknowns)},
           "digits": digits, "exact": mpmath.nstr(z[n], digits)}
    if graze_tau:
        out["orbit"]["t_hat"] = float(z[n + 1])
    if kappa:
        out["given"]["kappa"] = kappa
    return out


def loci(family: str, m: int, beta: float, *, kappa=None, exact=False, deltas=None, events=EVENTS,
         digits: int = 20, progress=None) -> list[dict]:
    """Every available line of ``family`` for period m at fixed β, as (ε, 4πδ − ε) points."""
    m = whole("m", m, 1, 64)
    beta = positive("beta", beta)
    fam = families.get(family, "impact" if kappa is None else "pwl")
    if deltas is None:
        # Every line of the paper's diagrams meets the δ axis below δ = 16β/(πm²)·… (Figs.
        # 9-14 are organised by (ε, 4πδ − ε) = (0, 16β/m²)); sample densely up to there.
        deltas = np.geomspace(beta * 1e-3, beta * 32 / (math.pi * m * m), 240)
    out = []
    for event in events:
        for phase in fam.np.PHASES:
            if event == "fold" and phase == "out":
                continue  # one fold line: both branches are born there
            try:
                eps = asymptotic_line(fam, m, phase, event, beta, deltas)
            except GearRattleError as exc:
                out.append({"event": event, "phase": phase, "note": str(exc), "points": []})
                continue
            line_d = deltas
            fin = np.flatnonzero(np.isfinite(eps))
            if len(fin) and len(fin) < 40:
                # Grazing lines live in a narrow band of δ: resample it.
                lo = deltas[max(fin[0] - 1, 0)]
                hi = deltas[min(fin[-1] + 1, len(deltas) - 1)]
                line_d = np.geomspace(lo, hi, 60)
                eps = asymptotic_line(fam, m, phase, event, beta, line_d)
            line = {"event": event, "phase": phase if event != "fold" else "both", "method": "asymptotic",
                    "delta": line_d.tolist(), "eps": eps.tolist(), "x": eps.tolist(),
                    "y": (4 * math.pi * line_d - eps).tolist()}
            out.append(line)
            if exact:
                ex = []
                # Exact points on a subsample of where the asymptotic line exists.
                keep = np.flatnonzero(np.isfinite(eps))
                keep = set(keep[np.linspace(0, len(keep) - 1, min(len(keep), 24)).astype(int)].tolist()) if len(keep) else set()
                for i, (d, e) in enumerate(zip(line_d, eps)):
                    if i not in keep:
                        ex.append(math.nan)
                        continue
                    if progress:
                        progress(f"loci: exact {event} {phase} {i + 1}/{len(line_d)}")
                    if not math.isfinite(e):
                        ex.append(math.nan)
                        continue
                    try:
                        r = locate(family, m, phase, event, delta=float(d), beta=beta, kappa=kappa, digits=digits)
                        ex.append(r["eps"])
                    except GearRattleError:
                        ex.append(math.nan)
                ex = np.array(ex)
                out.append({"event": event, "phase": line["phase"], "method": "exact", "delta": line_d.tolist(),
                            "eps": ex.tolist(), "x": ex.tolist(), "y": (4 * math.pi * line_d - ex).tolist()})
    return out
