"""The paper's printed formulas, transcribed once, exactly as printed — test oracles only.

Nothing here feeds generated code. derive/ checks each against its own derivation and
an mpmath evaluation, and the disagreements become generated/ERRATA.md. Where the
print is ambiguous the transcription says how it was read.
"""

from __future__ import annotations

import re

import sympy as sp

from .model import beta, delta, eps, kappa, m, pi, t

phi, v = sp.symbols("phi v", real=True)
cos, sin, sqrt, exp, atan, asin = sp.cos, sp.sin, sp.sqrt, sp.exp, sp.atan, sp.asin

#: (11) as printed: the eccentricity forcing of (10), ë ≈ Ω²ε cos(2πΩτ), for the
#: eccentricity e(τ) = ε cos(2πΩτ) of (2) and (6); Ω, τ as in section 2.
Omega, tau = sp.symbols("Omega tau", positive=True)
eq11_forcing = Omega**2 * eps * cos(2 * pi * Omega * tau)

#: (17) as printed: y'' + δy' − 2κ(y + β) = 4πδ + ε cos 2πt  (restoring term, y < −β).
eq17_restoring = lambda y: -2 * kappa * (y + beta)

#: (22) and (23).
eq22 = 2 * pi * delta / kappa * sqrt((2 * kappa - 4 * pi**2) ** 2 + 4 * pi**2 * delta**2)
eq23 = 4 * pi * delta

#: (30), the particular solution in y > β minus β.
eq30 = 2 * pi * delta / kappa + eps / (2 * (kappa - 2 * pi**2) ** 2 + 2 * pi**2 * delta**2) * (
    (kappa - 2 * pi**2) * cos(2 * pi * t) + pi * delta * sin(2 * pi * t))

#: (34) contact time, (35) restitution 1 + O(δ²).
eq34 = pi / sqrt(2 * kappa)

#: (45) Φ₁.
s_ = sp.Symbol("s", real=True)
eq45 = sp.Matrix([[1, (1 - exp(-delta * s_)) / delta], [0, exp(-delta * s_)]])

#: (52) impact saltation at y = +β, incoming velocity v_in.
t_in, v_in = sp.symbols("t_in v_in", real=True)
eq52 = sp.Matrix([[-1, 0], [8 * pi * delta / v_in + 2 * eps / v_in * cos(2 * pi * t_in), -1]])

# -- section 6.1, impacting P(m,1,0) ----------------------------------------------------

eq63 = 2 * pi * delta * m
#: (65): the arcsin argument, and φ for the root printed (the in-phase one).
eq65_arg = sqrt(delta**2 + 4 * pi**2) / eps * (
    4 * pi * m * delta * exp(-delta * m) / (1 - exp(-delta * m)) + 2 * pi * delta * m - 4 * pi)
eq65 = (asin(eq65_arg) - atan(delta / (2 * pi))) / (2 * pi)
#: (66), both branches, to the printed order.
eq66_in = m**2 * pi * delta**2 / (3 * eps) - delta / (4 * pi**2)
eq66_out = sp.Rational(1, 2) - m**2 * pi * delta**2 / (3 * eps) - delta / (4 * pi**2)
#: (67): leading term of the arcsin argument.
eq67 = 2 * m**2 * pi**2 * delta**2 / (3 * eps)
#: (68) fold: ε > 2π²m²δ²/3; (79) the same line; prose of 6.1.3 restates it as 2π³m²δ²/3.
eq68 = 2 * pi**2 * m**2 * delta**2 / 3
eq79 = eq68
prose_fold = 2 * pi**3 * m**2 * delta**2 / 3
#: (70) in-phase and (71) out-of-phase grazing bounds β > ..., m odd / even.
eq70_odd = m**2 * pi * delta / 4 + eps / (4 * pi**2)
eq70_even = m**2 * pi * delta / 4
eq71_odd = m**2 * pi * delta / 4 + eps / (4 * pi**2)
eq71_even = m**2 * pi * delta / 4
#: prose of 6.1.3: m odd, stable (out-of-phase) grazes at ε = 4π²β − π³m²δ,
#: unstable (in-phase) at ε = π³m²δ − 4π²β; m even both at δ = 4β/(m²π²).
prose_graze_out_odd_eps = 4 * pi**2 * beta - pi**3 * m**2 * delta
prose_graze_in_odd_eps = pi**3 * m**2 * delta - 4 * pi**2 * beta
prose_graze_even_delta = 4 * beta / (m**2 * pi**2)
#: (72) A₁ (labelled Φ₁(m) D(φ + m, 2πmδ)).
_d72 = 4 / m + eps / (pi * m * delta) * cos(2 * pi * phi)
eq72 = sp.Matrix([[-1, (exp(-delta * m) - 1) / delta],
                  [_d72, -(exp(-delta * m) - 1) / delta * _d72 - exp(-delta * m)]])
#: (73) in-phase multipliers, (74)-(75) out-of-phase.
eq73 = [1 + eps / (2 * pi * delta) + sgn / (2 * pi * delta) * sqrt(eps * (eps + 4 * pi * delta)) for sgn in (1, -1)]
eq75 = [(1 - m * delta / 2) * (1 - eps / (2 * pi * delta) + sgn * sp.I / (2 * pi * delta)
                               * sqrt(eps * (4 * pi * delta - eps))) for sgn in (1, -1)]
#: (77) multiplier −1: cos 2πφ = −4πδ/ε; (78) multiplier +1.
eq77 = -4 * pi * delta / eps
eq78 = -2 * pi * delta * (delta * m - 2 + exp(-delta * m) * (delta * m + 2)) / (eps * (exp(-delta * m) - 1))

# == section 6.2, PWL contact P(m,1,0): eqs. (47)-(48), (85)-(110), as printed ==========
# Only oracles for derive/p10_pwl.py. ε, κ, β, δ are the physical parameters; the
# expansion coefficients of (94)-(95) are named like the ansatz coefficients there
# (va_0, vb_1, phi_0, ...) so the printed vectors can be evaluated on the same points.

sigma, va, vb = sp.symbols("sigma va vb", real=True)

#: (48) and (47): Φ₂(s) = V diag(e^{λ₁s}, e^{λ₂s}) V⁻¹, V = [[λ₂/2κ, λ₁/2κ], [1, 1]].
eq48 = (-delta / 2 + sqrt(delta**2 / 4 - 2 * kappa), -delta / 2 - sqrt(delta**2 / 4 - 2 * kappa))
_V47 = sp.Matrix([[eq48[1] / (2 * kappa), eq48[0] / (2 * kappa)], [1, 1]])
eq47 = _V47 * sp.diag(exp(eq48[0] * s_), exp(eq48[1] * s_)) * _V47.inv()
#: 6.2.2: A₂ = Φ₁(m − σ) Φ₂(σ), with Φ₁ of (45) and Φ₂ of (47).
eq_A2 = eq45.subs(s_, m - sigma) * eq47.subs(s_, sigma)
#: 6.2.3 (1): det A₂ = e^{−δm}.
eq_detA2 = exp(-delta * m)

#: (87).
eq87 = ((-delta + sp.I * sqrt(8 * kappa - delta**2)) / 2, (-delta - sp.I * sqrt(8 * kappa - delta**2)) / 2)


def eq90(sign=1):
    """(90) as printed for sign=+1: a₃ = ε(2π² + κ) / (2(4π⁴ + 4π²κ + π²δ² + κ²)).

    ``sign`` multiplies both 2π² terms (numerator 2π², denominator 4π²κ); sign=−1 is
    the reading tested against the derivation, not part of the print.
    """
    return eps * (sign * 2 * pi**2 + kappa) / (2 * (4 * pi**4 + sign * 4 * pi**2 * kappa + pi**2 * delta**2 + kappa**2))


def eq91(sign=1):
    """(91) as printed for sign=+1: a₄ = πεδ / (2(4π⁴ + 4π²κ + π²δ² + κ²))."""
    return pi * eps * delta / (2 * (4 * pi**4 + sign * 4 * pi**2 * kappa + pi**2 * delta**2 + kappa**2))


def eq88(a3, a4, lam=eq87, exp_sign=1, const=None):
    """(88) as printed for exp_sign=+1, const=None: a₁ = e^{λ₁φ}/(λ₁−λ₂)((λ₂a₃ − 2πa₄)cos 2πφ
    + (2πa₃ + λ₂a₄) sin 2πφ − βλ₂ − v_b). ``exp_sign``/``const`` only for tested readings."""
    l1, l2 = lam
    const = -beta * l2 - vb if const is None else const
    return exp(exp_sign * l1 * phi) / (l1 - l2) * (
        (l2 * a3 - 2 * pi * a4) * cos(2 * pi * phi) + (2 * pi * a3 + l2 * a4) * sin(2 * pi * phi) + const)


