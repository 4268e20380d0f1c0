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
"""

from __future__ import annotations

import contextlib
import math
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
    "Trajectory",
    "BatchResult",
    "classify",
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
        truncation estimate |g⁽⁶⁾|Δ⁶/720 moves the zero by less than ~ulp(t);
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
            if lo < new < hi:
                x2 = x * x
                x6 = x2 * x2 * x2
                trunc = (abs(g6) + tp4 * ae) * x6 / 720
                if trunc <= eps_t * abs(g1) * (abs(t0) + abs(new) + abs(x)) * 0.25:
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
        """
        fp, d, e, b = self.fp, self.d, self.e, self.b
        F0, Fmin = self.F0, self.Fmin
        sk, yk, vk = 0 * s_end, y0, v0
        twopi, fourpid, cos = self.twopi, self.fourpid, self.bk.cos
        INF = _INF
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
            vmax = avk + F0 * W  # |y'| can grow at most F₀ per unit time
            amax = F0 + d * vmax
            amin = Fmin - d * vmax
            tUp = _first_pos_root(yk - b, vk, amax / 2)  # earliest +β
            tDn = _first_pos_root(yk + b, vk, amin / 2)  # earliest −β
            if tUp > W and tDn > W:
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
                        res = self._root(evv, lo, hi, (lo + hi) / 2, 1, -1)
                        if res is None:
                            self.stalled = "turning point not found"
                            return None
                        sm = res[0]
                        if sm >= s_end:
                            # Turning point after the end: y decreasing on the window.
                            ye, ve = fp(t0, s_end, y0, v0, d, e)
                            if ye > -b:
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
                if lo > s_end:
                    return None
                if hi > s_end:
                    ye, ve = fp(t0, s_end, y0, v0, d, e)
                    if (ye - level > 0) == (lo_sign > 0) and ye != level:
                        return None
                    hi = s_end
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
                return None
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
    legs, each by the closed-form flow from the leg's entry); ``attractor`` — see
    :func:`classify`.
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
    def attractor(self) -> str:
        if self._attractor is None:
            self._attractor = classify(self)
        return self._attractor

    def event_array(self):
        """Events as a numpy structured array (time, kind, side, velocity)."""
        dt = np.dtype([("time", float), ("kind", "U13"), ("side", int), ("velocity", float)])
        return np.array([(float(a), k, s, float(v)) for a, k, s, v in self.events], dtype=dt)


