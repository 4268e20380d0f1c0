"""Bifurcation loci: fold, grazing, period-doubling and +1 lines (sections 6.1.3, 7.1.3).

Asymptotic lines come from the generated δ-expansions; exact points from
``mpmath.findroot`` on the exact gluing equations augmented by the bifurcation
condition — multiplier +1 (fold, eq. 78; P(m,1,1): the ε ~ δ² cyclic fold (139)-(140)
and the +1 lines (146)-(149)), multiplier −1 (period doubling, eqs. 76, 142-145), or a
grazing (P(m,1,0): a freeplay turning point on y = −β, eqs. 69-71; P(m,1,1): v₂ = 0,
eqs. 133-136). Lines are drawn in the (ε, 4πδ − ε) plane of Fig. 6 at fixed β.
The PWL fold is the exception: its augmented system is nearly singular along the
branch, so it is found as the branch's turning point instead (:func:`_pwl_fold`).

The gluing equations are only necessary (section 5.2), so every exact point is checked
a posteriori on its orbit (:func:`verify_point`: impact velocities > 0, each leg in its
regime, no extra boundary crossing); a point whose orbit fails is rejected.

The P(m,1,1) +1 line (146), m odd, in-phase — measured on the exact equations (m = 1,
β₁ = β/δ = 6, δ = 10⁻⁶ … 10⁻³; m = 3, β₁ = 20 alike). The expansion (119)-(120) has the
pole (m²π² − 4)ε − 16π²β = 0 on the line because there the symmetric orbit (ψ − φ = m/2
at leading order) meets a pair of asymmetric ones: a pitchfork of the O(δ) equations,
made imperfect by the higher orders. With the asymmetry D = ψ − φ − m/2 as the
continuation parameter, ε₁ − ε₁* ≈ cD² − h/D along the exact orbits, h ∝ δ
(c ≈ 1.0·10³, h ≈ 8.8·10⁻⁵ at δ = 10⁻⁴):

* the in-phase orbit followed up from ε < ε* (the one born at the cyclic fold (139))
  crosses the line with no multiplier +1: it turns smoothly into an asymmetric orbit
  (D > 0, ε monotone in D) and tr − 1 − det stays < 0 (least |·| ≈ 2.8·10⁻³ at
  δ = 10⁻⁴);
* the +1 point is a cyclic fold just beyond the line, ε_f > ε*, where the
  near-symmetric orbit coming down from ε > ε* (D < 0, a saddle) meets an asymmetric
  one; its multipliers are 1 and e^(−δm). D_f ≈ −(h/2c)^(1/3) = O(δ^(1/3)) and
  ε_f − ε* = O(δ^(5/3)): D_f = −7.62·10⁻⁴, −1.64·10⁻³, −3.54·10⁻³, −7.62·10⁻³ and
  (ε_f − ε*)/δ = 0.00173, 0.00804, 0.0373, 0.173 at δ = 10⁻⁶, 10⁻⁵, 10⁻⁴, 10⁻³ (fitted
  slopes 0.3333, 0.6666). The expansion's own D is O(δ/(ε − ε*)): a poor seed there,
  so :func:`_plus1_fold` continues the exact orbit in D instead.
* Inside 0 < ε < 4πδ the line needs β₁ < (m²π² − 4)/4π, which is exactly where (133)
  fails: on (146) v₂₁ = 4β₁mπ²/(m²π² − 4) − mπ, zero where ε₁* = 4π. So in the paper's
  regime the +1 point belongs to an orbit with v₂ < 0 and is rejected (at finite δ too:
  m = 1, β = 6·10⁻⁴, v₂ turns positive only at β₁ ≈ 0.466, where ε_f > 4πδ already);
  verified +1 points all have ε > 4πδ and are reported with ``in_regime = False``.
"""

from __future__ import annotations

import math
import re

import mpmath
import numpy as np

from . import families
from .errors import GearRattleError
from .generated import model_mpmath as flow_mp
from .admissibility import check_itinerary
from .orbits import NoOrbit, multipliers, solve_exact
from .params import Params, positive, whole

EVENTS = ("fold", "graze", "pd", "plus1")
#: What :func:`loci` draws unless asked: the lines every two-parameter figure styles.
LINE_EVENTS = ("fold", "graze", "pd")

# -- asymptotic lines ----------------------------------------------------------------

def _series(coeffs, d):
    return sum(c * d**k for k, c in enumerate(coeffs))


def _call(fn, **avail):
    """Call a generated function with the arguments it names (its signature is the contract)."""
    import inspect
    return fn(*[avail[a] for a in inspect.signature(fn).parameters])


def _roots(fn, avail) -> tuple:
    """Every root ε₁ a generated multiplier-line function returns (one or a tuple)."""
    r = _call(fn, **avail)
    return r if isinstance(r, tuple) else (r,)


def asymptotic_condition(fam, m, phase, event, delta, eps, beta, kappa=None):
    """g(δ, ε, β) whose zero is the asymptotic locus (vectorised over numpy arrays)."""
    try:
        return _asymptotic_condition(fam, m, phase, event, delta, eps, beta, kappa)
    except GearRattleError:
        if fam.model != "pwl":
            raise
        # The PWL and impacting loci agree to leading order (sections 6.2.3, 7.2): use the
        # impacting line where the PWL module emits none; the exact solve is the PWL one.
        return _asymptotic_condition(families.get(fam.family, "impact"), m, phase, event, delta, eps, beta, kappa)


