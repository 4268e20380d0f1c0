"""P(m,1,0) orbits of the piecewise-linear (PWL) contact model — paper section 6.2, eqs. (80)-(110).

One contact per period with y > β: a contact_plus leg entered at t = φ in (β, v_a)
for a time σ, then a freeplay leg from (φ + σ, β, −v_b) back to y = β at φ + m
(eqs. 82-84, 92-93). Everything below comes from that itinerary and derive/model.py:

* the contact-segment solution in the paper's global-time form (85)-(91), to check
  the printed a₁…a₄, λ₁,₂ (not to use them: the builder works in local time);
* the four gluing equations (83), (84), (92), (93) in x = (φ, σ, v_a, v_b);
* their δ-expansion under (80): ε = ε₁δ, β = β₁δ, κ = κ₁/δ², with σ = δ(σ₀ + σ₁δ + …)
  so that ωσ is O(1) while ω = √(2κ − δ²/4) ~ √(2κ₁)/δ — the series engine carries the
  δ⁻¹ of ω and the precision it costs (eqs. 94-103 and one order beyond);
* the monodromy A₂ = Φ₁(m − σ)Φ₂(σ) (6.2.2; the crossing saltations are the identity),
  its −1/+1 conditions (6.2.3) and the ε ~ δ² fold (109)-(110);
* the equivalence with the impacting model (104)-(108) as derived series, including
  the rate at which each difference vanishes as κ → ∞ at fixed δ.

Every printed formula of 6.2 is checked in :func:`errata` — symbolically where it is a
formula, by fitted log-log slopes against 50-digit roots of the exact gluing equations
where it is an order claim.
"""

from __future__ import annotations

import mpmath
import sympy as sp

from . import model as M
from . import p10_impact as PI
from .build import Build
from .emit import Module
from .errata import compare, order_claim
from .itinerary import Itinerary, Leg
from .series import Ansatz, Series, expand, solve_orders
from .stable import cancellation_free

delta, eps, beta, kappa, m, pi, t = M.delta, M.eps, M.beta, M.kappa, M.m, M.pi, M.t
phi, sigma, va, vb = sp.symbols("phi sigma va vb", real=True)
eps1, eps2, beta1, kappa1 = sp.symbols("epsilon1 epsilon2 beta1 kappa1", positive=True)
u = sp.Symbol("u", positive=True)  # κ₁^(−1/2), for the κ → ∞ limits (105)-(108)

#: Eqs. (82)-(84), (92)-(93): contact from (φ, β, v_a) for σ, freeplay from (φ+σ, β, −v_b).
ITINERARY = Itinerary("P(m,1,0) PWL", (Leg("contact_plus", phi, beta, va),
                                       Leg("freeplay", phi + sigma, beta, -vb)), (phi, sigma, va, vb))
UNKNOWNS = (phi, sigma, va, vb)
PARAMS = [delta, eps, beta, kappa, m]
SCALED = [eps1, beta1, kappa1, m]
#: (80): the one-small-parameter scaling of section 4, eqs. (26)-(28).
SCALING = {eps: eps1 * delta, beta: beta1 * delta, kappa: kappa1 / delta**2}

PRINTED_ORDER = 2  # (96)-(103) are printed to O(δ³), i.e. through δ²
ORDER = 3  # generated: one order beyond the print
NAMES = ("phi", "sigma", "va", "vb")


def _trig_reduce(e):
    return PI._trig_reduce(e)


# -- the contact segment, eqs. (85)-(91) --------------------------------------------------

def contact_global_form():
    """Solve (82) with y(φ) = β, y'(φ) = v_a in the global-time form of (85)-(91).

    y − β = a₁e^{λ₁t} + a₂e^{λ₂t} + a₃ cos 2πt + a₄ sin 2πt + c: λ₁,₂ are the roots of
    the characteristic polynomial of (46), a₃, a₄, c the periodic particular solution of
    derive/model.py (eq. 30), and a₁, a₂ follow from the two initial conditions.
    """
    lam = sp.Symbol("lambda")
    char = (lam * sp.eye(2) - M.companion("contact_plus")).det()
    lam1, lam2 = -delta / 2 + sp.I * M.omega_expr, -delta / 2 - sp.I * M.omega_expr
    for L in (lam1, lam2):
        assert sp.simplify(sp.expand(char.subs(lam, L))) == 0
    P = sp.expand(M.segment_flow("contact_plus").particular[0] - beta)
    a3, a4 = P.coeff(sp.cos(2 * pi * t)), P.coeff(sp.sin(2 * pi * t))
    c = sp.simplify(P.subs({sp.cos(2 * pi * t): 0, sp.sin(2 * pi * t): 0}))
    # The 2×2 system for (a₁, a₂) is solved on placeholders (E = e^{λφ}, p = P(φ), q = P'(φ)):
    # solving it with the exponentials and ω in place costs minutes of gcd work.
    A1, A2, L1, L2, E1, E2, p0, q0 = sp.symbols("A1 A2 L1 L2 E1 E2 p0 q0")
    sol = sp.solve([A1 * E1 + A2 * E2 + p0, L1 * A1 * E1 + L2 * A2 * E2 + q0 - va], [A1, A2], dict=True)[0]
    Pphi = P.subs(t, phi)
    back = {L1: lam1, L2: lam2, E1: sp.exp(lam1 * phi), E2: sp.exp(lam2 * phi), p0: Pphi, q0: P.diff(t).subs(t, phi)}
    a1, a2 = (sp.factor(sol[A]).subs(back) for A in (A1, A2))
    Y = a1 * sp.exp(lam1 * t) + a2 * sp.exp(lam2 * t) + P
    return dict(lam=(lam1, lam2), a1=a1, a2=a2, a3=sp.factor(a3), a4=sp.factor(a4), c=c, y=Y)


def crossing_saltations_are_identity():
    """Eq. (49) with g = id at both crossings: f_in = f_out on y = β (2κ(y − β) = 0 there)."""
    for D in ITINERARY.saltations:
        assert D == sp.eye(2), D
    return True


# -- the δ-expansion, eqs. (94)-(103) -------------------------------------------------------

def sigma0() -> sp.Expr:
    """Leading contact time σ₀: σ = σ₀δ + …, the first return of the unforced contact flow.

    The contact time of one unforced PWL contact (eq. 34, derived exactly in
    derive/model.py as π/ω) under κ = κ₁/δ². It is the smallest positive zero of the
    δ² coefficient of (83), checked in :func:`_check_sigma0`.
    """
    tc, _ = M.restitution_estimate()
    ser = expand(tc, {delta: Series.var(), kappa: Series([kappa1], -2)}, 3)
    assert ser.val == 1
    return sp.simplify(ser.coeff(1))


