"""Batch mode: many trajectories of eq. (14) at once, vectorised over numpy arrays.

The same algorithm and certificates as the scalar engine of
:mod:`gearrattle.simulation` (closed-form flows, bracketed crossings), applied to the
trajectories still unresolved in each round; used where only final states and event
counts are wanted (basins, parameter sweeps).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .errors import GearRattleError
from .generated import model_numpy as _gn
from .params import FIG17
from .simulation import _FLOAT, _WINDOW, _Engine, _validate

__all__ = ["BatchResult", "simulate_batch"]

@dataclass
class BatchResult:
    """Final states and per-trajectory boundary-event counts of :func:`simulate_batch`."""

    t: np.ndarray
    y: np.ndarray
    v: np.ndarray
    n_plus: np.ndarray  # contacts (entries) or impacts at +β
    n_minus: np.ndarray
    n_events: np.ndarray  # all boundary events (entries + exits, or impacts)
    fallback: np.ndarray  # trajectories finished by the scalar engine

    @property
    def final(self):
        return np.stack([self.t, self.y, self.v], axis=-1)


def simulate_batch(delta: float = FIG17["delta"], eps: float = FIG17["eps"],
                   beta: float = FIG17["beta"], kappa: float | None = FIG17["kappa"],
                   y0: Sequence[float] | np.ndarray = (0.0,), v0: Sequence[float] | np.ndarray | None = None,
                   t0: float = 0.0, periods: float = 200, r: float = 1.0,
                   max_rounds: int = 10_000_000, workers: int = 1) -> BatchResult:
    """Advance many initial conditions in lockstep with numpy (``model_numpy`` flows).

    One round advances every live trajectory by one leg of its itinerary; the legs are
    resolved with the same certificates as :func:`simulate` (convex-freeplay envelopes
    and the two-zero Hermite bound in contact), vectorised. Trajectories whose leg no
    fast certificate covers (non-convex freeplay, near-sticking contacts, starts inside
    contact, chattering into sticking) are finished by the scalar engine, so the result
    never steps over a crossing either; so are the last few event-rich trajectories,
    when a round's fixed numpy overhead would exceed the scalar cost.

    Per round and leg the cost is about one flow evaluation: the freeplay crossing is
    started from the undamped surrogate's root and the contact exit from π/ω plus the
    first-order delay of the drive, each refined by one degree-5 Taylor step
    (re-evaluated only for the few not yet accepted); the turning-point question of
    down-going legs is settled by the surrogate and an O(δσ³) bound, without a flow
    evaluation, except within that bound of −β.
    """
    y0 = np.atleast_1d(np.asarray(y0, dtype=float))
    if v0 is None:
        v0 = np.full_like(y0, 2 * math.pi * float(delta))
    v0 = np.broadcast_to(np.asarray(v0, dtype=float), y0.shape).copy()
    y0 = y0.copy()
    for yy, vv in zip(y0[:1], v0[:1]):
        _validate(delta, eps, beta, kappa, yy, vv, t0, periods, r)
    if not (np.all(np.isfinite(y0)) and np.all(np.isfinite(v0))):
        raise GearRattleError("y0 and v0 must be finite numbers")
    if kappa is None and np.any(np.abs(y0) > beta):
        raise GearRattleError(f"y0 must lie in [-beta, beta] for the impacting model, beta={beta}")
    args = (float(delta), float(eps), float(beta), None if kappa is None else float(kappa))
    rest = (float(t0), float(periods), float(r), max_rounds)
    if workers <= 1 or y0.size < 2 * workers:
        return _batch(*args, y0, v0, *rest)
    # numpy's elementwise kernels are single-threaded: split the batch over processes.
    from concurrent.futures import ProcessPoolExecutor

    parts = np.array_split(np.arange(y0.size), workers)
    import multiprocessing as _mp

    with ProcessPoolExecutor(max_workers=workers, mp_context=_mp.get_context("fork")) as ex:
        outs = list(ex.map(_batch, *[[a] * workers for a in args],
                           [y0[p] for p in parts], [v0[p] for p in parts],
                           *[[a] * workers for a in rest]))
    cat = lambda name: np.concatenate([getattr(o, name) for o in outs])  # noqa: E731
    return BatchResult(t=cat("t"), y=cat("y"), v=cat("v"), n_plus=cat("n_plus"),
                       n_minus=cat("n_minus"), n_events=cat("n_events"), fallback=cat("fallback"))


def _np_first_pos_root(c, b, h):
    """Vectorised :func:`_first_pos_root` for h ≠ 0 (∞ where there is no root).

    IEEE arithmetic covers the special cases of the scalar version without masks: a
    negative discriminant gives NaN (→ ∞), and c == 0 gives the roots 0 and −b/h of
    which only −b/h > 0 survives.
    """
    disc = b * b - 4 * h * c
    sq = np.sqrt(disc)
    # Stable quadratic formula: no cancellation between b and √disc.
    q = -0.5 * (b + np.where(b >= 0, sq, -sq))
    r1 = q / h
    r2 = c / q
    r1 = np.where(r1 > 0, r1, np.inf)
    r2 = np.where(r2 > 0, r2, np.inf)
    return np.minimum(r1, r2)


def _cos_sin(t):
    """(cos 2πt, sin 2πt) for arrays of times, reduced to [−½, ½] periods first.

    t − rint(t) is exact, and numpy's cos/sin are ~1.5× faster on [−π, π] than on the
    few periods a leg spans (why: they are a large part of each round).
    """
    ph = (2 * math.pi) * (t - np.rint(t))
    return np.cos(ph), np.sin(ph)


def _batch(d, e, b, kappa, y0, v0, t0, periods, r, max_rounds):
    with np.errstate(invalid='ignore', divide='ignore', over='ignore'):
        return _Batch(d, e, b, kappa, y0, v0, t0, periods, r).run(max_rounds)


#: Fixed number of Newton steps on the local degree-5 Taylor polynomial (see
#: :meth:`_Batch._taylor`): from x₀ = −g/g' the error shrinks like C·err² with
#: C = |g''/2g'| ≈ 0.3 at Fig. 17, i.e. 3e-7 → 3e-14 → 3e-28 for the largest step the
#: truncation tests accept (|x| ≈ 1e-3); the last correction is checked besides.
_TAYLOR_NEWTON = 3
#: Newton steps on the undamped surrogate for the first freeplay evaluation point.
_GUESS_STEPS = 2
#: Flow evaluations allowed per root before the trajectory goes to the scalar engine.
_ROOT_ITERS = 8
#: Below this many live trajectories a round's fixed numpy overhead exceeds what the
#: scalar engine (~15 µs per event) needs for them, so they are finished there.
_SCALAR_TAIL = 12


class _Batch:
    """Lockstep event-driven integration of many trajectories (see simulate_batch).

    State per trajectory: time as integer base ``tb`` + fraction ``tf`` ∈ [0, 1) (the
    forcing has period 1 and the flows depend on t₀ only through cos/sin 2πt₀, so the
    phase stays accurate to ulp(1) in long runs, as in the scalar engine), y, y' and the
    regime. Every round resolves one leg for each live trajectory; all work arrays are
    compressed to the trajectories still unresolved, so converged ones cost nothing.
    """

    def __init__(self, d, e, b, kappa, y0, v0, t0, periods, r):
        pi = math.pi
        self.d, self.e, self.b, self.kappa, self.r = d, e, b, kappa, r
        self.F0, self.Fmin = 4 * pi * d + e, 4 * pi * d - e
        self.fourpid, self.twopi = 4 * pi * d, 2 * pi
        self.t_end = t0 + periods
        N = y0.size
        base = math.floor(t0)
        self.tb = np.full(N, float(base))
        self.tf = np.full(N, t0 - base)
        self.y, self.v = y0.copy(), v0.copy()
        self.regime = np.zeros(N, dtype=np.int64)
        self.n_plus = np.zeros(N, dtype=np.int64)
        self.n_minus = np.zeros(N, dtype=np.int64)
        self.n_ev = np.zeros(N, dtype=np.int64)
        self.done = np.zeros(N, dtype=bool)
        self.fallback = np.zeros(N, dtype=bool)
        if kappa is not None:
            y, v = self.y, self.v
            self.regime[(y > b) | ((y == b) & (v > 0))] = 1
            self.regime[(y < -b) | ((y == -b) & (v < 0))] = -1
            # Starts inside contact (not on its boundary) go to the scalar engine.
            self.fallback |= self.regime != 0
            self.k2 = 2 * kappa
            self.omega = math.sqrt(2 * kappa - d * d / 4)  # eq. (29)
            self.half = pi / self.omega
            # Damped free oscillation: its zero after g(0) = 0 is exactly π/ω; a constant
            # push F̄ on the g-equation delays it by F̄ e^{δπ/2ω}/(κ g'(0)) (first order).
            self.delay = math.exp(d * pi / (2 * self.omega)) / kappa
        tp = self.twopi
        # max |F'|, |F''| for the bound on |g⁽⁴⁾| of the two-zero Hermite certificate.
        self.F1, self.F2 = tp * e, tp * tp * e
        self.tp2, self.tp3, self.tp4 = tp * tp, tp ** 3, tp ** 4

    # ------------------------------------------------------------------ helpers
    def _remaining(self, idx):
        return (self.t_end - self.tb[idx]) - self.tf[idx]

    def _advance(self, idx, s, y, v):
        """Move trajectories idx to time tf + s with state (y, v), renormalising tf."""
        tn = self.tf[idx] + s
        k = np.floor(tn)
        self.tb[idx] += k
        self.tf[idx] = tn - k
        self.y[idx] = y
        self.v[idx] = v

    def _finish(self, idx, y, v):
        self.tb[idx] = self.t_end
        self.tf[idx] = 0.0
        self.y[idx] = y
        self.v[idx] = v
        self.done[idx] = True

    def _taylor(self, sgn, k2, t0, s, g0, g1, trig=None):
        """Vectorised step of :meth:`_Engine._taylor_root`.

        Derivatives g⁽ⁿ⁾ come from the regime ODE g'' = ±F − δg' − 2κg (κ = 0 in
        freeplay); Newton on the degree-5 Taylor polynomial gives the step x, accepted
        when the truncation bounds on the zero and on g' there, and the last Newton
        correction, are below ~ulp. ``trig``: cos/sin 2π(t0 + s) when the caller has them.
        Returns (x, g'(s + x), accepted).
        """
        d, e = self.d, self.e
        if trig is None:
            trig = _cos_sin(t0 + s)
        ec = e * trig[0]
        es = e * trig[1]
        f0 = sgn * (self.fourpid + ec)
        f1 = (-self.twopi * sgn) * es
        f2 = (-self.tp2 * sgn) * ec
        f3 = (self.tp3 * sgn) * es
        f4 = (self.tp4 * sgn) * ec
        if k2 == 0:
            g2 = f0 - d * g1
            g3 = f1 - d * g2
            g4 = f2 - d * g3
            g5 = f3 - d * g4
            g6 = f4 - d * g5
        else:
            g2 = f0 - d * g1 - k2 * g0
            g3 = f1 - d * g2 - k2 * g1
            g4 = f2 - d * g3 - k2 * g2
            g5 = f3 - d * g4 - k2 * g3
            g6 = f4 - d * g5 - k2 * g4
        a2, a3, a4, a5 = g2 * 0.5, g3 * (1 / 6), g4 * (1 / 24), g5 * (1 / 120)
        b2, b3, b4, b5 = g2, g3 * 0.5, g4 * (1 / 6), g5 * (1 / 24)  # coefficients of p'
        x = -g0 / g1
        for _ in range(_TAYLOR_NEWTON):
            p = g0 + x * (g1 + x * (a2 + x * (a3 + x * (a4 + x * a5))))
            dp = g1 + x * (b2 + x * (b3 + x * (b4 + x * b5)))
            dx = p / dp
            x = x - dx
        x2 = x * x
        x4 = x2 * x2
        tol = 2.0**-50 * (t0 + s + 1)  # t0 ∈ [0, 1), s ≥ 0: ~ulp of the event time
        c6 = np.abs(g6) + self.tp4 * e  # ≳ |g⁽⁶⁾| near s
        ag1 = np.abs(g1)
        # The zero moves by ≤ c6 x⁶/720 / |g'|; g' (the exit or impact velocity) by
        # ≤ c6 |x|⁵/120, which must stay below ulp(g') as well.
        acc = ((c6 * (x4 * x2) * (1 / 720) <= tol * ag1) & (np.abs(dx) <= tol)
               & (c6 * (x4 * np.abs(x)) * (1 / 120) <= 2.0**-50 * ag1))
        gp = g1 + x * (g2 + x * (b3 + x * (b4 + x * b5)))
        return x, gp, acc

    def _fp_root(self, tt, yy, vv, lvl, lo, hi, guess, cph, sph):
        """Crossing y = lvl of the freeplay flow from (tt, yy, vv) in [lo, hi].

        Returns (s, y'(s), ok). Each iteration evaluates the flow only where the root is
        not yet accepted (why: most are accepted at the first evaluation). guess lies in
        [lo, hi]; cph, sph are cos/sin 2π(tt + guess).
        """
        n = tt.size
        s_out = np.zeros(n)
        v_out = np.zeros(n)
        ok = np.zeros(n, dtype=bool)
        act = np.arange(n)
        s = guess
        fp = _gn.freeplay_state
        trig = (cph, sph)
        ta, ya, va, la, lo_a, hi_a = tt, yy, vv, lvl, lo, hi  # first pass: all of them
        for it in range(_ROOT_ITERS):
            if it:
                ta, ya, va, la = tt[act], yy[act], vv[act], lvl[act]
                lo_a, hi_a = lo[act], hi[act]
            ys, vs = fp(ta, s, ya, va, self.d, self.e)
            x, vn, acc = self._taylor(1.0, 0.0, ta, s, ys - la, vs, trig)
            trig = None
            new = s + x
            inb = (new >= lo_a) & (new <= hi_a)  # False for NaN
            fin = acc & inb
            if fin.any():
                j = act[fin]
                s_out[j] = new[fin]
                v_out[j] = vn[fin]
                ok[j] = True
            keep = ~fin
            if not keep.any():
                break
            act = act[keep]
            s = np.where(inb, new, 0.5 * (lo_a + hi_a))[keep]  # bisect when it leaves
        return s_out, v_out, ok

    # ------------------------------------------------------------------ freeplay legs
    def freeplay_round(self, fi):
        """One freeplay leg (eq. 16) for each trajectory in fi (see _Engine.freeplay_leg).

        Convex legs only (y'' ≥ a_min > 0 on the window, eq. 37); others go to the
        scalar engine. The side is decided by the quadratic envelopes: up (the lower
        envelope stays above −β, or y' ≥ 0), down (the upper envelope reaches −β inside
        the window), or ambiguous, which locates the turning point y' = 0.
        """
        d, e, b = self.d, self.e, self.b
        F0, Fmin = self.F0, self.Fmin
        fp = _gn.freeplay_state
        tt, yy, vv = self.tf[fi], self.y[fi], self.v[fi]
        rem = self._remaining(fi)
        av = np.abs(vv)
        # Envelope window, as in _Engine.freeplay_leg (why: a_min > 0 on long runs).
        Wc = _WINDOW + 4 * av / Fmin if Fmin > 0 else np.full(fi.size, _WINDOW)
        capped = rem > Wc
        W = np.minimum(rem, Wc)
        vmax = av + F0 * W
        amax = F0 + d * vmax
        amin = Fmin - d * vmax
        convex = amin > 0
        if not convex.all():
            self.fallback[fi[~convex]] = True
        ymin_lo = yy - (vv * vv) / (2 * amin)
        up = convex & ((vv >= 0) | (ymin_lo > -b))
        # up: latest +β crossing (lower envelope); else: the upper envelope's first −β,
        # which certifies a downward crossing when it lies inside the window.
        c = np.where(up, yy - b, yy + b)
        hi = _np_first_pos_root(c, vv, np.where(up, amin, amax) * 0.5)
        dn = convex & ~up & (hi <= W)
        amb = convex & ~up & ~dn
        if amb.any():
            # Updates up/dn/hi; legs it restarts or finishes stay unselected.
            self._turning(fi, amb, up, dn, hi, W, capped, amin, amax, tt, yy, vv)
            c = np.where(up, yy - b, yy + b)  # some may have turned out to go up
        sel = up | dn
        lo = _np_first_pos_root(c, vv, np.where(up, amax, amin) * 0.5)
        # No crossing in the window: continue from its end, or finish the run.
        none = sel & (lo > W)
        over = sel & ~none & (hi > W)
        if over.any():
            # The latest crossing is past the window (only at the end of the run): look
            # at the window's end — crossed there, or not at all (one crossing at most).
            k = np.nonzero(over)[0]
            yw, vw = fp(tt[k], W[k], yy[k], vv[k], d, e)
            crossed = np.where(up[k], yw >= b, yw <= -b)
            hi[k[crossed]] = W[k[crossed]]
            q = ~crossed
            self._no_crossing(fi[k[q]], capped[k[q]], W[k[q]], yw[q], vw[q])
            sel[k[q]] = False
        if none.any():
            k = np.nonzero(none)[0]
            yw, vw = fp(tt[k], W[k], yy[k], vv[k], d, e)
            self._no_crossing(fi[k], capped[k], W[k], yw, vw)
        go = np.nonzero(sel & ~none)[0]
        if not go.size:
            return
        tt, yy, vv, lo, hi, up = tt[go], yy[go], vv[go], lo[go], hi[go], up[go]
        lvl = np.where(up, b, -b)
        # Undamped surrogate guess (as in _Engine._freeplay_guess): cheap Newton steps
        # from the bracket's midpoint. Its error, O(δ·Δy'·σ²) ≈ 1e-5, is far inside the
        # radius in which one Taylor step on the exact flow is accepted (~4e-3).
        twopi = self.twopi
        ck, sn = _cos_sin(tt)
        a0 = self.fourpid - d * vv
        c4 = e / (twopi * twopi)
        cy = yy - lvl
        sig = 0.5 * (lo + hi)
        for it in range(_GUESS_STEPS + 1):
            cph, sph = _cos_sin(tt + sig)
            if it == _GUESS_STEPS:
                break  # cos/sin at the guess are reused by the first Taylor step
            f = cy + sig * (vv + a0 * 0.5 * sig) + c4 * (ck - cph - twopi * sig * sn)
            fpr = vv + a0 * sig + (e / twopi) * (sph - sn)
            new = sig - f / fpr
            sig = np.where((new >= lo) & (new <= hi), new, sig)
        s, vs, ok = self._fp_root(tt, yy, vv, lvl, lo, hi, sig, cph, sph)
        j = fi[go]
        if not ok.all():
            self.fallback[j[~ok]] = True
            j, s, vs, up = j[ok], s[ok], vs[ok], up[ok]
        if self.kappa is None:
            vout = -self.r * vs
            # Chattering into sticking (see _Engine.run): the scalar engine replays this
            # leg from its start, so that the impact and the stick are decided (and
            # counted) in one place, as in simulate().
            stick = vout * vout <= 2 * F0 * 64 * 2.0**-52 * b
            if stick.any():
                self.fallback[j[stick]] = True
                go_on = ~stick
                j, s, vs, up, vout = j[go_on], s[go_on], vs[go_on], up[go_on], vout[go_on]
        side = np.where(up, 1, -1)
        self.n_ev[j] += 1
        self.n_plus[j] += up
        self.n_minus[j] += ~up
        if self.kappa is None:
            self._advance(j, s, side * b, vout)
        else:
            self._advance(j, s, side * b, vs)
            self.regime[j] = side

    def _no_crossing(self, idx, capped, W, yw, vw):
        """The leg has no crossing in its window: restart it at the window's end (the leg
        is split exactly there), or finish the run when the window reaches t_end."""
        if capped.any():
            self._advance(idx[capped], W[capped], yw[capped], vw[capped])
        fin = ~capped
        if fin.any():
            self._finish(idx[fin], yw[fin], vw[fin])

    def _turning(self, fi, amb, up, dn, hi, W, capped, amin, amax, tt, yy, vv):
        """Convex legs going down whose minimum may or may not reach −β.

        Locate the turning point y' = 0 (y' is monotone on a convex leg) by Newton on
        [−y'/a_max, −y'/a_min]: if y ≤ −β there the crossing is on the decreasing branch
        (down, bracket capped at the turning point); otherwise y stays above −β and the
        leg goes up. Updates up/dn/hi in place.
        """
        d, e, b, fp = self.d, self.e, self.b, _gn.freeplay_state
        k = np.nonzero(amb)[0]
        lo_m = -vv[k] / amax[k]
        hi_m = -vv[k] / amin[k]
        late = hi_m > W[k]
        if late.any():
            # The turning point may lie after the window: look at the window's end.
            kl = k[late]
            Wl = W[kl]
            yw, vw = fp(tt[kl], Wl, yy[kl], vv[kl], d, e)
            dec = vw < 0  # y decreasing on the whole window
            q = dec & (yw > -b)  # ... and still above −β: no crossing in it
            if q.any():
                self._no_crossing(fi[kl[q]], capped[kl[q]], Wl[q], yw[q], vw[q])
            r_ = dec & (yw <= -b)  # crossed −β inside the window: down, bracket to W
            dn[kl[r_]] = True
            hi[kl[r_]] = Wl[r_]
            # Not decreasing at the window's end: the turning point is inside it.
            hi_m[late] = Wl
            keep = ~late
            keep[np.nonzero(late)[0][~dec]] = True
            k, lo_m, hi_m = k[keep], lo_m[keep], hi_m[keep]
        if not k.size:
            return
        # Decide most of them without a flow evaluation: the surrogate with the damping
        # frozen at y'_k (as in _freeplay_guess) differs from y by e with e(0) = e'(0) = 0,
        # |e''| = δ|y' − y'_k| ≤ δ a_max σ, so |e| ≤ δ a_max σ³/6 on [0, σ]; it is convex
        # (a₀ − ε > 0), and its minimum decides the side unless it lies within that bound
        # of −β. Only those go on to Newton on the exact flow.
        tk, yk, vk = tt[k], yy[k], vv[k]
        twopi, fourpid = self.twopi, self.fourpid
        ck, sn = _cos_sin(tk)
        a0 = fourpid - d * vk
        c4 = e / (twopi * twopi)
        su = np.minimum(np.maximum(-vk / (a0 + e * ck), lo_m), hi_m)
        for _ in range(4):
            cph, sph = _cos_sin(tk + su)
            vu = vk + a0 * su + (e / twopi) * (sph - sn)
            step = -vu / (a0 + e * cph)
            su = np.minimum(np.maximum(su + step, lo_m), hi_m)
        cph, sph = _cos_sin(tk + su)
        yu = yk + su * (vk + a0 * 0.5 * su) + c4 * (ck - cph - twopi * su * sn)
        vu = vk + a0 * su + (e / twopi) * (sph - sn)
        # The surrogate's minimum is at least yu − vu²/(2(a₀ − ε)) (convexity), whether or
        # not Newton has converged; the bound on e covers [0, hi_m] ∋ both turning points.
        Eb = d * amax[k] * (hi_m * hi_m * hi_m) * (1 / 6)
        sure = a0 > e
        above_u = sure & (yu - vu * vu / (2 * (a0 - e)) - Eb > -b)
        # Below: y(σ̂) ≤ y_u(σ̂) + E ≤ −β at the surrogate's turning point σ̂, so σ̂ lies
        # between the two −β crossings and [lo, σ̂] brackets the first one only.
        below_u = sure & ~above_u & (yu + Eb <= -b)
        kb = k[below_u]
        dn[kb] = True
        hi[kb] = su[below_u]
        ka = k[above_u]
        up[ka] = True
        hi[ka] = _np_first_pos_root(yy[ka] - b, vv[ka], amin[ka] * 0.5)
        rest = ~(above_u | below_u)
        if not rest.any():
            return
        k, lo_m, hi_m = k[rest], lo_m[rest], hi_m[rest]
        sm = np.minimum(np.maximum(-vv[k] / (self.fourpid - d * vv[k]), lo_m), hi_m)
        okm = np.zeros(k.size, dtype=bool)
        twopi = self.twopi
        for _ in range(30):
            _, vm_ = fp(tt[k], sm, yy[k], vv[k], d, e)
            am_ = self.fourpid + e * np.cos(twopi * (tt[k] + sm)) - d * vm_
            stp = -vm_ / am_
            okm |= np.abs(stp) <= 1e-13
            sm = np.where(okm, sm, np.minimum(np.maximum(sm + stp, lo_m), hi_m))
            if okm.all():
                break
        ym_, _ = fp(tt[k], sm, yy[k], vv[k], d, e)
        if not okm.all():
            self.fallback[fi[k[~okm]]] = True
        below = okm & (ym_ <= -b)
        dn[k[below]] = True
        hi[k[below]] = sm[below]
        # Minimum above −β: y' ≥ 0 afterwards, so the leg goes up to +β; its upward
        # bracket from the leg's entry is the up envelope's (valid on the window).
        above = okm & ~below
        ka = k[above]
        up[ka] = True
        hi[ka] = _np_first_pos_root(yy[ka] - b, vv[ka], amin[ka] * 0.5)

    # ------------------------------------------------------------------ contact legs
    def contact_round(self, ci, npl):
        """One contact leg (eqs. 15/17), entered at y = ±β, for each trajectory in ci
        (the first npl at +β, the rest at −β, so each flow runs on a contiguous slice).

        The exit is the zero of g = ±(y ∓ β) near π/ω (first-order guess for the push
        of the drive), refined by the Taylor step; accepted only under the two-zero
        Hermite certificate (module docstring); otherwise the scalar engine takes over.
        """
        d, e, b, kappa, k2 = self.d, self.e, self.b, self.kappa, self.k2
        half = self.half
        tt, yy, vv = self.tf[ci], self.y[ci], self.v[ci]
        n = ci.size
        sg = np.ones(n)
        sg[npl:] = -1.0
        gp0 = sg * vv
        Fbar = sg * (self.fourpid + e * np.cos(self.twopi * (tt + 0.5 * half)))
        dl = Fbar * self.delay / gp0
        s = half + np.minimum(np.maximum(dl, -0.5 * half), 0.5 * half)
        s_out = np.zeros(n)
        gpe = np.zeros(n)
        ok = np.zeros(n, dtype=bool)
        act = np.arange(n)
        cp, cm = _gn.contact_plus_state, _gn.contact_minus_state
        ta, ya, va, sa = tt, yy, vv, sg  # first pass: all of them
        for it in range(_ROOT_ITERS):
            if it:
                ta, ya, va, sa = tt[act], yy[act], vv[act], sg[act]
            if act.size == n:
                ys, vs = np.empty(n), np.empty(n)
                if npl:
                    ys[:npl], vs[:npl] = cp(ta[:npl], s[:npl], ya[:npl], va[:npl], d, e, b, kappa)
                if npl < n:
                    ys[npl:], vs[npl:] = cm(ta[npl:], s[npl:], ya[npl:], va[npl:], d, e, b, kappa)
            else:
                plus = sa > 0
                ys, vs = np.empty(act.size), np.empty(act.size)
                ip, im = np.nonzero(plus)[0], np.nonzero(~plus)[0]
                ys[ip], vs[ip] = cp(ta[ip], s[ip], ya[ip], va[ip], d, e, b, kappa)
                ys[im], vs[im] = cm(ta[im], s[im], ya[im], va[im], d, e, b, kappa)
            g = sa * ys - b
            x, gpn, acc = self._taylor(sa, k2, ta, s, g, sa * vs)
            new = s + x
            inb = new > 0  # False for NaN
            fin = acc & inb
            if fin.any():
                j = act[fin]
                s_out[j] = new[fin]
                gpe[j] = -gpn[fin]
                ok[j] = True
            keep = ~fin
            if not keep.any():
                break
            act = act[keep]
            s = np.where(inb, new, s)[keep]
        # Two-zero Hermite certificate: no zero of g on (0, s*) (module docstring).
        sE = np.abs(gp0) + self.F0 * s_out
        G0 = sE / math.sqrt(k2)
        G2 = self.F0 + d * sE + k2 * G0
        G3 = self.F1 + d * G2 + k2 * sE
        G4 = self.F2 + d * G3 + k2 * G2
        bound = G4 * (s_out * s_out * s_out) * (1 / 96) * (1 + 1e-9)  # 1e-9: rounding in g'
        cert = ok & (s_out > 0) & (np.minimum(gp0, gpe) > bound)
        if not cert.all():
            self.fallback[ci[~cert]] = True
        rem = self._remaining(ci)
        fin_in = cert & (s_out <= rem)
        j = ci[fin_in]
        sgi = sg[fin_in]
        self._advance(j, s_out[fin_in], sgi * b, -sgi * gpe[fin_in])
        self.regime[j] = 0
        self.n_ev[j] += 1
        past = cert & (s_out > rem)
        if past.any():
            # The contact outlasts the run: the end state by the flow from its entry.
            k = np.nonzero(past)[0]
            pl = sg[k] > 0
            yp, vp = cp(tt[k], rem[k], yy[k], vv[k], d, e, b, kappa)
            ym, vm = cm(tt[k], rem[k], yy[k], vv[k], d, e, b, kappa)
            self._finish(ci[k], np.where(pl, yp, ym), np.where(pl, vp, vm))

    # ------------------------------------------------------------------ driver
    def run(self, max_rounds):
        N = self.y.size
        rounds = 0
        tail = min(_SCALAR_TAIL, N)
        while True:
            live = ~self.done & ~self.fallback
            li = np.nonzero(live)[0]
            if not li.size:
                break
            if li.size < tail and rounds > 0:
                # A few event-rich trajectories left: the scalar engine is cheaper.
                self.fallback[li] = True
                break
            rounds += 1
            if rounds > max_rounds:
                self.fallback[li] = True
                break
            reg = self.regime[li]
            fi = li[reg == 0]
            if fi.size:
                self.freeplay_round(fi)
            if self.kappa is not None:
                # Includes the legs that entered contact in this round.
                li = li[~self.done[li] & ~self.fallback[li]]
                reg = self.regime[li]
                cplus, cminus = li[reg > 0], li[reg < 0]
                if cplus.size or cminus.size:
                    self.contact_round(np.concatenate((cplus, cminus)), cplus.size)
        return self._scalar_rest()

    def _scalar_rest(self):
        """Finish the fallback trajectories with the scalar engine, from the batch state."""
        d, e, b, kappa, r = self.d, self.e, self.b, self.kappa, self.r
        for i in np.nonzero(self.fallback & ~self.done)[0]:
            # Pass the fraction and the end relative to the base (the scalar engine
            # keeps its own base): the phase stays as accurate as in the batch.
            tb = self.tb[i]
            t_rel = self.t_end - tb
            if t_rel - self.tf[i] <= 0:
                continue
            eng = _Engine(_FLOAT, d, e, b, kappa, r, 10_000_000)
            (tfin, yf, vf), evs, _, status = eng.run(self.tf[i], self.y[i], self.v[i], t_rel,
                                                     record_legs=False)
            self.tb[i], self.tf[i] = tb, tfin
            self.y[i], self.v[i] = yf, vf
            self.done[i] = status == "ok"  # reached t_end
            for (_, kd, sd, _) in evs:
                if kd in ("impact", "contact_entry"):
                    self.n_plus[i] += sd > 0
                    self.n_minus[i] += sd < 0
                if kd in ("impact", "contact_entry", "contact_exit"):
                    self.n_ev[i] += 1
        t = np.where(self.done, self.t_end, self.tb + self.tf)
        return BatchResult(t=t, y=self.y, v=self.v, n_plus=self.n_plus, n_minus=self.n_minus,
                           n_events=self.n_ev, fallback=self.fallback)