def _asymptotic_condition(fam, m, phase, event, delta, eps, beta, kappa=None):
    mod = fam.np
    parity = "odd" if m % 2 else "even"
    # PWL coefficients may take κ₁ = κδ² (eq. 28): the O(κ^(−1/2)) shift of the grazing line.
    kappa1 = np.inf if kappa is None else kappa * delta**2
    avail = dict(epsilon1=eps / delta, beta1=beta / delta, kappa1=kappa1, m=m, delta=delta, beta=beta, epsilon=eps)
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
        return beta - _series(_call(fn, **avail), delta)  # every family emits β(δ) = Σ c_k(ε₁, m) δᵏ
    if event == "pd":
        if fam.family == "P10":
            raise GearRattleError("P(m,1,0) orbits have no period doubling while ε < 4πδ (eq. 77): "
                                  "cos 2πφ = −4πδ/ε needs ε > 4πδ, outside the paper's regime")
        fn = getattr(mod, f"pd_eps1_{phase}_{parity}", None)
        if fn is None:
            raise GearRattleError(f"no asymptotic period-doubling line for {fam.family} ({fam.model}) yet")
        roots = _roots(fn, avail)
        # The product over the leading-order roots (eqs. 142-145) vanishes on each −1 line.
        return np.prod([eps / delta - r for r in roots], axis=0)
    if event == "plus1":
        if fam.family == "P10":
            raise GearRattleError("for P(m,1,0) the multiplier +1 is the cyclic fold (eq. 78): use --event fold")
        fn = getattr(mod, f"fold_eps1_{phase}_{parity}", None)
        if fn is None:
            raise GearRattleError(f"no asymptotic +1 line for {fam.family} ({fam.model}) yet")
        roots = _roots(fn, avail)
        # (147)-(149) also give ε = 0 and ε = ±4πδ (the edges of the regime, where the
        # expansions are singular) and ε < 0: only roots strictly inside 0 < ε count.
        b1 = np.asarray(beta / delta, float)
        roots = [np.broadcast_to(np.asarray(r, float), b1.shape) for r in roots]
        live = [(r > 0) & (np.abs(r - 4 * math.pi) > 1e-9) for r in roots]
        if not any(np.any(k) for k in live):
            raise GearRattleError(
                f"no +1 line for the {phase}-phase {fam.label(m)} orbit: (147)-(149) give only ε = 0, "
                "ε = ±4πδ (the edges of 0 < ε < 4πδ) or ε < 0; the one relevant +1 line is (146), "
                "in-phase with m odd")
        return np.prod([np.where(k, eps / delta - r, 1.0) for r, k in zip(roots, live)], axis=0)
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


def asymptotic_line(fam, m, phase, event, beta, deltas, kappa=None):
    """ε on the asymptotic locus for each δ (β fixed); NaN where the line leaves 0 < ε < 4πδ."""
    deltas = np.asarray(deltas, float)
    g = lambda e: asymptotic_condition(fam, m, phase, event, deltas, e, beta, kappa)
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


#: What each event appends to the gluing equations, in words (for messages).
_CONDITION = {"fold": "a multiplier +1", "pd": "a multiplier −1", "graze": "a tangency to y = −β",
              "plus1": "a multiplier +1"}


def _extra(fam, event, x, p_mp, m, t_hat=None):
    """The bifurcation condition(s) appended to the gluing equations; ``t_hat``: the time
    of the freeplay turning point, for the P(m,1,0) graze."""
    if event == "fold":
        return [fam.mp.fold_condition(*x, *p_mp)]
    if event == "pd":
        return [fam.mp.pd_condition(*x, *p_mp)]
    if hasattr(fam.mp, "graze_condition"):
        return [fam.mp.graze_condition(*x, *p_mp)]
    # Grazing of y = −β at the turning point t̂ of the freeplay leg (eqs. 69-71).
    t0, y0, v0 = _freeplay_entry(fam.mp, x, p_mp)
    delta, eps, beta = p_mp[0], p_mp[1], p_mp[2]
    y, v = flow_mp.freeplay_state(t0, t_hat - t0, y0, v0, delta, eps)
    return [v, y + beta]


def _freeplay_entry(mod, x, p):
    """(t, y, y') where the freeplay leg starts: t = φ (impacting), φ + σ (PWL)."""
    legs = mod.legs(*x, *p)
    i = list(mod.LEG_REGIMES).index("freeplay")
    return tuple(legs[4 * i: 4 * i + 3])


# -- a-posteriori check of an exact point -------------------------------------------

def verify_point(fam, event, x: dict, m: int, p: Params, digits: int = 30):
    """Check the orbit of an exact bifurcation point: an :class:`~gearrattle.admissibility.Admissibility`.

    Its ``reason`` is short and number-free, so that :func:`loci` can count rejections by
    cause; ``message`` carries the numbers, ``margin`` the grazing margin. The check is the exact one of
    admissibility.py at ``digits`` (pass the root as solved, not rounded to float): every
    junction has the velocity sign its itinerary needs and every leg's turning points lie
    inside its regime. On a grazing line the orbit must touch a wall at exactly one time
    — the graze itself (P(m,1,0): a freeplay minimum on y = −β, eqs. 69-71; P(m,1,1):
    arrival at −β with v₂ = 0, eqs. 133-136, or in the PWL model the −β contact shrunk to
    a tangency, σ₂ = v₃ = v₄ = 0) — and be admissible everywhere else.
    """
    return check_itinerary(fam, x, m, p, digits=digits, grazing=event == "graze")


