"""P(m,1,1) orbits of the piecewise-linear (PWL) contact model — paper section 7.2, eqs. (150)-(152).

Four legs per period (eq. 150): contact y > β entered at t = φ with y' = v₁ for σ₁,
freeplay from (φ + σ₁, β, −v₂) to ψ, contact y < −β entered at ψ with y' = −v₃ for σ₂,
freeplay from (ψ + σ₂, −β, v₄) to φ + m. From that itinerary alone: the eight gluing
equations (151) in x = (φ, ψ, σ₁, σ₂, v₁, …, v₄) and the monodromy matrix (152). The
crossing saltations are the identity (eq. 49 with g = id: the vector fields agree on
y = ±β), so the monodromy is a product of the four flow Jacobians alone.

Not done here (see the helper's report): the δ-expansion of (151) under ε = ε₁δ,
β = β₁δ, κ = κ₁/δ².
"""

from __future__ import annotations

import sympy as sp

from . import model as M
from .build import Build
from .emit import Module
from .errata import compare
from .itinerary import Itinerary, Leg
from .stable import cancellation_free

delta, eps, beta, kappa, m, pi = M.delta, M.eps, M.beta, M.kappa, M.m, M.pi
phi, psi, sigma1, sigma2 = sp.symbols("phi psi sigma1 sigma2", real=True)
v1, v2, v3, v4 = sp.symbols("v1 v2 v3 v4", real=True)

#: Eq. (150) with the entry states of Fig. 16.
ITINERARY = Itinerary("P(m,1,1) PWL", (
    Leg("contact_plus", phi, beta, v1),
    Leg("freeplay", phi + sigma1, beta, -v2),
    Leg("contact_minus", psi, -beta, -v3),
    Leg("freeplay", psi + sigma2, -beta, v4)), (phi, psi, sigma1, sigma2, v1, v2, v3, v4))
UNKNOWNS = ITINERARY.unknowns
NAMES = tuple(x.name for x in UNKNOWNS)
PARAMS = [delta, eps, beta, kappa, m]


def _reduce(e):
    return e.replace(lambda x: isinstance(x, (sp.sin, sp.cos)), lambda x: x.func(sp.expand(x.args[0])))


def crossing_saltations_are_identity() -> None:
    for D in ITINERARY.saltations:
        assert sp.simplify(D - sp.eye(2)) == sp.zeros(2, 2), D


