"""Rattling periodic orbits at given parameters: existence, stability, a-posteriori check.

For each family the generated δ-expansions give a first answer (``method =
"asymptotic"``); the exact gluing equations f(x, p) = 0 are then solved with
``mpmath.findroot`` seeded by it (``method = "exact"`` reports those digits). The
conditions f = 0 are only necessary (section 5.2): every orbit reported here has also
been checked a posteriori — each leg stays in the regime its itinerary names, with
no extra boundary crossing — and an orbit that fails the check is not reported.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mpmath
import numpy as np

from . import families
from .errors import GearRattleError
from .generated import model_numpy as flow_np
from .params import Params, whole


@dataclass
class Orbit:
    family: str
    model: str
    m: int
    phase: str
    values: dict  # unknown name → float (as printed: asymptotic or exact)
    multipliers: tuple[complex, complex]
    stable: bool
    method: str
    verified: bool
    check: str  # what the a-posteriori itinerary check found
    exact: dict = field(default_factory=dict)  # unknown name → mpf, when solved exactly

    @property
    def type(self) -> str:
        return families.LABELS[self.family].format(m=self.m)

    def as_json(self) -> dict:
        out = {"type": self.type, "m": self.m, "phase": self.phase, "model": self.model}
        out.update({k: float(v) for k, v in self.values.items()})
        out["multipliers"] = [[float(z.real), float(z.imag)] for z in self.multipliers]
        # ``method`` says where the printed unknowns come from; the multipliers always come
        # from the verified exact root (see one_orbit).
        out.update(stable=self.stable, method=self.method, multipliers_from="exact root",
                   verified=self.verified, check=self.check)
        return out


# -- exact solution --------------------------------------------------------------------

def solve_exact(fam: families.Family, m: int, phase: str, params: Params, seed: dict | None = None,
                digits: int = 30):
    """Root of the exact gluing equations near the asymptotic orbit, at ``digits`` digits."""
    if seed is None:
        seed = {u: fam.expansion(u, phase, m, params) for u in fam.unknowns}
    with mpmath.workdps(digits + 10):
        p = fam.param_args(params, m, "mp")
        f = lambda *x: list(fam.mp.residuals(*x, *p))
        n = len(fam.unknowns)
        J = lambda *x: _jac(fam, x, p, n)
        x0 = [mpmath.mpf(seed[u]) for u in fam.unknowns]
        scale = max(abs(params.delta), abs(params.beta), abs(params.eps)) ** 2
        try:
            x = mpmath.findroot(f, x0, J=J, tol=mpmath.mpf(10) ** (-2 * digits) * scale, maxsteps=60)
        except (ValueError, ZeroDivisionError) as exc:
            raise NoOrbit(f"findroot did not converge from the asymptotic seed ({exc})") from None
        x = [x] if n == 1 else [x[i] for i in range(n)]
        res = max(abs(r) for r in f(*x))
        if not res <= mpmath.mpf(10) ** (-digits) * scale:
            raise NoOrbit(f"residual {mpmath.nstr(res, 3)} after findroot")
        return dict(zip(fam.unknowns, x))


def _jac(fam, x, p, n):
    vals = fam.mp.jacobian(*x, *p)
    return mpmath.matrix([[vals[i * n + j] for j in range(n)] for i in range(n)])


class NoOrbit(Exception):
    """No orbit of this type here: the exact equations have no root near the seed."""


# -- a-posteriori itinerary check -------------------------------------------------------

_FLOWS = {
    "freeplay": lambda t0, s, y0, v0, p: flow_np.freeplay_state(t0, s, y0, v0, p.delta, p.eps),
    "contact_plus": lambda t0, s, y0, v0, p: flow_np.contact_plus_state(t0, s, y0, v0, p.delta, p.eps, p.beta, p.kappa),
    "contact_minus": lambda t0, s, y0, v0, p: flow_np.contact_minus_state(t0, s, y0, v0, p.delta, p.eps, p.beta, p.kappa),
}


def leg_data(fam, x: dict, m: int, params: Params):
    """(regime, entry time, y, y', duration) for each leg of the orbit."""
    vals = fam.np.legs(*[float(x[u]) for u in fam.unknowns], *fam.param_args(params, m))
    vals = [float(v) for v in vals]
    return [(reg, *vals[4 * i: 4 * i + 4]) for i, reg in enumerate(fam.np.LEG_REGIMES)]


def verify_itinerary(fam, x: dict, m: int, params: Params, samples: int = 2001) -> tuple[bool, str]:
    """Does every leg stay in its regime, with no extra boundary crossing?

    Each leg is sampled densely on its closed-form flow; freeplay legs must keep
    |y| < β inside, contact legs y > β (or y < −β). Turning points of freeplay legs (where
    a grazing would happen first, eqs. 69-71) are located on the samples and their
    margin is reported.
    """
    b = params.beta
    report = []
    for i, (reg, t0, y0, v0, dur) in enumerate(leg_data(fam, x, m, params)):
        if not dur > 0:
            return False, f"leg {i} ({reg}) has duration {dur:.3g} ≤ 0"
        s = np.linspace(0.0, dur, samples)[1:-1]
        y, v = (np.asarray(a, dtype=float) for a in _FLOWS[reg](t0, s, y0, v0, params))
        if reg == "freeplay":
            # Entered at one boundary: the margin that matters is to the *other* one (a
            # grazing there, eqs. 70-71) and that the leg does not leave early.
            far = b + np.sign(y0) * y
            near = b - np.sign(y0) * y
            margin = np.minimum(far, near)
            other = "−" if y0 > 0 else "+"
            y_end, v_end = (float(np.asarray(a)) for a in _FLOWS[reg](t0, dur, y0, v0, params))
            if np.sign(y_end) != np.sign(y0):
                # It ends on the far boundary (P(m,1,1)): the grazing measure is the arrival
                # speed there (v₂ of eqs. 133-136), not the distance, which is 0 at the end.
                report.append(f"leg {i} freeplay reaches y = {other}β at t = {t0 + dur:.6g} with "
                              f"|y'| = {abs(v_end):.3g}")
            else:
                k = int(np.argmin(far))
                report.append(f"leg {i} freeplay comes within {far[k]:.3g} of y = {other}β "
                              f"at t = {t0 + s[k]:.6g}")
        elif reg == "contact_plus":
            margin = y - b
        else:
            margin = -b - y
        k = int(np.argmin(margin))
        if margin[k] <= 0:
            return False, (f"itinerary broken: leg {i} ({reg}) crosses its boundary by {-margin[k]:.3g} "
                           f"at t = {t0 + s[k]:.6g}")
    return True, "itinerary ok: " + "; ".join(report) + f" (β = {b:.3g})"


# -- stability -------------------------------------------------------------------------

def multipliers(fam, x: dict, m: int, params: Params, exact=False):
    """Floquet multipliers: eigenvalues of the monodromy matrix (sections 5.3, 6.1.2)."""
    if exact:
        with mpmath.workdps(30):
            vals = fam.mp.monodromy(*[x[u] for u in fam.unknowns], *fam.param_args(params, m, "mp"))
            M = np.array([[complex(vals[0]), complex(vals[1])], [complex(vals[2]), complex(vals[3])]]).real
    else:
        vals = fam.np.monodromy(*[float(x[u]) for u in fam.unknowns], *fam.param_args(params, m))
        M = np.array(vals, dtype=float).reshape(2, 2)
    lam = np.linalg.eigvals(M)
    lam = sorted(lam, key=lambda z: (-abs(z), -z.imag))
    return tuple(complex(z) for z in lam)


# -- the user-facing call ---------------------------------------------------------------

def orbits(params: Params, m_max: int = 4, exact: bool = False, digits: int = 30,
           family: str | None = None) -> list[Orbit]:
    """Every P(m,1,0) / P(m,1,1) orbit (m ≤ m_max, in- and out-of-phase) that exists here."""
    m_max = whole("m_max", m_max, 1, 64)
    digits = whole("digits", digits, 15, 1000)
    out = []
    fams = [f for f in families.available() if f.model == params.model and (family is None or f.family == family)]
    if family is not None and not fams:
        families.get(family, params.model)  # raises with the list of what exists
    for fam in fams:
        for m in range(1, m_max + 1):
            for phase in fam.np.PHASES:
                orb = one_orbit(fam, m, phase, params, exact, digits)
                if orb is not None:
                    out.append(orb)
    return out


def one_orbit(fam, m, phase, params, exact=False, digits=30) -> Orbit | None:
    has_exp = fam.has_expansion(phase, m)
    try:
        if has_exp:
            asym = {u: fam.expansion(u, phase, m, params) for u in fam.unknowns}
        else:
            asym = fam.seed_from_impact(phase, m, params)
    except (ZeroDivisionError, ValueError, OverflowError, GearRattleError):
        return None
    if not all(np.isfinite(float(v)) for v in asym.values()):
        return None
    try:
        ex = solve_exact(fam, m, phase, params, asym, digits if exact else 20)
    except NoOrbit:
        return None
    if not _same_branch(fam, asym, ex, params):
        return None  # findroot wandered to another orbit type's root: not this branch
    ok, msg = verify_itinerary(fam, ex, m, params)
    if not ok:
        return None
    # Without a generated expansion there is no asymptotic answer to report: say so.
    use_exact = exact or not has_exp
    values = ex if use_exact else asym
    # Stability always from the verified exact root: the monodromy is far more sensitive
    # than the orbit — Φ₂(σ) turns by ωσ with ω ~ √(2κ), so an O(δ²) error in a contact
    # time is an O(1) error in the PWL multipliers (P(m,1,1) is expanded to δ¹ only).
    lam = multipliers(fam, ex, m, params, exact=True)
    stable = max(abs(z) for z in lam) < 1
    method = "exact" if exact else ("asymptotic" if has_exp else "exact (seeded by the impacting orbit)")
    return Orbit(fam.family, fam.model, m, phase, {k: float(v) for k, v in values.items()}, lam, stable,
                 method, True, msg, ex)


def _same_branch(fam, asym, ex, params) -> bool:
    """The exact root lies near the seed: phases agree to within the seed's own accuracy."""
    for u in fam.unknowns:
        a, e = float(asym[u]), float(ex[u])
        if u.startswith(("phi", "psi")):
            if abs(a - e) > 0.25:
                return False
        elif abs(a - e) > 0.5 * max(abs(a), abs(e)) + 1e-300:
            return False
    return True


def silent(params: Params) -> dict:
    """Permanent-contact (silent) solution, eqs. (22)-(23)."""
    if params.kappa is None:
        eps_max = float(flow_np.silent_eps_max_impact(params.delta))
        note = ("κ → ∞ bound (23); the impacting model itself cannot hold permanent contact, "
                "pass --kappa for the PWL model of eq. (22)")
    else:
        eps_max = float(flow_np.silent_eps_max(params.delta, params.kappa))
        note = "bound (22) of the PWL model"
    return {"exists": params.eps < eps_max, "eps_max": eps_max, "note": note}



def entry_state(o: Orbit, params: Params):
    """(t, y, y') where the orbit enters its first leg: a start for simulation on it."""
    fam = families.get(o.family, o.model)
    return tuple(leg_data(fam, o.exact, o.m, params)[0][1:4])