# -- the +1 point of P(m,1,1): continuation in the asymmetry ψ − φ − m/2 -------------

def _plus1_fold(fam, m, phase, given, free, q0, kappa, digits):
    """Exact +1 point near the asymptotic line (146): (x, q, D) or GearRattleError.

    The expansion is singular on the line (module docstring), so start on the exact
    orbit a relative distance η = 0.2 from it, where the expansion is good, and follow
    the orbit with D = ψ − φ − m/2 held fixed at each step (D grows geometrically, by
    10^(1/8)), solving for the other unknowns and the free parameter q. A multiplier +1
    is where q turns along the branch, i.e. where tr − 1 − det changes sign: the bracket
    is narrowed by Illinois iterations in D at scan precision, then the augmented system
    (gluing + tr − 1 − det, unknowns x and q) is polished by Newton at full precision.
    The side where the fold is expected (ε > ε*; β < β* when β is free) is tried first.
    """
    n = len(fam.unknowns)
    iphi, ipsi = fam.unknowns.index("phi"), fam.unknowns.index("psi")
    rest = [i for i in range(n) if i != ipsi]
    kap = [kappa] if kappa else []
    scale = max([q0, *given.values()])  # residuals are O(δ, β, ε): tolerances relative to it

    def pvec(q):
        pv = {k: mpmath.mpf(v) for k, v in given.items()}
        pv[free] = q
        return [pv["delta"], pv["eps"], pv["beta"]] + [mpmath.mpf(k) for k in kap] + [m]

    def orbit(w, D):
        x = [None] * n
        for k, i in enumerate(rest):
            x[i] = w[k]
        x[ipsi] = x[iphi] + mpmath.mpf(m) / 2 + D
        return x

    def on_branch(D, w0):
        """The orbit with ψ − φ − m/2 = D: Newton on the gluing equations in (x without ψ, q)."""
        F = lambda *w: list(fam.mp.residuals(*orbit(w, D), *pvec(w[-1])))

        def J(*w):
            jx = fam.mp.jacobian(*orbit(w, D), *pvec(w[-1]))
            h = w[-1] * mpmath.sqrt(mpmath.eps)  # ∂/∂q by a forward difference
            dq = [(a - b) / h for a, b in zip(F(*w[:-1], w[-1] + h), F(*w))]
            cols = [[jx[r * n + i] + (jx[r * n + ipsi] if i == iphi else 0) for i in rest] for r in range(n)]
            return mpmath.matrix([cols[r] + [dq[r]] for r in range(n)])
        w = _newton(F, J, w0, mpmath.mpf(10) ** (5 - mpmath.mp.dps) * scale)
        return w, fam.mp.fold_condition(*orbit(w, D), *pvec(w[-1]))

    ivel = [k for k, i in enumerate(rest) if fam.unknowns[i].startswith("v")]

    def vsign(w):
        return tuple(w[k] > 0 for k in ivel)

    expected = 1 if free == "eps" else -1
    seen = []
    with mpmath.workdps(25):  # the scan only needs the sign of tr − 1 − det
        eta, ratio, d_max = mpmath.mpf("0.2"), mpmath.mpf(10) ** (mpmath.mpf(1) / 8), mpmath.mpf("0.25")
        for side in (expected, -expected):
            q_start = mpmath.mpf(q0) * (1 + side * eta)
            vals = {**given, free: float(q_start)}
            p = Params(vals["delta"], vals["eps"], vals["beta"], kappa)
            try:
                ex = solve_exact(fam, m, phase, p, _orbit_seed(fam, m, phase, "plus1", p), 15)
                D = ex["psi"] - ex["phi"] - mpmath.mpf(m) / 2
                w, fc = on_branch(D, [ex[fam.unknowns[i]] for i in rest] + [q_start])
            except (NoOrbit, GearRattleError, ValueError, ZeroDivisionError):
                seen.append(f"no exact orbit at {free} = {float(q_start):.4g}")
                continue
            D_start, least, bracket = D, abs(fc), None
            while abs(D) < d_max:
                try:
                    w1, fc1 = on_branch(D * ratio, w)
                except (ValueError, ZeroDivisionError):
                    break
                least = min(least, abs(fc1))
                # tr − 1 − det has the factor 1/(v₁v₂) of the impacts' saltation (eq. 141):
                # it also changes sign where an impact velocity does — a pole, not a +1.
                if fc * fc1 < 0 and vsign(w) == vsign(w1):
                    bracket = (D, D * ratio)
                    break
                D, w, fc = D * ratio, w1, fc1
            if bracket is None:
                seen.append(f"from {free} = {float(q_start):.4g}, ψ − φ − m/2 = {float(D_start):.3g} … "
                            f"{float(D):.3g}: "
                            f"tr − 1 − det keeps its sign (least |·| = {float(least):.3g})")
                continue
            warm = {"w": w}

            def fold_at(Dm):
                warm["w"], g = on_branch(Dm, warm["w"])
                return g
            try:
                Df = mpmath.findroot(fold_at, bracket, solver="illinois", tol=abs(D) * mpmath.mpf(10) ** -12,
                                     maxsteps=40, verify=False)
                w, fcf = on_branch(Df, warm["w"])
                if not abs(fcf) < mpmath.mpf(10) ** -8:
                    raise ValueError(f"tr − 1 − det = {mpmath.nstr(fcf, 3)} at the end")
            except (ValueError, ZeroDivisionError):
                raise GearRattleError(f"the +1 condition changes sign between ψ − φ − m/2 = "
                                      f"{float(bracket[0]):.4g} and {float(bracket[1]):.4g}, but no orbit "
                                      "between them has tr − 1 − det = 0 to 10⁻⁸ (the branch may end there)") from None
            z0 = orbit(w, Df) + [w[-1]]
            break
        else:
            raise GearRattleError("no multiplier +1 on the exact orbits near the asymptotic +1 line: "
                                  + "; ".join(seen))

    # Polish: the fold is a regular root of (gluing, tr − 1 − det) in (x, q).
    def G(*z):
        return list(fam.mp.residuals(*z[:n], *pvec(z[n]))) + [fam.mp.fold_condition(*z[:n], *pvec(z[n]))]
    try:
        z = _newton(G, lambda *z: mpmath.jacobian(G, z), [mpmath.mpf(c) for c in z0],
                    mpmath.mpf(10) ** (-digits) * scale)
    except (ValueError, ZeroDivisionError):
        raise GearRattleError(f"the exact +1 conditions (gluing equations and tr − 1 − det = 0) found on the "
                              f"continued orbit do not refine to {digits} digits") from None
    return z[:n], z[n], z[ipsi] - z[iphi] - mpmath.mpf(m) / 2