def classify(traj: Trajectory, tail: int | None = None, m_max: int = 12, rtol: float = 1e-7) -> str:
    """Name what ``traj`` settles on: "silent", "P(m,n+,n-)" (Sec. 5.1) or "other".

    "silent": permanent contact at +β (Sec. 3) over the final part of the run (PWL:
    no event in the last periods and y > β; impacting: stuck on +β).
    "P(m,n+,n-)": the stroboscopic samples repeat with period m (smallest m ≤ m_max)
    over the final part, and n± are the contacts (PWL: entries) or impacts at ±β per
    m forcing periods, counted over that part.
    """
    tf = float(traj.final[0])
    if traj.status != "ok":
        return "other"
    beta = traj.params["beta"]
    t_start = float(traj.legs[0][0])
    span = tf - t_start
    if tail is None:
        tail = max(4, min(int(span // 3), 60))
    last_ev = float(traj.events[-1][0]) if traj.events else t_start
    if traj.permanent_contact or (
        traj.params["kappa"] is not None and traj.legs[-1][1] == CONTACT_PLUS
        and tf - last_ev >= min(tail, span / 2) and float(traj.final[1]) > beta):
        return "silent"
    if traj.legs[-1][1] == STUCK_PLUS:
        return "silent"
    st = traj.strobe
    if len(st) < 3:
        return "other"
    n = len(st)
    scale_y = beta
    scale_v = max(np.max(np.abs(st[:, 2])), 1e-300)
    for m in range(1, m_max + 1):
        k = min(tail, n - 1 - m)
        if k < max(2, m):
            break
        a = st[n - k:]
        bb = st[n - k - m:n - m]
        if np.all(np.abs(a[:, 1] - bb[:, 1]) <= rtol * scale_y) and np.all(
                np.abs(a[:, 2] - bb[:, 2]) <= rtol * scale_v):
            # Count boundary events over a whole number of m-periods in the tail.
            cycles = max(1, k // m)
            t_hi = a[-1, 0]
            t_lo = t_hi - cycles * m
            kinds = ("impact",) if traj.params["kappa"] is None else ("contact_entry",)
            npl = sum(1 for (te, kd, sd, _) in traj.events
                      if kd in kinds and sd > 0 and t_lo <= float(te) < t_hi)
            nmi = sum(1 for (te, kd, sd, _) in traj.events
                      if kd in kinds and sd < 0 and t_lo <= float(te) < t_hi)
            if npl % cycles or nmi % cycles:
                return "other"
            return f"P({m},{npl // cycles},{nmi // cycles})"
    return "other"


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
    contact) are finished by the scalar engine, so the result never steps over a
    crossing either.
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
    """Vectorised :func:`_first_pos_root` for h ≠ 0."""
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = b * b - 4 * h * c
        sq = np.sqrt(np.where(disc >= 0, disc, 0.0))
        q = np.where(b >= 0, -(b + sq) / 2, -(b - sq) / 2)
        r1 = q / h
        r2 = np.where(q != 0, c / q, np.inf)
        r1 = np.where(r1 > 0, r1, np.inf)
        r2 = np.where(r2 > 0, r2, np.inf)
        out = np.minimum(r1, r2)
        zero_c = c == 0
        out = np.where(zero_c, np.where(-b / h > 0, -b / h, np.inf), out)
        out = np.where(disc < 0, np.inf, out)
    return out


def _batch(d, e, b, kappa, y0, v0, t0, periods, r, max_rounds):
    with np.errstate(invalid='ignore', divide='ignore', over='ignore'):
        return _batch_impl(d, e, b, kappa, y0, v0, t0, periods, r, max_rounds)


def _batch_impl(d, e, b, kappa, y0, v0, t0, periods, r, max_rounds):
    N = y0.size
    pi = math.pi
    F0, Fmin = 4 * pi * d + e, 4 * pi * d - e
    fourpid, twopi = 4 * pi * d, 2 * pi
    t_end = t0 + periods
    t = np.full(N, t0)
    y, v = y0.copy(), v0.copy()
    regime = np.zeros(N, dtype=np.int64)
    if kappa is not None:
        regime[(y > b) | ((y == b) & (v > 0))] = 1
        regime[(y < -b) | ((y == -b) & (v < 0))] = -1
        k2 = 2 * kappa
        omega = math.sqrt(2 * kappa - d * d / 4)
        half = pi / omega
    n_plus = np.zeros(N, dtype=np.int64)
    n_minus = np.zeros(N, dtype=np.int64)
    n_ev = np.zeros(N, dtype=np.int64)
    done = np.zeros(N, dtype=bool)
    fallback = np.zeros(N, dtype=bool)
    # Trajectories starting inside contact (not on its boundary) go to the scalar engine.
    if kappa is not None:
        fallback |= regime != 0
    m = _gn

    def taylor_step(sgn, kk2, tt, s, g0, g1):
        """Vectorised step of :meth:`_Engine._taylor_root`: Newton on the degree-5
        Taylor polynomial whose derivatives come from the regime ODE."""
        ph = twopi * (tt + s)
        c, sn = np.cos(ph), np.sin(ph)
        f0 = sgn * (fourpid + e * c)
        f1 = -sgn * twopi * e * sn
        f2 = -sgn * twopi**2 * e * c
        f3 = sgn * twopi**3 * e * sn
        f4 = sgn * twopi**4 * e * c
        g2 = f0 - d * g1 - kk2 * g0
        g3 = f1 - d * g2 - kk2 * g1
        g4 = f2 - d * g3 - kk2 * g2
        g5 = f3 - d * g4 - kk2 * g3
        g6 = f4 - d * g5 - kk2 * g4
        a2, a3, a4, a5 = g2 / 2, g3 / 6, g4 / 24, g5 / 120
        x = -g0 / g1
        for _ in range(4):
            p = g0 + x * (g1 + x * (a2 + x * (a3 + x * (a4 + x * a5))))
            dp = g1 + x * (2 * a2 + x * (3 * a3 + x * (4 * a4 + x * 5 * a5)))
            x = x - p / dp
        x6 = x**6
        trunc = (np.abs(g6) + twopi**4 * e) * x6 / 720
        acc = trunc <= 2.0**-50 * np.abs(g1) * (np.abs(tt) + np.abs(s) + 1)
        vv = g1 + x * (g2 + x * (g3 / 2 + x * (g4 / 6 + x * g5 / 24)))
        return x, vv, acc

    def halley_fp(idx, lvl, lo, hi, guess):
        tt, yy, vv = t[idx], y[idx], v[idx]
        s = np.clip(guess, lo, hi)
        ok = np.zeros(idx.size, dtype=bool)
        vs = np.zeros(idx.size)
        for _ in range(8):
            ys, vs_ = m.freeplay_state(tt, s, yy, vv, d, e)
            x, vn, acc = taylor_step(1.0, 0.0, tt, s, ys - lvl, vs_)
            new = s + x
            inb = np.isfinite(new) & (new >= lo) & (new <= hi)
            fin = acc & inb & ~ok
            vs = np.where(fin, vn, vs)
            s = np.where(ok, s, np.where(inb, new, (lo + hi) / 2))
            ok |= fin
            if ok.all():
                break
        return s, vs, ok

    rounds = 0
    while True:
        live = ~done & ~fallback
        nlive = int(live.sum())
        if nlive == 0:
            break
        if nlive * 200 < N and rounds > 8:
            # Long tail of event-rich trajectories: numpy overhead per round would
            # dominate; the scalar engine (same certificates) finishes them.
            fallback |= live
            break
        rounds += 1
        if rounds > max_rounds:
            fallback |= live
            break
        # ---------------- freeplay legs
        fi = np.nonzero(live & (regime == 0))[0]
        if fi.size:
            tt, yy, vv = t[fi], y[fi], v[fi]
            W = t_end - tt
            vmax = np.abs(vv) + F0 * W
            amax = F0 + d * vmax
            amin = Fmin - d * vmax
            convex = amin > 0
            with np.errstate(divide="ignore", invalid="ignore"):
                vmin_ = np.minimum(vv, 0.0)
                ymin_lo = yy - vmin_ ** 2 / (2 * amin)
                ymin_hi = yy - vmin_ ** 2 / (2 * amax)
            up = convex & ((vv >= 0) | (ymin_lo > -b))
            dn = convex & ~up & (ymin_hi < -b)
            amb = ~(up | dn)
            # Convex but ambiguous about −β: locate the turning point y' = 0 (y' is
            # monotone there) and restart the leg from it; non-convex: scalar engine.
            tp_ = amb & convex & (vv < 0)
            hi_cap = np.full(fi.size, np.inf)
            fallback[fi[amb & ~tp_]] = True
            if tp_.any():
                kk = fi[tp_]
                lo_m = -vv[tp_] / amax[tp_]
                hi_m = -vv[tp_] / amin[tp_]
                sm = -vv[tp_] / (fourpid - d * vv[tp_])
                okm = np.zeros(kk.size, dtype=bool)
                for _ in range(30):
                    ym_, vm_ = m.freeplay_state(t[kk], sm, y[kk], v[kk], d, e)
                    am_ = fourpid + e * np.cos(twopi * (t[kk] + sm)) - d * vm_
                    stp = -vm_ / am_
                    nw = np.clip(sm + stp, lo_m, hi_m)
                    okm |= np.abs(stp) <= 1e-13
                    sm = np.where(okm, sm, nw)
                    if okm.all():
                        break
                ym_, vm_ = m.freeplay_state(t[kk], sm, y[kk], v[kk], d, e)
                below = ym_ <= -b
                fallback[kk[~okm]] = True
                # Turning point inside freeplay: continue the leg from there next round.
                mv = okm & ~below & (sm < W[tp_])
                jm = kk[mv]
                t[jm] += sm[mv]
                y[jm], v[jm] = ym_[mv], vm_[mv]
                # Dips below −β before turning: the crossing is on the decreasing branch.
                dn_idx = np.nonzero(tp_)[0][okm & below]
                dn[dn_idx] = True
                amb[dn_idx] = False
                hi_cap[dn_idx] = sm[okm & below]
                # Turning point after the end: y decreases on the whole window.
                tl = okm & ~below & (sm >= W[tp_])
                tail_ = np.nonzero(tp_)[0][tl]
                if tail_.size:
                    yw, vw = m.freeplay_state(t[fi[tail_]], W[tail_], y[fi[tail_]], v[fi[tail_]], d, e)
                    cross = yw <= -b
                    dn[tail_[cross]] = True
                    amb[tail_[cross]] = False
                    hi_cap[tail_[cross]] = W[tail_[cross]]
                    q = fi[tail_[~cross]]
                    y[q], v[q], t[q] = yw[~cross], vw[~cross], t_end
                    done[q] = True
            lvl = np.where(up, b, -b)
            lo = np.where(up, _np_first_pos_root(yy - b, vv, amax / 2),
                          _np_first_pos_root(yy + b, vv, amin / 2))
            hi = np.where(up, _np_first_pos_root(yy - b, vv, amin / 2),
                          _np_first_pos_root(yy + b, vv, amax / 2))
            hi = np.minimum(hi, hi_cap)
            sel = ~amb & ~done[fi]
            # Undamped surrogate guess (as in the scalar engine).
            ck, sn = np.cos(twopi * tt), np.sin(twopi * tt)
            a0 = fourpid - d * vv
            c4 = e / (twopi * twopi)
            sig = np.where(np.isfinite(hi), (lo + hi) / 2, lo)
            for _ in range(4):
                ph = twopi * (tt + sig)
                f = yy - lvl + vv * sig + a0 * sig * sig / 2 + c4 * (ck - np.cos(ph) - twopi * sig * sn)
                fpr = vv + a0 * sig + e * (np.sin(ph) - sn) / twopi
                with np.errstate(divide="ignore", invalid="ignore"):
                    new = sig - f / fpr
                sig = np.where(np.isfinite(new) & (new >= lo) & (new <= hi), new, sig)
            beyond = sel & (lo > W)
            ii = np.nonzero(sel & ~beyond)[0]
            if ii.size:
                s, vs, ok = halley_fp(fi[ii], lvl[ii], lo[ii], hi[ii], sig[ii])
                fallback[fi[ii[~ok]]] = True
                okk = ok & (s <= W[ii])
                late = ok & (s > W[ii])
                beyond[ii[late]] = True
                jj = fi[ii[okk]]
                side = np.where(lvl[ii[okk]] > 0, 1, -1)
                t[jj] = t[jj] + s[okk]
                y[jj] = side * b
                n_ev[jj] += 1
                n_plus[jj] += side > 0
                n_minus[jj] += side < 0
                if kappa is None:
                    v[jj] = -r * vs[okk]
                    # Chattering into sticking: hand to the scalar engine.
                    stick = v[jj] ** 2 <= 2 * F0 * 64 * 2.0**-52 * b
                    fallback[jj[stick]] = True
                else:
                    v[jj] = vs[okk]
                    regime[jj] = side
            bi = fi[beyond]
            if bi.size:
                y[bi], v[bi] = m.freeplay_state(t[bi], t_end - t[bi], y[bi], v[bi], d, e)
                t[bi] = t_end
                done[bi] = True
        # ---------------- contact legs
        if kappa is not None:
            ci = np.nonzero(live & (regime != 0) & ~fallback)[0]
            if ci.size:
                tt, yy, vv = t[ci], y[ci], v[ci]
                sg = regime[ci].astype(float)
                W = t_end - tt
                s = np.full(ci.size, half)
                ok = np.zeros(ci.size, dtype=bool)
                vs = np.zeros(ci.size)
                plus = sg > 0
                for _ in range(8):
                    ys_ = np.empty(ci.size)
                    vs_ = np.empty(ci.size)
                    if plus.any():
                        ys_[plus], vs_[plus] = m.contact_plus_state(tt[plus], s[plus], yy[plus], vv[plus], d, e, b, kappa)
                    if (~plus).any():
                        ys_[~plus], vs_[~plus] = m.contact_minus_state(tt[~plus], s[~plus], yy[~plus], vv[~plus], d, e, b, kappa)
                    g = sg * (ys_ - sg * b)
                    gp = sg * vs_
                    x, gpn, acc = taylor_step(sg, k2, tt, s, g, gp)
                    new = s + x
                    inb = np.isfinite(new) & (new > 0)
                    fin = acc & inb & ~ok
                    vs = np.where(fin, sg * gpn, vs)
                    s = np.where(ok | ~inb, s, new)
                    ok |= fin
                    if ok.all():
                        break
                # Two-zero Hermite certificate (see module docstring).
                gp0 = sg * vv
                gpe = -sg * vs
                sE = np.abs(gp0) + F0 * s
                G0 = sE / math.sqrt(k2)
                G1 = sE
                G2 = F0 + d * G1 + k2 * G0
                G3 = 2 * pi * e + d * G2 + k2 * G1
                G4 = 4 * pi * pi * e + d * G3 + k2 * G2
                cert = ok & (s > 0) & (np.minimum(gp0, gpe) > G4 * s**3 / 96 * (1 + 1e-9))
                fallback[ci[~cert]] = True
                fin_in = cert & (s <= W)
                jj = ci[fin_in]
                t[jj] = t[jj] + s[fin_in]
                y[jj] = sg[fin_in] * b
                v[jj] = vs[fin_in]
                regime[jj] = 0
                n_ev[jj] += 1
                past = ci[cert & (s > W)]
                if past.size:
                    sgp = regime[past]
                    yp, vp = m.contact_plus_state(t[past], t_end - t[past], y[past], v[past], d, e, b, kappa)
                    ym, vm = m.contact_minus_state(t[past], t_end - t[past], y[past], v[past], d, e, b, kappa)
                    y[past] = np.where(sgp > 0, yp, ym)
                    v[past] = np.where(sgp > 0, vp, vm)
                    t[past] = t_end
                    done[past] = True
    # Scalar engine for the rest: it continues from the batch state at its time.
    for i in np.nonzero(fallback & ~done)[0]:
        rem = t_end - t[i]
        if rem <= 0:
            continue
        eng = _Engine(_FLOAT, d, e, b, kappa, r, 10_000_000)
        eng_entry = kappa is not None and regime[i] != 0 and abs(y[i]) == b
        (tf, yf, vf), evs, _, _ = _run_from(eng, t[i], y[i], v[i], t_end, int(regime[i]), eng_entry)
        t[i], y[i], v[i] = tf, yf, vf
        for (_, kd, sd, _) in evs:
            if kd in ("impact", "contact_entry"):
                n_plus[i] += sd > 0
                n_minus[i] += sd < 0
            if kd in ("impact", "contact_entry", "contact_exit"):
                n_ev[i] += 1
    return BatchResult(t=t, y=y, v=v, n_plus=n_plus, n_minus=n_minus, n_events=n_ev,
                       fallback=fallback)


def _run_from(eng, t, y, v, t_end, regime, entry):
    """Scalar continuation of a batch trajectory; the driver re-derives the regime from
    (y, y') on the closed boundary exactly as for a fresh start."""
    return eng.run(t, y, v, t_end, record_legs=False)