def _check_sigma0(s0):
    """The δ² coefficient of (83) with σ = sδ, v_a = a₁δ is a₁ sin(√(2κ₁)s)/√(2κ₁).

    (Higher ansatz terms enter (83) only from δ³ on, so the truncated ansatz is exact here.)
    """
    s, a1 = sp.symbols("s a1", positive=True)
    env = {delta: Series.var(), **{p: expand(f, {delta: Series.var()}, 6) for p, f in SCALING.items()},
           phi: Series([sp.Symbol("phi_0")]), sigma: Series([s], 1), va: Series([a1], 1), vb: Series([a1], 1)}
    c2 = sp.simplify(expand(ITINERARY.residuals[0], env, 5).coeff(2))
    zeros = [z for z in sp.solve(c2, s) if z.is_positive]
    assert zeros and sp.simplify(min(zeros, key=lambda z: float(z.subs(kappa1, 1))) - s0) == 0, (c2, zeros)
    return c2


def _ansatz(s0):
    return [Ansatz(phi, 0), Ansatz(sigma, 1, fixed={1: s0}), Ansatz(va, 0), Ansatz(vb, 0)]


def expansions(order=ORDER, scaling=SCALING):
    """(94)-(103) and beyond: φ, σ, v_a, v_b as series in δ, both branches, keyed by phase."""
    s0 = sigma0()
    branches = solve_orders(ITINERARY.residuals, _ansatz(s0), scaling, delta, order)
    out = {}
    for b in branches:
        # in-phase: φ₀ near 0; out-of-phase: φ₀ near ½ (section 5.1).
        out["in" if b[sp.Symbol("phi_0")] == 0 else "out"] = b
    assert set(out) == {"in", "out"}, out
    return out, s0


PHI0 = sp.Symbol("phi_0")  # the leading phase, as named by the ansatz


def fold_expansion(order=ORDER):
    """6.2.3 (3): the ε ~ δ² orbit, parametrised by its phase φ ≡ φ₀ instead of by ε.

    With ε = ε₂δ² the phase equation becomes sin 2πφ₀ = F(ε₂) (eq. 109), and solving
    for φ₀ drags arcsin and √(9ε₂² − 4π⁴m⁴) into every later order (order 2 of that
    expansion did not finish in 300 s here). Taking φ₀ as the parameter and
    ε = ε₂δ² + ε₃δ³ + … as the unknown keeps cos 2πφ₀, sin 2πφ₀ as symbols and every
    order linear. The two phases of (109) are the two sides of the minimum of ε₂(φ₀).
    """
    s0 = sigma0()
    ans = [Ansatz(sigma, 1, fixed={1: s0}), Ansatz(va, 0), Ansatz(vb, 0), Ansatz(eps, 2)]
    br, = solve_orders(ITINERARY.residuals, ans, {beta: beta1 * delta, kappa: kappa1 / delta**2}, delta, order,
                       known={phi: Series([PHI0])})
    out = {}
    for name, sym, lead in (("sigma", sigma, 1), ("va", va, 0), ("vb", vb, 0), ("eps", eps, 2)):
        fixed = {1: s0} if name == "sigma" else {}
        out[name] = [sp.simplify(fixed[k]) if k in fixed else sp.factor(br.get(sp.Symbol(f"{sym.name}_{k}"), 0))
                     for k in range(order + 1)]
    return out


def fold_phases(e0):
    """Invert ε₂ = e₀(φ₀) for φ₀ in [0, ½]: the in-phase root below ¼, the out-of-phase above."""
    roots = sp.solve(sp.Eq(eps2, e0), PHI0)
    x = {r: float(r.subs({eps2: 100, m: 1})) for r in roots}
    inn = [r for r in roots if 0 <= x[r] < 0.25]
    out = [r for r in roots if 0.25 < x[r] <= 0.5]
    if not out:  # sympy returns one root of sin 2πφ₀ = c; the other is ½ − φ₀
        out = [sp.Rational(1, 2) - inn[0]]
    return {"in": sp.simplify(inn[0]), "out": sp.simplify(out[0])}


def fold_env(fb, s0, order=ORDER):
    env = {delta: Series.var(), beta: Series([beta1], 1), kappa: Series([kappa1], -2), phi: Series([PHI0])}
    env[sigma] = Series(fb["sigma"], 0, order + 1)
    env[va] = Series(fb["va"], 0, order + 1)
    env[vb] = Series(fb["vb"], 0, order + 1)
    env[eps] = Series(fb["eps"], 0, order + 1)
    return env


def coefficients(branch, name, s0, order=ORDER):
    """Coefficients of δ⁰…δ^order of one unknown on a branch (σ's δ⁰ is 0, its δ¹ is σ₀)."""
    fixed = {"sigma": {1: s0}}.get(name, {})
    return [sp.simplify(fixed[k]) if k in fixed else sp.factor(branch.get(sp.Symbol(f"{name}_{k}"), 0))
            for k in range(order + 1)]


def branch_env(branch, s0, scaling=SCALING, order=ORDER):
    env = {delta: Series.var(), **{p: expand(f, {delta: Series.var()}, order + 6) for p, f in scaling.items()}}
    for sym, name in zip(UNKNOWNS, NAMES):
        env[sym] = Series(coefficients(branch, name, s0, order), 0, order + 1)
    return env


def kappa_split(c):
    """c(κ₁) = c⁽⁰⁾ + c⁽¹⁾κ₁^(−1/2) + O(1/κ₁) as κ₁ → ∞: returns (c⁽⁰⁾, c⁽¹⁾)."""
    e = sp.cancel(sp.together(sp.sympify(c).subs(kappa1, u**-2)))
    ser = sp.series(e, u, 0, 2).removeO()
    assert not any(p.exp < 0 for p in ser.atoms(sp.Pow) if p.base == u), f"{c} grows as κ₁ → ∞"
    return sp.factor(ser.coeff(u, 0)), sp.factor(ser.coeff(u, 1))


