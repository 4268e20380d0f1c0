"""The paper's printed formulas, transcribed once, exactly as printed — test oracles only.

Nothing here feeds generated code. derive/ checks each against its own derivation and
an mpmath evaluation, and the disagreements become generated/ERRATA.md. Where the
print is ambiguous the transcription says how it was read.
"""

from __future__ import annotations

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