def eq89(a3, a4, lam=eq87, exp_sign=1, const=None):
    """(89) as printed: a₂ = e^{λ₂φ}/(λ₁−λ₂)((−λ₁a₃ + 2πa₄)cos 2πφ − (2πa₃ + λ₁a₄) sin 2πφ + βλ₁ + v_b)."""
    l1, l2 = lam
    const = beta * l1 + vb if const is None else const
    return exp(exp_sign * l2 * phi) / (l1 - l2) * (
        (-l1 * a3 + 2 * pi * a4) * cos(2 * pi * phi) - (2 * pi * a3 + l1 * a4) * sin(2 * pi * phi) + const)


def eq85_86(a1, a2, a3, a4, lam=eq87):
    """(85) and (86): the left-hand sides at t = φ + σ (each printed "= 0")."""
    l1, l2 = lam
    T = phi + sigma
    r85 = a1 * exp(l1 * T) + a2 * exp(l2 * T) + a3 * cos(2 * pi * T) + a4 * sin(2 * pi * T) + 4 * pi * delta / (2 * kappa)
    r86 = (l1 * a1 * exp(l1 * T) + l2 * a2 * exp(l2 * T) - 2 * pi * a3 * sin(2 * pi * T)
           + 2 * pi * a4 * cos(2 * pi * T) + vb)
    return r85, r86


#: (94) and (95): the δ⁰ and δ¹ coefficients of f(x, p), rows (83), (84), (92), (93).
va0, vb0, va1, vb1, phi0 = sp.symbols("va_0 vb_0 va_1 vb_1 phi_0")
eps1_ = sp.Symbol("epsilon1", positive=True)
eq94 = sp.Matrix([0, vb0 - va0, -m * vb0, -vb0 - va0])


def eq95(sign=1):
    """(95) as printed for sign=+1; ``sign`` multiplies the ε₁ sin 2πφ₀ term (a tested reading)."""
    return sp.Matrix([0, vb1 - va1, m / (2 * pi) * (4 * m * pi**2 - 2 * pi * vb1 + sign * eps1_ * sin(2 * pi * phi0)),
                      4 * m * pi - va1 - vb1])

#: (96)-(103), each as its list of printed terms (summed: the printed formula), in
#: the physical parameters. Brackets of (98)/(102) are kept as printed, term by term.
_r2k = sqrt(2 * kappa)
eq96_terms = [2 * pi * m * delta, -pi * (4 * pi * delta + eps) / (2 * _r2k)]
eq97_terms = list(eq96_terms)
eq98_terms = [-pi / (2 * _r2k), pi * m**2 * delta**2 / (3 * eps), -delta / (4 * pi**2),
              -pi**2 * m * delta**2 / (2 * eps * _r2k), -1 / (m * kappa), -eps / (4 * pi * m * kappa * delta)]
eq99_terms = [pi / _r2k, (4 * pi * delta + eps) / (2 * pi * m * kappa * delta)]
eq100_terms = [2 * pi * m * delta, -pi * (4 * pi * delta - eps) / (2 * _r2k)]
eq101_terms = list(eq100_terms)
eq102_terms = [sp.Rational(1, 2), -pi / (2 * _r2k), -pi * m**2 * delta**2 / (3 * eps), -delta / (4 * pi**2),
               pi**2 * m * delta**2 / (2 * eps * _r2k), -1 / (m * kappa), eps / (4 * pi * m * kappa * delta)]
eq103_terms = [pi / _r2k, (4 * pi * delta - eps) / (2 * pi * m * kappa * delta)]
eq96, eq97, eq98, eq99, eq100, eq101, eq102, eq103 = (
    sp.Add(*t) for t in (eq96_terms, eq97_terms, eq98_terms, eq99_terms,
                         eq100_terms, eq101_terms, eq102_terms, eq103_terms))
#: (104) v_a − v_b = O(δ³); (105) v_a, v_b → 2πδm; (108) σ → 0 (statements, no formula).
#: (106): φ + σ/2, both phases, to the printed order.
eq106_in_terms = [pi * m**2 * delta**2 / (3 * eps), -delta / (4 * pi**2), pi**2 * m * delta**2 / (2 * eps * _r2k)]
eq106_out_terms = [sp.Rational(1, 2), -pi * m**2 * delta**2 / (3 * eps), delta / (4 * pi**2),
                   -pi**2 * m * delta**2 / (2 * eps * _r2k)]
eq106_in, eq106_out = sp.Add(*eq106_in_terms), sp.Add(*eq106_out_terms)
#: (109) the ε ~ δ² orbit's phase and (110) its existence bound (= the fold).
eq109 = asin(2 * m**2 * pi**2 * delta**2 / (3 * eps)) / (2 * pi)
eq110 = 2 * m**2 * pi**2 * delta**2 / 3

# -- section 7.1, impacting P(m,1,1) ----------------------------------------------------
# Transcribed by the p11_impact helper. Keys are (phase, parity); m is the symbol of
# derive/model.py, to be given a value of the stated parity.

psi = sp.Symbol("psi", real=True)
v1, v2 = sp.symbols("v1 v2", real=True)
_D7o = lambda s: (m**2 * pi**2 - 4) * eps + s * 16 * pi**2 * beta  # denominators of (119)-(128)
#: (117)-(132): v₁, v₂, φ, ψ for the four cases.
eq117_132 = {
    ("in", "odd"): {  # (117)-(120)
        "v1": m * pi * delta + 4 * beta / m + eps / (m * pi**2),
        "v2": -m * pi * delta + 4 * beta / m + eps / (m * pi**2),
        "phi": beta * delta / eps - m**4 * pi**3 * delta**2 * (4 * pi * delta - eps) / (12 * eps * _D7o(-1)),
        "psi": m / 2 + beta * delta / eps - m**4 * pi**3 * delta**2 * (4 * pi * delta + eps) / (12 * eps * _D7o(-1)),
    },
    ("in", "even"): {  # (121)-(124)
        "v1": m * pi * delta + 4 * beta / m,
        "v2": -m * pi * delta + 4 * beta / m,
        "phi": -delta / (4 * pi**2) + m**2 * pi * delta**2 / (12 * eps) + beta * delta / (4 * pi * delta + eps)
               + 16 * beta**2 * delta / (m**2 * eps * (4 * pi * delta + eps)),
        "psi": m / 2 - delta / (4 * pi**2) + m**2 * pi * delta**2 / (12 * eps) - beta * delta / (4 * pi * delta + eps)
               + 16 * beta**2 * delta / (m**2 * eps * (4 * pi * delta + eps)),
    },
    ("out", "odd"): {  # (125)-(128)
        "v1": m * pi * delta + 4 * beta / m - eps / (m * pi**2),
        "v2": -m * pi * delta + 4 * beta / m - eps / (m * pi**2),
        "phi": sp.Rational(1, 2) - beta * delta / eps
               - m**4 * pi**3 * delta**2 * (4 * pi * delta + eps) / (12 * eps * _D7o(1)),
        "psi": sp.Rational(1, 2) + m / 2 - beta * delta / eps
               - m**4 * pi**3 * delta**2 * (4 * pi * delta - eps) / (12 * eps * _D7o(1)),
    },
    ("out", "even"): {  # (129)-(132)
        "v1": m * pi * delta + 4 * beta / m,
        "v2": -m * pi * delta + 4 * beta / m,
        "phi": sp.Rational(1, 2) - delta / (4 * pi**2) - m**2 * pi * delta**2 / (12 * eps)
               + beta * delta / (4 * pi * delta - eps) - 16 * beta**2 * delta / (m**2 * eps * (4 * pi * delta - eps)),
        "psi": sp.Rational(1, 2) + m / 2 - delta / (4 * pi**2) - m**2 * pi * delta**2 / (12 * eps)
               - beta * delta / (4 * pi * delta - eps) - 16 * beta**2 * delta / (m**2 * eps * (4 * pi * delta - eps)),
    },
}
#: (133)-(136): itinerary (v₂ > 0) conditions, as the β bound printed.
eq133_136 = {("in", "odd"): m**2 * pi * delta / 4 - eps / (4 * pi**2),
             ("in", "even"): m**2 * pi * delta / 4,
             ("out", "odd"): m**2 * pi * delta / 4 + eps / (4 * pi**2),
             ("out", "even"): m**2 * pi * delta / 4}
#: (138): sin 2πφ₀ with ε = ε₂δ², β = β₁δ; (139) m odd and (140) m even: ε > ….
_eps2, _beta1 = sp.symbols("epsilon2 beta1", positive=True)
eq138 = -pi * (pi**2 * m**4 + 48 * _beta1**2) / (
    3 * _eps2 * (4 * _beta1 * ((-1) ** m - 1) + pi * m**2 * ((-1) ** (m + 1) - 1)))
eq139 = 2 * pi * beta * delta + m**4 * pi**3 * delta**3 / (24 * beta)
eq140 = m**2 * pi**2 * delta**2 / 6 + 8 * beta**2 / m**2


def eq141(phi_, psi_, v1_, v2_):
    """(141) as printed, A₃ = D(φ+m, v₁) Φ₁(φ−ψ+m) D(ψ, −v₂) Φ(ψ−φ), with D from (52)
    (y'_in = the second argument) and Φ read as Φ₁ of (45)."""
    D = lambda tt, vv: eq52.subs({t_in: tt, v_in: vv}, simultaneous=True)
    F = lambda ss: eq45.subs(s_, ss)
    return D(phi_ + m, v1_) * F(phi_ - psi_ + m) * D(psi_, -v2_) * F(psi_ - phi_)