def minimum_displacement(branch, s0, order=ORDER - 1):
    """The turning point of the freeplay leg and the grazing line β(δ), as (69)-(71) for the
    impacting model (:func:`derive.p10_impact.turning_point`): the leg from (φ + σ, β, −v_b)
    grazes y = −β when y(t̂) − β = −2β.

    Returns {parity: (t̂ coefficients, β coefficients)}. Section 6.2.1 states (citing [7])
    that this is the impacting condition to leading order; here it is derived, with its
    first κ correction.
    """
    def known_of(mm):
        return {sym: Series([c.subs(m, mm) for c in coefficients(branch, name, s0)], 0, ORDER + 1)
                for sym, name in zip(UNKNOWNS, NAMES)}
    tp = PI.turning_point(ITINERARY, 1, known_of, {eps: eps1 * delta, kappa: kappa1 / delta**2}, order)
    return {parity: (taus, [sp.factor(-c / 2) for c in dy]) for parity, (taus, dy) in tp.items()}


# -- exact roots (for the order claims) -----------------------------------------------------

class ExactRoots:
    """50-digit roots of the four exact gluing equations, seeded by the expansion."""

    def __init__(self, residuals, jac):
        args = list(UNKNOWNS) + PARAMS
        self.f = sp.lambdify(args, list(residuals), "mpmath")
        self.J = sp.lambdify(args, jac, "mpmath")

    def solve(self, seed, params, dps=50):
        with mpmath.workdps(dps + 15):
            p = [mpmath.mpf(x) if not isinstance(x, int) else x for x in params]
            f = lambda *x: self.f(*x, *p)
            J = lambda *x: self.J(*x, *p)
            x = mpmath.findroot(f, [mpmath.mpf(s) for s in seed], J=J, tol=mpmath.mpf(10) ** (-2 * dps))
            return [+x[i] for i in range(4)]


def slope(ds, errs):
    """Least-squares slope of log|err| against log δ."""
    xs = [mpmath.log(d) for d in ds]
    ys = [mpmath.log(abs(e)) for e in errs]
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    return float(sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs))


def numeric_study(ex, s0, roots, imp_roots, e1=2, k1=10, mv=1, b1=2, exps=(2, 2.5, 3, 3.5, 4)):
    """Exact roots at δ = 10^(−exps), ε = ε₁δ, β = β₁δ, κ = κ₁/δ² for both phases; and the
    exact impacting orbit (φ^imp, v^imp) at the same (δ, ε)."""
    out = {}
    pt = {eps1: e1, kappa1: k1, m: mv, beta1: b1}
    with mpmath.workdps(65):
        ds = [mpmath.mpf(10) ** (-mpmath.mpf(e)) for e in exps]
        for phase, br in ex.items():
            cs = {n: [mpmath.mpf(sp.N(c.subs(pt), 70)) for c in coefficients(br, n, s0)] for n in NAMES}
            exact, imp = [], []
            for d in ds:
                seed = [sum(c * d**k for k, c in enumerate(cs[n])) for n in NAMES]
                exact.append(roots.solve(seed, [d, e1 * d, b1 * d, k1 / d**2, mv]))
                imp.append(imp_roots(phase, d, e1 * d, mv))
            out[phase] = dict(ds=ds, coeffs=cs, exact=exact, imp=imp)
    return out, pt


# -- emission ---------------------------------------------------------------------------------

