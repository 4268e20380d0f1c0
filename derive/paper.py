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