def _newton(F, J, x0, tol, maxsteps=30):
    """Plain Newton, bounded: mpmath's MDNewton halves its step without limit when the
    residual stops decreasing, which can stall a continuation for minutes."""
    x = mpmath.matrix(list(x0))
    for _ in range(maxsteps):
        f = mpmath.matrix(F(*x))
        if mpmath.norm(f, mpmath.inf) < tol:
            return [x[i] for i in range(len(x))]
        x = x - mpmath.lu_solve(J(*x), f)
    f = F(*x)
    if not max(abs(r) for r in f) < tol:
        raise ValueError(f"Newton: residual {mpmath.nstr(max(abs(r) for r in f), 3)} after {maxsteps} steps")
    return [x[i] for i in range(len(x))]


# -- the PWL fold: the turning point of the orbit branch, followed in φ -------------

def _from_impact(fam, x: dict, sigma) -> list:
    """PWL unknowns of the orbit whose κ → ∞ limit is the impacting orbit x: each impact
    is mid-contact and every contact lasts σ (eqs. 34, 105-108; as Family.seed_from_impact)."""
    if fam.family == "P10":
        v = dict(phi=x["phi"] - sigma / 2, sigma=sigma, va=x["v"], vb=x["v"])
    else:
        v = dict(phi=x["phi"] - sigma / 2, psi=x["psi"] - sigma / 2, sigma1=sigma, sigma2=sigma,
                 v1=x["v1"], v2=x["v1"], v3=x["v2"], v4=x["v2"])
    return [v[u] for u in fam.unknowns]


def _newton_steps(F, J, w0, tol, maxsteps=40):
    """Newton on F(w) = 0, converged when every step component is below tol·|w_i|: the PWL
    gluing residuals carry terms of size κ, so a residual tolerance would depend on κ."""
    w = mpmath.matrix(list(w0))
    for _ in range(maxsteps):
        dw = mpmath.lu_solve(J(*w), mpmath.matrix(F(*w)))
        w = w - dw
        if all(abs(dw[i]) <= tol * abs(w[i]) for i in range(len(w))):
            return [w[i] for i in range(len(w))]
    raise ValueError(f"Newton did not settle in {maxsteps} steps")