def build() -> Build:
    b = Build()
    mod = Module("p10_pwl", "P(m,1,0) orbits, PWL contact model: paper section 6.2", "p10_pwl.py")
    mod.constants.update(FAMILY="P10", MODEL="pwl", UNKNOWNS=NAMES, ORDER=ORDER,
                         LEG_REGIMES=("contact_plus", "freeplay"), PHASES=("in", "out"),
                         SCALED_ARGS=("epsilon1", "beta1", "kappa1", "m"), PRINTED_ORDER=PRINTED_ORDER)
    mod.describe(ITINERARY, "P({m},1,0)", "6.2", absent=PI.ABSENT, equivalence={
        "speed jump": "O(δ³), eq. (104)",
        "speed": "→ 0 as κ → ∞, eq. (105); O(δ²) at κ = κ₁/δ²",
        "mid-contact": "O(δ²), eqs. (106)-(107)",
        "duration": "→ 0 as κ → ∞, eq. (108); π/√(2κ) = {sigma0} to leading order"})
    b.heading("P(m,1,0), PWL contact model (section 6.2)")
    R = ITINERARY.residuals
    X = list(UNKNOWNS)
    # Contact residuals (83)-(84): expanded, so that the entry y = β cancels the β of the
    # particular solution symbolically (left as (βκ + 2πδ)/κ − β, float64 loses ulp(β)
    # against 2πδ/κ ~ δ³: 10⁻²¹ of error on a 10⁻²⁵ residual at δ = 10⁻⁵). The freeplay
    # ones (92)-(93) cancel like (55)-(56) of the impacting model: the same rewriting.
    R_emit = [sp.expand(R[0]), sp.expand(R[1])] + [cancellation_free(_trig_reduce(r), {delta}) for r in R[2:]]
    assert not any(r.has(beta) for r in R_emit[:2])
    mod.add("residuals", X + PARAMS, R_emit,
            "Gluing residuals (83), (84), (92), (93): y(φ+σ) − β, y'(φ+σ) + v_b, y(φ+m) − β, y'(φ+m) − v_a.",
            optimise=False)
    J = sp.Matrix(R).jacobian(X)
    mod.add("jacobian", X + PARAMS, J, "∂(residuals)/∂(φ, σ, v_a, v_b), row-major.")
    legs = []
    for i, leg in enumerate(ITINERARY.legs):
        legs += [leg.start, leg.y, leg.v, ITINERARY.duration(i)]
    mod.add("legs", X + PARAMS, legs, "Per leg: entry time, entry y, entry y', duration (flattened).")

    crossing_saltations_are_identity()
    Mono = ITINERARY.monodromy
    Phi1 = M.segment_flow("freeplay").jacobian
    Phi2 = M.segment_flow("contact_plus").jacobian
    assert (Mono - Phi1.subs(M.s, m - sigma) * Phi2.subs(M.s, sigma)).applyfunc(sp.expand) == sp.zeros(2, 2)
    mod.add("monodromy", X + PARAMS, Mono,
            "Monodromy A₂ = Φ₁(m − σ)Φ₂(σ) from contact entry (6.2.2; crossing saltations are I), row-major.")
    tr = Mono.trace()
    det = sp.simplify(sp.simplify(Phi1.det()).subs(M.s, m - sigma) * sp.simplify(Phi2.det()).subs(M.s, sigma))
    mod.add("fold_condition", X + PARAMS, tr - 1 - det, "tr − (1 + det): zero at a multiplier +1, 6.2.3 (3).")
    mod.add("pd_condition", X + PARAMS, tr + 1 + det, "tr + (1 + det): zero at a multiplier −1, 6.2.3 (2).")
    b.formula("6.2.2 monodromy", "A_2", r"\Phi_1(m-\sigma)\,\Phi_2(\sigma)",
              note="crossing saltations of eq. (49) with g = id are the identity (vector fields agree on y = β)")
    b.formula("6.2.3 (1)", r"\det A_2", det)

    # Contact segment in the paper's form (85)-(91).
    cg = contact_global_form()
    for k, eq in (("a3", 90), ("a4", 91)):
        mod.add(f"contact_{k}", [delta, eps, kappa], cg[k], f"{k} of the contact solution (85): eq. ({eq}) as derived.")
    b.formula("(87)", r"\lambda_{1,2}", sp.Matrix(cg["lam"]))
    b.formula("(88)", "a_1", cg["a1"])
    b.formula("(89)", "a_2", cg["a2"])
    b.formula("(90)", "a_3", cg["a3"])
    b.formula("(91)", "a_4", cg["a4"])

    # δ-expansions (94)-(103) and one order beyond.
    s0 = sigma0()
    _check_sigma0(s0)
    ex, _ = expansions()
    b.formula("σ₀", r"\sigma/\delta\,|_{\delta\to0}", s0, note="first return of the unforced contact flow, cf. (34)")
    imp = PI.expansions(ORDER)
    cs = {ph: {n: coefficients(br, n, s0) for n in NAMES} for ph, br in ex.items()}
    for phase in ("in", "out"):
        c = cs[phase]
        for n in NAMES:
            mod.add(f"{n}_{phase}_coeffs", SCALED, c[n],
                    f"Coefficients of δ⁰…δ^{ORDER} of {n} ({phase}-phase), ε = ε₁δ, β = β₁δ, κ = κ₁/δ²: "
                    f"eqs. (96)-(103) and one order beyond.")
            b.formula(f"(96)-(103) {phase}-phase", n, sum(ck * delta**k for k, ck in enumerate(c[n])) + sp.O(delta ** (ORDER + 1)))
        # Equivalence statements (104)-(108) as derived series.
        phi_imp = PI.coefficients(imp[phase], "phi", ORDER)
        v_imp = PI.coefficients(imp[phase], "v", ORDER)
        d = {"va_minus_vb": [sp.factor(a - bb) for a, bb in zip(c["va"], c["vb"])],
             "midcontact": [sp.factor(p + s / 2) for p, s in zip(c["phi"], c["sigma"])]}
        d["midcontact_minus_impact"] = [sp.factor(x - y) for x, y in zip(d["midcontact"], phi_imp)]
        d["va_minus_impact"] = [sp.factor(x - y) for x, y in zip(c["va"], v_imp)]
        d["vb_minus_impact"] = [sp.factor(x - y) for x, y in zip(c["vb"], v_imp)]
        for name in ("va_minus_vb", "midcontact", "midcontact_minus_impact"):
            mod.add(f"{name}_{phase}_coeffs", SCALED, d[name],
                    f"Coefficients of δ⁰…δ^{ORDER} of {name.replace('_', ' ')} ({phase}-phase): eqs. (104), (106)-(107).")
            b.formula(f"(104)-(107) {phase}-phase", name.replace("_", r"\_"),
                      sum(ck * delta**k for k, ck in enumerate(d[name])) + sp.O(delta ** (ORDER + 1)))
        # κ → ∞ at fixed δ: κ₁ = κδ², so a term c⁽¹⁾κ₁^(−1/2)δᵏ is c⁽¹⁾κ^(−1/2)δ^(k−1).
        rates = {}
        for name, series in (("va_minus_impact", d["va_minus_impact"]), ("vb_minus_impact", d["vb_minus_impact"]),
                             ("va_minus_vb", d["va_minus_vb"]),
                             ("midcontact_minus_impact", d["midcontact_minus_impact"]), ("sigma", c["sigma"])):
            split = [kappa_split(ck) for ck in series]
            assert all(c0 == 0 for c0, _ in split), (name, split)  # (105)-(108): the limits are the impact values
            lead = [c1 for _, c1 in split]
            rates[name] = lead
            mod.add(f"{name}_kappa_{phase}_coeffs", [eps1, m], lead,
                    f"κ → ∞ at fixed δ ({phase}-phase): {name.replace('_', ' ')} ≈ κ^(−1/2) Σₖ cₖ δ^(k−1), "
                    f"cₖ for k = 0…{ORDER}; derived from the δ-series, eqs. (105)-(108).")
            b.formula(f"(105)-(108) κ → ∞, {phase}-phase", name.replace("_", r"\_") + r"\cdot\sqrt{\kappa}",
                      sum(ck * delta ** (k - 1) for k, ck in enumerate(lead)) + sp.O(delta**ORDER))
        ex[phase]["_d"], ex[phase]["_rates"] = d, rates
        # Multipliers: tr A₂ as a series on the branch (det A₂ = e^(−δm) exactly).
        env = branch_env(ex[phase], s0)
        trs = expand(tr, env, ORDER + 2)  # 1/δ factors of Φ₁ and ω cost two orders
        nt = min(ORDER - 1, int(trs.prec))
        tcs = [sp.factor(trs.coeff(k)) for k in range(nt)]
        mod.add(f"trace_{phase}_coeffs", SCALED, tcs,
                f"Coefficients of δ⁰…δ^{nt - 1} of tr A₂ on the {phase}-phase orbit (ε = ε₁δ, κ = κ₁/δ²).")
        b.formula(f"6.2.2 tr A₂, {phase}-phase", r"\mathrm{tr}\,A_2", sum(ck * delta**k for k, ck in enumerate(tcs)) + sp.O(delta**nt))
        ex[phase]["_trace"] = tcs
        # Grazing of y = −β by the freeplay leg (6.2.1, 6.2.3): same contract as p10_impact.
        graze = minimum_displacement(ex[phase], s0)
        imp_graze = PI.minimum_displacement(imp[phase])
        for parity, (taus, betas) in sorted(graze.items()):
            mod.add(f"graze_beta_{phase}_{parity}_coeffs", [eps1, kappa1, m], betas,
                    f"β at which the {phase}-phase orbit (m {parity}) grazes y = −β: coefficients of "
                    f"δ⁰…δ^{ORDER - 1} with ε = ε₁δ, κ = κ₁/δ²; the PWL counterpart of (70)-(71).")
            mod.add(f"turning_time_{phase}_{parity}_coeffs", [eps1, kappa1, m], taus,
                    f"Local time of the minimum of y on the freeplay leg (m {parity}), coefficients of "
                    f"δ⁰…δ^{ORDER - 1}: the PWL counterpart of (69).")
            line = sum(c * delta**k for k, c in enumerate(betas))
            b.formula(f"grazing, {phase}-phase, m {parity}", r"\beta_{graze}",
                      line.subs({eps1: eps / delta, kappa1: kappa * delta**2}) + sp.O(delta ** ORDER),
                      note="the impacting (70)-(71) as derived plus the contact-time correction")
            ib = [-c / 2 for c in imp_graze[parity][1]]
            diff = [sp.factor(x - y) for x, y in zip(betas, ib)]
            assert diff[0] == diff[1] == 0, diff  # leading order: the impacting line (6.2.1)
            split = [kappa_split(c) for c in diff]
            assert all(c0 == 0 for c0, _ in split), split  # → the impacting line as κ → ∞
            ex[phase].setdefault("_graze", {})[parity] = (betas, diff)

    # 6.2.3 (2): multiplier −1 on the ε ~ δ branches, leading order.
    pd_eps1 = {ph: sp.solve(sp.factor(ex[ph]["_trace"][0] + 2), eps1) for ph in ("in", "out")}
    fold_eps1 = {ph: sp.solve(sp.factor(ex[ph]["_trace"][0] - 2), eps1) for ph in ("in", "out")}
    b.formula("6.2.3 (2) multiplier −1, leading order", r"\epsilon_1", sp.Matrix(pd_eps1["out"]),
              note=f"in-phase: {pd_eps1['in']}; multiplier +1 with ε ~ δ: in {fold_eps1['in']}, out {fold_eps1['out']}")

    # 6.2.3 (3): ε = ε₂δ², eqs. (109)-(110), on the branch parametrised by its phase.
    fb = fold_expansion()
    e0 = fb["eps"][2]
    phi0_f = fold_phases(e0)
    env = fold_env(fb, s0)
    fold_s = expand(tr - 1 - det, env, ORDER + 2)
    k0 = min(k for k in range(int(fold_s.prec)) if sp.simplify(fold_s.coeff(k)) != 0)
    fold_lead = sp.factor(sp.simplify(fold_s.coeff(k0)))
    # tan → sin/cos so that the zeros of a cotangent are zeros of a numerator.
    num = sp.numer(sp.together(fold_lead.replace(sp.tan, lambda a: sp.sin(a) / sp.cos(a))))
    phi0_fold = sorted(z for z in sp.solve(num, PHI0) if 0 <= z <= sp.Rational(1, 2))
    eps2_fold = sorted({sp.simplify(e0.subs(PHI0, z)) for z in phi0_fold}, key=sp.default_sort_key)
    assert len(eps2_fold) == 1, eps2_fold
    for ph in ("in", "out"):
        mod.add(f"fold_phi0_{ph}", [eps2, m], phi0_f[ph],
                f"Leading φ of the {ph}-phase orbit with ε = ε₂δ²: eq. (109).")
    mod.add("fold_eps2_of_phase", [PHI0, m], e0,
            "ε/δ² at leading order on the ε ~ δ² orbit of phase φ₀ (the branch parametrised by φ₀), cf. (109).")
    mod.add("fold_eps2", [m], eps2_fold[0], "Multiplier +1 with ε = ε₂δ² at leading order: ε₂ of eq. (110).")
    b.formula("(109) branch", r"\epsilon/\delta^2", e0 + sp.O(delta), note="on the orbit of leading phase φ₀")
    b.formula("(109)", r"\phi_0\,|_{\epsilon=\epsilon_2\delta^2}", sp.Matrix([phi0_f["in"], phi0_f["out"]]))
    b.formula("(110)", r"\epsilon_2^{fold}", eps2_fold[0],
              note=f"leading term δ^{k0} of tr A₂ − 1 − det A₂ on the branch: ${sp.latex(fold_lead)}$, "
                   f"zero at φ₀ = {phi0_fold}, where also dε₂/dφ₀ = {sp.sstr(sp.simplify(e0.diff(PHI0)))} vanishes")
    b.modules.append(mod)
    b.errata += errata(ex, cs, s0, cg, R, J, Mono, det, imp, pd_eps1, fold_eps1, phi0_f, eps2_fold, fold_lead)
    return b