def build() -> Build:
    b = Build()
    mod = Module("p11_pwl", "P(m,1,1) orbits, PWL contact model: paper section 7.2", "p11_pwl.py")
    mod.constants.update(FAMILY="P11", MODEL="pwl", UNKNOWNS=NAMES,
                         LEG_REGIMES=tuple(leg.regime for leg in ITINERARY.legs), PHASES=("in", "out"))
    b.heading("P(m,1,1), PWL contact model (section 7.2)")
    R = ITINERARY.residuals
    X = list(UNKNOWNS)
    # Freeplay residuals cancel at O(1) like (116); contact ones do not (cf. p10_pwl).
    R_emit = [cancellation_free(_reduce(r), {delta}) if ITINERARY.legs[i // 2].regime == "freeplay" else r
              for i, r in enumerate(R)]
    mod.add("residuals", X + PARAMS, R_emit,
            "Gluing residuals (151), leg by leg: position and velocity at the end of each leg minus the "
            "next leg's entry state (σ of the printed fifth row read as σ₂).", optimise=False)
    mod.add("jacobian", X + PARAMS, sp.Matrix(R).jacobian(X), "∂(residuals)/∂x, row-major (8×8).")
    legs = []
    for i, leg in enumerate(ITINERARY.legs):
        legs += [leg.start, leg.y, leg.v, ITINERARY.duration(i)]
    mod.add("legs", X + PARAMS, legs, "Per leg (eq. 150): entry time, entry y, entry y', duration (flattened).")
    crossing_saltations_are_identity()
    Mono = ITINERARY.monodromy
    Phi1 = M.segment_flow("freeplay").jacobian
    Phi2 = M.segment_flow("contact_plus").jacobian
    assert Phi2 == M.segment_flow("contact_minus").jacobian  # same Φ₂ on both sides (needs eq. 17's sign fixed)
    prod = (Phi1.subs(M.s, m + phi - psi - sigma2) * Phi2.subs(M.s, sigma2)
            * Phi1.subs(M.s, psi - phi - sigma1) * Phi2.subs(M.s, sigma1))
    # Equal as functions (expand cannot match the exponentials' forms): check at a point.
    pt = {delta: sp.Rational(1, 1000), kappa: 10**6, m: 3, phi: sp.Rational(1, 100), psi: sp.Rational(3, 2),
          sigma1: sp.Rational(3, 1000), sigma2: sp.Rational(2, 1000)}
    assert max(abs(sp.N((Mono - prod)[k].subs(pt), 40)) for k in range(4)) < 1e-30
    mod.add("monodromy", X + PARAMS, Mono,
            "Φ₁(φ+m−ψ−σ₂)Φ₂(σ₂)Φ₁(ψ−φ−σ₁)Φ₂(σ₁) from contact entry at +β: eq. (152) corrected, row-major.")
    tr = Mono.trace()
    # det of each factor is e^(−δ·duration) (Liouville); the durations sum to m.
    d1, d2 = sp.simplify(Phi1.det()), sp.simplify(Phi2.det())
    det = sp.simplify(d1.subs(M.s, m + phi - psi - sigma2) * d2.subs(M.s, sigma2)
                      * d1.subs(M.s, psi - phi - sigma1) * d2.subs(M.s, sigma1))
    assert det == sp.exp(-delta * m), det
    mod.add("fold_condition", X + PARAMS, tr - 1 - det, "tr − (1 + det): zero at a multiplier +1 (7.2.2).")
    mod.add("pd_condition", X + PARAMS, tr + 1 + det, "tr + (1 + det): zero at a multiplier −1 (7.2.2).")
    b.formula("(152) corrected", "A_4",
              r"\Phi_1(\phi+m-\psi-\sigma_2)\,\Phi_2(\sigma_2)\,\Phi_1(\psi-\phi-\sigma_1)\,\Phi_2(\sigma_1)",
              note="crossing saltations of eq. (49) with g = id are the identity; det = e^{-\\delta m}")
    b.modules.append(mod)
    b.errata += errata(Mono, Phi1, Phi2)
    return b


def errata(Mono, Phi1, Phi2):
    from . import paper as P
    pt = {delta: sp.Rational(1, 1000), eps: sp.Rational(3, 1000), beta: sp.Rational(2, 1000), kappa: 10**6, m: 3,
          phi: sp.Rational(1, 100), psi: sp.Rational(152, 100), sigma1: sp.Rational(3, 1000),
          sigma2: sp.Rational(2, 1000), v1: sp.Rational(1, 100), v2: sp.Rational(1, 101),
          v3: sp.Rational(1, 200), v4: sp.Rational(1, 201)}
    printed = P.eq152(Phi1, Phi2, phi, psi, sigma1, sigma2)
    rows = [compare("(152)", printed, Mono, pt,
                    verdict="typo: freeplay durations are ψ−φ−σ₁ and φ+m−ψ−σ₂",
                    note="printed Φ₁(φ+m−ψ), Φ₁(ψ−φ) count the contacts twice: the legs of (150) run "
                         "φ+σ₁ → ψ and ψ+σ₂ → φ+m; with the corrected durations the product equals the builder's")]
    fixed = (Phi1.subs(M.s, m + phi - psi - sigma2) * Phi2.subs(M.s, sigma2)
             * Phi1.subs(M.s, psi - phi - sigma1) * Phi2.subs(M.s, sigma1))
    rows.append(compare("(152) with corrected durations", fixed, Mono, pt))
    pr151 = [ITINERARY.leg_state(i)[c] - rhs for i, c, rhs in
             ((0, 0, beta), (0, 1, -v2), (1, 0, -beta), (1, 1, -v3), (2, 0, -beta), (2, 1, v4), (3, 0, beta),
              (3, 1, v1))]
    rows.append(compare("(151)", sp.Matrix(pr151), sp.Matrix(ITINERARY.residuals), pt,
                        verdict="agrees (typo: σ in row 5 is σ₂)",
                        note="rows of (151) with y_c(ψ + σ) read as y_c(ψ + σ₂), against the builder's residuals"))
    rows[-1].printed = "(151) as printed, σ read as σ₂"
    rows[-1].derived = "builder residuals of `Itinerary` (150)"
    rows[0].printed = "$\\Phi_1(\\phi+m-\\psi)\\Phi_2(\\sigma_2)\\Phi_1(\\psi-\\phi)\\Phi_2(\\sigma_1)$"
    rows[0].derived = "$\\Phi_1(\\phi+m-\\psi-\\sigma_2)\\Phi_2(\\sigma_2)\\Phi_1(\\psi-\\phi-\\sigma_1)\\Phi_2(\\sigma_1)$"
    rows[1].printed = rows[0].derived
    rows[1].derived = "`Itinerary.monodromy`"
    return rows
