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
"undecided". :func:`simulate_long` runs many periods in chunks and, with
``settle=True``, until the verdict is no longer "transient".
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from .errors import GearRattleError
from .params import FIG17, positive
from .generated import model_math as _gm
from .generated import model_numpy as _gn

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
    try:
        pf = float(periods)
    except (TypeError, ValueError):
        raise GearRattleError(f"periods must be a number in (0, 1e7], got {periods!r}") from None
    if not math.isfinite(pf) or pf <= 0 or pf > 1e7:
        raise GearRattleError(f"periods must be a number in (0, 1e7], got {periods!r}")
    try:
        rf = float(r)
    except (TypeError, ValueError):
        raise GearRattleError(f"r must be a restitution coefficient in (0, 1], got {r!r}") from None
    if not (0 < rf <= 1):
        raise GearRattleError(f"r must be a restitution coefficient in (0, 1], got {r!r}")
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


# --------------------------------------------------------------------------- classifier
#: Damping times 2/δ a run must span before a non-periodic tail may be called "other":
#: transients decay like e^{−δt/2} (the Floquet multipliers of the rattling orbits have
#: modulus e^{−δm/2} per m periods, eqs. 73-75), so a shorter run cannot tell a slowly
#: converging transient from an attractor that is not periodic.
SETTLE_DAMPING_TIMES = 3.0
#: A residual that shrinks by at least this factor between two measurements one
#: damping time or more apart is a transient still converging.
_SHRINK = 2.0
#: Best residuals at least this large name no candidate orbit (a transient far off).
_VAGUE = 0.1
CLASS_LABELS = ("silent", "P(m,n+,n-)", "transient", "other", "undecided")


@dataclass
class Classification:
    """Verdict of :func:`diagnose`; ``str()`` is the label.

    label — "silent", "P(m,n+,n-)", "transient" (not settled yet: the run is too short
    to decide), "other" (long enough, and not silent nor periodic with m ≤ m_max) or
    "undecided" (the run stopped early). reason — one sentence for people. m, n_plus,
    n_minus — the period and contacts (PWL: entries) or impacts per period of the
    orbit found, or of the closest candidate for a transient. residual — the largest
    |X_k − X_{k−m}| over the tail (y in units of β, y' in units of max |y'|); rate —
    its measured decay per period (None when not measurable); needed — estimated
    further periods for the residual to reach rtol.
    """

    label: str
    reason: str
    periods: float = 0.0
    damping_time: float = math.inf
    m: int | None = None
    n_plus: int | None = None
    n_minus: int | None = None
    residual: float | None = None
    rtol: float | None = None
    rate: float | None = None
    needed: float | None = None
    residuals: Any = field(default=None, repr=False)  # per m = 1..m_max, at t_end

    def __str__(self):
        return self.label

    def as_dict(self):
        out = {k: getattr(self, k) for k in ("label", "reason", "periods", "damping_time", "m",
                                             "n_plus", "n_minus", "residual", "rtol", "rate",
                                             "needed")}
        out["damping_time"] = None if not math.isfinite(self.damping_time) else self.damping_time
        return out


def classify(traj: Trajectory, tail: int | None = None, m_max: int = 60, rtol: float = 1e-7) -> str:
    """Name what ``traj`` settles on: "silent", "P(m,n+,n-)" (Sec. 5.1), "transient",
    "other" or "undecided" — the label of :func:`diagnose` (which also gives the reason)."""
    return diagnose(traj, tail=tail, m_max=m_max, rtol=rtol).label


def _residuals(st, k, m_max, scale_v, beta):
    """r_m = max over the last k samples of max(|Δy|/β, |Δy'|/scale_v), Δ = X_j − X_{j−m}."""
    n = len(st)
    out = np.full(m_max, np.inf)
    for m in range(1, m_max + 1):
        kk = min(max(k, 2 * m), n - m)
        if kk < max(2, m):
            break
        a, b = st[n - kk:], st[n - kk - m:n - m]
        out[m - 1] = max(np.max(np.abs(a[:, 1] - b[:, 1])) / beta,
                         np.max(np.abs(a[:, 2] - b[:, 2])) / scale_v)
    return out