# -- errata ------------------------------------------------------------------------------------

def _impact_roots():
    """Exact impacting P(m,1,0) orbit by findroot on (55)-(56), seeded by (66)."""
    Rimp = PI.ITINERARY.residuals
    f = sp.lambdify([PI.phi, PI.v, delta, eps, beta, m], list(Rimp), "mpmath")
    ex = PI.expansions(2)
    seeds = {ph: [sp.lambdify([eps1, m, delta], sum(c * delta**k for k, c in enumerate(PI.coefficients(ex[ph], n, 2))))
                  for n in ("phi", "v")] for ph in ex}

    def solve(phase, d, e, mv):
        x0 = [s(e / d, mv, d) for s in seeds[phase]]
        x = mpmath.findroot(lambda p, v: f(p, v, d, e, 0, mv), x0, tol=mpmath.mpf(10) ** -100)
        return [+x[0], +x[1]]
    return solve


def _fmt_slope(s):
    return f"{s:.2f}"


def errata(ex, cs, s0, cg, R, J, Mono, det, imp, pd_eps1, fold_eps1, phi0_f, eps2_fold, fold_lead):
    from . import paper as P
    rows = []
    # Contact segment (85)-(91) at a generic point (not on an orbit: the formulas are identities).
    ptc = {delta: sp.Rational(1, 1000), eps: sp.Rational(3, 1000), beta: sp.Rational(6, 10000), kappa: 10**7,
           m: 2, phi: sp.Rational(1, 10), sigma: sp.Rational(7, 10000), va: sp.Rational(1, 80), vb: sp.Rational(1, 81)}
    lam = cg["lam"]
    rows.append(compare("(87)", sp.Matrix(P.eq87), sp.Matrix(lam), ptc))
    rows.append(compare("(90)", P.eq90(), cg["a3"], ptc, verdict="typo: sign of 2π²",
                        note="derived a₃ is the cos 2πt coefficient of the particular solution (30): "
                             "ε(κ − 2π²)/(2((κ − 2π²)² + π²δ²))"))
    rows.append(compare("(90) read with κ − 2π²", P.eq90(-1), cg["a3"], ptc,
                        note="both 2π² terms of (90) with the sign flipped; agrees with (30)"))
    rows.append(compare("(91)", P.eq91(), cg["a4"], ptc, verdict="typo: sign of 4π²κ"))
    rows.append(compare("(91) read with −4π²κ", P.eq91(-1), cg["a4"], ptc))
    a1p, a2p = P.eq88(P.eq90(), P.eq91()), P.eq89(P.eq90(), P.eq91())
    rows.append(compare("(88)", a1p, cg["a1"], ptc, verdict="typo: e^{λ₁φ} should be e^{−λ₁φ}; constant term",
                        note="see the next rows for which changes make it agree"))
    rows.append(compare("(89)", a2p, cg["a2"], ptc, verdict="typo: e^{λ₂φ} should be e^{−λ₂φ}; constant term"))
    l1, l2 = lam
    cpos = 2 * pi * delta / kappa  # the constant part c of y − β on the contact leg (eq. 30)
    for lbl, kw1, kw2 in (
        ("(88)-(89) with e^{−λφ} and derived a₃, a₄", dict(exp_sign=-1), dict(exp_sign=-1)),
        ("(88)-(89) with e^{−λφ}, derived a₃, a₄ and constant λ₂c + v_a / −λ₁c − v_a",
         dict(exp_sign=-1, const=l2 * cpos + va), dict(exp_sign=-1, const=-l1 * cpos - va)),
    ):
        a1r = P.eq88(cg["a3"], cg["a4"], lam, **kw1)
        a2r = P.eq89(cg["a3"], cg["a4"], lam, **kw2)
        rows.append(compare(lbl, sp.Matrix([a1r, a2r]), sp.Matrix([cg["a1"], cg["a2"]]), ptc,
                            note="c = 2πδ/κ is the constant of (30); printed has −βλ₂ − v_b (resp. βλ₁ + v_b)"
                            if "constant" in lbl else "exponent fixed only: the bracket is still wrong"))
    r85 = P.eq85_86(a1p, a2p, P.eq90(), P.eq91())
    rows.append(compare("(85)-(86) with printed a₁…a₄", sp.Matrix(r85), sp.Matrix(R[:2]), ptc,
                        verdict="differs (through (88)-(91))"))
    rg = P.eq85_86(cg["a1"], cg["a2"], cg["a3"], cg["a4"], lam)
    rows.append(compare("(85)-(86) with derived a₁…a₄", sp.Matrix(rg), sp.Matrix(R[:2]), ptc,
                        note="global-time form ≡ the itinerary builder's local-time (83)-(84)"))

    # (94)-(95): the δ⁰, δ¹ coefficients of f with the ansatz (81), σ = σ₀δ + ….
    env = {delta: Series.var(), **{p: expand(f, {delta: Series.var()}, 6) for p, f in SCALING.items()}}
    for a in _ansatz(s0):
        env[a.symbol] = a.series(4)
    fs = [expand(r, env, 5) for r in R]  # two orders go to the δ⁻¹ of ω and of Φ₁
    f0 = sp.Matrix([s.coeff(0) for s in fs])
    f1 = sp.Matrix([sp.simplify(s.coeff(1).subs({sp.Symbol("va_0"): 0, sp.Symbol("vb_0"): 0})) for s in fs])
    pt9 = {sp.Symbol("va_0"): sp.Rational(3, 7), sp.Symbol("vb_0"): sp.Rational(2, 9), sp.Symbol("va_1"): 5,
           sp.Symbol("vb_1"): 7, sp.Symbol("phi_0"): sp.Rational(1, 10), eps1: 2, kappa1: 10, m: 3,
           sp.Symbol("phi_1"): sp.Rational(1, 3), sp.Symbol("sigma_2"): sp.Rational(1, 5)}
    rows.append(compare("(94)", P.eq94, f0, pt9, note="rows (83), (84), (92), (93); σ₀ = π/√(2κ₁) makes cos ωσ = −1"))
    rows.append(compare("(95)", P.eq95(), f1, pt9, verdict="typo: sign of ε₁ sin 2πφ₀",
                        note="with v_a0 = v_b0 = 0 from (94); row (92) is (m/2π)(4π²m − 2πv_b1 − ε₁ sin 2πφ₀): "
                             "the forcing integrated twice over the freeplay leg gives −εm sin(2πφ)/(2π); "
                             "the conclusion φ₀ ∈ {0, ½} is unaffected"))
    rows.append(compare("(95) read with −ε₁ sin 2πφ₀", P.eq95(-1), f1, pt9))

    # (96)-(103) at a point, through the printed order.
    pt = {delta: sp.Rational(1, 1000), eps: sp.Rational(2, 1000), kappa: 10**7, m: 2}
    back = {eps1: eps / delta, kappa1: kappa * delta**2}
    trunc = lambda c, n=PRINTED_ORDER: sum(c[k] * delta**k for k in range(n + 1)).subs(back)
    printed = {("in", "va"): P.eq96, ("in", "vb"): P.eq97, ("in", "phi"): P.eq98, ("in", "sigma"): P.eq99,
               ("out", "va"): P.eq100, ("out", "vb"): P.eq101, ("out", "phi"): P.eq102, ("out", "sigma"): P.eq103}
    terms = {("in", "va"): P.eq96_terms, ("in", "vb"): P.eq97_terms, ("in", "phi"): P.eq98_terms,
             ("in", "sigma"): P.eq99_terms, ("out", "va"): P.eq100_terms, ("out", "vb"): P.eq101_terms,
             ("out", "phi"): P.eq102_terms, ("out", "sigma"): P.eq103_terms}
    label = {("in", "va"): "(96)", ("in", "vb"): "(97)", ("in", "phi"): "(98)", ("in", "sigma"): "(99)",
             ("out", "va"): "(100)", ("out", "vb"): "(101)", ("out", "phi"): "(102)", ("out", "sigma"): "(103)"}
    for key in printed:
        ph, n = key
        nxt = sp.factor(cs[ph][n][PRINTED_ORDER + 1])
        rows.append(compare(label[key], printed[key], trunc(cs[ph][n]), pt,
                            note=f"derived through δ² with ε = ε₁δ, κ = κ₁/δ²; next term δ³·({sp.sstr(nxt)})"))

    # Order claims against exact 50-digit roots.
    roots = ExactRoots(R, J)
    study, spt = numeric_study(ex, s0, roots, _impact_roots())
    where = (f"ε₁={spt[eps1]}, κ₁={spt[kappa1]}, m={spt[m]}, β₁={spt[beta1]}, δ = 10^-2 … 10^-4 "
             f"(5 points), exact roots of (83)-(93) by mpmath.findroot at 50 digits")
    fit = {}
    for ph, st in study.items():
        ds = st["ds"]
        for i, n in enumerate(NAMES):
            ex_n = [x[i] for x in st["exact"]]
            c = st["coeffs"][n]
            for k in range(ORDER + 1):
                errs = [e - sum(c[j] * d**j for j in range(k + 1)) for e, d in zip(ex_n, ds)]
                fit[ph, n, k] = slope(ds, errs)
            f_pr = sp.lambdify([delta, eps, kappa, m], terms[ph, n], "mpmath")
            per = []
            with mpmath.workdps(60):
                vals = [f_pr(d, spt[eps1] * d, spt[kappa1] / d**2, spt[m]) for d in ds]
                whole = slope(ds, [e - sum(v) for e, v in zip(ex_n, vals)])
                c3 = c[PRINTED_ORDER + 1]
                for j, term in enumerate(terms[ph, n]):
                    # Drop one printed term: the error then shows that term's own order. The
                    # derived δ³ term is taken off too, so a small O(δ²) term is not masked by it.
                    per.append(slope(ds, [e - sum(v) + v[j] - c3 * d**3 for e, v, d in zip(ex_n, vals, ds)]))
            tl = "; ".join(f"{sp.sstr(tm)} → order {_fmt_slope(sl)}" for tm, sl in zip(terms[ph, n], per))
            tl += " (exact − printed + term − derived δ³ term)"
            rows.append(order_claim(
                f"{label[ph, n]} order", f"error O(δ³)", f"fitted order {_fmt_slope(whole)}",
                f"{where}: |exact − printed| has log-log slope {_fmt_slope(whole)}; dropping each printed term "
                f"(the error then has that term's order): {tl}; derived truncations through δ⁰…δ^{ORDER} "
                f"have slopes " + ", ".join(_fmt_slope(fit[ph, n, k]) for k in range(ORDER + 1)),
                "agrees" if abs(whole - 3) < 0.3 else "differs"))
        # (104): v_a − v_b; (107): φ + σ/2 − φ^imp; (105), (108) vs κ at fixed δ are in the tests.
        dv = [x[2] - x[3] for x in st["exact"]]
        dm = [x[0] + x[1] / 2 - im[0] for x, im in zip(st["exact"], st["imp"])]
        st["fit104"], st["fit107"] = slope(ds, dv), slope(ds, dm)
    d_in, d_out = ex["in"]["_d"], ex["out"]["_d"]
    rows.append(order_claim("(104)", "v_a − v_b = O(δ³)",
                            f"δ³·({sp.sstr(d_in['va_minus_vb'][3])}) (in); δ³·({sp.sstr(d_out['va_minus_vb'][3])}) (out)",
                            f"{where}: fitted orders {_fmt_slope(study['in']['fit104'])} (in), "
                            f"{_fmt_slope(study['out']['fit104'])} (out); derived coefficients of δ⁰…δ² vanish",
                            "agrees" if all(abs(study[p]['fit104'] - 3) < 0.3 for p in study) else "differs"))
    rv = ex["in"]["_rates"]
    rows.append(order_claim("(105)", "v_a, v_b → 2πδm as κ → ∞",
                            "every δ-coefficient of v_a − 2πδm, v_b − 2πδm → 0 as κ₁ → ∞; "
                            f"v_a − 2πδm ≈ κ^(−1/2)({sp.sstr(sum(c * delta**(k - 1) for k, c in enumerate(rv['va_minus_impact'])))})",
                            "derived by κ₁ = u⁻², series in u; rate κ^(−1/2) at fixed δ fitted in "
                            "tests/test_p10_pwl.py::test_equivalence_with_impacting_model",
                            "agrees"))
    mid = {ph: sum(ex[ph]["_d"]["midcontact"][k] * delta**k for k in range(PRINTED_ORDER + 1)).subs(back)
           for ph in ("in", "out")}
    ev106 = {}
    for ph, pr in (("in", P.eq106_in), ("out", P.eq106_out)):
        st = study[ph]
        f_pr = sp.lambdify([delta, eps, kappa, m], pr, "mpmath")
        ex_mid = [x[0] + x[1] / 2 for x in st["exact"]]
        with mpmath.workdps(60):
            sl = slope(st["ds"], [e - f_pr(d, spt[eps1] * d, spt[kappa1] / d**2, spt[m])
                                  for e, d in zip(ex_mid, st["ds"])])
            d, (x, im) = st["ds"][-1], (st["exact"][-1], st["imp"][-1])
            c2 = (x[0] + x[1] / 2 - im[0]) / d**2
        ev106[ph] = (f"{where}: |exact − printed (106)| has fitted order {_fmt_slope(sl)} (claimed 3); "
                     f"exact (φ + σ/2 − φ^imp)/δ² at δ = 10^-4 is {mpmath.nstr(c2, 8)}, derived coefficient "
                     f"{mpmath.nstr(sp.N(ex[ph]['_d']['midcontact_minus_impact'][2].subs(spt), 10), 8)}")
    rows.append(compare("(106) in-phase", P.eq106_in, mid["in"], pt,
                        verdict="typo: sign of π²mδ²/(2ε√(2κ))",
                        note=f"derived δ² coefficient of φ + σ/2 is {sp.sstr(d_in['midcontact'][2])} (= φ₂ + σ₂/2 of "
                             f"(98)-(99), whose φ term has the minus sign); {ev106['in']}"))
    rows.append(compare("(106) out-of-phase", P.eq106_out, mid["out"], pt,
                        verdict="typo: signs of δ/(4π²) and π²mδ²/(2ε√(2κ))",
                        note=f"derived: 1/2 − πm²δ²/(3ε) − δ/(4π²) + ({sp.sstr(d_out['midcontact'][2])})δ²; "
                             f"the δ/(4π²) sign must match (66) out-of-phase and (102); {ev106['out']}"))
    rows.append(order_claim("(107)", "φ + σ/2 = φ^imp + O(δ²)",
                            f"difference δ²·({sp.sstr(d_in['midcontact_minus_impact'][2])}) (in), "
                            f"δ²·({sp.sstr(d_out['midcontact_minus_impact'][2])}) (out)",
                            f"{where}, φ^imp from (55)-(56) exactly: fitted orders {_fmt_slope(study['in']['fit107'])} "
                            f"(in), {_fmt_slope(study['out']['fit107'])} (out)",
                            "agrees" if all(abs(study[p]['fit107'] - 2) < 0.3 for p in study) else "differs"))
    rows.append(order_claim("(108)", "σ → 0 as κ → ∞",
                            f"σ ≈ κ^(−1/2)({sp.sstr(sum(c * delta**(k - 1) for k, c in enumerate(rv['sigma'])))})",
                            "derived by κ₁ = u⁻²; the leading term is π/√(2κ), the contact time (34)", "agrees"))

    # 6.2.2-6.2.3: A₂, det, −1 and +1 conditions.
    ptA = {**ptc, sigma: sp.Rational(7, 10000)}
    rows.append(compare("6.2.2 A₂ = Φ₁(m − σ)Φ₂(σ)", P.eq_A2, Mono, ptA,
                        note="printed Φ₁ (45) and Φ₂ (47)-(48) against the itinerary builder's product"))
    rows.append(compare("6.2.3 case 1: det A₂", P.eq_detA2, det, ptA))
    T0 = {ph: ex[ph]["_trace"][0] for ph in ("in", "out")}
    rows.append(order_claim("6.2.2 stability", "out-of-phase stable, in-phase unstable (numerically)",
                            f"tr A₂ = {sp.sstr(T0['in'])} + O(δ) (in), {sp.sstr(T0['out'])} + O(δ) (out); det = e^(−δm)",
                            "in-phase: tr > 2 for ε₁ > 0, a real multiplier > 1; out-of-phase: |tr| < 2 for "
                            "0 < ε₁ < 4π, a complex pair of modulus e^(−δm/2); same leading traces as (72); "
                            "iteration of the exact flow in tests/test_p10_pwl.py::test_in_phase_orbit_is_unstable_by_iteration "
                            "and ::test_out_of_phase_orbit_is_stable_by_iteration", "agrees"))
    for phase in ("in", "out"):
        for parity, (betas, diff) in sorted(ex[phase]["_graze"].items()):
            rows.append(order_claim(
                f"6.2.1 itinerary, {phase}-phase, m {parity}",
                "the condition y > −β is 'the same to leading order' as the impacting one (stated, not shown; [7])",
                f"β_graze^PWL − β_graze^imp = "
                f"{sp.sstr(sp.simplify(sum(c * delta**k for k, c in enumerate(diff)).subs(kappa1, kappa * delta**2)))}"
                " + O(δ³) (derived with ε = ε₁δ, κ = κ₁/δ²): equal at O(δ); the gap vanishes as κ → ∞",
                "δ-expansion of the freeplay turning point on the PWL orbit (derive/p10_pwl.py "
                "minimum_displacement) against the impacting (69)-(71) as derived",
                "agrees"))
    rows.append(order_claim("6.2.3 case 2", "multiplier −1 only at ε = 4πδ",
                            f"leading tr + 2 = 0 at ε₁ ∈ {pd_eps1['out']} (out), {pd_eps1['in']} (in)",
                            "from the derived trace series", "agrees" if pd_eps1["out"] == [4 * pi] else "differs"))
    rows.append(order_claim("6.2.3 case 3", "no multiplier +1 with ε ~ δ",
                            f"leading tr − 2 = 0 at ε₁ ∈ {fold_eps1['in']} (in), {fold_eps1['out']} (out)",
                            "from the derived trace series", "agrees" if not any(fold_eps1.values()) else "differs"))
    ptf = {delta: sp.Rational(1, 1000), eps: sp.Rational(3, 100000), m: 2}
    rows.append(compare("(109)", P.eq109, phi0_f["in"].subs(eps2, eps / delta**2), ptf,
                        note=f"in-phase branch with ε = ε₂δ²; out-of-phase: {sp.sstr(phi0_f['out'])}"))
    rows.append(compare("(110)", P.eq110, eps2_fold[0] * delta**2, ptf,
                        note=f"derived: the leading term of tr A₂ − 1 − det A₂ on the ε ~ δ² branch is "
                             f"{sp.sstr(fold_lead)}, zero at φ₀ = 1/4 where ε₂(φ₀) is least"))
    rows += _audit_rows(cs, R, ptc, P)
    return rows


