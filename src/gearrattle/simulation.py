"""Exact event-driven simulation of the backlash oscillator, eq. (14).

    y'' + δy' + 2B(y, β, κ) = 4πδ + ε cos 2πt,     B from eq. (1),

split into the linear regimes (15)-(17): contact at +β (y > β, eq. 15), freeplay
(|y| < β, eq. 16) and contact at −β (y < −β, eq. 17). With ``kappa=None`` the
impacting limit κ → ∞ of Sec. 2.2 / 4.1 is used instead: freeplay flow only, and the
restitution law y' ↦ −r·y' (eq. 50 has r = 1) whenever |y| = β.

Every leg of the itinerary is advanced by the closed-form segment flow that derive/
emits (``gearrattle.generated.model_math``; ``model_mpmath`` for the high-precision
reference), always evaluated from the leg's entry point, so no error accumulates
inside a leg. Boundary-crossing times |y| = β are found by safeguarded root finding
(bracket + Halley/Newton) on the same closed form, with y' and y'' taken from the same
flow and from the regime ODE.

No crossing is stepped over. Every leg is covered by one of these certificates:

* freeplay, convex case (y'' ≥ a_min > 0 on the window, which holds whenever
  ε < 4πδ − δ|y'|, eq. 37): y is convex, so it has at most one turning point and each
  of the levels ±β is crossed at most once on the way down (−β) and once on the way
  up (+β). Quadratic envelopes y_k + v_k σ + a_{min,max} σ²/2 bracket every
  crossing (the "earliest" and "latest" possible times).
* freeplay, general case: the same envelopes give a *safe step* (the upper envelope
  cannot reach +β, the lower cannot reach −β), i.e. conservative advancement; a
  crossing is accepted only inside a bracket on which y' provably keeps its sign.
* contact, fast path: after Newton has found the zero s* of g = ±(y ∓ β) nearest
  the half period π/ω, the cubic Hermite interpolant through the two zeros g(0) =
  g(s*) = 0 and the bound |g''''| ≤ G4 prove g ≠ 0 on (0, s*) when
  min(|g'(0)|, |g'(s*)|) > G4 s*³/96.  (At κ = 10⁸ this holds with a margin ≈ 3.)
* contact, general case: steps of a third of the half period π/ω with Hermite
  interpolation error bounds (|g - H| ≤ G4 h⁴/384, and the same for g'), bisecting
  where neither "no zero" nor "exactly one zero" can be proven; and an energy bound
  on the homogeneous part which proves permanent contact (the silent solution of
  Sec. 3, eqs. 18-22) for the rest of the run.

Bounds G_n ≥ |g⁽ⁿ⁾| on a window come from the regime ODE g'' = ±F − δg' − 2κg and
the energy E = g'² + 2κg², for which dE/ds = 2g'(±F − δg') gives √E(s) ≤ √E(0) + F₀s.

What a run settles on is judged by :func:`diagnose` (:func:`classify` gives its label)
on the stroboscopic samples of the tail, against the damping time 2/δ over which
transients die out: "silent", "P(m,n+,n-)" (Sec. 5.1), "transient" (too short to
decide, with the closest candidate and the periods still needed), "other" or
"undecided" (gearrattle/attractor.py). :func:`simulate_long` runs many periods in
chunks and, with ``settle=True``, until the verdict is no longer "transient". Many
trajectories at once: :func:`simulate_batch` (gearrattle/batch.py).
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .attractor import Classification, classify, diagnose
from .errors import GearRattleError
from .params import FIG17, positive
from .generated import model_math as _gm

__all__ = [
    "simulate",
    "simulate_batch",
    "simulate_long",
    "Trajectory",
    "BatchResult",
    "LongRun",
    "Classification",
    "classify",
    "diagnose",
    "EVENT_KINDS",
]

EVENT_KINDS = ("impact", "contact_entry", "contact_exit", "stick", "release")

# Regime codes of a leg of the itinerary.
FREEPLAY, CONTACT_PLUS, CONTACT_MINUS, STUCK_PLUS, STUCK_MINUS = 0, 1, -1, 2, -2

_INF = float("inf")


# --------------------------------------------------------------------------- backends
class _Backend:
    """Number type, elementary functions and generated flows the engine runs on.

    The float backend is the production path; the mpmath backend runs the *same*
    algorithm at arbitrary precision and is the 30-digit reference of the tests.
    """

    def __init__(self, kind: str):
        self.kind = kind
        if kind == "float":
            self.m = _gm
            self.num = float
            self.sqrt, self.cos, self.sin = math.sqrt, math.cos, math.sin
            self.acos, self.exp, self.pi = math.acos, math.exp, math.pi
            # Halley's step is accepted without a further evaluation once it is this
            # small (relative to the leg's time scale): the next error is O(step³).
            self.accept = 1e-6
            self.ulp = 2.0**-52
        elif kind == "mpmath":
            import mpmath

            from .generated import model_mpmath as _gmp

            self.m = _gmp
            self.num = mpmath.mpf
            self.sqrt, self.cos, self.sin = mpmath.sqrt, mpmath.cos, mpmath.sin
            self.acos, self.exp, self.pi = mpmath.acos, mpmath.exp, mpmath.pi
            self.accept = mpmath.mpf(2) ** (-(mpmath.mp.prec // 3) - 2)
            self.ulp = mpmath.mpf(2) ** (-mpmath.mp.prec)
        else:  # pragma: no cover - internal
            raise ValueError(kind)


_FLOAT = _Backend("float")


# --------------------------------------------------------------------------- helpers
#: Freeplay envelopes are formed over a window of _WINDOW + 4|y'|/F_min periods (just
#: _WINDOW when F_min ≤ 0): a few periods plus twice the time a convex leg (eq. 37)
#: needs to turn round, so that its turning point and next crossing normally lie inside.
_WINDOW = 4.0


def _first_pos_root(c, b, h):
    """Smallest σ > 0 with c + bσ + hσ² = 0 (∞ if none); c == 0 excludes σ = 0."""
    if h == 0:
        if b == 0:
            return _INF
        r = -c / b
        return r if r > 0 else _INF
    if c == 0:
        r = -b / h
        return r if r > 0 else _INF
    disc = b * b - 4 * h * c
    if disc < 0:
        return _INF
    sq = disc**0.5
    # Stable quadratic formula: no cancellation between b and √disc.
    q = -(b + sq) / 2 if b >= 0 else -(b - sq) / 2
    r1 = q / h
    r2 = c / q if q != 0 else _INF
    best = _INF
    if r1 > 0:
        best = r1
    if 0 < r2 < best:
        best = r2
    return best


def _cubic_range(a, b, ga, gpa, gb, gpb):
    """(min, max) of the cubic Hermite interpolant of (g, g') at a, b over [a, b]."""
    h = b - a
    # H(τ) = ga + gpa h τ + c2 τ² + c3 τ³ on τ ∈ [0, 1].
    d = gb - ga
    c2 = 3 * d - (2 * gpa + gpb) * h
    c3 = -2 * d + (gpa + gpb) * h
    lo = ga if ga < gb else gb
    hi = gb if ga < gb else ga
    # Critical points: gpa h + 2 c2 τ + 3 c3 τ² = 0.
    A, B, C = 3 * c3, 2 * c2, gpa * h
    taus = []
    if A == 0:
        if B != 0:
            taus.append(-C / B)
    else:
        disc = B * B - 4 * A * C
        if disc >= 0:
            sq = disc**0.5
            q = -(B + sq) / 2 if B >= 0 else -(B - sq) / 2
            if q != 0:
                taus.append(q / A)
                taus.append(C / q)
            else:
                taus.append(0 * A)
    for tau in taus:
        if 0 < tau < 1:
            v = ga + (gpa * h + (c2 + c3 * tau) * tau) * tau
            if v < lo:
                lo = v
            if v > hi:
                hi = v
    return lo, hi


@dataclass
class _Params:
    delta: Any
    eps: Any
    beta: Any
    kappa: Any  # None: impacting model
    r: Any
    F0: Any = None  # max |4πδ + ε cos 2πt|
    Fmin: Any = None  # min (4πδ + ε cos 2πt), eq. (37); > 0 under eq. (23)
    F1: Any = None  # max |F'|
    F2: Any = None
    F3: Any = None
    omega: Any = None  # eq. (29)
    k2: Any = None  # 2κ


class _Engine:
    """The event-driven integrator on one backend (see module docstring)."""

    def __init__(self, bk: _Backend, delta, eps, beta, kappa, r, max_events: int):
        self.bk = bk
        n = bk.num
        pi = bk.pi
        self.d, self.e, self.b = n(delta), n(eps), n(beta)
        self.kappa = None if kappa is None else n(kappa)
        self.r = n(r)
        d, e = self.d, self.e
        self.F0 = 4 * pi * d + abs(e)
        self.Fmin = 4 * pi * d - abs(e)
        self.F1 = 2 * pi * abs(e)
        self.F2 = 4 * pi * pi * abs(e)
        self.F3 = 8 * pi**3 * abs(e)
        self.fourpid = 4 * pi * d
        self.twopi = 2 * pi
        self.max_events = max_events
        m = bk.m
        self.fp = m.freeplay_state
        if self.kappa is not None:
            k = self.kappa
            self.k2 = 2 * k
            self.omega = bk.sqrt(2 * k - d * d / 4)  # eq. (29)
            self.half = pi / self.omega  # half period of a contact oscillation
            self.cp, self.cm = m.contact_plus_state, m.contact_minus_state
            # Particular (silent) solution of the g-equation, eqs. (19)-(21).
            self.p_off = m.silent_offset(d, k)
            self.p_amp = m.silent_amplitude(d, e, k)
        self.permanent = False
        self.stalled = ""

    # ------------------------------------------------------------------ forcing
    def F(self, t):
        return self.fourpid + self.e * self.bk.cos(self.twopi * t)

    # ------------------------------------------------------------------ root finder
    def _root(self, ev, lo, hi, s, scale, lo_sign):
        """Safeguarded Halley iteration for a zero of g in the bracket [lo, hi].

        ``ev(s) -> (g, g', g'', y, v)``; ``lo_sign`` is the sign of g at lo (g has the
        opposite sign at hi; hi may be ∞ when only lo is known). Returns (s, v) with v
        the velocity at the zero, or None when the iteration fails.
        """
        bk = self.bk
        tol = bk.accept * scale
        ulp_tol = 8 * bk.ulp
        if not (lo < s < hi):
            s = (lo + hi) / 2 if hi != _INF else lo + scale
        for _ in range(200):
            g, gp, gpp, y, v = ev(s)
            if g == 0:
                return s, v
            if (g > 0) == (lo_sign > 0):
                lo = s
            else:
                hi = s
            step = _INF
            if gp != 0:
                newt = -g / gp
                den = 1 - newt * gpp / (2 * gp)
                step = newt / den if den > 0.5 else newt  # Halley; Newton if unsafe
            new = s + step
            bisected = False
            if not (lo < new < hi):
                # Outside the bracket: bisect (or expand while no upper end is known).
                new = (lo + hi) / 2 if hi != _INF else s + (s - lo) + scale
                step = new - s
                bisected = True
            if not bisected and (abs(step) <= tol or abs(step) <= ulp_tol * abs(s)):
                # Accept the last step without evaluating: v moves by y''·Δ, O(Δ²) error.
                return new, v + self._dv(gp, gpp, step, v)
            if hi != _INF and hi - lo <= ulp_tol * abs(hi):
                return new, v
            s = new
        return None

    def _taylor_root(self, ev, sgnF, k2, t0, lo, hi, s, lo_sign):
        """Zero of g in [lo, hi] from one flow call per iteration (why: speed).

        At a trial point the flow gives g and g'; the regime ODE gives every higher
        derivative exactly, g⁽ⁿ⁾ = ±F⁽ⁿ⁻²⁾ − δg⁽ⁿ⁻¹⁾ − 2κg⁽ⁿ⁻²⁾ (κ = 0 in freeplay), so the
        local degree-5 Taylor polynomial is solved for the step. Accepted when the
        truncation estimate |g⁽⁶⁾|Δ⁶/720 moves the zero by less than ~ulp(t), and
        |g⁽⁶⁾||Δ|⁵/120 moves g' by less than ~ulp(g');
        otherwise the flow is evaluated at the new point (bisection if it leaves
        the bracket). Returns (s, v) or None.
        """
        bk = self.bk
        cos, sin = bk.cos, bk.sin
        d, e, tp, fourpid = self.d, self.e, self.twopi, self.fourpid
        eps_t = 4 * bk.ulp
        ae = abs(e)
        tp2 = tp * tp
        tp4 = tp2 * tp2
        if not (lo < s < hi):
            s = (lo + hi) / 2
        for _ in range(60):
            g0, g1, y, v = ev(s)
            ph = tp * (t0 + s)
            c, sn = cos(ph), sin(ph)
            f0 = sgnF * (fourpid + e * c)
            f1 = -sgnF * tp * e * sn
            f2 = -sgnF * tp2 * e * c
            f3 = sgnF * tp2 * tp * e * sn
            f4 = sgnF * tp4 * e * c
            g2 = f0 - d * g1 - k2 * g0
            g3 = f1 - d * g2 - k2 * g1
            g4 = f2 - d * g3 - k2 * g2
            g5 = f3 - d * g4 - k2 * g3
            g6 = f4 - d * g5 - k2 * g4
            if g0 == 0:
                return s, v
            if (g0 > 0) == (lo_sign > 0):
                lo = s
            else:
                hi = s
            if g1 == 0:
                x = _INF
            else:
                a2, a3, a4, a5 = g2 / 2, g3 / 6, g4 / 24, g5 / 120
                x = -g0 / g1
                for _k in range(8):
                    p = g0 + x * (g1 + x * (a2 + x * (a3 + x * (a4 + x * a5))))
                    dp = g1 + x * (2 * a2 + x * (3 * a3 + x * (4 * a4 + x * 5 * a5)))
                    if dp == 0:
                        break
                    dx = p / dp
                    x = x - dx
                    if abs(dx) <= eps_t * abs(x):
                        break
            new = s + x
            # Inclusive: a converged step can round onto the bracket end that the last
            # evaluation just set (new == s); an exclusive test would bisect forever.
            if lo <= new <= hi:
                ax = abs(x)
                x4 = ax * ax * ax * ax
                c6 = abs(g6) + tp4 * ae
                ag1 = abs(g1)
                # ... and g' (the velocity handed on) by at most c6|x|⁵/120 ≤ ~ulp(g').
                if (c6 * x4 * ax * ax / 720 <= eps_t * ag1 * (abs(t0) + abs(new) + ax) * 0.25
                        and c6 * x4 * ax / 120 <= eps_t * ag1):
                    vv = g1 + x * (g2 + x * (g3 / 2 + x * (g4 / 6 + x * g5 / 24)))
                    # g' = ±v: undo the side sign
                    return new, (vv if (g1 > 0) == (v > 0) or v == 0 else -vv)
            else:
                new = (lo + hi) / 2 if hi != _INF else 2 * s - lo
            if hi != _INF and hi - lo <= eps_t * (abs(hi) + abs(t0)):
                return new, v
            s = new
        return None

    @staticmethod
    def _dv(gp, gpp, step, v):
        # y' of g is ±v; g'' = ±a, so Δv = ±gpp·step has the sign of gp/v.
        sgn = 1 if (gp > 0) == (v > 0) else -1
        return sgn * gpp * step

    # ------------------------------------------------------------------ freeplay leg
    def freeplay_leg(self, t0, y0, v0, s_end):
        """First boundary crossing of the freeplay leg (t0, y0, v0), eq. (16).

        Returns (s, side, v) with s ≤ s_end, or None when the leg outlasts s_end.

        The envelopes are taken over a window [s_k, s_k + W] with W capped at
        _WINDOW + 4|y'_k|/F_min periods: the bound |y'| ≤ |y'_k| + F₀W grows with W, and over a
        whole long run (10⁴-10⁵ periods) it would make a_min < 0, i.e. lose the convex
        certificate of eq. (37) and fall back to small safe steps. A leg that outlasts
        its window is continued from the window's end (still evaluated from the leg's
        entry, so nothing accumulates).
        """
        fp, d, e, b = self.fp, self.d, self.e, self.b
        F0, Fmin = self.F0, self.Fmin
        sk, yk, vk = 0 * s_end, y0, v0
        twopi, fourpid, cos = self.twopi, self.fourpid, self.bk.cos
        INF = _INF
        win_k = 4 / Fmin if Fmin > 0 else 0 * Fmin
        guard = 0
        while True:
            guard += 1
            if guard > 100000:
                self.stalled = "freeplay leg did not resolve (grazing at rounding level)"
                return None
            W = s_end - sk
            if W <= 0:
                return None
            avk = vk if vk >= 0 else -vk
            Wc = _WINDOW + win_k * avk
            capped = W > Wc
            if capped:
                W = Wc
            w_end = sk + W  # the envelopes below hold on [sk, w_end]
            vmax = avk + F0 * W  # |y'| can grow at most F₀ per unit time
            amax = F0 + d * vmax
            amin = Fmin - d * vmax
            tUp = _first_pos_root(yk - b, vk, amax / 2)  # earliest +β
            tDn = _first_pos_root(yk + b, vk, amin / 2)  # earliest −β
            if tUp > W and tDn > W:
                if capped:  # no crossing in this window: continue from its end
                    sk = w_end
                    yk, vk = fp(t0, sk, y0, v0, d, e)
                    continue
                return None
            if amin > 0:
                # Convex leg: y'' > 0 throughout (eq. 37 with damping bounded).
                side = 0
                hi_cap = _INF
                if vk >= 0:
                    side = 1
                else:
                    ymin_lo = yk - vk * vk / (2 * amin)
                    ymin_hi = yk - vk * vk / (2 * amax)
                    if ymin_lo > -b:
                        side = 1
                    elif ymin_hi < -b:
                        side = -1
                    else:
                        # Ambiguous: locate the turning point y' = 0 (v is monotone).
                        def evv(s, t0=t0, y0=y0, v0=v0):
                            y, v = fp(t0, s, y0, v0, d, e)
                            a = fourpid + e * cos(twopi * (t0 + s)) - d * v
                            j = -twopi * e * self.bk.sin(twopi * (t0 + s)) - d * a
                            return v, a, j, y, v
                        lo = sk + (-vk) / amax
                        hi = sk + (-vk) / amin
                        if hi > w_end and fp(t0, w_end, y0, v0, d, e)[1] < 0:
                            sm = INF  # y' < 0 on the whole window: turns after it
                        else:
                            if hi > w_end:
                                hi = w_end
                            res = self._root(evv, lo, hi, (lo + hi) / 2, 1, -1)
                            if res is None:
                                self.stalled = "turning point not found"
                                return None
                            sm = res[0]
                        if sm >= w_end:
                            # Turning point after the window: y decreasing on it.
                            ye, ve = fp(t0, w_end, y0, v0, d, e)
                            if ye > -b:
                                if capped:
                                    sk, yk, vk = w_end, ye, ve
                                    continue
                                return None
                            side = -1
                        else:
                            ym, vm = fp(t0, sm, y0, v0, d, e)
                            if ym <= -b:
                                side = -1
                                hi_cap = sm  # y ≤ −β at the turning point
                            else:
                                sk, yk, vk = sm, ym, vm
                                continue
                if side == 1:
                    lo = sk + tUp
                    hi = sk + _first_pos_root(yk - b, vk, amin / 2)
                    level = b
                    lo_sign = -1
                else:
                    lo = sk + tDn
                    hi = sk + _first_pos_root(yk + b, vk, amax / 2)
                    if hi_cap < hi:
                        hi = hi_cap
                    level = -b
                    lo_sign = 1
                if lo > w_end:
                    if capped:
                        sk = w_end
                        yk, vk = fp(t0, sk, y0, v0, d, e)
                        continue
                    return None
                if hi > w_end:
                    ye, ve = fp(t0, w_end, y0, v0, d, e)
                    if (ye - level > 0) == (lo_sign > 0) and ye != level:
                        if capped:
                            sk, yk, vk = w_end, ye, ve
                            continue
                        return None
                    hi = w_end
                guess = self._freeplay_guess(t0, sk, yk, vk, level, lo, hi)
                return self._freeplay_root(t0, y0, v0, level, side, lo, hi, guess, lo_sign)
            # General case: conservative advancement with a monotone-bracket test.
            late_up = _first_pos_root(yk - b, vk, amin / 2)  # y ≥ β by then, surely
            if late_up <= W and vk > 0 and vk + amin * late_up > 0 and late_up < tDn:
                lo, hi = sk + tUp, sk + late_up
                guess = self._freeplay_guess(t0, sk, yk, vk, b, lo, hi)
                return self._freeplay_root(t0, y0, v0, b, 1, lo, hi, guess, -1)
            late_dn = _first_pos_root(yk + b, vk, amax / 2)
            if late_dn <= W and vk < 0 and vk + amax * late_dn < 0 and late_dn < tUp:
                lo, hi = sk + tDn, sk + late_dn
                guess = self._freeplay_guess(t0, sk, yk, vk, -b, lo, hi)
                return self._freeplay_root(t0, y0, v0, -b, -1, lo, hi, guess, 1)
            safe = tUp if tUp < tDn else tDn
            tiny = 64 * self.bk.ulp * (1 + abs(t0 + sk))
            if safe < tiny:
                safe = tiny  # a touch at rounding level: a graze, not a crossing
            if safe > W:
                if not capped:
                    return None
                safe = W
            sk = sk + safe
            yk, vk = fp(t0, sk, y0, v0, d, e)
            if yk >= b or yk <= -b:
                # Only possible at rounding level: land the crossing here.
                return (sk, 1 if yk >= b else -1, vk)

    def _freeplay_guess(self, t0, sk, yk, vk, level, lo, hi):
        """Initial guess from the undamped surrogate of eq. (16) (why: 2 flow calls/root).

        Over a leg the damping term δy' changes y by O(δ·Δv·σ²), so the zero of
        y_k + v_kσ + (4πδ − δv_k)σ²/2 + ε[cos 2πt_k − cos 2π(t_k+σ) − 2πσ sin 2πt_k]/4π²
        is within ~10⁻³ of the true crossing time; three cheap Newton steps on it.
        """
        bk = self.bk
        cos, sin = bk.cos, bk.sin
        d, e, twopi = self.d, self.e, self.twopi
        tk = t0 + sk
        ck, sn = cos(twopi * tk), sin(twopi * tk)
        a0 = self.fourpid - d * vk
        c4 = e / (twopi * twopi)
        sigma = (lo + hi) / 2 - sk if hi != _INF else lo - sk
        lo_, hi_ = lo - sk, hi - sk
        for _ in range(4):
            ph = twopi * (tk + sigma)
            f = yk - level + vk * sigma + a0 * sigma * sigma / 2 + c4 * (ck - cos(ph) - twopi * sigma * sn)
            fp_ = vk + a0 * sigma + e * (sin(ph) - sn) / twopi
            if fp_ == 0:
                break
            new = sigma - f / fp_
            if not (lo_ <= new <= hi_):
                break
            sigma = new
        return sk + sigma

    def _freeplay_root(self, t0, y0, v0, level, side, lo, hi, guess, lo_sign):
        fp, d, e = self.fp, self.d, self.e
        twopi, fourpid, cos = self.twopi, self.fourpid, self.bk.cos

        def ev(s):
            y, v = fp(t0, s, y0, v0, d, e)
            return y - level, v, y, v

        if hi <= lo:
            hi = lo  # degenerate bracket (crossing known to rounding): take it
            y, v = fp(t0, lo, y0, v0, d, e)
            return (lo, side, v)
        res = self._taylor_root(ev, 1, 0, t0, lo, hi, guess, lo_sign)
        if res is None:
            self.stalled = "freeplay crossing: root finder failed"
            return None
        return (res[0], side, res[1])

    # ------------------------------------------------------------------ contact leg
    def _contact_ev(self, sgn, t0, y0, v0):
        flow = self.cp if sgn > 0 else self.cm
        d, e, b, k, k2 = self.d, self.e, self.b, self.kappa, self.k2
        twopi, fourpid, cos = self.twopi, self.fourpid, self.bk.cos
        lvl = sgn * b

        def ev(s):
            y, v = flow(t0, s, y0, v0, d, e, b, k)
            g = sgn * (y - lvl)
            gp = sgn * v
            gpp = sgn * (fourpid + e * cos(twopi * (t0 + s))) - d * gp - k2 * g
            return g, gp, gpp, y, v

        return ev

    def _contact_bounds(self, g0, gp0, W):
        """G₀…G₅ ≥ |g⁽ⁿ⁾| on a window of length W of the contact g-equation."""
        k2, d = self.k2, self.d
        sE = self.bk.sqrt(gp0 * gp0 + k2 * g0 * g0) + self.F0 * W
        G0 = sE / self.bk.sqrt(k2)
        G1 = sE
        G2 = self.F0 + d * G1 + k2 * G0
        G3 = self.F1 + d * G2 + k2 * G1
        G4 = self.F2 + d * G3 + k2 * G2
        G5 = self.F3 + d * G4 + k2 * G3
        return G4, G5

    def contact_leg(self, sgn, t0, y0, v0, s_end, entry: bool):
        """First exit y = ±β of the contact leg (eqs. 15/17) entered at t0.

        Returns (s, side, v) with s ≤ s_end, or None when the leg outlasts s_end.
        """
        ev = self._contact_ev(sgn, t0, y0, v0)
        half = self.half
        if entry:
            gp0 = sgn * v0
            flow = self.cp if sgn > 0 else self.cm
            d, e, b, k = self.d, self.e, self.b, self.kappa
            lvl = sgn * b

            def ev4(s):
                y, v = flow(t0, s, y0, v0, d, e, b, k)
                return sgn * (y - lvl), sgn * v, y, v

            res = self._taylor_root(ev4, sgn, self.k2, t0, 0 * half, _INF, half, 1)
            if res is not None:
                ss, vs = res
                gpe = -sgn * vs
                G4, _ = self._contact_bounds(0 * gp0, gp0, ss)
                mn = gp0 if gp0 < gpe else gpe
                # Two-zero Hermite certificate; 1e-9 margin covers rounding in g'.
                if ss > 0 and mn > G4 * ss**3 / 96 * (1 + 1e-9) + 0 * mn:
                    if ss > s_end:
                        return None
                    return (ss, sgn, vs)
        return self._contact_general(sgn, t0, y0, v0, s_end, ev, entry)

    def _particular(self, sgn, t0):
        """(p, p') of the g-equation at t0: the fixed point of the one-period flow.

        Uses only the generated flow: X(t0+1) − X₀ = (I − Φ(1))(X_p − X₀) (periodic X_p).
        Returns None when I − Φ(1) is near-singular (ω near 2π·integer).
        """
        m, d, e, b, k = self.bk.m, self.d, self.e, self.b, self.kappa
        flow = self.cp if sgn > 0 else self.cm
        lvl = sgn * b
        y1, v1 = flow(t0, 1 + 0 * t0, lvl, 0 * b, d, e, b, k)
        z1, z2 = y1 - lvl, v1
        jac = m.contact_plus_jacobian(1 + 0 * t0, d, k)
        a11, a12, a21, a22 = 1 - jac[0], -jac[1], -jac[2], 1 - jac[3]
        det = a11 * a22 - a12 * a21
        if abs(det) < 1e-6:
            return None
        py = (a22 * z1 - a12 * z2) / det
        pv = (-a21 * z1 + a11 * z2) / det
        return sgn * py, sgn * pv

    def _permanent(self, sgn, t0, g0, gp0):
        """True when the energy of the homogeneous part proves g > 0 for all later s."""
        pgmin = sgn * self.p_off - self.p_amp
        if sgn < 0 or pgmin <= 0:
            return False
        pp = self._particular(sgn, t0)
        if pp is None:
            return False
        u0, u1 = g0 - pp[0], gp0 - pp[1]
        c2 = (u1 + self.d * u0 / 2) / self.omega
        R = self.bk.sqrt(u0 * u0 + c2 * c2)  # |u(s)| ≤ R e^{−δs/2} exactly
        # Margin covers the cancellation in the fixed-point solve (relative ~1e-7).
        return R * (1 + 1e-6) + 1e-6 * (self.p_off + self.p_amp) < pgmin

    def _contact_general(self, sgn, t0, y0, v0, s_end, ev, entry):
        h = self.half / 3
        g0 = sgn * (y0 - sgn * self.b)
        gp0 = sgn * v0
        if self._permanent(sgn, t0, g0, gp0):
            self.permanent = True
            return None
        a = 0 * h
        ga, gpa, gppa, _, _ = ev(a) if not entry else (0 * h, gp0, 0 * h, y0, v0)
        if entry:
            gppa = ev(a)[2]
        steps = 0
        stack: list = []
        b_ = a + h
        while True:
            if a >= s_end:
                return None
            if b_ > s_end:
                b_ = s_end
            steps += 1
            if steps > 2_000_000:
                self.stalled = "contact leg did not resolve (sticking near grazing)"
                return None
            gb, gpb, gppb, yb, vb = ev(b_)
            hh = b_ - a
            G4, G5 = self._contact_bounds(ga, gpa, hh)
            err_g = G4 * hh**4 / 384
            err_gp = G5 * hh**4 / 384
            at_zero = ga == 0
            resolved = False
            if gb < 0:
                # Sign change: accept if g' keeps its sign on [a, b] (then one zero).
                lo_p, hi_p = _cubic_range(a, b_, gpa, gppa, gpb, gppb)
                if hi_p + err_gp < 0 or lo_p - err_gp > 0:
                    res = self._root(ev, a, b_, (a + b_) / 2, 1 / self.omega, 1)
                    if res is None:
                        self.stalled = "contact exit: root finder failed"
                        return None
                    return (res[0], sgn, res[1])
            else:
                if at_zero:
                    lo_p, hi_p = _cubic_range(a, b_, gpa, gppa, gpb, gppb)
                    resolved = lo_p - err_gp > 0  # g increasing from 0: no zero in (a,b]
                else:
                    lo_g, _ = _cubic_range(a, b_, ga, gpa, gb, gpb)
                    resolved = lo_g - err_g > 0
            if resolved or hh <= 64 * self.bk.ulp * (1 + abs(t0 + b_)):
                a, ga, gpa, gppa = b_, gb, gpb, gppb
                if gb <= 0 and not resolved:
                    return (b_, sgn, vb)  # crossing at rounding level
                if steps % 64 == 0 and self._permanent(sgn, t0 + a, ga, gpa):
                    self.permanent = True
                    return None
                b_ = stack.pop() if stack else a + h
            else:
                stack.append(b_)
                b_ = (a + b_) / 2

    # ------------------------------------------------------------------ driver
    def run(self, t0, y0, v0, t_end, record_legs: bool = True):
        bk = self.bk
        b, d, e = self.b, self.d, self.e
        impacting = self.kappa is None
        events: list = []
        legs: list = []  # (t_start, regime, y, v)
        # Time is kept as base (an integer) + t with t ∈ [0, 1): the forcing has period
        # 1 and the flows depend on t₀ only through cos/sin 2πt₀, so passing the
        # fractional part keeps the forcing phase (and the event times) accurate to
        # ulp(1) instead of ulp(t) late in long runs.
        base = int(math.floor(float(t0)))
        t, y, v = t0 - base, y0, v0
        t_end_abs = t_end
        # Initial regime, decided on the closed boundary by the direction of motion.
        if impacting:
            regime = FREEPLAY
        elif y > b or (y == b and (v > 0 or (v == 0 and self.F(t) > 0))):
            regime = CONTACT_PLUS
        elif y < -b or (y == -b and (v < 0 or (v == 0 and self.F(t) < 0))):
            regime = CONTACT_MINUS
        else:
            regime = FREEPLAY
        entry = regime != FREEPLAY and (y == b or y == -b)
        n_ev = 0
        stuck_events = 0
        status = "ok"
        while True:
            if record_legs:
                legs.append((base + t, regime, y, v, base, t))
            s_end = (t_end_abs - base) - t
            if regime == FREEPLAY:
                if impacting and (y == b and v > 0 or y == -b and v < 0):
                    res = (0 * s_end, 1 if y == b else -1, v)
                else:
                    res = self.freeplay_leg(t, y, v, s_end)
            elif regime in (CONTACT_PLUS, CONTACT_MINUS):
                res = self.contact_leg(regime, t, y, v, s_end, entry)
            else:  # stuck on a wall of the impacting model
                res = self._stuck_leg(regime, t, s_end)
            if res is None:
                if self.stalled:
                    status = "stalled: " + self.stalled
                    break
                # Leg outlasts the run: evaluate the end state from the leg's entry.
                y, v = self._state(regime, t, s_end, y, v)
                t = t_end_abs - base
                break
            s, side, vs = res
            if s > 0:
                stuck_events = 0
            else:
                stuck_events += 1
                if stuck_events > 1000:
                    status = "stalled: events without time advance (Zeno)"
                    t, y, v = t + s, side * b, vs
                    break
            tn = t + s
            if tn >= 1:
                k = int(math.floor(float(tn)))
                base += k
                tn = tn - k
            n_ev += 1
            if n_ev > self.max_events:
                status = "max_events"
                y, v = side * b, vs
                t = tn
                break
            if regime == FREEPLAY:
                if impacting:
                    events.append((base + tn, "impact", side, vs))
                    vout = -self.r * vs
                    a_push = side * self.F(tn)
                    # Chattering: a rebound whose excursion v²/2a from the wall is below
                    # the resolution of y near β cannot be followed in floating point;
                    # it is sticking (the Zeno limit of r < 1). Hold while the drive pushes.
                    if a_push > 0 and vout * vout <= 2 * a_push * 64 * bk.ulp * b:
                        events.append((base + tn, "stick", side, 0 * vs))
                        regime = STUCK_PLUS if side > 0 else STUCK_MINUS
                        t, y, v = tn, side * b, 0 * vs
                    else:
                        t, y, v = tn, side * b, vout
                else:
                    events.append((base + tn, "contact_entry", side, vs))
                    regime = CONTACT_PLUS if side > 0 else CONTACT_MINUS
                    t, y, v = tn, side * b, vs
                    entry = True
            elif regime in (CONTACT_PLUS, CONTACT_MINUS):
                events.append((base + tn, "contact_exit", side, vs))
                regime = FREEPLAY
                t, y, v = tn, side * b, vs
            else:
                events.append((base + tn, "release", side, 0 * vs))
                regime = FREEPLAY
                t, y, v = tn, side * b, 0 * vs
        return (base + t, y, v), events, legs, status

    def _stuck_leg(self, regime, t, s_end):
        """Sticking on the wall ±β (impacting model): held while ±F(t) > 0.

        Release happens where the drive 4πδ + ε cos 2πt changes sign against the wall,
        which needs |ε| > 4πδ (never under eq. 23).
        """
        side = 1 if regime == STUCK_PLUS else -1
        bk = self.bk
        if abs(self.e) <= self.fourpid:
            if side > 0:
                self.permanent = True
                return None
            # Under eq. (23) the drive never pushes into −β: release at once.
            return (0 * s_end, side, 0 * s_end)
        # Zeros of F: cos 2πt = −4πδ/ε.
        c = -self.fourpid / self.e
        th = bk.acos(c)  # in (0, π)
        best = _INF
        for k in range(-1, 3):
            for z in (th + 2 * bk.pi * k, -th + 2 * bk.pi * k):
                tz = z / self.twopi + math.floor(t) if bk.kind == "float" else z / self.twopi + int(t)
                s = tz - t
                if s > 0 and s < best:
                    # Release only where the push reverses: side·F' < 0 there.
                    dF = -self.twopi * self.e * bk.sin(self.twopi * tz)
                    if side * dF < 0:
                        best = s
        if best > s_end:
            return None
        return (best, side, 0 * best)

    def _state(self, regime, t, s, y, v):
        d, e = self.d, self.e
        if regime == FREEPLAY:
            return self.fp(t, s, y, v, d, e)
        if regime == CONTACT_PLUS:
            return self.cp(t, s, y, v, d, e, self.b, self.kappa)
        if regime == CONTACT_MINUS:
            return self.cm(t, s, y, v, d, e, self.b, self.kappa)
        return (y, v)  # stuck: the wall holds the state


# --------------------------------------------------------------------------- validation
def _check_positive_finite(name, x, rng="(0, ∞)"):
    # One validator for the whole package (params.positive); the range text is ours.
    try:
        return positive(name, x)
    except GearRattleError:
        raise GearRattleError(f"{name} must be a finite number in {rng}, got {x!r}") from None


#: The one range of ``periods`` (every entry point, and the CLI's --periods).
PERIODS_MAX = 1e7
#: Start times are limited to |t0| ≤ T0_MAX. Why: the forcing has period 1, so t0 only
#: sets its phase, and a float64 time keeps that phase to ulp(t0): 1.9e-9 of a period at
#: 1e7 (and at the end of the longest run, t0 + PERIODS_MAX), but 1.5e4 periods at 1e20.
T0_MAX = 1e7
T0_WHY = ("the forcing has period 1, so t0 only sets its phase, and float64 time resolves "
          "that phase to ulp(t0) (2e-9 of a period at 1e7; none left at 1e16): give t0 modulo 1")


def _validate(delta, eps, beta, kappa, y0, v0, t0, periods, r):
    _check_positive_finite("delta", delta)
    try:
        ef = float(eps)
    except (TypeError, ValueError):
        raise GearRattleError(f"eps must be a finite number >= 0, got {eps!r}") from None
    if not math.isfinite(ef) or ef < 0:
        raise GearRattleError(f"eps must be a finite number >= 0, got {eps!r}")
    _check_positive_finite("beta", beta)
    if kappa is not None:
        kf = _check_positive_finite("kappa", kappa, "(δ²/8, ∞) or None for the impacting model")
        if 8 * kf <= float(delta) ** 2:
            raise GearRattleError(
                f"kappa must exceed delta**2/8 = {float(delta)**2/8:g} (underdamped contact, "
                f"eq. 29), got {kappa!r}")
    for name, x in (("y0", y0), ("v0", v0), ("t0", t0)):
        try:
            xf = float(x)
        except (TypeError, ValueError):
            raise GearRattleError(f"{name} must be a finite number, got {x!r}") from None
        if not math.isfinite(xf):
            raise GearRattleError(f"{name} must be a finite number, got {x!r}")
    if abs(float(t0)) > T0_MAX:
        raise GearRattleError(f"t0 must be a finite number in [-1e7, 1e7], got {t0!r}: {T0_WHY}")
    try:
        pf = float(periods)
    except (TypeError, ValueError):
        raise GearRattleError(f"periods must be a number in (0, 1e7], got {periods!r}") from None
    if not math.isfinite(pf) or pf <= 0 or pf > PERIODS_MAX:
        raise GearRattleError(f"periods must be a number in (0, 1e7], got {periods!r}")
    try:
        rf = float(r)
    except (TypeError, ValueError):
        raise GearRattleError(f"r must be a restitution coefficient in (0, 1], got {r!r}") from None
    if not (0 < rf <= 1):
        raise GearRattleError(f"r must be a restitution coefficient in (0, 1], got {r!r}")
    if kappa is not None and rf != 1:
        raise GearRattleError(f"r (restitution) applies to the impacting model only (kappa=None); the "
                              f"PWL contact model (kappa = {kappa!r}) has none, got r={r!r}")
    if kappa is None and abs(float(y0)) > float(beta):
        raise GearRattleError(
            f"y0 must lie in [-beta, beta] = [{-float(beta):g}, {float(beta):g}] for the "
            f"impacting model (kappa=None), got {y0!r}")


# --------------------------------------------------------------------------- trajectory
@dataclass
class Trajectory:
    """One simulated trajectory of eq. (14).

    ``final`` — (t, y, y') at t0 + periods; ``events`` — list of (time, kind, side,
    velocity) with kind in {"impact", "contact_entry", "contact_exit"} (plus "stick"
    and "release" for the sticking phase of the impacting model); ``strobe`` —
    Poincaré samples (t, y, y') at integer t (computed on first access from the stored
    legs, each by the closed-form flow from the leg's entry); ``attractor`` and
    ``classification`` — see :func:`classify`.

    ``prior_periods`` / ``prior_residuals``: when this trajectory is the last chunk of
    a longer run (:func:`simulate_long`), the periods simulated before it and the
    strobe residuals measured at the end of earlier chunks, so that the classifier
    judges the whole run and its trend, not just this chunk.
    """

    params: dict
    final: tuple
    events: list
    legs: list
    status: str
    permanent_contact: bool
    _engine: Any = field(repr=False, default=None)
    dense: Any = None
    _strobe: Any = field(default=None, repr=False)
    _attractor: Any = field(default=None, repr=False)
    #: decimal digits of an mpmath run: every later evaluation works at them too,
    #: without touching the caller's global mpmath.mp.dps.
    precision: int | None = None
    prior_periods: float = 0.0
    prior_residuals: list = field(default_factory=list, repr=False)
    _starts: Any = field(default=None, repr=False)

    def _digits(self):
        if self.precision is None:
            return contextlib.nullcontext()
        import mpmath
        return mpmath.workdps(self.precision)

    # Evaluate the trajectory at any time of the run from the itinerary of legs.
    def at(self, t):
        """(y, y') at time t (t0 ≤ t ≤ final time), by the leg's closed-form flow."""
        legs = self.legs
        import bisect

        starts = [lg[0] for lg in legs]
        i = bisect.bisect_right(starts, t) - 1
        if i < 0:
            raise GearRattleError(f"t must lie in [{legs[0][0]}, {self.final[0]}], got {t}")
        _, reg, y, v, base, tau = legs[i]
        with self._digits():
            return self._engine._state(reg, tau, (t - base) - tau, y, v)

    def strobe_at(self, ks):
        """Poincaré samples (k, y, y') at the given integer times k of the run.

        Same values as :attr:`strobe`, for only the samples asked for (why: the
        classifier needs a few hundred of them from runs of 10⁵-10⁶ periods).
        """
        if self._starts is None:
            self._starts = np.array([float(lg[0]) for lg in self.legs])
        legs, t_final = self.legs, float(self.final[0])
        out = []
        js = np.searchsorted(self._starts, np.asarray(ks, dtype=float), side="right") - 1
        with self._digits():
            for k, j in zip(ks, js):
                if k == t_final:
                    out.append((float(k), float(self.final[1]), float(self.final[2])))
                    continue
                _, reg, y, v, base, tau = legs[max(int(j), 0)]
                yy, vv = self._engine._state(reg, tau, (k - base) - tau, y, v)
                out.append((float(k), float(yy), float(vv)))
        return np.array(out, dtype=float).reshape(-1, 3)

    @property
    def strobe(self):
        """Poincaré samples (t, y, y') at the integer times of the run, eq. (14) phase 0."""
        if self._strobe is None:
            t_start = self.legs[0][0]
            t_final = self.final[0]
            k0 = math.ceil(float(t_start))
            out = []
            legs = self.legs
            j = 0
            for k in range(k0, math.floor(float(t_final)) + 1):
                while j + 1 < len(legs) and legs[j + 1][0] <= k:
                    j += 1
                _, reg, y, v, base, tau = legs[j]
                if k == float(t_final):
                    out.append((float(k), float(self.final[1]), float(self.final[2])))
                    continue
                with self._digits():
                    yy, vv = self._engine._state(reg, tau, (k - base) - tau, y, v)
                out.append((float(k), float(yy), float(vv)))
            self._strobe = np.array(out, dtype=float).reshape(-1, 3)
        return self._strobe

    @property
    def classification(self) -> "Classification":
        """What the run settles on, with the reason (see :func:`classify`)."""
        if self._attractor is None:
            self._attractor = diagnose(self)
        return self._attractor

    @property
    def attractor(self) -> str:
        return self.classification.label

    def event_array(self):
        """Events as a numpy structured array (time, kind, side, velocity)."""
        dt = np.dtype([("time", float), ("kind", "U13"), ("side", int), ("velocity", float)])
        return np.array([(float(a), k, s, float(v)) for a, k, s, v in self.events], dtype=dt)


# --------------------------------------------------------------------------- public API


def simulate(delta: float = FIG17["delta"], eps: float = FIG17["eps"], beta: float = FIG17["beta"],
             kappa: float | None = FIG17["kappa"], y0: float = 0.0, v0: float | None = None,
             t0: float = 0.0, periods: float = 200, r: float = 1.0, dense: bool | int = False,
             precision: int | None = None, max_events: int = 10_000_000) -> Trajectory:
    """Integrate eq. (14) exactly, leg by leg (see module docstring).

    ``kappa=None`` selects the impacting model with restitution ``r`` ∈ (0, 1]
    (eq. 50 generalised: y' ↦ −r y' at |y| = β). ``v0`` defaults to 2πδ (the Fig. 17
    start). ``dense``: True (or a number of points per period, default 200) stores
    samples (t, y, y') on a uniform grid plus every event in ``.dense``.
    ``precision``: decimal digits for the mpmath backend (the same algorithm on the
    ``model_mpmath`` flows); None uses float64 and ``model_math``.
    """
    if v0 is None:
        v0 = 2 * math.pi * float(delta)
    _validate(delta, eps, beta, kappa, y0, v0, t0, periods, r)
    if precision is None:
        bk = _FLOAT
        conv = float
        digits = contextlib.nullcontext()
    else:
        import mpmath

        precision = int(precision)
        digits = mpmath.workdps(precision)  # local: the caller's mpmath.mp.dps is left alone
        conv = mpmath.mpf
    with digits:
        if precision is not None:
            bk = _Backend("mpmath")
        eng = _Engine(bk, delta, eps, beta, kappa, r, max_events)
        t0n = conv(t0)
        t_end = t0n + conv(periods)
        final, events, legs, status = eng.run(t0n, conv(y0), conv(v0), t_end)
    params = dict(delta=float(delta), eps=float(eps), beta=float(beta),
                  kappa=None if kappa is None else float(kappa), r=float(r))
    traj = Trajectory(params=params, final=final, events=events, legs=legs, status=status,
                      permanent_contact=eng.permanent, _engine=eng, precision=precision)
    if dense:
        per = 200 if dense is True else int(dense)
        tt = [float(t0n) + i / per for i in range(int(float(periods) * per) + 1)]
        tt += [float(ev[0]) for ev in events]
        tt = sorted(set(x for x in tt if x <= float(final[0])))
        ys = np.array([[t, *map(float, traj.at(conv(t) if precision else t))] for t in tt])
        traj.dense = ys
    return traj


# --------------------------------------------------------------------------- long runs
@dataclass
class LongRun:
    """Result of :func:`simulate_long`: the last chunk plus totals over the whole run."""

    traj: Trajectory  # the last chunk: its events, legs, strobe and classification
    periods: float  # simulated in total
    events: int  # events of every kind, in total
    event_counts: dict  # {"contact_entry+": n, ...}, in total
    pieces: list  # the earlier chunks, when kept
    settled: bool  # settle mode: stopped because the classifier decided

    @property
    def classification(self) -> Classification:
        return self.traj.classification

    @property
    def attractor(self) -> str:
        return self.traj.attractor


#: Largest period m the classifier of simulate_long tries (it evaluates ~2·m_max strobe samples).
M_MAX_MAX = 1000


def default_settle_periods(delta: float) -> float:
    """Periods ``simulate_long(settle=True)`` allows by default: 20 damping times 2/δ
    (a transient of size 1 decays to 2e-9 in them), at least 10³, at most 5·10⁶."""
    return float(min(max(40 / float(delta), 1e3), 5e6))


def simulate_long(delta: float = FIG17["delta"], eps: float = FIG17["eps"],
                  beta: float = FIG17["beta"], kappa: float | None = FIG17["kappa"],
                  y0: float = 0.0, v0: float | None = None, t0: float = 0.0,
                  periods: float | None = None, r: float = 1.0, *, settle: bool = False,
                  chunk: float | None = None, dense: bool | int = False, keep: bool = False,
                  progress: Callable[[str], None] | None = None, tail: int | None = None,
                  m_max: int = 60, rtol: float = 1e-7) -> LongRun:
    """Run eq. (14) for many periods in chunks, classifying the tail as it goes.

    Each chunk is a :func:`simulate` from the previous chunk's final state (an exact
    split of the leg in progress: nothing is lost beyond an ulp). Only the last chunk is
    kept (``keep=True`` keeps them all, e.g. for a plot); event counts are totalled.
    After every chunk the tail is classified (:func:`diagnose`) with the whole run's
    length and the residuals of earlier chunks, so "transient" versus "other" is judged
    on the run, not the chunk. ``settle=True``: stop as soon as the verdict is no longer
    "transient", after at most ``periods`` (default :func:`default_settle_periods`).
    ``progress`` receives a one-line report at most about once a second. ``m_max``,
    ``rtol`` and ``tail`` are the classifier's (:func:`diagnose`): every chunk's verdict,
    hence the stopping decision of ``settle``, uses them.
    """
    if v0 is None:
        v0 = 2 * math.pi * float(delta)
    if periods is None:
        periods = default_settle_periods(delta) if settle else 200.0
    _validate(delta, eps, beta, kappa, y0, v0, t0, periods, r)
    periods = float(periods)
    try:
        m_max = int(m_max)
        rtol = float(rtol)
    except (TypeError, ValueError):
        raise GearRattleError(f"m_max must be a whole number in [1, {M_MAX_MAX}] and rtol a number "
                              f"in (0, 1), got m_max={m_max!r}, rtol={rtol!r}") from None
    if not 1 <= m_max <= M_MAX_MAX:
        raise GearRattleError(f"m_max must be a whole number in [1, {M_MAX_MAX}], got {m_max!r}")
    if not (0 < rtol < 1):
        raise GearRattleError(f"rtol must be a number in (0, 1), got {rtol!r}")
    T = 2 / float(delta)
    if chunk is None:
        chunk = min(max(T / 4, 2000.0), 5e4)
    chunk = float(chunk)
    done, pieces, prior, n_ev, counts = 0.0, [], [], 0, {}
    tr = None
    start = last_report = time.perf_counter()
    settled = False
    while done < periods:
        step = min(chunk, periods - done)
        if periods - done - step < 1e-9 * periods:
            step = periods - done
        tr = simulate(delta, eps, beta, kappa, y0=y0, v0=v0, t0=t0 + done, periods=step, r=r,
                      dense=dense)
        tr.prior_periods = done
        tr.prior_residuals = list(prior)
        # The verdict with the caller's m_max, rtol and tail (tr.classification returns it).
        tr._attractor = diagnose(tr, tail=tail, m_max=m_max, rtol=rtol)
        done += step
        for _, kind, side, _ in tr.events:
            key = f"{kind}{'+' if side > 0 else '-'}"
            counts[key] = counts.get(key, 0) + 1
        n_ev += len(tr.events)
        c = tr.classification
        now = time.perf_counter()
        finished = done >= periods or tr.status != "ok" or (settle and c.label != "transient")
        if progress is not None and (finished or now - last_report >= 1.0):
            last_report = now
            extra = ""
            if c.label == "transient" and c.residual is not None:
                cand = f"closest P({c.m},{c.n_plus},{c.n_minus})" if c.m else "no candidate yet"
                extra = f" ({cand}, residual {c.residual:.1e})"
            progress(f"simulate: {done:.6g}/{periods:.6g} periods, {n_ev} events, "
                     f"{now - start:.1f} s: {c.label}{extra}")
        if finished:
            settled = settle and c.label != "transient"
            break
        if keep:
            pieces.append(tr)
        prior.append((float(tr.final[0]), c.residuals))
        _, y0, v0 = tr.final
        y0, v0 = float(y0), float(v0)
    return LongRun(traj=tr, periods=done, events=n_ev, event_counts=counts, pieces=pieces,
                   settled=settled)


def __getattr__(name):
    # Batch mode lives in batch.py, which builds on this module's engine; resolved on
    # first use so that either module may be imported first.
    if name in ("simulate_batch", "BatchResult"):
        from . import batch
        return getattr(batch, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
