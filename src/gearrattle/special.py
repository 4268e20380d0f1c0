"""φ₃(a) = (eᵃ − 1 − a − a²/2)/a³, the one special function the generated code calls.

derive/stable.py rewrites every small-argument exponential through φ₃ so that the
O(1) cancellations of the gluing equations happen symbolically; what is left for
run time is φ₃ itself, which must not cancel either. Near zero it is summed as its
Taylor series Σ aᵏ/(k+3)!; elsewhere the closed form is exact enough.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np

# |a| < 0.5: 16 terms leave a remainder below 0.5¹⁶/19! ≈ 1e-22, far under float64 ulp.
_TAYLOR = np.array([1.0 / math.factorial(k + 3) for k in range(16)])
_CUT = 0.5


def phi3(a):
    """φ₃ for numpy scalars or arrays (float or complex)."""
    a = np.asarray(a)
    small = np.abs(a) < _CUT
    # Horner on the small part; closed form (with the small part masked out) elsewhere.
    acc = np.zeros_like(a, dtype=np.result_type(a, 1.0))
    for c in _TAYLOR[::-1]:
        acc = acc * a + c
    safe = np.where(small, 1.0, a)
    direct = (np.expm1(safe) - safe - safe * safe / 2) / (safe * safe * safe)
    out = np.where(small, acc, direct)
    return out[()] if out.ndim == 0 else out


def mp_phi3(a):
    """φ₃ at the current mpmath precision, by series near zero (no cancellation)."""
    a = mpmath.mpmathify(a)
    if abs(a) < 1:
        tol = mpmath.mpf(2) ** (-mpmath.mp.prec - 10)
        term = mpmath.mpf(1) / 6
        acc, k = term, 0
        while abs(term) > tol:
            k += 1
            term = term * a / (k + 3)
            acc += term
        return acc
    return (mpmath.exp(a) - 1 - a - a * a / 2) / a**3


_TAYLOR_F = [float(c) for c in _TAYLOR[::-1]]


def phi3_float(a: float) -> float:
    """φ₃ for a Python float, without numpy's per-call overhead (simulator inner loop)."""
    if abs(a) < _CUT:
        acc = 0.0
        for c in _TAYLOR_F:
            acc = acc * a + c
        return acc
    return (math.expm1(a) - a - a * a / 2) / (a * a * a)


def arb_phi3(a):
    """φ₃ enclosed in a python-flint ``arb`` ball (generated arb flavour, gearrattle.certify).

    For |a| ≤ 2 (every point of the ball): the Taylor sum Σ_{k<K} aᵏ/(k+3)! plus the tail
    as a radius, |Σ_{k≥K} aᵏ/(k+3)!| ≤ |a|ᴷ/(K+3)! · 1/(1 − |a|/(K+4)) ≤ 2|a|ᴷ/(K+3)!, with K
    taken so that the tail is below 2^−prec relative to φ₃ ≥ 1/24 there; elsewhere the closed
    form, which does not cancel for |a| > 2 (the ball then excludes 0)."""
    from flint import arb, ctx

    a = arb(a)
    m = a.abs_upper()
    if m <= 2:
        prec = ctx.prec
        acc, term, k = arb(0), arb(1) / 6, 0
        bound = arb(1) / 6  # |a|^k/(k+3)! at |a| = m
        while True:
            acc += term
            k += 1
            term = term * a / (k + 3)
            bound = bound * m / (k + 3)
            if bound.upper() * 2 < arb(2) ** (-prec - 8):
                break
        tail = (2 * bound).upper()
        return acc + arb(0, tail)
    return (a.exp() - 1 - a - a * a / 2) / a**3