#: (142)-(145) multiplier −1: ε = … (both signs of ±); (146)-(149) multiplier +1.
eq142_145 = {("in", "odd"): [2 * pi**2 * (4 * beta + sg * m**2 * pi * delta) / (m**2 * pi**2 - 2) for sg in (1, -1)],
             ("in", "even"): [-2 * pi * delta + sg * 8 * beta / m**2 for sg in (1, -1)],
             ("out", "odd"): [2 * pi**2 * (-4 * beta + sg * m**2 * pi * delta) / (m**2 * pi**2 - 2) for sg in (1, -1)],
             ("out", "even"): [2 * pi * delta + sg * 8 * beta / m**2 for sg in (1, -1)]}
eq146_149 = {("in", "odd"): [16 * beta * pi**2 / (m**2 * pi**2 - 4)],
             ("in", "even"): [sp.Integer(0), -4 * pi * delta],
             ("out", "odd"): [sp.Integer(0), -16 * pi**2 * beta / (m**2 * pi**2 - 4)],
             ("out", "even"): [sp.Integer(0), 4 * pi * delta]}

# -- section 7.2, PWL P(m,1,1) (p11_pwl helper) ------------------------------------------


def eq152(Phi1, Phi2, phi_, psi_, sigma1_, sigma2_):
    """(152) as printed: Φ₁(φ+m−ψ)Φ₂(σ₂)Φ₁(ψ−φ)Φ₂(σ₁), with Φ₁(s), Φ₂(s) given in s."""
    s = sp.Symbol("s", real=True)
    return Phi1.subs(s, phi_ + m - psi_) * Phi2.subs(s, sigma2_) * Phi1.subs(s, psi_ - phi_) * Phi2.subs(s, sigma1_)

# == sections 2-5 and the remaining numbered equations (the audit of every equation) =====
# Physical symbols of section 2: inertia I, damping c, pitch radius r, stiffness k, drive
# torque T̄, shaft angles' derivatives as plain symbols (θ̇ → thX1, θ̈ → thX2, …).
I_, c_, r_, k_, Tbar = sp.symbols("I c r k Tbar", positive=True)
thX1, thX2, thY1, thY2, b_ = sp.symbols("thX1 thX2 thY1 thY2 b", real=True)
Y0, Y1, Y2, E1, E2, Bv = sp.symbols("Y0 Y1 Y2 E1 E2 B", real=True)  # y, y', y'', e', e'', B(y)


def eq1(Theta, k=k_):
    """(1) B(Θ, β, k) on its three pieces: Θ > β, |Θ| < β, Θ < −β."""
    return (k * (Theta - beta), sp.Integer(0), k * (Theta + beta))


epsX, epsY, zeta = sp.symbols("epsilon_X epsilon_Y zeta", positive=True)
#: (3) the effective eccentricity.
eq3 = sqrt(epsX**2 + epsY**2 - 2 * epsX * epsY * cos(zeta))
#: (4), (5) left minus right side (θ̈, θ̇ as symbols); (7), (8) with θ̄ the mean speeds.
eq4 = I_ * thX2 + c_ * thX1 + r_ * b_ - Tbar
eq5 = I_ * thY2 + c_ * thY1 - r_ * b_
thXbar, thYbar, bbar = sp.symbols("thXbar thYbar bbar", real=True)
eq7 = c_ / I_ * thXbar + r_ / I_ * bbar - Tbar / I_
eq8 = c_ / I_ * thYbar - r_ / I_ * bbar
eq9 = 4 * pi * c_ * Omega
#: (10): ÿ + (c/I)ẏ + (2r/I)B − (4πcΩ/I + (c/I)ė + ë).
eq10 = Y2 + c_ / I_ * Y1 + 2 * r_ / I_ * Bv - (4 * pi * c_ * Omega / I_ + c_ / I_ * E1 + E2)
#: (12) in t = Ωτ, with Y1, Y2 now y', y'' (apostrophes).
eq12 = Y2 + c_ / (I_ * Omega) * Y1 + 2 * r_ / (I_ * Omega**2) * Bv - (4 * pi * c_ / (I_ * Omega) + eps * cos(2 * pi * t))
#: (13).
eq13 = (c_ / (Omega * I_), r_ * k_ / (Omega**2 * I_))
#: (14), (15), (16), (18) with B(y, β, κ) = κ·b₁ (b₁ = B(y, β, 1), on a piece: y ∓ β or 0).
eq14 = lambda b1: Y2 + delta * Y1 + 2 * kappa * b1 - 4 * pi * delta - eps * cos(2 * pi * t)
eq15 = Y2 + delta * Y1 + 2 * kappa * (Y0 - beta) - 4 * pi * delta - eps * cos(2 * pi * t)
eq16 = Y2 + delta * Y1 - 4 * pi * delta - eps * cos(2 * pi * t)
eq18 = eq15
#: (19): ŷ'' + δŷ' + 2κŷ − ε cos 2πt (Y0, Y1, Y2 read as ŷ and its derivatives), ŷ > −2πδ/κ.
eq19 = Y2 + delta * Y1 + 2 * kappa * Y0 - eps * cos(2 * pi * t)
eq19_bound = -2 * pi * delta / kappa
s_lap = sp.Symbol("s_L")
#: (20) G(s); (21) |G(2πi)|.
eq20 = eps / (s_lap**2 + delta * s_lap + 2 * kappa)
eq21 = eps / sqrt((2 * kappa - 4 * pi**2) ** 2 + 4 * pi**2 * delta**2)
#: (29) with P(t) of (30); (31); (32); (33).
C1, C2 = sp.symbols("C1 C2", real=True)
_w29 = sqrt(2 * kappa - delta**2 / 4)
eq29 = exp(-delta * t / 2) * (C1 * cos(t * _w29) + C2 * sin(t * _w29)) + beta + eq30
eq31 = sqrt(2 * kappa)
eq32 = exp(-delta * t / 2) * (C1 * cos(sqrt(2 * kappa) * t) + C2 * sin(sqrt(2 * kappa) * t)) + beta
v0_ = sp.Symbol("v0", real=True)
eq33 = sp.Rational(1, 2) * exp(-delta * t / 2) * v0_ / sqrt(2 * kappa) * sin(sqrt(2 * kappa) * t) + beta
#: (37) y'' at a freeplay turning point; (38) the freeplay field; (41) A; (46) contact A.
eq37 = 4 * pi * delta + eps * cos(2 * pi * t)
eq38 = lambda y1, y2: sp.Matrix([y2, -delta * y2 + 4 * pi * delta + eps * cos(2 * pi * t)])
eq41 = sp.Matrix([[0, 1], [0, -delta]])
eq46 = sp.Matrix([[0, 1], [-2 * kappa, -delta]])
#: (50) g_y; (51) h± = y₁ ± β.
eq50 = sp.Matrix([[1, 0], [0, -1]])
eq51 = lambda y1, sgn: y1 + sgn * beta

# -- section 6.1.1, (53)-(64) and (76) ----------------------------------------------------
c1_, c2_ = sp.symbols("c1 c2", real=True)
_th = atan(delta / (2 * pi))
_rr = sqrt(delta**2 + 4 * pi**2)
#: right sides of (57)-(60) as printed (the trig argument of (59)-(60) is 2πφ, m dropped).
eq57 = 4 * pi * phi - eps / (2 * pi * _rr) * cos(2 * pi * phi + _th) + c1_ + c2_ * exp(-delta * phi)
eq58 = 4 * pi + eps / _rr * sin(2 * pi * phi + _th) - c2_ * delta * exp(-delta * phi)
eq59 = 4 * pi * (phi + m) - eps / (2 * pi * _rr) * cos(2 * pi * phi + _th) + c1_ + c2_ * exp(-delta * (phi + m))
eq60 = 4 * pi + eps / _rr * sin(2 * pi * phi + _th) - c2_ * delta * exp(-delta * (phi + m))
#: (61) and (62) as right minus left side.
eq61 = -4 * pi * m + c2_ * exp(-delta * phi) * (1 - exp(-delta * m))
eq62 = -c2_ * delta * exp(-delta * phi) * (1 - exp(-delta * m)) + 2 * v
eq64 = 4 * pi * m * exp(delta * phi) / (1 - exp(-delta * m))
#: (76): the left side as printed (its right side is −1 − e^{−δm}).
eq76_lhs = -1 - (exp(-delta * m) - 1) / delta * _d72 + exp(-delta * m)
eq76_rhs = -1 - exp(-delta * m)
#: 6.2.1: "σ = π/√(2κ + σ₂δ²)" as printed.
sigma2_ = sp.Symbol("sigma_2")
eq_sigma_ansatz = pi / sqrt(2 * kappa + sigma2_ * delta**2)