def _audit_rows(cs, R, ptc, P):
    """Rows for (82)-(84), (92)-(93) and the σ ansatz of 6.2.1, which the rows above leave out."""
    yf = sp.Function("y")(M.t)
    plain = lambda e: e.subs(yf.diff(M.t, 2), P.Y2).subs(yf.diff(M.t), P.Y1).subs(yf, P.Y0)
    pty = {**ptc, M.t: sp.Rational(3, 10), P.Y0: sp.Rational(4, 1000), P.Y1: sp.Rational(1, 3), P.Y2: 5}
    rows = [compare("(82)", P.eq15, plain(M.regime_ode("contact_plus")), pty, note="(15) restated")]
    # (83)-(84), (92)-(93): the end states of the two legs against the next entry states.
    for lbl, leg, nxt in (("(83)-(84)", 0, (beta, -vb)), ("(92)-(93)", 1, (beta, va))):
        printed = ITINERARY.leg_state(leg) - sp.Matrix(nxt)
        rows.append(compare(lbl, printed, sp.Matrix(R[2 * leg:2 * leg + 2]), ptc,
                            note=f"leg {leg} of derive/p10_pwl.py ITINERARY ({ITINERARY.legs[leg].regime}) ends in "
                                 f"y = {sp.sstr(nxt[0])}, y' = {sp.sstr(nxt[1])}: the builder's residuals"))
        rows[-1].printed = f"$y = {sp.latex(nxt[0])},\\ y' = {sp.latex(nxt[1])}$ at the end of leg {leg}"
        rows[-1].derived = "builder residuals of `Itinerary`"
    # 6.2.1: "σ = π/√(2κ + σ₂δ²)" against the derived σ = π/√(2κ) + σ₂δ² + … of (99).
    gap = sp.series(P.eq_sigma_ansatz.subs(kappa, kappa1 / delta**2) - pi * delta / sp.sqrt(2 * kappa1), delta, 0, 7)
    low = sp.Poly(gap.removeO(), delta).monoms()[-1][0]
    s2 = sp.factor(cs["in"]["sigma"][2])
    rows.append(order_claim("6.2.1 prose: σ = π/√(2κ + σ₂δ²)", "σ = π/√(2κ + σ₂δ²) (the ansatz for σ)",
                            f"derived σ = π/√(2κ) + σ₂δ² + O(δ³) with σ₂ = {sp.sstr(s2)} (in-phase; (99))",
                            f"with κ = κ₁/δ², π/√(2κ + σ₂δ²) − π/√(2κ) starts at δ^{low} (sympy series): it cannot "
                            f"carry the O(δ²) term of (99) for an O(1) σ₂",
                            "typo: read σ = π/√(2κ) + σ₂δ² (as (99) has)" if low > 2 else "agrees"))
    return rows
