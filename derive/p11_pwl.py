"""P(m,1,1) orbits of the piecewise-linear (PWL) contact model — paper section 7.2, eqs. (150)-(152).

Four legs per period (eq. 150): contact y > β entered at t = φ with y' = v₁ for σ₁,
freeplay from (φ + σ₁, β, −v₂) to ψ, contact y < −β entered at ψ with y' = −v₃ for σ₂,
freeplay from (ψ + σ₂, −β, v₄) to φ + m. From that itinerary alone: the eight gluing
equations (151) in x = (φ, ψ, σ₁, σ₂, v₁, …, v₄) and the monodromy matrix (152). The
crossing saltations are the identity (eq. 49 with g = id: the vector fields agree on
y = ±β), so the monodromy is a product of the four flow Jacobians alone.

The paper omits the δ-expansion of (151) ("for the sake of brevity", 7.2.1); it is
derived here under the scaling (80) of section 6.2, ε = ε₁δ, β = β₁δ, κ = κ₁/δ²,
with σᵢ = σ₀δ + … (σ₀ = π/√(2κ₁), the unforced half-period of contact, eq. 34), in
the four cases in/out-of-phase × m odd/even, to the paper's order of (117)-(132)
(v to δ¹, φ and ψ to δ¹). From it, symbolically:

* v₁ = v₂ and v₃ = v₄ to that order, equal to the impacting v₁ and v₂ — so the
  itinerary conditions (v₃ > 0: the freeplay leg from +β reaches −β falling) are
  exactly (133)-(136), as 7.2.1 states;
* φ + σ₁/2 and ψ + σ₂/2 (mid-contact) equal the impacting φ and ψ, the analogue of
  (107) for P(m,1,0);
* under ε = ε₂δ² (eq. 137) the consistency condition for φ₀ is the impacting (138),
  so the fold bounds (139)-(140) hold for the PWL model too ("an identical condition
  on existence corresponding to a fold bifurcation", 7.2.1).
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from . import model as M
from . import p11_impact as PI
from . import paper as P
from .build import Build
from .emit import Module
from .errata import compare, not_checkable
from .itinerary import Itinerary, Leg
from .series import Ansatz, Series, expand, solve_orders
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
eps1, eps2, beta1, j = PI.eps1, PI.eps2, PI.beta1, PI.j
kappa1 = sp.Symbol("kappa1", positive=True)
SCALED = [eps1, beta1, kappa1, m]
#: Eq. (80) of section 6.2 applied to (151); and its ε ~ δ² variant, eq. (137).
SCALING1 = {eps: eps1 * delta, beta: beta1 * delta, kappa: kappa1 / delta**2}
SCALING2 = {eps: eps2 * delta**2, beta: beta1 * delta, kappa: kappa1 / delta**2}
ORDER = 1  # the order the paper prints for the impacting (117)-(132): v to δ¹, φ, ψ to δ¹
PHI0 = sp.Symbol("phi_0")


@lru_cache(maxsize=None)
def _parity_residuals(p: int):
    """(151) with m = 2j + p and trig arguments expanded (see derive/p11_impact.py); cached:
    the leading order, the expansion and the ε ~ δ² condition all start from them."""
    return tuple(PI._reduce(r, p) for r in ITINERARY.residuals)


def sigma0() -> sp.Expr:
    """σ₀ = π/√(2κ₁): the contact time π/ω of eq. (34) (derived in derive/model.py) at
    leading order under κ = κ₁/δ²; the same on both sides of the lash."""
    tc, _ = M.restitution_estimate()
    ser = expand(tc, {delta: Series.var(), kappa: Series([kappa1], -2)}, 3)
    assert ser.val == 1
    return sp.simplify(ser.coeff(1))


def _ansatz(p: int, s0, phi0=None):
    """Eq. (36) for the eight unknowns: φ, ψ = O(1), σ₁, σ₂ = σ₀δ + …, v₁…v₄ = O(δ).

    ψ₀ = φ₀ + m/2 for the reason given in derive/p11_impact.py: at O(δ) the contact rows
    give v₂ = v₁, v₄ = v₃, and the freeplay rows are then the impacting ones.
    """
    base = PHI0 if phi0 is None else phi0
    return [Ansatz(phi, 0, fixed={} if phi0 is None else {0: phi0}),
            Ansatz(psi, 0, fixed={0: base + sp.Rational(p, 2) + j}),
            Ansatz(sigma1, 1, fixed={1: s0}), Ansatz(sigma2, 1, fixed={1: s0}),
            Ansatz(v1, 1), Ansatz(v2, 1), Ansatz(v3, 1), Ansatz(v4, 1)]


_VEL1 = sp.symbols("v1_1 v2_1 v3_1 v4_1")


def leading_order(p: int, s0):
    """The O(δ) equations of (151) and their roots (φ₀, v₁₁…v₄₁), as for the impacting model:
    linear in (v's, cos 2πφ₀, sin 2πφ₀), closed by cos² + sin² = 1."""
    C, S = PI.C, PI.S
    ser = [expand(r, PI._env(_ansatz(p, s0), SCALING1, 4, pad=4), 4) for r in _parity_residuals(p)]
    eqs = [e for e in (PI._trig_to_CS(s.coeff(1), PHI0) for s in ser) if e != 0]
    out = []
    for sol in sp.solve(eqs + [C**2 + S**2 - 1], [C, S, *_VEL1], dict=True):
        ph = sp.atan2(sol[S], sol[C]) / (2 * pi)
        out.append({PHI0: ph + 1 if ph < 0 else ph, **{a: sp.factor(sol[a]) for a in _VEL1}})
    return out


@lru_cache(maxsize=None)
def expansions(order=ORDER):
    """{(phase, parity): {name: [coefficients of δ⁰…δ^order]}} for the eight unknowns."""
    s0 = sigma0()
    out = {}
    for parity, p in PI.PARITIES:
        for lead in leading_order(p, s0):
            ans = _ansatz(p, s0, lead[PHI0])
            (sol,) = solve_orders(_parity_residuals(p), ans, SCALING1, delta, order)
            cs = {}
            for a in ans:
                cs[a.symbol.name] = [sp.Integer(0) if k < a.lead else
                                     PI._back(sp.sympify(a.coefficient(k)).subs(sol), p) for k in range(order + 1)]
            out[(PI._phase(lead), parity)] = cs
    return out


def equivalence(ex, imp):
    """7.2.1's claim, term by term: the PWL series against the impacting (117)-(132).

    Returns {(phase, parity): {statement: [coefficients of the difference]}}; every
    entry is asserted zero, and the statements go to the formula report.
    """
    out = {}
    for key, c in ex.items():
        ic = imp[key]
        half = [sp.Integer(0)] + [s / 2 for s in c["sigma1"][1:]]
        half2 = [sp.Integer(0)] + [s / 2 for s in c["sigma2"][1:]]
        d = {r"v_1 - v_2": [a - b for a, b in zip(c["v1"], c["v2"])],
             r"v_3 - v_4": [a - b for a, b in zip(c["v3"], c["v4"])],
             r"v_1 - v_1^{imp}": [a - b for a, b in zip(c["v1"], ic["v1"])],
             r"v_3 - v_2^{imp}": [a - b for a, b in zip(c["v3"], ic["v2"])],
             r"\phi + \sigma_1/2 - \phi^{imp}": [a + h - b for a, h, b in zip(c["phi"], half, ic["phi"])],
             r"\psi + \sigma_2/2 - \psi^{imp}": [a + h - b for a, h, b in zip(c["psi"], half2, ic["psi"])]}
        d = {k: [sp.simplify(x) for x in v] for k, v in d.items()}
        assert all(x == 0 for v in d.values() for x in v), (key, d)
        out[key] = d
    return out


def eps2_consistency(s0):
    """ε = ε₂δ² (eq. 137) in (151): O(δ) fixes the v's, O(δ²) is linear in the next
    coefficients with a singular matrix; its left null vectors applied to the right
    side are the consistency conditions for φ₀ (cf. derive/p11_impact.py)."""
    out = {}
    for parity, p in PI.PARITIES:
        ser = [expand(r, PI._env(_ansatz(p, s0), SCALING2, 5, pad=4), 5) for r in _parity_residuals(p)]
        (lead,) = sp.solve([s.coeff(1) for s in ser], _VEL1, dict=True)
        eqs2 = [PI._trig_to_CS(s.coeff(2).subs(lead), PHI0) for s in ser]
        targets = sp.symbols("phi_1 psi_1 sigma1_2 sigma2_2 v1_2 v2_2 v3_2 v4_2")
        A, rhs = sp.linear_eq_to_matrix(eqs2, targets)
        conds = [sp.expand(sp.simplify((n.T * rhs)[0])) for n in A.T.nullspace()]
        conds = [c for c in conds if c != 0]
        assert len(conds) == 1 and not conds[0].has(PI.C), conds  # one condition, in sin 2πφ₀ only
        sin = sp.factor(sp.solve(conds[0], PI.S)[0])
        out[parity] = {"sin": PI._back(sin, p), "eps2_min": PI._back(sp.factor(sin * eps2), p),
                       **{a.name: PI._back(lead[a], p) for a in _VEL1}}
    return out


def crossing_saltations_are_identity() -> None:
    for D in ITINERARY.saltations:
        assert sp.simplify(D - sp.eye(2)) == sp.zeros(2, 2), D


def build() -> Build:
    b = Build()
    mod = Module("p11_pwl", "P(m,1,1) orbits, PWL contact model: paper section 7.2", "p11_pwl.py")
    mod.constants.update(FAMILY="P11", MODEL="pwl", UNKNOWNS=NAMES, ORDER=ORDER,
                         LEG_REGIMES=tuple(leg.regime for leg in ITINERARY.legs), PHASES=("in", "out"),
                         SCALED_ARGS=tuple(x.name for x in SCALED), PARITY_SPLIT=True,
                         SCALED2_ARGS=("epsilon2", "beta1", "kappa1", "m"))
    mod.describe(ITINERARY, "P({m},1,1)", "7.2", equivalence={
        "speed jump": "small: entry ≈ exit speed, as (104)",
        "speed": "→ 0 as κ → ∞: same orbit at leading order (section 7.2.1)",
        "mid-contact": "→ 0: the impact is mid-contact, as (106)-(107)",
        "duration": "π/√(2κ) = {sigma0} to leading order, eq. (34)"})
    b.heading("P(m,1,1), PWL contact model (section 7.2)")
    R = ITINERARY.residuals
    X = list(UNKNOWNS)
    # Freeplay residuals cancel at O(1) like (116); contact ones do not (cf. p10_pwl).
    R_emit = [cancellation_free(PI._reduce(r), {delta}) if ITINERARY.legs[i // 2].regime == "freeplay" else r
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
    b.errata += errata(Mono, Phi1, Phi2)
    expansion_part(b, mod)
    b.modules.append(mod)
    return b


def expansion_part(b: Build, mod: Module) -> None:
    """7.2.1: the δ-expansion the paper omits, its equivalence with 7.1, and (137)-(140)."""
    s0 = sigma0()
    ex = expansions()
    imp = PI.expansions(ORDER)
    eq = equivalence(ex, imp)
    b.text("\n### 7.2.1 δ-expansion of (151) (omitted in the paper)\n\n"
           "ε = ε₁δ, β = β₁δ, κ = κ₁/δ² (eq. 80); σ₁, σ₂ = σ₀δ + O(δ²) with "
           f"$\\sigma_0 = {sp.latex(s0)}$ (eq. 34). Coefficients through δ^{ORDER}, the order of (117)-(132).\n")
    rows = []
    for (phase, parity), cs in sorted(ex.items()):
        label = f"{PI._PHASE[phase]}, m {parity}"
        for name in NAMES:
            mod.add(f"{name}_{phase}_{parity}_coeffs", SCALED, cs[name],
                    f"Coefficients of δ⁰…δ^{ORDER} of {name} ({phase}-phase, m {parity}), ε = ε₁δ, β = β₁δ, "
                    f"κ = κ₁/δ²: the expansion of (151) that 7.2.1 omits.")
            b.formula(f"(151) expanded, {label}", sp.latex(sp.Symbol(name)),
                      sum(c * delta**k for k, c in enumerate(cs[name])) + sp.O(delta ** (ORDER + 1)))
        (b0,) = sp.solve(cs["v3"][1], beta1)
        # β = β₁δ where v₃ = 0: the freeplay leg from +β becomes tangent to y = −β.
        mod.add(f"graze_beta_{phase}_{parity}_coeffs", [eps1, m], [sp.Integer(0), sp.factor(b0)],
                f"β where v₃ = 0 (grazing of y = −β), coefficients of δ⁰, δ¹ ({phase}-phase, m {parity}): "
                f"(133)-(136), identical to the impacting model at leading order.")
        graze = sp.expand(b0.subs(eps1, eps / delta) * delta)
        b.formula(f"itinerary condition, {label}", r"\beta_{graze}", graze,
                  note="v₃ > 0 (the freeplay leg from +β reaches −β falling) ⟺ β > β_graze: the impacting (133)-(136)")
        b.text(f"  - equal to the impacting model through δ^{ORDER} ({label}): "
               + ", ".join(f"${k} = O(\\delta^{ORDER + 1})$" for k in eq[(phase, parity)]))
        pt = {delta: sp.Rational(1, 1000), eps: sp.Rational(3, 1000), m: 3 if parity == "odd" else 2}
        rows.append(compare(f"7.2.1 existence, {label}", P.eq133_136[(phase, parity)], graze, pt,
                            note="PWL itinerary condition v₃ > 0 from the δ-expansion of (151) the paper omits; "
                                 "the paper states it equals the impacting (133)-(136)"))
        rows[-1].printed = f"same as ({133 + [('in', 'odd'), ('in', 'even'), ('out', 'odd'), ('out', 'even')].index((phase, parity))}): ${sp.latex(P.eq133_136[(phase, parity)])}$"
    e2 = eps2_consistency(s0)
    for parity, r in sorted(e2.items()):
        imp_sin = PI.eps2_consistency()[parity]["sin"]
        assert sp.simplify(r["sin"] - imp_sin) == 0, (r["sin"], imp_sin)
        fold_eps = sp.expand(r["eps2_min"].subs(beta1, beta / delta) * delta**2)
        mod.add(f"fold_eps_{parity}", [delta, beta, m], fold_eps,
                f"Existence bound ε > … (cyclic fold, ε ~ δ²), m {parity}, PWL: eq. "
                f"({139 if parity == 'odd' else 140}), derived from (151) under (137).")
        b.formula(f"(138) from (151), m {parity}", r"\sin 2\pi\phi_0", r["sin"], note="identical to the impacting (138)")
        b.formula(f"({139 if parity == 'odd' else 140}) from (151), m {parity}", r"\epsilon_{min}", fold_eps)
        eqn = 139 if parity == "odd" else 140
        pt = {delta: sp.Rational(1, 1000), beta: sp.Rational(2, 1000), m: 3 if parity == "odd" else 2}
        rows.append(compare(f"7.2.1 fold, m {parity}", P.eq139 if parity == "odd" else P.eq140, fold_eps, pt,
                            note="consistency condition of (151) under ε = ε₂δ², β = β₁δ, κ = κ₁/δ² is the "
                                 "impacting (138) symbolically; the paper states the fold condition is identical"))
        rows[-1].printed = f"same as ({eqn})"
    for parity, r in e2.items():
        for phase, phi0 in PI.eps2_phases(r["sin"]).items():
            cs = {"phi": [phi0], "psi": [phi0 + m / 2], "sigma1": [sp.Integer(0), s0], "sigma2": [sp.Integer(0), s0],
                  **{f"v{i}": [sp.Integer(0), r[f"v{i}_1"]] for i in range(1, 5)}}
            for name in NAMES:
                mod.add(f"{name}_{phase}_{parity}_eps2_coeffs", [eps2, beta1, kappa1, m], cs[name],
                        f"Coefficients of δ⁰… of {name} ({phase}-phase, m {parity}) with ε = ε₂δ², β = β₁δ, "
                        f"κ = κ₁/δ² (eq. 137): leading order, φ₀ from (138).")
    b.errata += rows


def errata(Mono, Phi1, Phi2):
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
                        verdict="typo: σ in row 5 is σ₂ (so read, (151) agrees)",
                        note="rows of (151) with y_c(ψ + σ) read as y_c(ψ + σ₂), against the builder's residuals"))
    rows[-1].printed = "(151) as printed, σ read as σ₂"
    rows[-1].derived = "builder residuals of `Itinerary` (150)"
    rows[0].printed = "$\\Phi_1(\\phi+m-\\psi)\\Phi_2(\\sigma_2)\\Phi_1(\\psi-\\phi)\\Phi_2(\\sigma_1)$"
    rows[0].derived = "$\\Phi_1(\\phi+m-\\psi-\\sigma_2)\\Phi_2(\\sigma_2)\\Phi_1(\\psi-\\phi-\\sigma_1)\\Phi_2(\\sigma_1)$"
    rows[1].printed = rows[0].derived
    rows[1].derived = "`Itinerary.monodromy`"
    return rows + _audit_rows(pt)


def _audit_rows(pt):
    """(150), the stability sentence of 7.2.2 and the permanent-contact part of Fig. 17's caption."""
    legs = ITINERARY.legs
    printed = sp.Matrix([phi, phi + sigma1, psi, psi + sigma2, phi + m])
    derived = sp.Matrix([legs[0].start, legs[1].start, legs[2].start, legs[3].start, ITINERARY.end(3)])
    rows = [compare("(150)", printed, derived, pt,
                    note="leg start times of derive/p11_pwl.py ITINERARY, regimes "
                         + ", ".join(f"{leg.regime} from y = {sp.sstr(leg.y)}" for leg in legs)
                         + " — the four parts y_a…y_d as printed")]
    rows.append(not_checkable("7.2.2 prose: 'the same stability results … are still valid'",
                              "numerical simulations show the PWL stability equals the impacting one",
                              "a numerical claim; tests/test_p11_pwl.py::test_stability_matches_the_impacting_model "
                              "compares the multipliers of (152) corrected with those of (141)", "numerical claim"))
    # Fig. 17: the permanent contact solution, "a sinusoid of amplitude ε/(2κ) centred at y = β + 2πδ/κ".
    p17 = {delta: sp.Rational(1, 20000), eps: sp.Rational(1, 10000), beta: sp.Rational(6, 10000), kappa: 10**8}
    amp, off = M.silent_amplitude(), M.silent_offset()
    rows.append(compare("Fig. 17 caption: silent solution amplitude ε/(2κ)", eps / (2 * kappa), amp, p17,
                        verdict="agrees to leading order",
                        note=f"derived amplitude (21) {sp.sstr(amp)} = ε/(2κ)(1 + O(1/κ)); its mean is β + "
                             f"{sp.sstr(off)} as printed; it exists at Fig. 17's point: ε = 1e-4 < (22) = "
                             f"{sp.sstr(sp.N(M.silent_eps_max().subs(p17), 6))}"))
    return rows
