"""Attractor census: which attractor each start of eq. (14) settles on (issue 11, items 1-2).

A set of starts (a grid over (y, y') at the forcing phase t0, or seeded random draws) is
advanced by the batch back end one forcing period at a time, so that every trajectory
leaves its stroboscopic samples X_k = (y, y')(t0 + k). Each start gets one verdict:

* **silent** — permanent contact at +β (PWL: in contact, y > β, no event over the whole
  sample window; impacting model, r < 1: stuck on +β);
* **a periodic orbit** — the strobe repeats with period m ≤ ``m_max``. The first
  trajectory of a chunk that comes near a period-m cycle (strobe residual below
  ``CANDIDATE_TOL``) seeds the engine (:func:`gearrattle.engine.refine`): the exact orbit,
  its type and multipliers, once per distinct attractor, matched afterwards by strobe
  state. A trajectory is labelled there when its residual is below ``rtol``, or earlier,
  when it enters the orbit's *contraction neighbourhood* (below);
* **non-periodic** — neither, after the budget of periods, and far from every period
  (best residual above ``CANDIDATE_TOL``): its largest Lyapunov exponent, from the product
  of flow Jacobians and impact saltation matrices (eqs. 45-52) along the trajectory, says
  "chaotic" when clearly positive (more than three standard errors above 0);
* **undecided** — anything else (the periods run are recorded per start).

Contraction neighbourhood (why early labelling is sound). Let X* be a strobe point of a
stable period-m orbit, J = DP^m(X*) its strobe-map Jacobian (exact: the product of the
generated flow Jacobians and saltations over the m periods from X*), and V the real
Jordan basis of J (eigenvectors; real and imaginary parts for a complex pair). In the
coordinates w = V⁻¹(X − X*) the linear part is diag(λ₁, λ₂) or ρ·rotation, so its
2-norm is ρ = max|λ| < 1, and P^m(X) − X* = J(X − X*) + R(X) with ‖V⁻¹R‖ ≤ K‖w‖² on the
ball where the itinerary does not change (the flows are analytic and the impacts
transversal there). Then ‖w_{k+1}‖ ≤ (ρ + K‖w_k‖)‖w_k‖, which for ‖w_k‖ ≤ r* =
(1 − ρ)/(2K) is at most ((1 + ρ)/2)‖w_k‖: the ball is mapped into itself and every
start in it converges to X*. K is measured, not interval-proven: the second-order
remainder is sampled on a circle of radius h in w (8 directions, h = ``_PROBE``) and
multiplied by ``_K_SAFETY``; r* is capped at h, and set to 0 (no early labelling) if
any probe changes the orbit's impact counts (the ball would cross a grazing).
``certify.py`` is the place for an interval version.

A start on a wall moving outward (impacting model) impacts at once: y' → −r y'.
Chunks are independent (each discovers and refines its own attractors), so the labels
do not depend on how chunks are scheduled; :func:`merge` names the attractors of all
chunks in chunk order. The batch back end is one function, :data:`BACKENDS`
(``simulate_batch`` today; the compiled kernel of issue 11 item 6 can be registered
there without touching the census).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import GearRattleError
from .params import Params

__all__ = ["census_chunk", "merge", "wilson", "grid_starts", "random_starts", "Attractor", "BACKENDS",
           "lyapunov", "strobe_jacobians", "CANDIDATE_TOL"]

#: Strobe residual (y/β, y'/(2πβ) units) below which a period is worth refining.
CANDIDATE_TOL = 1e-3
#: Radius (in the eigen-coordinates w) at which the second-order remainder is probed.
_PROBE = 1e-3
#: Factor on the sampled remainder constant K (why: 8 directions sample a circle).
_K_SAFETY = 4.0
#: Most boundary events per period-m cycle refined by the engine (why: its mpmath
#: Newton on 2-4 unknowns per event grows like the cube of their number); a longer
#: cycle is labelled when it settles to rtol, with its type from the strobe and counts.
_REFINE_EVENTS = 12
#: Digits of the exact refinement (the census needs the orbit, not 30 digits of it).
_DIGITS = 20
#: Periods between verdict checks (each is a few numpy reductions over the window).
_CHECK_EVERY = 8
#: Periods of the representative run for a Lyapunov exponent, and its blocks.
_LYAP_PERIODS = 500
_LYAP_BLOCKS = 10

# Codes of how a start was labelled (the store's ``how`` variable).
HOW = {"settled": 0, "captured": 1, "silent": 2, "non-periodic": 3, "undecided": 4}


def _simulate_batch(*args, **kw):
    from .batch import simulate_batch
    return simulate_batch(*args, **kw)


#: name → batch function with the signature of :func:`gearrattle.batch.simulate_batch`.
BACKENDS = {"batch": _simulate_batch}


# -- starts --------------------------------------------------------------------------------

def grid_starts(ny, nv, y_range, v_range):
    """Grid coordinates (end to end over both ranges) and the flattened starts (y, v)."""
    ys = np.linspace(float(y_range[0]), float(y_range[1]), int(ny))
    vs = np.linspace(float(v_range[0]), float(v_range[1]), int(nv))
    Y, V = np.meshgrid(ys, vs, indexing="ij")
    return ys, vs, Y.ravel(), V.ravel()


def random_starts(n, y_range, v_range, seed=0):
    """``n`` seeded uniform draws over the box y_range × v_range."""
    rng = np.random.default_rng(seed)
    return (rng.uniform(y_range[0], y_range[1], n), rng.uniform(v_range[0], v_range[1], n))


def check_starts(params: Params, y_range, v_range):
    b = params.beta
    for name, (lo, hi) in (("--y-range", y_range), ("--v-range", v_range)):
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise GearRattleError(f"{name} must be two finite numbers A < B (got {lo:g} {hi:g})")
    if params.kappa is None and (y_range[0] < -b or y_range[1] > b):
        raise GearRattleError(f"--y-range must lie in [-β, β] = [{-b:g}, {b:g}] for the impacting model "
                              f"(got {y_range[0]:g} {y_range[1]:g})")


def _wall_rule(params, r, y, v):
    """Impacting model: a start on a wall moving outward impacts at once (y' → −r y')."""
    if params.kappa is None:
        b = params.beta
        out = ((y >= b) & (v > 0)) | ((y <= -b) & (v < 0))
        v = np.where(out, -r * v, v)
    return y, v


# -- Jacobians along a trajectory ---------------------------------------------------------

def _leg_phi(F, regime, s, params):
    from .simulation import CONTACT_MINUS, CONTACT_PLUS, FREEPLAY
    if regime == FREEPLAY:
        a = F.freeplay_jacobian(s, params.delta)
    elif regime == CONTACT_PLUS:
        a = F.contact_plus_jacobian(s, params.delta, params.kappa)
    elif regime == CONTACT_MINUS:
        a = F.contact_minus_jacobian(s, params.delta, params.kappa)
    else:  # stuck on a wall: the state is held there
        return np.zeros((2, 2))
    return np.array([[a[0], a[1]], [a[2], a[3]]], dtype=float)


def strobe_jacobians(traj, params: Params, r: float, t_start: float, n: int):
    """Jacobians of the one-period strobe maps X(t_start + k) ↦ X(t_start + k + 1),
    k = 0..n−1, along ``traj`` (a :class:`~gearrattle.simulation.Trajectory`): products of
    the generated flow Jacobians Φ (eqs. 45, 47) of the legs, split at the strobe times,
    and the saltation matrix of each impact (eq. 49 with restitution r, eq. 52)."""
    from .generated import model_math as F
    impacts = {float(t): (side, float(v)) for (t, kind, side, v) in traj.events if kind == "impact"}
    legs = traj.legs
    t_end = t_start + n
    out = [np.eye(2) for _ in range(n)]
    for i, (ta, reg, *_rest) in enumerate(legs):
        ta = float(ta)
        tb = float(legs[i + 1][0]) if i + 1 < len(legs) else float(traj.final[0])
        a, b = max(ta, t_start), min(tb, t_end)
        while a < b:
            k = int(math.floor(a - t_start + 1e-12))
            k = min(k, n - 1)
            c = min(b, t_start + k + 1)
            out[k] = _leg_phi(F, reg, c - a, params) @ out[k]
            a = c
        if tb in impacts and t_start <= tb < t_end:
            side, vin = impacts[tb]
            k = min(int(math.floor(tb - t_start + 1e-12)), n - 1)
            fn = F.impact_saltation_plus_r if side > 0 else F.impact_saltation_minus_r
            s = fn(tb, vin, params.delta, params.eps, r)
            out[k] = np.array([[s[0], s[1]], [s[2], s[3]]], dtype=float) @ out[k]
    return out


def lyapunov(params: Params, r: float, t0: float, y: float, v: float, periods: int = _LYAP_PERIODS):
    """Largest Lyapunov exponent per forcing period from (y, y') at t0, with a standard
    error from ``_LYAP_BLOCKS`` block means: the strobe-map Jacobians along one exact
    trajectory (:func:`strobe_jacobians`), renormalised every period (Benettin/QR)."""
    from .simulation import simulate
    tr = simulate(params.delta, params.eps, params.beta, params.kappa, y0=y, v0=v, t0=t0,
                  periods=periods, r=r, max_events=200_000)
    n = int(math.floor(float(tr.final[0]) - t0 + 1e-9))
    if n < _LYAP_BLOCKS:
        return None, None
    Js = strobe_jacobians(tr, params, r, t0, n)
    u = np.array([1.0, 1.0]) / math.sqrt(2)
    logs = np.empty(n)
    for k, J in enumerate(Js):
        u = J @ u
        g = float(np.hypot(u[0], u[1]))
        if g == 0:
            return -math.inf, 0.0
        logs[k] = math.log(g)
        u = u / g
    blocks = logs[: n - n % _LYAP_BLOCKS].reshape(_LYAP_BLOCKS, -1).mean(axis=1)
    return float(logs.mean()), float(blocks.std(ddof=1) / math.sqrt(_LYAP_BLOCKS))


# -- attractors ---------------------------------------------------------------------------

@dataclass
class Attractor:
    """One attractor met by a chunk: its type, strobe points at phase t0 (rows (y, y')),
    and for a stable orbit the exact orbit and its contraction neighbourhoods."""

    type: str
    m: int = 0
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    orbit: dict | None = None  # ExactOrbit.as_json()
    stable: bool | None = None
    lyapunov: float | None = None
    lyapunov_se: float | None = None
    radius: np.ndarray = field(default_factory=lambda: np.zeros(0))  # r* per strobe point
    frames: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 2)))  # V⁻¹ per point (scaled)
    seconds: float = 0.0

    def as_dict(self) -> dict:
        return {"type": self.type, "m": self.m, "points": self.points.tolist(), "orbit": self.orbit,
                "stable": self.stable, "lyapunov": self.lyapunov, "lyapunov_se": self.lyapunov_se,
                "radius": [float(x) for x in self.radius]}

    @classmethod
    def from_dict(cls, d):
        return cls(type=d["type"], m=d["m"], points=np.asarray(d["points"], dtype=float).reshape(-1, 2),
                   orbit=d["orbit"], stable=d["stable"], lyapunov=d["lyapunov"], lyapunov_se=d["lyapunov_se"],
                   radius=np.asarray(d["radius"], dtype=float))


class _Refiner:
    """Exact orbits of the period-m candidates a chunk meets, and their neighbourhoods."""

    def __init__(self, params: Params, r: float, scale):
        self.p, self.r, self.scale = params, r, scale
        self.failed = []  # (m, point): seeds the engine refused or found unstable

    def _sim(self, t0, y, v, periods):
        from .simulation import simulate
        p = self.p
        return simulate(p.delta, p.eps, p.beta, p.kappa, y0=y, v0=v, t0=t0, periods=periods, r=self.r)

    def _counts(self, tr):
        kinds = ("impact",) if self.p.kappa is None else ("contact_entry",)
        ev = [(s > 0) for (_, k, s, _) in tr.events if k in kinds]
        return sum(ev), len(ev) - sum(ev)

    def attractor(self, t, y, v, m):
        """The stable exact orbit of period m through (near) the strobe state (y, v) at
        time t, or None (recorded as failed, so the seed is not retried)."""
        import time

        from .engine import refine
        t1 = time.time()
        try:
            orb = refine(self.p, float(y), float(v), float(t), int(m), r=self.r, digits=_DIGITS)
        except GearRattleError:
            self.failed.append((m, np.array([y, v])))
            return None
        sy, sv = (float(z) for z in orb.strobe())
        ph = float(orb.t0)
        tr = self._sim(ph, sy, sv, m)
        pts = np.array([[sy, sv]] + [list(tr.at(ph + k)) for k in range(1, m)], dtype=float)
        a = Attractor(type=str(orb.type), m=m, points=pts, orbit=orb.as_json(), stable=bool(orb.stable))
        if not orb.stable:
            self.failed.append((m, np.array([y, v])))
            return None
        a.radius, a.frames = self._neighbourhoods(ph, pts, m)
        a.seconds = time.time() - t1
        return a

    def _neighbourhoods(self, ph, pts, m):
        """r* and V⁻¹ (in scaled coordinates) at each strobe point (module docstring)."""
        S = np.diag(1 / self.scale)
        radii, frames = np.zeros(m), np.zeros((m, 2, 2))
        for k in range(m):
            tr = self._sim(ph + k, pts[k, 0], pts[k, 1], m)
            want = self._counts(tr)
            J = np.eye(2)
            for Jk in strobe_jacobians(tr, self.p, self.r, ph + k, m):
                J = Jk @ J
            Js = S @ J @ np.linalg.inv(S)
            lam, vec = np.linalg.eig(Js)
            i = int(np.argmax(np.abs(lam)))
            rho = float(np.abs(lam).max())
            if abs(lam[i].imag) > 0:
                V = np.column_stack([vec[:, i].real, vec[:, i].imag])
            else:
                V = vec.real
            Vi = np.linalg.inv(V)
            L = Vi @ Js @ V
            frames[k] = Vi
            if not rho < 1:
                continue
            K, same = 0.0, True
            for th in np.linspace(0, 2 * math.pi, 8, endpoint=False):
                w = _PROBE * np.array([math.cos(th), math.sin(th)])
                x = pts[k] + (V @ w) * self.scale
                trp = self._sim(ph + k, x[0], x[1], m)
                same &= self._counts(trp) == want and trp.status == "ok"
                fin = np.array([float(trp.final[1]), float(trp.final[2])])
                w1 = Vi @ ((fin - pts[k]) / self.scale)
                K = max(K, float(np.linalg.norm(w1 - L @ w)) / _PROBE ** 2)
            if same:
                K = max(K * _K_SAFETY, 1e-300)
                radii[k] = min(_PROBE, (1 - rho) / (2 * K))
        return radii, frames

    def was_refused(self, m, y, v, tol):
        return any(mm == m and max(abs(pt[0] - y) / self.scale[0], abs(pt[1] - v) / self.scale[1]) < tol
                   for mm, pt in self.failed)


def _match(atts, m, y, v, scale, tol):
    """Index of the attractor (period m) with a strobe point within tol of (y, v), or −1."""
    for j, a in enumerate(atts):
        if a.m == m and a.points.size:
            d = np.max(np.abs(a.points - np.array([y, v])) / scale, axis=1)
            if np.min(d) < tol:
                return j
    return -1


# -- one chunk ----------------------------------------------------------------------------

def census_chunk(spec: dict, y0, v0) -> dict:
    """Verdicts for the starts (y0, v0) at phase spec["t0"] (module docstring).

    spec: delta, eps, beta, kappa (None: impacting), r, t0, periods (budget), m_max,
    rtol, backend (a key of :data:`BACKENDS`), keep (strobe samples to return per start).
    Returns per-start arrays ``code`` (index into ``attractors``, −1 undecided), ``how``
    (:data:`HOW`), ``periods``, ``final`` (y, y') and ``samples`` (last ``keep`` strobe
    states), and ``attractors`` (list of :meth:`Attractor.as_dict`).
    """
    p = Params(spec["delta"], spec["eps"], spec["beta"], spec["kappa"])
    r = float(spec.get("r", 1.0))
    t0 = float(spec.get("t0", 0.0))
    budget = int(spec["periods"])
    m_max = int(spec.get("m_max", 24))
    rtol = float(spec.get("rtol", 1e-7))
    keep = int(spec.get("keep", 0))
    sim = BACKENDS[spec.get("backend", "batch")]
    b = p.beta
    scale = np.array([b, 2 * math.pi * b])
    y = np.asarray(y0, dtype=float).copy()
    v = np.asarray(v0, dtype=float).copy()
    y, v = _wall_rule(p, r, y, v)
    N = y.size
    L = max(3 * m_max, keep, 16)
    H = np.full((N, L, 2), np.nan)  # scaled strobe samples, newest last
    Cp = np.zeros((N, L), dtype=np.int64)  # contacts/impacts at +β per period
    Cm = np.zeros((N, L), dtype=np.int64)
    Ce = np.zeros((N, L), dtype=np.int64)  # all boundary events per period
    code = np.full(N, -1, dtype=np.int64)
    how = np.full(N, HOW["undecided"], dtype=np.int64)
    ran = np.zeros(N)
    live = np.ones(N, dtype=bool)
    atts: list[Attractor] = []
    ref = _Refiner(p, r, scale)
    silent_j = -1
    # After a refused seed, a start waits a damping time before it may seed again (why:
    # a trajectory lingering near a saddle cycle would otherwise refine it every check).
    next_try = np.zeros(N)
    k = 0
    while k < budget and live.any():
        li = np.nonzero(live)[0]
        res = sim(p.delta, p.eps, b, p.kappa, y0=y[li], v0=v[li], t0=t0 + k, periods=1, r=r)
        k += 1
        yy = res.y if p.kappa is not None else np.clip(res.y, -b, b)  # last-ulp overshoot of a wall
        y[li], v[li] = yy, res.v
        ran[li] = k
        H[li, :-1] = H[li, 1:]
        H[li, -1, 0], H[li, -1, 1] = yy / scale[0], res.v / scale[1]
        for C, x in ((Cp, res.n_plus), (Cm, res.n_minus), (Ce, res.n_events)):
            C[li, :-1] = C[li, 1:]
            C[li, -1] = x
        if k % _CHECK_EVERY and k < budget:
            continue
        # 1. Inside the contraction neighbourhood of a known stable orbit.
        for j, a in enumerate(atts):
            if not a.radius.size or not np.any(a.radius > 0):
                continue
            li = np.nonzero(live)[0]
            X = np.stack([y[li], v[li]], axis=1)
            for q in range(a.m):
                if a.radius[q] <= 0:
                    continue
                w = ((X - a.points[q]) / scale) @ a.frames[q].T
                inside = np.hypot(w[:, 0], w[:, 1]) <= a.radius[q]
                code[li[inside]] = j
                how[li[inside]] = HOW["captured"]
                live[li[inside]] = False
        if k < min(L, budget):
            continue
        li = np.nonzero(live)[0]
        if not li.size:
            break
        # 2. Silent: permanent contact at +β (PWL), stuck on +β (impacting, r < 1).
        Hl = H[li]
        if p.kappa is not None:
            sil = (Ce[li].sum(axis=1) == 0) & np.all(Hl[:, :, 0] * b > b, axis=1)
        else:
            sil = np.all(np.abs(Hl[:, :, 0] - 1) <= 1e-12, axis=1) & np.all(Hl[:, :, 1] == 0, axis=1)
        if sil.any():
            if silent_j < 0:
                atts.append(Attractor(type="silent", points=np.array([[y[li[sil][0]], v[li[sil][0]]]])))
                silent_j = len(atts) - 1
            code[li[sil]] = silent_j
            how[li[sil]] = HOW["silent"]
            live[li[sil]] = False
            li, Hl = li[~sil], Hl[~sil]
        if not li.size:
            continue
        # 3. Periodic: the smallest m whose strobe residual is small, with whole event counts.
        resid = np.full((li.size, m_max), np.inf)
        for m in range(1, m_max + 1):
            kk = min(L - m, max(2 * m, 16))
            d = np.abs(Hl[:, L - kk:] - Hl[:, L - kk - m:L - m])
            resid[:, m - 1] = d.max(axis=(1, 2))
        best_m = np.argmax(resid <= CANDIDATE_TOL, axis=1) + 1
        near = np.any(resid <= CANDIDATE_TOL, axis=1)
        for i in np.nonzero(near)[0]:
            g, m = li[i], int(best_m[i])
            rm = resid[i, m - 1]
            j = _match(atts, m, y[g], v[g], scale, max(10 * rm, 1e-6))
            small = Ce[g, L - m:].sum() <= _REFINE_EVENTS * (2 if p.kappa is not None else 1)
            if j < 0 and small and k >= next_try[g] and not ref.was_refused(m, y[g], v[g], 1e-2):
                a = ref.attractor(t0 + k, y[g], v[g], m)
                if a is None:
                    next_try[g] = k + 2 / p.delta
                else:
                    atts.append(a)
                    j = len(atts) - 1
                    wq = [((np.array([y[g], v[g]]) - a.points[q]) / scale) @ a.frames[q].T for q in range(m)]
                    if any(np.hypot(*w) <= a.radius[q] for q, w in enumerate(wq)):
                        code[g], how[g], live[g] = j, HOW["captured"], False
                        continue
            if rm <= rtol:
                cyc = [(Cp[g, L - (c + 1) * m:L - c * m].sum(), Cm[g, L - (c + 1) * m:L - c * m].sum())
                       for c in range(2)]
                if cyc[0] != cyc[1]:
                    continue
                if j < 0:
                    # Settled on a cycle the engine refused (or unstable): keep it as data.
                    pts = np.array([H[g, L - m + q] * scale for q in range(m)])
                    atts.append(Attractor(type=f"P({m},{cyc[0][0]},{cyc[0][1]})", m=m, points=pts))
                    j = len(atts) - 1
                code[g], how[g], live[g] = j, HOW["settled"], False
    # 4. Out of budget: non-periodic (far from every period) or undecided.
    li = np.nonzero(live)[0]
    if li.size and k >= L:
        Hl = H[li]
        resid = np.full((li.size, m_max), np.inf)
        for m in range(1, m_max + 1):
            kk = min(L - m, max(2 * m, 16))
            resid[:, m - 1] = np.abs(Hl[:, L - kk:] - Hl[:, L - kk - m:L - m]).max(axis=(1, 2))
        # Only after SETTLE_DAMPING_TIMES damping times 2/δ (attractor.py): a shorter run
        # cannot tell a slow transient from a non-periodic attractor.
        from .attractor import SETTLE_DAMPING_TIMES
        far = (resid.min(axis=1) > CANDIDATE_TOL) & (k >= SETTLE_DAMPING_TIMES * 2 / p.delta)
        if far.any():
            g = li[far][0]
            lam, se = lyapunov(p, r, t0 + k, float(y[g]), float(v[g]))
            # Chaotic only when clearly positive; otherwise the starts stay undecided (a
            # negative or unclear exponent far from every period is a transient still).
            if lam is not None and se is not None and lam - 3 * se > 0:
                atts.append(Attractor(type="chaotic", points=np.zeros((0, 2)), lyapunov=lam, lyapunov_se=se))
                code[li[far]] = len(atts) - 1
                how[li[far]] = HOW["non-periodic"]
    samples = (H[:, L - keep:] * scale) if keep else np.zeros((N, 0, 2))
    return {"code": code, "how": how, "periods": ran, "final": np.stack([y, v], axis=1),
            "samples": samples, "attractors": [a.as_dict() for a in atts]}


# -- merging chunks -----------------------------------------------------------------------

def _same(a: dict, b: dict, scale, tol=1e-6) -> bool:
    if a["type"] != b["type"]:
        return False
    if a["type"] in ("silent", "chaotic", "non-periodic"):
        return True  # one label each (distinct chaotic attractors are not told apart)
    pa, pb = np.asarray(a["points"]), np.asarray(b["points"])
    if not pa.size or not pb.size:
        return False
    d = np.max(np.abs(pa[:, None, :] - pb[None, :, :]) / scale, axis=2)
    return bool(np.min(d) < tol)


def merge(chunks, beta) -> tuple[list[dict], list[np.ndarray]]:
    """Global attractors from the chunks' lists (in chunk order) and, per chunk, the map
    from its local codes to global indices (−1 stays −1)."""
    scale = np.array([beta, 2 * math.pi * beta])
    glob: list[dict] = []
    maps = []
    for ch in chunks:
        mp = []
        for a in ch:
            j = next((i for i, g in enumerate(glob) if _same(g, a, scale)), -1)
            if j < 0:
                glob.append(a)
                j = len(glob) - 1
            elif glob[j].get("orbit") is None and a.get("orbit") is not None:
                glob[j] = a
            mp.append(j)
        maps.append(np.array(mp + [-1], dtype=np.int64))  # index −1 → −1
    return glob, maps


def names(glob: list[dict]) -> list[str]:
    """Labels: the type, with "/2", "/3" … for further attractors of one type."""
    seen: dict = {}
    out = []
    for a in glob:
        n = seen.get(a["type"], 0) + 1
        seen[a["type"]] = n
        out.append(a["type"] if n == 1 else f"{a['type']}/{n}")
    return out


def wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval (95 %) for a fraction k/n."""
    if n == 0:
        return 0.0, 1.0
    ph = k / n
    den = 1 + z * z / n
    c = (ph + z * z / (2 * n)) / den
    h = z * math.sqrt(ph * (1 - ph) / n + z * z / (4 * n * n)) / den
    return max(0.0, c - h), min(1.0, c + h)


# -- basins: a grid census through the executor and the store -------------------------------

def _chunk_task(spec, y0, v0):
    """The executor's unit of work (top level: it is pickled to processes and Dask)."""
    return census_chunk(spec, y0, v0)


def default_budget(delta: float) -> int:
    """Periods per start before a verdict of 'non-periodic' or 'undecided': 10 damping times 2/δ."""
    return int(math.ceil(20 / delta))


def basins(params: Params, grid, y_range, v_range, *, t0=0.0, r=1.0, store=None, workers=1,
           scheduler=None, dask_processes=True, periods=None, m_max=24, rtol=1e-7, rows_per_chunk=None,
           progress=False, on_chunk=None, backend="batch") -> dict:
    """Census of the grid ``grid`` = (NY, NV) over y_range × v_range (end to end) at phase
    t0, chunk by chunk (blocks of rows of y) through :func:`gearrattle.executor.run_tasks`,
    each chunk written to the zarr ``store`` as it completes (resumable; a store path is
    derived from the sweep's definition when None). ``on_chunk(key)`` is called after
    each chunk is written. Returns labels (xarray DataArray over (y, v), −1 undecided),
    attractors (merged, with names), fractions with Wilson intervals, the store path."""
    import hashlib
    import json

    import xarray as xr

    from . import executor
    from .cli_args import version
    from .store import SweepStore

    ny, nv = (int(g) for g in grid)
    check_starts(params, y_range, v_range)
    ys, vs, Y, V = grid_starts(ny, nv, y_range, v_range)
    budget = int(periods or default_budget(params.delta))
    spec = dict(delta=params.delta, eps=params.eps, beta=params.beta, kappa=params.kappa, r=float(r),
                t0=float(t0), periods=budget, m_max=int(m_max), rtol=float(rtol), backend=backend)
    rows = int(rows_per_chunk or max(1, min(ny, 4096 // max(nv, 1))))
    identity = {"command": "basins", **{k: spec[k] for k in spec if k != "backend"},
                "grid": [ny, nv], "y_range": list(map(float, y_range)), "v_range": list(map(float, v_range)),
                "rows_per_chunk": rows}
    if store is None:
        h = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()[:10]
        store = f"gearrattle-basins-{h}.zarr"
    attrs = {"gearrattle_version": version(), "command": "basins", "model": params.model,
             **{k: ("inf" if v is None else v) for k, v in spec.items()}, "grid": [ny, nv],
             "description": "attractor census (census.py): code = chunk-local attractor index, "
                            "label = global attractor index (attrs 'attractors'), -1 undecided"}
    tmpl = xr.Dataset(
        {"code": (("y", "v"), np.full((ny, nv), -1, dtype=np.int16)),
         "label": (("y", "v"), np.full((ny, nv), -1, dtype=np.int16)),
         "how": (("y", "v"), np.full((ny, nv), HOW["undecided"], dtype=np.int8)),
         "periods": (("y", "v"), np.zeros((ny, nv), dtype=np.float64)),
         "final_y": (("y", "v"), np.full((ny, nv), np.nan)),
         "final_v": (("y", "v"), np.full((ny, nv), np.nan))},
        coords={"y": ys, "v": vs}, attrs={k: (json.dumps(v) if isinstance(v, list) else v) for k, v in attrs.items()})
    st = SweepStore(store, tmpl, {"y": rows, "v": nv}, identity)
    done = st.done()
    keys = [f"rows-{i:06d}" for i in range(0, ny, rows)]
    tasks = []
    for key in keys:
        if key in done:
            continue
        i = int(key.split("-")[1])
        sl = slice(i * nv, min(i + rows, ny) * nv)
        tasks.append((key, (spec, Y[sl], V[sl])))

    def on_result(key, out):
        i = int(key.split("-")[1])
        j = min(i + rows, ny)
        sh = (j - i, nv)
        st.write(key, {"y": slice(i, j)},
                 {"code": (("y", "v"), out["code"].reshape(sh).astype(np.int16)),
                  "how": (("y", "v"), out["how"].reshape(sh).astype(np.int8)),
                  "periods": (("y", "v"), out["periods"].reshape(sh)),
                  "final_y": (("y", "v"), out["final"][:, 0].reshape(sh)),
                  "final_v": (("y", "v"), out["final"][:, 1].reshape(sh))},
                 {"attractors": out["attractors"]})
        if on_chunk is not None:
            on_chunk(key)

    executor.run_tasks(_chunk_task, tasks, on_result, workers=workers, scheduler=scheduler,
                       dask_processes=dask_processes, progress=progress, desc="basins", done=len(done))
    glob, maps = merge([st.meta(k)["attractors"] for k in keys], params.beta)
    ds = st.open()
    code = ds["code"].values.astype(np.int64)
    label = np.full((ny, nv), -1, dtype=np.int64)
    for key, mp in zip(keys, maps):
        i = int(key.split("-")[1])
        j = min(i + rows, ny)
        label[i:j] = mp[code[i:j]]
    used = [i for i in range(len(glob)) if np.any(label == i)]  # attractors no start reached: dropped
    remap = np.full(len(glob) + 1, -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    label = remap[label]
    glob = [glob[i] for i in used]
    nm = names(glob)
    st.write("labels", {"y": slice(0, ny)}, {"label": (("y", "v"), label.astype(np.int16))})
    st.set_attrs(attractors=[{"label": n, **{k: a[k] for k in ("type", "m", "points", "stable", "lyapunov")}}
                             for n, a in zip(nm, glob)], labels=nm)
    n_tot = ny * nv
    counts = [int(np.sum(label == i)) for i in range(len(glob))]
    labels = xr.DataArray(label, coords={"y": ys, "v": vs}, dims=("y", "v"), name="label",
                          attrs={"labels": nm})
    return {"labels": labels, "names": nm, "attractors": glob, "counts": counts,
            "fractions": {n: c / n_tot for n, c in zip(nm, counts)},
            "intervals": {n: list(wilson(c, n_tot)) for n, c in zip(nm, counts)},
            "undecided": int(np.sum(label < 0)), "how": ds["how"].values.copy(),
            "periods": ds["periods"].values.copy(), "store": st.path, "chunks": len(keys),
            "computed": len(tasks)}