# -- the paper's text, verbatim: the "printed" column of generated/ERRATA.md ---------------
#: Every numbered display of the paper, verbatim (the LaTeX of the paper's text,
#: /work/shared/paper/backlash-oscillators.txt, delimiters and number included). A row
#: labelled "(N)…" quotes the displays its label names (see :func:`quote`).
DISPLAYS = {
    1: r"$$B(\Theta, \beta, k) = \begin{cases} k(\Theta - \beta), & \Theta > \beta, & \text{(X drives Y)} \\ 0, & |\Theta| < \beta, & \text{(freeplay)} \\ k(\Theta + \beta), & \Theta < -\beta. & \text{(Y drives X)} \end{cases} \quad (1)$$",
    2: r"$$\Theta_{\text{outer}} = \Theta_{\text{shaft}} + \epsilon \cos(2\pi\Omega\tau), \quad (2)$$",
    3: r"$$\epsilon = \sqrt{\epsilon_X^2 + \epsilon_Y^2 - 2\epsilon_X\epsilon_Y \cos \zeta}, \quad (3)$$",
    4: r"$$I\ddot{\theta}_X + c\dot{\theta}_X + rb(\theta_X, \theta_Y, \tau) = \bar{T}, \quad (4)$$",
    5: r"$$I\ddot{\theta}_Y + c\dot{\theta}_Y - rb(\theta_X, \theta_Y, \tau) = 0, \quad (5)$$",
    6: r"$$b(\theta_X, \theta_Y, \tau) = B(\theta_X - \theta_Y + e(\tau), \beta, k), \quad (6)$$",
    7: r"$$\frac{c}{I}\bar{\theta}_X + \frac{r}{I}\bar{b} = \frac{\bar{T}}{I}, \quad (7)$$",
    8: r"$$\frac{c}{I}\bar{\theta}_Y - \frac{r}{I}\bar{b} = 0. \quad (8)$$",
    9: r"$$\bar{T} = 4\pi c\Omega. \quad (9)$$",
    10: r"$$\ddot{y} + \frac{c}{I}\dot{y} + \frac{2r}{I}B(y, \beta, k) = \frac{4\pi c\Omega}{I} + \frac{c}{I}\dot{e} + \ddot{e}. \quad (10)$$",
    11: r"$$\frac{4\pi c\Omega}{I} + \Omega^2\epsilon \cos(2\pi\Omega\tau). \quad (11)$$",
    12: r"$$y'' + \frac{c}{I\Omega}y' + \frac{2r}{I\Omega^2}B(y, \beta, k) = \frac{4\pi c}{I\Omega} + \epsilon \cos(2\pi t). \quad (12)$$",
    13: r"$$\delta = \frac{c}{\Omega I}, \quad \kappa = \frac{rk}{\Omega^2 I}, \quad (13)$$",
    14: r"$$y'' + \delta y' + 2B(y, \beta, \kappa) = 4\pi\delta + \epsilon \cos(2\pi t), \quad (14)$$",
    15: r"$$y'' + \delta y' + 2\kappa(y - \beta) = 4\pi\delta + \epsilon \cos(2\pi t), \quad (15)$$",
    16: r"$$y'' + \delta y' = 4\pi\delta + \epsilon \cos(2\pi t), \quad (16)$$",
    17: r"$$y'' + \delta y' - 2\kappa(y + \beta) = 4\pi\delta + \epsilon \cos(2\pi t). \quad (17)$$",
    18: r"$$y'' + \delta y' + 2\kappa(y - \beta) = 4\pi\delta + \epsilon \cos(2\pi t), \quad y > \beta. \quad (18)$$",
    19: r"$$\hat{y}'' + \delta\hat{y}' + 2\kappa\hat{y} = \epsilon \cos(2\pi t), \quad \hat{y} > -\frac{2\pi\delta}{\kappa}. \quad (19)$$",
    20: r"$$G(s) = \frac{\mathcal{L}(\hat{y}(t))}{\mathcal{L}(u(t))} = \frac{\epsilon}{s^2 + \delta s + 2\kappa}. \quad (20)$$",
    21: r"$$|G(2\pi i)| = \frac{\epsilon}{\sqrt{(2\kappa - 4\pi^2)^2 + 4\pi^2\delta^2}}. \quad (21)$$",
    22: r"$$\epsilon < \frac{2\pi\delta}{\kappa} \sqrt{(2\kappa - 4\pi^2)^2 + 4\pi^2\delta^2}. \quad (22)$$",
    23: r"$$\epsilon < 4\pi\delta. \quad (23)$$",
    24: r"$$\delta \sim \beta \sim \epsilon. \quad (24)$$",
    25: r"$$\kappa \sim \mathcal{O}(1/\delta^2), \quad (25)$$",
    26: r"$$\beta = \beta_1\delta, \quad (26)$$",
    27: r"$$\epsilon = \epsilon_1\delta, \quad (27)$$",
    28: r"$$\kappa = \frac{\kappa_1}{\delta^2}, \quad (28)$$",
    29: r"$$y(t) = \exp\left(-\frac{\delta t}{2}\right) \left(C_1 \cos\left(t\sqrt{2\kappa - \frac{\delta^2}{4}}\right) + C_2 \sin\left(t\sqrt{2\kappa - \frac{\delta^2}{4}}\right) \right) + \beta + P(t), \quad (29)$$",
    30: r"$$P(t) = \frac{2\pi\delta}{\kappa} + \frac{\epsilon}{2(\kappa - 2\pi^2)^2 + 2\pi^2\delta^2} \left((\kappa - 2\pi^2) \cos(2\pi t) + \pi\delta \sin(2\pi t) \right). \quad (30)$$",
    31: r"$$\sqrt{2\kappa - \frac{\delta^2}{4}} \sim \sqrt{2\kappa}. \quad (31)$$",
    32: r"$$\lim_{\kappa \rightarrow \infty} y(t) = \exp\left(-\frac{\delta t}{2}\right) \left(C_1 \cos(\sqrt{2\kappa}t) + C_2 \sin(\sqrt{2\kappa}t)\right) + \beta, \quad (32)$$",
    33: r"$$\lim_{\kappa \rightarrow \infty} y(t) = \frac{1}{2} \exp\left(-\frac{\delta t}{2}\right) \frac{v_0}{\sqrt{2\kappa}} \sin(\sqrt{2\kappa}t) + \beta. \quad (33)$$",
    34: r"$$t = \frac{\pi}{\sqrt{2\kappa}}, \quad (34)$$",
    35: r"$$v_1 = -v_0 + \mathcal{O}(\delta^2), \quad (35)$$",
    36: r"$$\mathbf{x} = \dots + \mathbf{x}_{-1}\delta^{-1} + \mathbf{x}_0 + \mathbf{x}_1\delta + \dots, \quad (36)$$",
    37: r"$$y'' = 4\pi\delta + \epsilon \cos(2\pi t). \quad (37)$$",
    38: r"$$\frac{d}{dt} \begin{bmatrix} y_1 \\ y_2 \end{bmatrix} = \begin{bmatrix} y_2 \\ -\delta y_2 + 4\pi\delta + \epsilon \cos(2\pi t) \end{bmatrix}. \quad (38)$$",
    39: r"$$\mathbf{y}(t) = \mathbf{Y}_0(t) + \mathbf{z}(t). \quad (39)$$",
    40: r"$$\mathbf{z}'(t) = A\mathbf{z}, \quad (40)$$",
    41: r"$$A = \begin{bmatrix} 0 & 1 \\ 0 & -\delta \end{bmatrix}. \quad (41)$$",
    42: r"$$Z(t) = [z_1 \ z_2], \quad (42)$$",
    43: r"$$Z' = AZ. \quad (43)$$",
    44: r"$$Z(t_1) = \Phi_1(t_1 - t_0)Z(t_0), \quad (44)$$",
    45: r"$$\Phi_1(t_1 - t_0) = \begin{bmatrix} 1 & \frac{1}{\delta}(1 - e^{-\delta(t_1-t_0)}) \\ 0 & e^{-\delta(t_1-t_0)} \end{bmatrix}. \quad (45)$$",
    46: r"$$Z' = \begin{bmatrix} 0 & 1 \\ -2\kappa & -\delta \end{bmatrix} Z, \quad (46)$$",
    47: r"$$\Phi_2(t_1 - t_0) = \begin{bmatrix} \frac{\lambda_2}{2\kappa} & \frac{\lambda_1}{2\kappa} \\ 1 & 1 \end{bmatrix} \begin{bmatrix} e^{\lambda_1(t_1-t_0)} & 0 \\ 0 & e^{\lambda_2(t_1-t_0)} \end{bmatrix} \begin{bmatrix} \frac{\lambda_2}{2\kappa} & \frac{\lambda_1}{2\kappa} \\ 1 & 1 \end{bmatrix}^{-1}, \quad (47)$$",
    48: r"$$\lambda_1 = -\frac{\delta}{2} + \sqrt{\frac{\delta^2}{4} - 2\kappa}, \quad \lambda_2 = -\frac{\delta}{2} - \sqrt{\frac{\delta^2}{4} - 2\kappa}. \quad (48)$$",
    49: r"$$D(t_{\text{in}}, \mathbf{y}_{\text{in}}) = \mathbf{g}_{\mathbf{y}}(\mathbf{y}_{\text{in}}) + \frac{(\mathbf{f}_{\text{out}} - \mathbf{g}_{\mathbf{y}}(\mathbf{y}_{\text{in}})\mathbf{f}_{\text{in}})h_{\mathbf{y}}(\mathbf{y}_{\text{in}})}{h_{\mathbf{y}}(\mathbf{y}_{\text{in}})\mathbf{f}_{\text{in}}}, \quad (49)$$",
    50: r"$$\mathbf{g}(\mathbf{y}) = \begin{bmatrix} 1 & 0 \\ 0 & -1 \end{bmatrix} \mathbf{y}, \quad (50)$$",
    51: r"$$h_{\pm}(\mathbf{y}) = \begin{bmatrix} 1 & 0 \end{bmatrix} \mathbf{y} \pm \beta. \quad (51)$$",
    52: r"$$D(t_{\text{in}}, \mathbf{y}_{\text{in}}) = \begin{bmatrix} -1 & 0 \\ \frac{8\pi\delta}{y'_{\text{in}}} + \frac{2\epsilon}{y'_{\text{in}}} \cos(2\pi t_{\text{in}}) & -1 \end{bmatrix}. \quad (52)$$",
    53: r"$$y(\phi) = \beta, \quad (53)$$",
    54: r"$$y'(\phi) = -v, \quad (54)$$",
    55: r"$$y(m + \phi) = \beta, \quad (55)$$",
    56: r"$$y'(m + \phi) = v. \quad (56)$$",
    57: r"$$\beta = 4\pi\phi - \frac{\epsilon}{2\pi\sqrt{\delta^2 + 4\pi^2}} \cos\left(2\pi\phi + \arctan\left(\frac{\delta}{2\pi}\right)\right) + c_1 + c_2 e^{-\delta\phi}, \quad (57)$$",
    58: r"$$-v = 4\pi + \frac{\epsilon}{\sqrt{\delta^2 + 4\pi^2}} \sin\left(2\pi\phi + \arctan\left(\frac{\delta}{2\pi}\right)\right) - c_2\delta e^{-\delta\phi}, \quad (58)$$",
    59: r"$$\beta = 4\pi(\phi + m) - \frac{\epsilon}{2\pi\sqrt{\delta^2 + 4\pi^2}} \cos\left(2\pi\phi + \arctan\left(\frac{\delta}{2\pi}\right)\right) + c_1 + c_2 e^{-\delta(\phi+m)}, \quad (59)$$",
    60: r"$$v = 4\pi + \frac{\epsilon}{\sqrt{\delta^2 + 4\pi^2}} \sin\left(2\pi\phi + \arctan\left(\frac{\delta}{2\pi}\right)\right) - c_2\delta e^{-\delta(\phi+m)}, \quad (60)$$",
    61: r"$$0 = -4\pi m + c_2 e^{-\delta\phi}(1 - e^{-\delta m}), \quad (61)$$",
    62: r"$$-2v = -c_2\delta e^{-\delta\phi}(1 - e^{-\delta m}). \quad (62)$$",
    63: r"$$v = 2\pi\delta m, \quad (63)$$",
    64: r"$$c_2 = \frac{4\pi m e^{\delta\phi}}{1 - e^{-\delta m}}. \quad (64)$$",
    65: r"$$\phi = \frac{1}{2\pi} \left(\arcsin\left(\frac{\sqrt{\delta^2 + 4\pi^2}}{\epsilon} \left(\frac{4\pi m \delta e^{-\delta m}}{1 - e^{-\delta m}} + 2\pi\delta m - 4\pi\right)\right) - \arctan\left(\frac{\delta}{2\pi}\right) \right). \quad (65)$$",
    66: r"$$\phi = \begin{cases} \frac{m^2\pi\delta^2}{3\epsilon} - \frac{\delta}{4\pi^2} + \mathcal{O}(\delta^3) & : \text{in-phase solution,} \\ \frac{1}{2} - \frac{m^2\pi\delta^2}{3\epsilon} - \frac{\delta}{4\pi^2} + \mathcal{O}(\delta^3) & : \text{out-of-phase solution.} \end{cases} \quad (66)$$",
    67: r"$$\frac{\sqrt{\delta^2 + 4\pi^2}}{\epsilon} \left(\frac{4m\pi\delta e^{-m\delta}}{1 - e^{-m\delta}} + 2m\pi\delta - 4\pi \right) = \frac{2m^2\pi^2\delta^2}{3\epsilon} + \mathcal{O}(\delta^2). \quad (67)$$",
    68: r"$$\epsilon > \frac{2\pi^2 m^2 \delta^2}{3} + \mathcal{O}(\delta^3). \quad (68)$$",
    69: r"$$\hat{t} = \phi + \frac{m}{2} + \hat{t}_0 + \hat{t}_1\delta + \hat{t}_2\delta^2 + \dots, \quad (69)$$",
    70: r"$$\beta > \begin{cases} \frac{m^2\pi\delta}{4} + \frac{\epsilon}{4\pi^2} - \mathcal{O}(\delta^2) & : m \text{ odd,} \\ \frac{m^2\pi\delta}{4} + \mathcal{O}(\delta^2) & : m \text{ even,} \end{cases} \quad (70)$$",
    71: r"$$\beta > \begin{cases} \frac{m^2\pi\delta}{4} + \frac{\epsilon}{4\pi^2} + \mathcal{O}(\delta^2) & : m \text{ odd,} \\ \frac{m^2\pi\delta}{4} + \mathcal{O}(\delta^2) & : m \text{ even.} \end{cases} \quad (71)$$",
    72: r"$$A_1 = \begin{bmatrix} -1 & \frac{1}{\delta}(e^{-\delta m} - 1) \\ \frac{4}{m} + \frac{\epsilon}{\pi m\delta} \cos(2\pi\phi) & -\frac{1}{\delta}(e^{-\delta m} - 1) \left(\frac{4}{m} + \frac{\epsilon}{\pi m\delta} \cos(2\pi\phi) \right) - e^{-\delta m} \end{bmatrix}, \quad (72)$$",
    73: r"$$\lambda_{1,2} = 1 + \frac{\epsilon}{2\pi\delta} \pm \frac{1}{2\pi\delta} \sqrt{\epsilon(\epsilon + 4\pi\delta)} + \mathcal{O}(\delta), \quad (73)$$",
    74: r"$$\lambda_{1,2} = \left(1 - \frac{m\delta}{2} \right) f_{1,2} + \mathcal{O}(\delta^2), \quad (74)$$",
    75: r"$$f_{1,2} = 1 - \frac{\epsilon}{2\pi\delta} \pm \frac{i}{2\pi\delta} \sqrt{\epsilon(4\pi\delta - \epsilon)}. \quad (75)$$",
    76: r"$$-1 - \frac{1}{\delta}(e^{-\delta m} - 1) \left(\frac{4}{m} + \frac{\epsilon}{\pi m \delta} \cos(2\pi\phi) \right) + e^{-\delta m} = -1 - e^{-\delta m}, \quad (76)$$",
    77: r"$$\cos(2\pi\phi) = -\frac{4\pi\delta}{\epsilon}. \quad (77)$$",
    78: r"$$\cos(2\pi\phi) = -\frac{2\pi\delta(\delta m - 2 + e^{-\delta m}(\delta m + 2))}{\epsilon(e^{-\delta m} - 1)}. \quad (78)$$",
    79: r"$$\epsilon = \frac{2\pi^2 m^2 \delta^2}{3} + \mathcal{O}(\delta^4). \quad (79)$$",
    80: r"$$\mathbf{p} = \begin{bmatrix} \delta \\ \epsilon \\ \beta \\ \kappa \end{bmatrix} = \begin{bmatrix} \delta \\ \epsilon_1 \delta \\ \beta_1 \delta \\ \kappa_1 / \delta^2 \end{bmatrix}. \quad (80)$$",
    81: r"$$\mathbf{x} = \begin{bmatrix} v_{a0} \\ v_{b0} \\ \phi_0 \\ \sigma_0 \end{bmatrix} + \begin{bmatrix} v_{a1} \\ v_{b1} \\ \phi_1 \\ \sigma_1 \end{bmatrix} \delta + \begin{bmatrix} v_{a2} \\ v_{b2} \\ \phi_2 \\ \sigma_2 \end{bmatrix} \delta^2 + \dots, \quad (81)$$",
    82: r"$$y'' + \delta y' + 2\kappa(y - \beta) = 4\pi\delta + \epsilon \cos(2\pi t), \quad (82)$$",
    83: r"$$y(\phi + \sigma) = \beta, \quad (83)$$",
    84: r"$$y'(\phi + \sigma) = -v_b. \quad (84)$$",
    85: r"$$a_1 e^{\lambda_1(\phi+\sigma)} + a_2 e^{\lambda_2(\phi+\sigma)} + a_3 \cos(2\pi(\phi+\sigma)) + a_4 \sin(2\pi(\phi+\sigma)) + \frac{4\pi\delta}{2\kappa} = 0, \quad (85)$$",
    86: r"$$\lambda_1 a_1 e^{\lambda_1(\phi+\sigma)} + \lambda_2 a_2 e^{\lambda_2(\phi+\sigma)} - 2\pi a_3 \sin(2\pi(\phi+\sigma)) + 2\pi a_4 \cos(2\pi(\phi+\sigma)) + v_b = 0, \quad (86)$$",
    87: r"$$\lambda_1 = \frac{-\delta + i\sqrt{8\kappa - \delta^2}}{2}, \lambda_2 = \frac{-\delta - i\sqrt{8\kappa - \delta^2}}{2}, \quad (87)$$",
    88: r"$$a_1 = \frac{e^{\lambda_1\phi}}{\lambda_1 - \lambda_2} ((\lambda_2 a_3 - 2\pi a_4) \cos(2\pi\phi) + (2\pi a_3 + \lambda_2 a_4) \sin(2\pi\phi) - \beta\lambda_2 - v_b), \quad (88)$$",
    89: r"$$a_2 = \frac{e^{\lambda_2\phi}}{\lambda_1 - \lambda_2} ((-\lambda_1 a_3 + 2\pi a_4) \cos(2\pi\phi) - (2\pi a_3 + \lambda_1 a_4) \sin(2\pi\phi) + \beta\lambda_1 + v_b), \quad (89)$$",
    90: r"$$a_3 = \frac{\epsilon(2\pi^2 + \kappa)}{2(4\pi^4 + 4\pi^2\kappa + \pi^2\delta^2 + \kappa^2)}, \quad (90)$$",
    91: r"$$a_4 = \frac{\pi\epsilon\delta}{2(4\pi^4 + 4\pi^2\kappa + \pi^2\delta^2 + \kappa^2)}. \quad (91)$$",
    92: r"$$y(\phi + m) = \beta, \quad (92)$$",
    93: r"$$y'(\phi + m) = v_a. \quad (93)$$",
    94: r"$$\begin{bmatrix} 0 \\ v_{b0} - v_{a0} \\ -mv_{b0} \\ -v_{b0} - v_{a0} \end{bmatrix} = \mathbf{0}, \quad (94)$$",
    95: r"$$\begin{bmatrix} 0 \\ v_{b1} - v_{a1} \\ \frac{m}{2\pi} (4m\pi^2 - 2\pi v_{b1} + \epsilon_1 \sin(2\pi\phi_0)) \\ 4m\pi - v_{a1} - v_{b1} \end{bmatrix} \delta = \mathbf{0}, \quad (95)$$",
    96: r"$$v_a = 2\pi m\delta - \frac{\pi(4\pi\delta + \epsilon)}{2\sqrt{2\kappa}} + \mathcal{O}(\delta^3), \quad (96)$$",
    97: r"$$v_b = 2\pi m\delta - \frac{\pi(4\pi\delta + \epsilon)}{2\sqrt{2\kappa}} + \mathcal{O}(\delta^3), \quad (97)$$",
    98: r"$$\phi = \left(-\frac{\pi}{2\sqrt{2\kappa}} + \frac{\pi m^2 \delta^2}{3\epsilon} - \frac{\delta}{4\pi^2} \right) + \left(-\frac{\pi^2 m \delta^2}{2\epsilon\sqrt{2\kappa}} - \frac{1}{m\kappa} - \frac{\epsilon}{4\pi m\kappa\delta} \right) + \mathcal{O}(\delta^3), \quad (98)$$",
    99: r"$$\sigma = \frac{\pi}{\sqrt{2\kappa}} + \frac{4\pi\delta + \epsilon}{2\pi m\kappa\delta} + \mathcal{O}(\delta^3), \quad (99)$$",
    100: r"$$v_a = 2\pi m\delta - \frac{\pi(4\pi\delta - \epsilon)}{2\sqrt{2\kappa}} + \mathcal{O}(\delta^3), \quad (100)$$",
    101: r"$$v_b = 2\pi m\delta - \frac{\pi(4\pi\delta - \epsilon)}{2\sqrt{2\kappa}} + \mathcal{O}(\delta^3), \quad (101)$$",
    102: r"$$\phi = \frac{1}{2} + \left(-\frac{\pi}{2\sqrt{2\kappa}} - \frac{\pi m^2 \delta^2}{3\epsilon} - \frac{\delta}{4\pi^2} \right) + \left(\frac{\pi^2 m \delta^2}{2\epsilon\sqrt{2\kappa}} - \frac{1}{m\kappa} + \frac{\epsilon}{4\pi m\kappa\delta} \right) + \mathcal{O}(\delta^3), \quad (102)$$",
    103: r"$$\sigma = \frac{\pi}{\sqrt{2\kappa}} + \frac{4\pi\delta - \epsilon}{2\pi m\kappa\delta} + \mathcal{O}(\delta^3). \quad (103)$$",
    104: r"$$v_a - v_b = \mathcal{O}(\delta^3), \quad (104)$$",
    105: r"$$v_a, v_b \rightarrow 2\pi\delta m = v^{\text{imp}}, \quad (105)$$",
    106: r"$$\phi + \frac{\sigma}{2} = \begin{cases} \left(\frac{\pi m^2 \delta^2}{3\epsilon} - \frac{\delta}{4\pi^2} \right) + \frac{\pi^2 m \delta^2}{2\epsilon\sqrt{2\kappa}} + \mathcal{O}(\delta^3) & : \text{in-phase solution,} \\ \frac{1}{2} - \left(\frac{\pi m^2 \delta^2}{3\epsilon} - \frac{\delta}{4\pi^2} \right) - \frac{\pi^2 m \delta^2}{2\epsilon\sqrt{2\kappa}} + \mathcal{O}(\delta^3) & : \text{out-of-phase solution,} \end{cases} \quad (106)$$",
    107: r"$$= \phi^{\text{imp}} + \mathcal{O}(\delta^2). \quad (107)$$",
    108: r"$$\sigma \rightarrow 0, \quad (108)$$",
    109: r"$$\phi = \frac{1}{2\pi} \arcsin\left(\frac{2m^2\pi^2\delta^2}{3\epsilon}\right), \quad (109)$$",
    110: r"$$\epsilon > \frac{2m^2\pi^2\delta^2}{3}, \quad (110)$$",
    111: r"$$y(t) = \begin{cases} y_a(t) & \phi < t < \psi, \\ y_b(t) & \psi < t < \phi + m, \end{cases} \quad (111)$$",
    112: r"$$y_a(\phi) = \beta, \quad (112)$$",
    113: r"$$y'_a(\phi) = -v_1, \quad (113)$$",
    114: r"$$y_b(\psi) = -\beta, \quad (114)$$",
    115: r"$$y'_b(\psi) = v_2, \quad (115)$$",
    116: r"$$\mathbf{f}(\mathbf{x}, \mathbf{p}) = \begin{bmatrix} y_a(\psi) \\ y'_a(\psi) \\ y_b(m + \phi) \\ y'_b(m + \phi) \end{bmatrix} = \begin{bmatrix} -\beta \\ -v_2 \\ \beta \\ v_1 \end{bmatrix} \quad (116)$$",
    117: r"$$v_1 = m\pi\delta + \frac{4\beta}{m} + \frac{\epsilon}{m\pi^2}, \quad (117)$$",
    118: r"$$v_2 = -m\pi\delta + \frac{4\beta}{m} + \frac{\epsilon}{m\pi^2}, \quad (118)$$",
    119: r"$$\phi = \frac{\beta\delta}{\epsilon} - \frac{m^4\pi^3\delta^2(4\pi\delta - \epsilon)}{12\epsilon((m^2\pi^2 - 4)\epsilon - 16\pi^2\beta)}, \quad (119)$$",
    120: r"$$\psi = \frac{m}{2} + \frac{\beta\delta}{\epsilon} - \frac{m^4\pi^3\delta^2(4\pi\delta + \epsilon)}{12\epsilon((m^2\pi^2 - 4)\epsilon - 16\pi^2\beta)}. \quad (120)$$",
    121: r"$$v_1 = m\pi\delta + \frac{4\beta}{m}, \quad (121)$$",
    122: r"$$v_2 = -m\pi\delta + \frac{4\beta}{m}, \quad (122)$$",
    123: r"$$\phi = -\frac{\delta}{4\pi^2} + \frac{m^2\pi\delta^2}{12\epsilon} + \frac{\beta\delta}{4\pi\delta + \epsilon} + \frac{16\beta^2\delta}{m^2\epsilon(4\pi\delta + \epsilon)}, \quad (123)$$",
    124: r"$$\psi = \frac{m}{2} - \frac{\delta}{4\pi^2} + \frac{m^2\pi\delta^2}{12\epsilon} - \frac{\beta\delta}{4\pi\delta + \epsilon} + \frac{16\beta^2\delta}{m^2\epsilon(4\pi\delta + \epsilon)}. \quad (124)$$",
    125: r"$$v_1 = m\pi\delta + \frac{4\beta}{m} - \frac{\epsilon}{m\pi^2}, \quad (125)$$",
    126: r"$$v_2 = -m\pi\delta + \frac{4\beta}{m} - \frac{\epsilon}{m\pi^2}, \quad (126)$$",
    127: r"$$\phi = \frac{1}{2} - \frac{\beta\delta}{\epsilon} - \frac{m^4\pi^3\delta^2(4\pi\delta + \epsilon)}{12\epsilon((m^2\pi^2 - 4)\epsilon + 16\pi^2\beta)}, \quad (127)$$",
    128: r"$$\psi = \frac{1}{2} + \frac{m}{2} - \frac{\beta\delta}{\epsilon} - \frac{m^4\pi^3\delta^2(4\pi\delta - \epsilon)}{12\epsilon((m^2\pi^2 - 4)\epsilon + 16\pi^2\beta)}. \quad (128)$$",
    129: r"$$v_1 = m\pi\delta + \frac{4\beta}{m}, \quad (129)$$",
    130: r"$$v_2 = -m\pi\delta + \frac{4\beta}{m}, \quad (130)$$",
    131: r"$$\phi = \frac{1}{2} - \frac{\delta}{4\pi^2} - \frac{m^2\pi\delta^2}{12\epsilon} + \frac{\beta\delta}{4\pi\delta - \epsilon} - \frac{16\beta^2\delta}{m^2\epsilon(4\pi\delta - \epsilon)}, \quad (131)$$",
    132: r"$$\psi = \frac{1}{2} + \frac{m}{2} - \frac{\delta}{4\pi^2} - \frac{m^2\pi\delta^2}{12\epsilon} - \frac{\beta\delta}{4\pi\delta - \epsilon} - \frac{16\beta^2\delta}{m^2\epsilon(4\pi\delta - \epsilon)}. \quad (132)$$",
    133: r"$$\beta > \frac{m^2\pi\delta}{4} - \frac{\epsilon}{4\pi^2}. \quad (133)$$",
    134: r"$$\beta > \frac{m^2\pi\delta}{4}. \quad (134)$$",
    135: r"$$\beta > \frac{m^2\pi\delta}{4} + \frac{\epsilon}{4\pi^2}. \quad (135)$$",
    136: r"$$\beta > \frac{m^2\pi\delta}{4}. \quad (136)$$",
    137: r"$$\epsilon = \epsilon_2\delta^2, \quad \beta = \beta_1\delta, \quad (137)$$",
    138: r"$$\sin(2\pi\phi_0) = -\frac{\pi(\pi^2m^4 + 48\beta_1^2)}{3\epsilon_2(4\beta_1((-1)^m - 1) + \pi m^2((-1)^{m+1} - 1))}. \quad (138)$$",
    139: r"$$\epsilon > 2\pi\beta\delta + \frac{m^4\pi^3\delta^3}{24\beta}, \quad (139)$$",
    140: r"$$\epsilon > \frac{m^2\pi^2\delta^2}{6} + \frac{8\beta^2}{m^2}. \quad (140)$$",
    141: r"$$A_3 = D(\phi + m, v_1)\Phi_1(\phi - \psi + m)D(\psi, -v_2)\Phi(\psi - \phi). \quad (141)$$",
    142: r"$$\epsilon = \frac{2\pi^2(4\beta \pm m^2\pi\delta)}{m^2\pi^2 - 2}, \quad (142)$$",
    143: r"$$\epsilon = -2\pi\delta \pm \frac{8\beta}{m^2}, \quad (143)$$",
    144: r"$$\epsilon = \frac{2\pi^2(-4\beta \pm m^2\pi\delta)}{m^2\pi^2 - 2}, \quad (144)$$",
    145: r"$$\epsilon = 2\pi\delta \pm \frac{8\beta}{m^2}. \quad (145)$$",
    146: r"$$\epsilon = \frac{16\beta\pi^2}{m^2\pi^2 - 4}, \quad (146)$$",
    147: r"$$\epsilon = 0, \quad -4\pi\delta, \quad (147)$$",
    148: r"$$\epsilon = 0, \quad -\frac{16\pi^2\beta}{m^2\pi^2 - 4}, \quad (148)$$",
    149: r"$$\epsilon = 0, \quad 4\pi\delta, \quad (149)$$",
    150: r"$$y(t) = \begin{cases} y_a(t) & \phi < t < \phi + \sigma_1 & (y > \beta), \\ y_b(t) & \phi + \sigma_1 < t < \psi & (|y| < \beta), \\ y_c(t) & \psi < t < \psi + \sigma_2 & (y < -\beta), \\ y_d(t) & \psi + \sigma_2 < t < \phi + m & (|y| < \beta), \end{cases} \quad (150)$$",
    151: r"$$\mathbf{f}(\mathbf{x}, \mathbf{p}) = \begin{bmatrix} y_a(\phi + \sigma_1) - \beta \\ y'_a(\phi + \sigma_1) + v_2 \\ y_b(\psi) + \beta \\ y'_b(\psi) + v_3 \\ y_c(\psi + \sigma) + \beta \\ y'_c(\psi + \sigma) - v_4 \\ y_d(\phi + m) - \beta \\ y'_d(\phi + m) - v_1 \end{bmatrix} = \mathbf{0}. \quad (151)$$",
    152: r"$$\Phi_1(\phi + m - \psi)\Phi_2(\sigma_2)\Phi_1(\psi - \phi)\Phi_2(\sigma_1), \quad (152)$$",
}