def _pwl_fold(fam, m, phase, given, free, kappa, digits):
    """Exact PWL cyclic fold (multipliers 1 and e^(−δm)): (x, q, evaluations) or GearRattleError.

    Not the augmented system (gluing residuals, tr − 1 − det) from the expansion seed, as
    for the other events: for the PWL orbits tr − 1 − det does not depend on the forcing
    phase (P(m,1,0): on σ alone, 6.2.3; P(m,1,1): on ψ − φ and the contact times), while
    the branch turns at the fold by moving the phase — so that system is nearly singular
    along the branch (P(2,1,1), δ = 10⁻³, κ = 10¹²: smallest scaled singular value 10⁻⁸)
    and Newton leaves for φ + k/2, often with ε < 0.

    Instead the branch is followed in its turning coordinate: at each fixed φ the gluing
    equations are solved for the other unknowns and the free parameter q (regular at the
    fold, whose tangent is along φ), started from the impacting fold mapped to the PWL
    unknowns (σ = π/√(2κ), mid-contact at the impact time; the PWL orbit is a smooth
    function of κ^(−1/2) with the impacting one at κ^(−1/2) = 0); the fold is where
    tr − 1 − det changes sign along it, solved by secant in φ on the branch through
    that start.
    """
    imp = locate(fam.family, m, phase, "fold", **given, digits=max(digits, 20), reject=False)
    n = len(fam.unknowns)
    iphi = fam.unknowns.index("phi")
    others = [i for i in range(n) if i != iphi]
    label = f"{fam.label(m)} {phase}-phase"
    count = {"solves": 0}
    with mpmath.workdps(digits + 10):
        kap = mpmath.mpf(kappa)
        tol = mpmath.mpf(10) ** -digits

        def pvec(q):
            pv = {k: mpmath.mpf(v) for k, v in given.items()}
            pv[free] = q
            return [pv["delta"], pv["eps"], pv["beta"], kap, m]

        def orbit(phi, w):
            x = [None] * n
            x[iphi] = phi
            for k, i in enumerate(others):
                x[i] = w[k]
            return x

        def on_branch(phi, w0):
            """The orbit with this φ: Newton on the gluing equations in (x without φ, q)."""
            F = lambda *w: list(fam.mp.residuals(*orbit(phi, w), *pvec(w[-1])))

            def J(*w):
                jx = fam.mp.jacobian(*orbit(phi, w), *pvec(w[-1]))
                h = w[-1] * mpmath.sqrt(mpmath.eps)  # ∂/∂q by a central difference
                dq = [(a - b) / (2 * h) for a, b in zip(F(*w[:-1], w[-1] + h), F(*w[:-1], w[-1] - h))]
                return mpmath.matrix([[jx[r * n + i] for i in others] + [dq[r]] for r in range(n)])
            count["solves"] += 1
            w = _newton_steps(F, J, w0, tol)
            return w, fam.mp.fold_condition(*orbit(phi, w), *pvec(w[-1]))

        x_imp = {u: mpmath.mpf(v) for u, v in imp["orbit"].items()}
        q_imp = mpmath.mpf(imp[free])
        d = q_imp if free == "delta" else mpmath.mpf(given["delta"])
        Params(float(d), 1.0, 1.0, kappa)  # κ > δ²/8 at the impacting fold's δ, or no contact flow
        start = _from_impact(fam, x_imp, flow_mp.contact_time(d, kap))
        seed = [start[i] for i in others] + [q_imp]
        try:
            w, g = on_branch(start[iphi], seed)
        except (ValueError, ZeroDivisionError):
            w = None
        # The start is the branch of the requested orbit only if the solve stayed near it.
        if w is None or not all(a * b > 0 and abs(a - b) <= abs(b) / 10 for a, b in zip(w, seed)):
            sigma = start[fam.unknowns.index("sigma" if fam.family == "P10" else "sigma1")]
            raise GearRattleError(
                f"no {label} orbit at κ = {kappa:g} with φ = {float(start[iphi]):.6g} near the impacting fold "
                f"({free} = {float(q_imp):.6g}) with its impacts made contacts of duration "
                f"σ = {float(sigma):.3g}: the contacts are too long "
                "for the impacting fold to locate the PWL one")
        # Secant in φ on tr − 1 − det, each value on the branch warm-started from the last.
        p0, g0, w0 = start[iphi], g, w
        p1 = p0 + mpmath.mpf(10) ** -4
        try:
            w1, g1 = on_branch(p1, w0)
            for _ in range(60):
                if g1 == 0:
                    break
                if g1 == g0:
                    raise ValueError("tr − 1 − det flat along the branch")
                p2 = p1 - g1 * (p1 - p0) / (g1 - g0)
                if abs(p2 - start[iphi]) > mpmath.mpf("0.1"):
                    raise ValueError("left the start's neighbourhood")
                p0, g0, w0 = p1, g1, w1
                p1 = p2
                w1, g1 = on_branch(p1, w0)
                if abs(p1 - p0) <= tol:
                    break
            else:
                raise ValueError("the secant did not settle")
        except (ValueError, ZeroDivisionError):
            raise GearRattleError(
                f"tr − 1 − det has no zero on the {label} branch at κ = {kappa:g} within 0.1 in φ of the "
                f"impacting fold (φ = {float(x_imp['phi']):.6g}): no fold of this orbit near it") from None
        x = orbit(p1, w1)
    return x, w1[-1], count["solves"]


# -- locate and loci ---------------------------------------------------------------