def diagnose(traj: Trajectory, tail: int | None = None, m_max: int = 60,
             rtol: float = 1e-7) -> Classification:
    """Classify the tail of a run and say why (Sec. 5.1 names, plus honest verdicts).

    "silent": permanent contact at +β (Sec. 3) over the final part of the run (PWL:
    proved by the energy bound, or no event in the last periods and y > β; impacting:
    stuck on +β).
    "P(m,n+,n-)": the stroboscopic samples X_k = (y, y')(k) repeat with period m
    (smallest m ≤ m_max) to ``rtol`` over the last ``tail`` samples, and n± are the
    contacts (PWL: entries) or impacts at ±β per m forcing periods, counted there.
    Otherwise the run has not settled to either, and the verdict depends on how long
    it is against the damping time T = 2/δ (transients decay like e^{−t/T}):
    "transient" when the run (with its earlier chunks) spans fewer than
    ``SETTLE_DAMPING_TIMES`` T, or its best residual is still shrinking between
    measurements ≥ T apart — the reason names the closest candidate P(m,n+,n-) and
    estimates the periods still needed; "other" when neither holds (quasi-periodic,
    chaotic, or periodic with m > m_max); "undecided" when the run stopped early.
    """
    delta, beta = traj.params["delta"], traj.params["beta"]
    T = 2 / delta
    tf = float(traj.final[0])
    t_start = float(traj.legs[0][0]) if traj.legs else tf
    span = tf - t_start
    total = span + traj.prior_periods
    base = dict(periods=total, damping_time=T, rtol=rtol)
    if traj.status != "ok":
        return Classification("undecided", f"the run stopped early ({traj.status})", **base)
    if tail is None:
        tail = max(4, min(int(span // 3), 60))
    last_ev = float(traj.events[-1][0]) if traj.events else t_start
    if traj.legs and traj.legs[-1][1] == STUCK_PLUS:
        return Classification("silent", "stuck on +β after chattering (restitution r < 1, "
                              "Sec. 4.1): the drive holds it there", **base)
    if traj.permanent_contact:
        return Classification("silent", "permanent contact at +β, proved by the energy bound "
                              "on the homogeneous part (Sec. 3)", **base)
    if (traj.params["kappa"] is not None and traj.legs and traj.legs[-1][1] == CONTACT_PLUS
            and tf - last_ev >= min(tail, span / 2) and float(traj.final[1]) > beta):
        return Classification("silent", f"in contact at +β without events for the last "
                              f"{tf - last_ev:.4g} periods (Sec. 3)", **base)
    # Strobe samples: the last tail + 2·m_max, plus a window one damping time back (or
    # mid-run) for the trend; only these are evaluated unless the strobe is at hand.
    k_hi = math.floor(tf + 1e-9)
    k_lo = math.ceil(t_start - 1e-9)
    need = tail + 2 * m_max + 1
    if traj._strobe is not None:
        st_all = traj._strobe
        st = st_all[-need:]
    else:
        st_all = None
        st = traj.strobe_at(list(range(max(k_lo, k_hi - need + 1), k_hi + 1)))
    if len(st) < 3:
        return Classification("transient", f"the run of {total:.4g} periods is too short to "
                              "sample the strobe", **base)
    scale_v = max(float(np.max(np.abs(st[:, 2]))), 1e-300)
    res = _residuals(st, tail, m_max, scale_v, beta)
    kinds = ("impact",) if traj.params["kappa"] is None else ("contact_entry",)

    def counts(m):
        """(n+, n-) per m periods over whole m-cycles of the tail, or None if not whole."""
        k = min(max(tail, 2 * m), len(st) - m)
        cycles = max(1, k // m)
        t_hi = st[-1, 0]
        t_lo = t_hi - cycles * m
        npl = sum(1 for (te, kd, sd, _) in traj.events
                  if kd in kinds and sd > 0 and t_lo <= float(te) < t_hi)
        nmi = sum(1 for (te, kd, sd, _) in traj.events
                  if kd in kinds and sd < 0 and t_lo <= float(te) < t_hi)
        if npl % cycles or nmi % cycles:
            return None
        return npl // cycles, nmi // cycles

    ok = np.nonzero(res <= rtol)[0]
    if ok.size:
        m = int(ok[0]) + 1
        c = counts(m)
        if c is None:
            return Classification("other", f"the strobe repeats with period {m}, but the "
                                  "boundary events per period do not", m=m,
                                  residual=float(res[m - 1]), residuals=res, **base)
        return Classification(f"P({m},{c[0]},{c[1]})",
                              f"the strobe repeats with period {m} to {res[m - 1]:.1e} "
                              f"(rtol {rtol:g}) over the last {min(max(tail, 2 * m), len(st) - m)}"
                              " periods", m=m, n_plus=c[0], n_minus=c[1],
                              residual=float(res[m - 1]), residuals=res, **base)
    # Not settled: the closest candidate (the smallest m within 1.5× of the best; its
    # multiples have larger residuals).
    finite = np.isfinite(res)
    if not finite.any():
        return Classification("transient", f"the run of {total:.4g} periods is too short to "
                              "compare strobe samples", **base)
    best = float(np.min(res[finite]))
    m = int(np.nonzero(res <= 1.5 * best)[0][0]) + 1
    r_now = float(res[m - 1])
    c = counts(m)
    cand = f"P({m},{c[0]},{c[1]})" if c else f"period {m}"
    # A residual of order 1 names nothing: the strobe is not near any period yet.
    vague = r_now >= _VAGUE
    # Trend: the same residual one damping time earlier, from an earlier chunk of the
    # run or from this one.
    rate = None
    earlier = [(t, r) for (t, r) in traj.prior_residuals
               if tf - t >= T and r is not None and len(r) >= m and np.isfinite(r[m - 1])]
    if earlier:
        t_e, r_e = earlier[-1]
        r_e = float(r_e[m - 1])
    else:
        back = min(T, span / 2)
        t_e = k_hi - math.floor(back)
        if back >= 2 * m and t_e - need >= k_lo:
            if st_all is not None:
                j = int(np.searchsorted(st_all[:, 0], t_e, side="right"))
                st_e = st_all[max(0, j - need):j]
            else:
                st_e = traj.strobe_at(list(range(t_e - need + 1, t_e + 1)))
            r_e = float(_residuals(st_e, tail, m, scale_v, beta)[m - 1])
        else:
            r_e = None
    if r_e is not None and np.isfinite(r_e) and r_e > 0 and r_now > 0 and tf - t_e > 0:
        rate = math.log(r_e / r_now) / (tf - t_e)
    shrinking = rate is not None and rate * max(tf - t_e, 0) >= math.log(_SHRINK)
    # A trend counts only over at least a damping time, or when it is already clear
    # (why: over less, a residual that decays like e^{−t/T} has not moved measurably).
    long_enough = rate is not None and tf - t_e >= T
    if not (shrinking or long_enough):
        rate = None
    if shrinking:
        needed = math.log(r_now / rtol) / rate
    else:
        needed = math.log(r_now / rtol) * T  # at the generic rate 1/T
    fields = dict(m=None if vague else m, n_plus=c[0] if c and not vague else None,
                  n_minus=c[1] if c and not vague else None, residual=r_now, rate=rate,
                  needed=needed, residuals=res, **base)
    near = (f"no period ≤ {m_max} is close yet (best strobe residual {r_now:.1e} at "
            f"period {m})" if vague else
            f"closest to {cand}, strobe residual {r_now:.1e} > rtol {rtol:g}")
    trend = (f", shrinking e-fold every {1 / rate:.3g} periods" if shrinking else
             (f", not shrinking over the last {tf - t_e:.4g} periods" if long_enough else ""))
    short = total < SETTLE_DAMPING_TIMES * T
    if short or shrinking:
        why = (f"only {total / T:.2g} damping times 2/δ = {T:.4g} periods" if short
               else "the residual is still shrinking")
        return Classification(
            "transient",
            f"not settled after {total:.4g} periods ({why}): {near}{trend}; about "
            f"{needed:.2g} more periods needed", **fields)
    return Classification(
        "other",
        f"not silent and no period ≤ {m_max} after {total:.4g} periods "
        f"({total / T:.2g} damping times) and the residual {r_now:.1e} at period {m} is "
        "not shrinking: quasi-periodic, chaotic or of longer period", **fields)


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
    ``progress`` receives a one-line report at most about once a second.
    """
    if v0 is None:
        v0 = 2 * math.pi * float(delta)
    if periods is None:
        periods = default_settle_periods(delta) if settle else 200.0
    _validate(delta, eps, beta, kappa, y0, v0, t0, min(float(periods), 1e7), r)
    periods = float(periods)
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


# --------------------------------------------------------------------------- batch mode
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