#: The sentences of the paper a prose, caption or remark row checks, verbatim; several
#: pieces of one row are quoted in the paper's order and joined by " … " (QUOTE_SEP).
PROSE = {
    '3 prose: (23) keeps the right side of (18) positive': [
        r"Throughout, we suppose that (23) holds so that in particular the RHS of (18) is positive for all time",
    ],
    '4.1 prose: P(t) ~ O(1/κ)': [
        r"We can see that $P(t) \sim \mathcal{O}(1/\kappa)$, therefore $\lim_{\kappa \rightarrow \infty} P(t) = 0$.",
    ],
    '4.2 prose: P(t) ~ O(δ³)': [
        r"Now, suppose κ is a finite large value satisfying (25). We then have $P(t) \sim \mathcal{O}(\delta^3)$.",
    ],
    '5.2 prose: no maximum in |y| < β': [
        r"The acceleration $y''(t)$ must therefore be positive at such a turning point. Therefore we cannot have a maximum in the region $|y(t)| < \beta$.",
    ],
    '5.3 prose: the PWL crossing needs no correction': [
        r"as the discontinuity induced by the piecewise linear one is in terms of order higher than linear and therefore we do not need to add any correction",
    ],
    '5.3.1 prose: det Φ₁, eigenvalues': [
        r"Note that the determinant of Φ_1 is $e^{-\delta(t_1-t_0)}$ and the eigenvalues are 1 and $e^{-\delta(t_1-t_0)}$.",
    ],
    '5.3.2 prose: det Φ₂ = e^{−δt}': [
        r"The determinant of $\Phi_2(t)$ is then given by $e^{(\lambda_1+\lambda_2)t} = e^{-\delta t}$",
    ],
    '5.3.2 prose: κ ≫ δ keeps the eigenvalues e^{λt} inside the unit circle': [
        r"and the eigenvalues are $e^{\lambda_1 t}$ and $e^{\lambda_2 t}$. As we have assumed that $\kappa \gg \delta$, these eigenvalues will always be within the unit circle",
    ],
    '6.1.2 prose: one in-phase multiplier outside the unit circle': [
        r"of which one is outside the unit circle for $\epsilon < 4\pi\delta$.",
    ],
    '6.1.2 prose: |f₁,₂| = 1, |λ| ≈ 1 − mδ/2': [
        r"It is clear that $|f_{1,2}| = 1$, therefore $|\lambda_{1,2}| \approx 1 - m\delta/2$ and this solution is thus stable for $\epsilon < 4\pi\delta$ and $\epsilon \sim \delta$.",
    ],
    '6.1.3 prose: fold at ε = 2π³m²δ²/3': [
        r"we first (at $\epsilon = 2\pi^3 m^2 \delta^2 / 3$) see a cyclic fold bifurcation",
    ],
    '6.1.3 prose: even-m grazing at δ = 4β/(m²π²)': [
        r"while in the case of even m , both graze simultaneously (at $\delta = 4\beta / (m^2 \pi^2)$).",
    ],
    '6.1.3 case 1: no multipliers e^{±iθ}': [
        r"This cannot occur for $\delta > 0$ as we require $\lambda_1\lambda_2 = 1 = e^{-\delta m}$ (product of the eigenvalues of A_1 is $\det(A_1)$).",
    ],
    '6.1.3 case 3: the +1 multiplier is the existence boundary (fold)': [
        r"Our solutions (in this form) cannot exist past the bifurcation point (see (68)) so we cannot have a transcritical bifurcation. Therefore we have a cyclic-fold bifurcation, where unstable and stable solutions meet and disappear.",
    ],
    '6.1.3 prose: period doubling needs ε > 4πδ': [
        r"This equation can only have solutions for $\epsilon > 4\pi\delta$, i.e., outside our region of interest.",
    ],
    "6.1.3 prose: 'provided that 4πδ − ε < 16β'": [
        r"Provided that $4\pi\delta - \epsilon < 16\beta$, as we increase ϵ from zero while keeping $4\pi\delta - \epsilon$ constant (following the dash/dotted lines in Figs. 9 and 10), we first (at $\epsilon = 2\pi^3 m^2 \delta^2 / 3$) see a cyclic fold bifurcation that simultaneously gives birth to a pair of solutions that hit $y = \beta$ once per period (m), one stable and one unstable.",
    ],
    '6.1.3 prose and Fig. 9 caption: fold, then the stable orbit grazes, then the unstable (m odd)': [
        r"in the case of odd m , the stable solution grazes first (at $\epsilon = 4\pi^2 \beta - \pi^3 m^2 \delta$), followed by unstable one (at $\epsilon = \pi^3 m^2 \delta - 4\pi^2 \beta$)",
        r"first a cyclic-fold where the unstable and stable solutions are created, then a grazing where the stable solution impacts the boundary at $y = -\beta$, and finally a grazing where the unstable solution impacts the boundary at $y = -\beta$.",
    ],
    '6.1.3 prose and Fig. 10 caption: fold, then simultaneous grazing (m even)': [
        r"while in the case of even m , both graze simultaneously",
        r"first a cyclic-fold where the unstable and stable solutions are born, and then a simultaneous (to $\mathcal{O}(\delta^2)$) grazing of both solutions with the boundary $y = -\beta$.",
    ],
    "6.1.3 prose: 'infinitely many stable rattling solutions'": [
        r"Thus according to this model, there are infinitely many stable rattling solutions coexisting with the silent permanent contact solution, unless one reduces ϵ to $\mathcal{O}(\delta^2)$.",
    ],
    '6.2.2 A₂ = Φ₁(m − σ)Φ₂(σ)': [
        r"Here the stability is given by the eigenvalues of the matrix $A_2 = \Phi_1(m - \sigma)\Phi_2(\sigma)$.",
    ],
    '6.2.2 stability': [
        r"upon numerical investigation of the formula for the eigenvalues we can show that, as in the impacting case, we have a stable out-of-phase solution and an unstable in-phase solution.",
    ],
    '6.2.1 itinerary, in-phase, m even': [
        r"It may be shown [7] that the condition for this to hold is again the same to leading order as that found with the impacting contact model.",
    ],
    '6.2.1 itinerary, in-phase, m odd': [
        r"It may be shown [7] that the condition for this to hold is again the same to leading order as that found with the impacting contact model.",
    ],
    '6.2.1 itinerary, out-phase, m even': [
        r"It may be shown [7] that the condition for this to hold is again the same to leading order as that found with the impacting contact model.",
    ],
    '6.2.1 itinerary, out-phase, m odd': [
        r"It may be shown [7] that the condition for this to hold is again the same to leading order as that found with the impacting contact model.",
    ],
    '6.2.1 prose: σ = π/√(2κ + σ₂δ²)': [
        r"which implies that $\sigma = \pi/\sqrt{2\kappa + \sigma_2\delta^2}$",
    ],
    '6.2.3 case 1: det A₂': [
        r"Again this is not possible as the determinant of our matrix A_2 is $e^{-\delta m}$.",
    ],
    '6.2.3 case 2': [
        r"expand in terms of δ and ϵ and find that this is only satisfied if $\epsilon = 4\pi\delta$; the boundary of our region of interest.",
    ],
    '6.2.3 case 3': [
        r"With the assumption $\epsilon \sim \delta$ there is no solution to our trace condition.",
    ],
    '7.1.3 remark after (142)': [
        r"which has two solutions if $4\beta/(m^2\pi) > \delta$.",
    ],
    '7.1.3 case 1: det A₃': [
        r"Complex conjugate Floquet multipliers on the unit circle are not possible as before.",
    ],
    "7.1.3 prose: 'provided that 4πδ − ε < 16β'": [
        r"provided that $4\pi\delta - \epsilon < 16\beta$, as we increase ϵ from zero while keeping $4\pi\delta - \epsilon$ constant (following the dash/dotted lines in Figures 13 and 14) we first see a cyclic fold bifurcation at which a pair of solutions is born, one stable and one unstable",
    ],
    '7.1.3 prose: grazing lines meet at (ε, δ) = (0, 16β/m²)': [
        r"As before, these grazing bifurcations appear to meet and be organised in points $(\epsilon, \delta) = (0, 16\beta/m^2)$.",
    ],
    "7.1.3 prose: unstable orbits graze 'separately (for m even) or together (for m odd)'": [
        r"then both unstable $P(m, 1, 1)$ solutions are destroyed through grazing solutions, either separately (for m even) or together (for m odd).",
    ],
    "7.1.3 prose: 'they are all born when ε ~ δ²'": [
        r"they are all born when $\epsilon \sim \delta^2$ however.",
    ],
    'Fig. 13 caption: the period-doubled orbit grazes before the original unstable one': [
        r"As we follow the dash-dotted line we have a cyclic-fold bifurcation where the unstable and stable solutions are born, then a period-doubling bifurcation where the stable solution becomes unstable. This unstable solution then grazes the boundary at $y = -\beta$ before the original unstable solution grazes the boundary $y = -\beta$.",
    ],
    'Fig. 14 caption: fold, period doubling, then simultaneous grazing (m even)': [
        r"As we follow the dash-dotted line we have a cyclic-fold bifurcation where the unstable and stable solutions are born, then a period-doubling bifurcation where the stable solution becomes unstable, and finally both unstable solutions simultaneously (to $\mathcal{O}(\delta^2)$) graze the boundary $y = -\beta$.",
    ],
    'Fig. 15 caption: more stable solutions towards the origin; folds too close to the axis': [
        r"The number of solutions increases as we approach the origin. The locations of the cyclic-fold bifurcations are not shown as they are too close to the $(4\pi\delta - \epsilon)$ -axis to be visible.",
    ],
    '7.2.1 existence, in-phase, m even': [
        r"We again find that, to leading order, the existence criteria correspond exactly to those in the impacting case.",
    ],
    '7.2.1 existence, in-phase, m odd': [
        r"We again find that, to leading order, the existence criteria correspond exactly to those in the impacting case.",
    ],
    '7.2.1 existence, out-of-phase, m even': [
        r"We again find that, to leading order, the existence criteria correspond exactly to those in the impacting case.",
    ],
    '7.2.1 existence, out-of-phase, m odd': [
        r"We again find that, to leading order, the existence criteria correspond exactly to those in the impacting case.",
    ],
    '7.2.1 fold, m even': [
        r"We also find an identical condition, on existence corresponding to a fold bifurcation, as in the impacting contact model case.",
    ],
    '7.2.1 fold, m odd': [
        r"We also find an identical condition, on existence corresponding to a fold bifurcation, as in the impacting contact model case.",
    ],
    'Fig. 17 caption: stable P(m,1,0) for m = 1, 2, 3': [
        r"Numerical integration of (14) showing coexisting stable $P(m, 1, 0)$ and $P(m, 1, 1)$ solutions for $m = 1, 2, 3$ with the piecewise linear contact model, $\delta = 0.5 \times 10^{-4}$, $\epsilon = 10^{-4}$, $\beta = 6 \times 10^{-4}$, $\kappa = 10^8$.",
    ],
    'Fig. 17 caption: stable P(m,1,1) for m = 1, 2, 3': [
        r"Numerical integration of (14) showing coexisting stable $P(m, 1, 0)$ and $P(m, 1, 1)$ solutions for $m = 1, 2, 3$ with the piecewise linear contact model, $\delta = 0.5 \times 10^{-4}$, $\epsilon = 10^{-4}$, $\beta = 6 \times 10^{-4}$, $\kappa = 10^8$.",
    ],
    "7.2.2 prose: 'the same stability results … are still valid'": [
        r"Numerical simulations show that the same stability results obtained in the impacting case are still valid.",
    ],
    'Fig. 17 caption: silent solution amplitude ε/(2κ)': [
        r"These solutions all coexist with the permanent contact solution, a sinusoid of amplitude $\epsilon/(2\kappa)$ centred at $y = \beta + 2\pi\delta/\kappa$.",
    ],
}

QUOTE_SEP = " … "
_EQNO = re.compile(r"\((\d{1,3})\)")
_RANGE = re.compile(r"\((\d{1,3})\)\s*-\s*\((\d{1,3})\)")


def quote(label: str) -> str:
    """What the paper prints for the row ``label``, verbatim: its PROSE entry, else the
    displays of the equation numbers the label names ("(N)", and "(a)-(b)" for a short
    range b − a ≤ 3, as tests/test_errata_audit.py reads labels), in order."""
    if label in PROSE:
        return QUOTE_SEP.join(PROSE[label])
    nums = [int(n) for n in _EQNO.findall(label)]
    for a, b in _RANGE.findall(label):
        a, b = int(a), int(b)
        if 0 < b - a <= 3:
            nums += range(a + 1, b)
    nums = sorted(set(nums))
    if not nums:
        raise KeyError(f"no quote of the paper for the errata row {label!r}: add it to derive/paper.py PROSE")
    return QUOTE_SEP.join(DISPLAYS[n] for n in nums)