def locate(family: str, m: int, phase: str, event: str, *, delta=None, eps=None, beta=None, kappa=None,
           digits: int = 30, reject: bool = True, seed: dict | None = None) -> dict:
    """Solve the exact bifurcation conditions for the one of (δ, ε, β) not given.

    The point's orbit is checked a posteriori (:func:`verify_point`); the result carries
    ``verified`` and ``check``. A point whose orbit fails is rejected — GearRattleError —
    unless ``reject=False``, when it is returned with ``verified = False`` (for
    :func:`loci`, which counts rejections by cause).

    ``event = "plus1"`` (P(m,1,1) only): the multiplier +1 near the line (146); found by
    continuation in ψ − φ − m/2 (:func:`_plus1_fold`), not from the expansion seed, and —
    unlike the other events — also beyond ε = 4πδ, where all its verified points lie
    (module docstring); ``in_regime`` says on which side of 4πδ the point is.

    ``event = "fold"`` in the PWL model: the turning point of the branch through the
    impacting fold, found in φ (:func:`_pwl_fold`); ``seed`` is not used there.

    ``seed``: unknowns to start from instead of the asymptotic orbit (a neighbouring
    exact point, when :func:`loci` continues along a line).

    The result's ``orbit`` holds the unknowns as floats, ``orbit_exact`` the same at
    ``digits`` digits (strings). For the P(m,1,0) graze both also carry ``t_hat``, the
    time t̂ = φ + m/2 + … of the freeplay minimum y' = 0 on y = −β (eq. 69).
    """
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
    if kappa is not None:
        # Params' own checks (κ > δ²/8: oscillatory contact, eq. 29) before any solve; with δ
        # free they are made where δ is known (the PWL fold's start, the solution).
        if "delta" in given:
            Params(given["delta"], 1.0, 1.0, kappa)
    fam = families.get(family, "impact" if kappa is None else "pwl")
    free = ({"delta", "eps", "beta"} - set(given)).pop()
    if event == "fold" and fam.family == "P10" and free == "beta":
        raise GearRattleError("β does not enter the fold of P(m,1,0) (eqs. 67-68): give --beta with "
                              "--delta or --eps and solve for the other")
    if event == "plus1" and fam.family == "P10":
        raise GearRattleError("for P(m,1,0) the multiplier +1 is the cyclic fold (eq. 78): use --event fold")
    if event == "plus1" and free == "delta":
        raise GearRattleError("δ does not enter the +1 line (146), ε = 16π²β/(m²π² − 4): give --delta with "
                              "--beta or --eps and solve for the other")
    # Asymptotic value of the free parameter: a 1-D root of the asymptotic condition.
    def g(q):
        vals = {**given, free: q}
        return asymptotic_condition(fam, m, phase, event, vals["delta"], vals["eps"], vals["beta"], kappa)
    if free == "eps":
        d = given["delta"]
        lo = (1e-6 if event == "fold" else 1e-3) * d  # the fold lives at ε ~ δ² (eq. 68)
        # The +1 line (146) is explicit and δ-free: search past 4πδ too (module docstring).
        hi = 1.0 if event == "plus1" else 4 * math.pi * d * (1 - 1e-9)
        q0 = float(solve_free(g, lo, hi)[()])
        if not math.isfinite(q0) and event != "plus1":
            # A line that touches this δ only briefly (the ends of a grazing band) can
            # fall between two scan points: search again as asymptotic_line does —
            # short of the expansions' pole at ε₁ = 4π — on a finer grid.
            q0 = float(solve_free(g, lo, 0.97 * 4 * math.pi * d, scan=512)[()])
    elif free == "beta":
        q0 = float(solve_free(g, 1e-12, 1.0)[()])
    else:
        q0 = float(solve_free(g, given["eps"] / (0.97 * 4 * math.pi), 1.0)[()])  # short of the pole at ε₁ = 4π
    if not math.isfinite(q0):
        where = "0 < ε" if event == "plus1" else "0 < ε < 4πδ"
        raise GearRattleError(f"no {event} of {fam.label(m)} {phase}-phase near these parameters "
                              f"(the asymptotic line does not cross {where} here)")
    vals = {**given, free: q0}
    graze_tau = event == "graze" and not hasattr(fam.mp, "graze_condition")
    n = len(fam.unknowns)
    extra_out = {}
    with mpmath.workdps(digits + 10):
        if event == "plus1":
            xs, q, Df = _plus1_fold(fam, m, phase, given, free, q0, kappa, digits)
            z = list(xs) + [q]
            extra_out["asymmetry"] = float(Df)
            if abs(float(q) - q0) > 0.25 * q0:
                raise GearRattleError(f"the nearest multiplier +1 is at {free} = {float(q):.6g}, far from the "
                                      f"asymptotic line ({q0:.6g}): no +1 point of this orbit near (146)")
        elif event == "fold" and fam.model == "pwl":
            xs, q, solves = _pwl_fold(fam, m, phase, given, free, kappa, digits)
            z = list(xs) + [q]
            extra_out["solved_by"] = (f"turning point of the branch through the impacting fold, followed in φ "
                                   f"({solves} orbit solves)")
        else:
            p0 = Params(vals["delta"], vals["eps"], vals["beta"], kappa)
            start = seed
            seed = _orbit_seed(fam, m, phase, event, p0)
            if start is not None:
                seed = {**seed, **{u: float(v) for u, v in start.items()}}

            def F(*z):
                x, q = list(z[:n]), z[n]
                pv = {k: mpmath.mpf(v) for k, v in given.items()}
                pv[free] = q
                p_mp = [pv["delta"], pv["eps"], pv["beta"]] + ([mpmath.mpf(kappa)] if kappa else []) + [m]
                res = list(fam.mp.residuals(*x, *p_mp))
                return res + _extra(fam, event, x, p_mp, m, z[n + 1] if graze_tau else None)
            z0 = [mpmath.mpf(seed[u]) for u in fam.unknowns] + [mpmath.mpf(q0)]
            if graze_tau:
                # t̂ = φ + m/2 + … (eq. 69): half a period after the freeplay leg starts.
                t_start = _freeplay_entry(fam.np, [seed[u] for u in fam.unknowns], fam.param_args(p0, m))[0]
                z0.append(mpmath.mpf(seed.get("t_hat", float(t_start) + m / 2)))
            try:
                z = mpmath.findroot(F, z0, tol=mpmath.mpf(10) ** (-2 * digits), maxsteps=80)
            except (ValueError, ZeroDivisionError):
                # mpmath's own message ("try another starting point") means nothing to a user.
                raise GearRattleError(f"the exact {event} conditions (gluing equations and {_CONDITION[event]}) "
                                      f"have no root near the asymptotic seed {free} = {q0:.6g}: the point "
                                      "may be outside the asymptotic regime") from None
            z = [z[i] for i in range(len(z0))]
            for i, u in enumerate(fam.unknowns):
                if u.startswith(("phi", "psi")) and abs(float(z[i]) - seed[u]) > 0.25:
                    raise GearRattleError(f"the exact {event} conditions converged to another solution "
                                          f"({u} = {float(z[i]):.6g}, seed {seed[u]:.6g}); no {event} of this "
                                          "orbit here")
        exact_text = mpmath.nstr(z[n], digits)
        orbit_text = {u: mpmath.nstr(z[i], digits) for i, u in enumerate(fam.unknowns)}
        t_hat_text = mpmath.nstr(z[n + 1], digits) if graze_tau else None
    if not float(z[n]) > 0:
        raise GearRattleError(f"the exact {event} conditions give {free} = {float(z[n]):.6g} ≤ 0: no {event} here")
    orbit = {u: float(z[i]) for i, u in enumerate(fam.unknowns)}
    solved = {**given, free: float(z[n])}
    p = Params(solved["delta"], solved["eps"], solved["beta"], kappa)
    x_exact = dict(zip(fam.unknowns, z[:n]))
    adm = verify_point(fam, event, x_exact, m, p, digits)
    ok, reason, check = adm.ok, adm.reason, adm.message
    if not ok and event == "plus1":
        check += ("; on the +1 line (146) v₂₁ = 4β₁mπ²/(m²π² − 4) − mπ, negative wherever the line is "
                  "inside 0 < ε < 4πδ: no true orbit has a +1 point there")
    if not ok and reject:
        raise GearRattleError(f"the exact {event} point {free} = {float(z[n]):.6g} is rejected: its "
                              f"{fam.label(m)} {phase}-phase orbit fails the a-posteriori check: {check}")
    out = {free: float(z[n]), "asymptotic": q0, "event": event, "family": fam.family, "model": fam.model,
           "type": fam.label(m), "m": m, "phase": phase, "given": given,
           "orbit": orbit, "orbit_exact": orbit_text, "digits": digits, "exact": exact_text,
           "verified": ok, "check": check, "reason": reason, "margin": float(adm.margin),
           "multipliers": _point_multipliers(fam, x_exact, m, p),
           "in_regime": p.eps < 4 * math.pi * p.delta, **extra_out}
    if graze_tau:
        # The time of the graze itself, y' = 0 on y = −β (eq. 69), not measured from φ.
        out["orbit"]["t_hat"] = float(z[n + 1])
        out["orbit_exact"]["t_hat"] = t_hat_text
    if kappa:
        out["given"]["kappa"] = kappa
    return out


def _point_multipliers(fam, x, m, p) -> list:
    """Multipliers at an exact point, from the root as solved (at a PWL fold, σ rounded to
    a float moves the trace by ~κ·ulp(σ)). At a grazing impact (v = 0) the saltation
    matrix (52) is singular and so are the multipliers: NaN (null in JSON)."""
    try:
        return list(multipliers(fam, x, m, p, exact=True))
    except ZeroDivisionError:
        return [complex(math.nan, math.nan)] * 2


def _cause(msg: str) -> str:
    """A solver failure message without its numbers, to count failures by cause."""
    # Drop parenthesised details, but not orbit labels such as P(1,1,0).
    msg = re.sub(r"\((?!\d+,\d+,\d+\))[^()]*\)", "", msg.split(":")[0] if msg.startswith("no multiplier") else msg)
    # Numbers with a point or an exponent are values; small integers (leg numbers, +1) are words.
    return re.sub(r"[-+]?\d+(\.\d*(e[-+]?\d+)?|e[-+]?\d+)", "#", msg).strip()


def loci(family: str, m: int, beta: float, *, kappa=None, exact=False, deltas=None, events=LINE_EVENTS,
         digits: int = 20, progress=None) -> list[dict]:
    """Every available line of ``family`` for period m at fixed β, as (ε, 4πδ − ε) points.

    ``events``: which lines (default :data:`LINE_EVENTS`; the CLI asks for all of
    :data:`EVENTS`, the +1 lines included). With ``exact``, each exact line drops the
    points whose orbit fails the a-posteriori check and says how many and why
    (``rejected``, ``rejected_by``), and likewise for points the solver did not find
    (``unsolved``, ``unsolved_by``).
    """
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
                eps = asymptotic_line(fam, m, phase, event, beta, deltas, kappa)
            except GearRattleError as exc:
                out.append({"event": event, "phase": phase, "note": str(exc), "points": []})
                continue
            line_d = deltas
            fin = np.flatnonzero(np.isfinite(eps))
            if not len(fin) and event == "graze":
                # Even m: the grazing lines (71), (134), (136) are δ = 4β/(πm²) + …, the same
                # for every ε — no ε solves them at a given δ. Parametrise by ε instead.
                out += _graze_by_eps(fam, family, m, phase, beta, kappa, exact, digits, progress)
                continue
            if len(fin) and len(fin) < 40:
                # Grazing lines live in a narrow band of δ: resample it.
                lo = deltas[max(fin[0] - 1, 0)]
                hi = deltas[min(fin[-1] + 1, len(deltas) - 1)]
                line_d = np.geomspace(lo, hi, 60)
                eps = asymptotic_line(fam, m, phase, event, beta, line_d, kappa)
            line = {"event": event, "phase": phase if event != "fold" else "both", "method": "asymptotic",
                    "delta": line_d.tolist(), "eps": eps.tolist(), "x": eps.tolist(),
                    "y": (4 * math.pi * line_d - eps).tolist()}
            note, exists = _itinerary_note(fam, m, phase, event, beta, line_d, eps)
            if note:
                line["note"] = note
                line["orbit_exists"] = exists
            out.append(line)
            if exact:
                out.append(_exact_line(family, m, phase, event, beta, kappa, digits, line_d, eps, line["phase"],
                                       progress))
    return out


def asymptotic_line_by_eps(fam, m, phase, event, beta, epss, kappa=None):
    """δ on the asymptotic locus for each ε (β fixed); NaN where there is none with ε < 4πδ."""
    epss = np.asarray(epss, float)
    g = lambda d: asymptotic_condition(fam, m, phase, event, d, epss, beta, kappa)
    # Stop short of ε₁ = 4π, where the expansions have poles (as asymptotic_line does):
    # a sign change across a pole is not a line.
    return solve_free(g, epss / (0.97 * 4 * math.pi), np.full_like(epss, 1.0))


def _graze_by_eps(fam, family, m, phase, beta, kappa, exact, digits, progress):
    """A grazing line sampled in ε (for lines of nearly constant δ), asymptotic and exact."""
    # The lines of period m end on x + y = 4πδ = 16β/m² (section 7.1.3): sample ε below that.
    epss = np.geomspace(16 * beta / m**2 * 1e-3, 16 * beta / m**2 * 0.999, 60)
    d = asymptotic_line_by_eps(fam, m, phase, "graze", beta, epss, kappa)
    line = {"event": "graze", "phase": phase, "method": "asymptotic", "delta": d.tolist(), "eps": epss.tolist(),
            "x": epss.tolist(), "y": (4 * math.pi * d - epss).tolist(), "parametrised_by": "eps"}
    out = [line]
    if exact:
        ex = _exact_line(family, m, phase, "graze", beta, kappa, digits, d, epss, phase, progress, free="delta")
        out.append(ex)
    return out


def _itinerary_note(fam, m, phase, event, beta, line_d, eps):
    """Where a P(m,1,1) line runs with v₂ < 0 at leading order (eqs. 133-136), say so:
    no true orbit has that bifurcation there (the (144) '+' and (146) lines)."""
    if fam.family != "P11" or event in ("fold", "graze"):
        return None, None  # the fold is at ε ~ δ², out of reach of the ε ~ δ expansion; on the graze v₂ = 0
    imp = families.get("P11", "impact")
    ok = np.isfinite(eps)
    if not ok.any():
        return None, None
    v2 = np.full(len(eps), np.nan)
    v2[ok] = [float(imp.expansion("v2", phase, m, Params(d, e, beta))) for d, e in zip(line_d[ok], eps[ok])]
    bad = int((v2[ok] < 0).sum())
    if not bad:
        return None, None
    return (f"v₂ < 0 at leading order on {bad} of {int(ok.sum())} points (eqs. 133-136): the orbit does not exist "
            "there, so neither does this bifurcation; its exact points are rejected"), (v2 > 0).tolist()


def _exact_line(family, m, phase, event, beta, kappa, digits, line_d, eps, label, progress, free="eps"):
    """Exact points on a subsample of where the asymptotic line exists; rejected and
    unsolved points are dropped (NaN) and counted by cause. ``free``: the parameter
    solved for at each point ("eps" at the line's δ, or "delta" at its ε)."""
    ex, rejected, unsolved = [], {}, {}
    last, continued = None, 0  # the previous verified exact orbit, and how often it seeded a point
    keep = np.flatnonzero(np.isfinite(eps) & np.isfinite(line_d))
    keep = set(keep[np.linspace(0, len(keep) - 1, min(len(keep), 24)).astype(int)].tolist()) if len(keep) else set()
    for i, (d, e) in enumerate(zip(line_d, eps)):
        if i not in keep or not math.isfinite(e):
            ex.append(math.nan)
            continue
        if progress:
            progress(f"loci: exact {event} {phase} {i + 1}/{len(line_d)}")
        at = dict(delta=float(d)) if free == "eps" else dict(eps=float(e))
        try:
            try:
                r = locate(family, m, phase, event, **at, beta=beta, kappa=kappa, digits=digits, reject=False)
            except GearRattleError:
                if last is None:
                    raise
                # Continue along the line: start from the neighbouring exact orbit.
                r = locate(family, m, phase, event, **at, beta=beta, kappa=kappa, digits=digits, reject=False,
                           seed=last)
                continued += 1
        except GearRattleError as exc:
            key = _cause(str(exc))
            unsolved[key] = unsolved.get(key, 0) + 1
            ex.append(math.nan)
            continue
        if r["verified"]:
            last = r["orbit"]
        if not r["verified"]:
            rejected[r["reason"]] = rejected.get(r["reason"], 0) + 1
            ex.append(math.nan)
            continue
        ex.append(r[free])
    ex = np.array(ex)
    if free == "delta":
        dd, ee = ex, np.asarray(eps, float)
    else:
        dd, ee = np.asarray(line_d, float), ex
    return {"event": event, "phase": label, "method": "exact", "delta": dd.tolist(),
            "eps": ee.tolist(), "x": ee.tolist(), "y": (4 * math.pi * dd - ee).tolist(),
            "tried": len(keep), "verified": int(np.isfinite(ex).sum()),
            "rejected": sum(rejected.values()), "rejected_by": rejected,
            "unsolved": sum(unsolved.values()), "unsolved_by": unsolved, "continued": continued}
