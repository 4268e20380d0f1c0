"""P(m,1,0) orbits of the impacting model — paper section 6.1, eqs. (53)-(79).

One impact per period at y = +β (restitution 1), freeplay in between. From the
itinerary alone: the gluing equations (55)-(56), their exact solution (63), (65), the
δ-expansions (66) to any order, the fold (67)-(68), (79), the minimum-displacement
expansion (69) and grazing lines (70)-(71), the monodromy matrix (72) with its
multipliers (73)-(75) and the −1/+1 conditions (76)-(78).
"""

from __future__ import annotations

import sympy as sp

from . import model as M
from .build import Build
from .emit import Module
from .errata import compare, order_claim
from .itinerary import Itinerary, Leg
from .series import Ansatz, Series, expand, solve_orders
from .stable import cancellation_free

delta, eps, beta, m, pi = M.delta, M.eps, M.beta, M.m, M.pi
phi, v = sp.symbols("phi v", real=True)
tau = sp.Symbol("tau", real=True)  # local time along the freeplay leg
eps1, eps2, beta1 = sp.symbols("epsilon1 epsilon2 beta1", positive=True)
C, S = sp.symbols("C S", real=True)  # cos 2πφ, sin 2πφ while solving

#: Eqs. (53)-(56): leave y = β at t = φ with y' = −v, impact again at φ + m.
ITINERARY = Itinerary("P(m,1,0)", (Leg("freeplay", phi, beta, -v),), (phi, v))

ORDER = 4  # δ-expansions are generated to δ^ORDER (the paper stops at δ²)
PARAMS = [delta, eps, beta, m]


def _trig_reduce(e: sp.Expr) -> sp.Expr:
    """cos(2π(φ + m)) → cos 2πφ (m integer): expand arguments so sympy sees the period."""
    return e.replace(lambda x: isinstance(x, (sp.sin, sp.cos)), lambda x: x.func(sp.expand(x.args[0])))


def drop_positive_abs(e: sp.Expr) -> sp.Expr:
    """|x| → x where x is positive for every δ, ε > 0, m ≥ 1 (checked on a grid)."""
    def repl(a):
        pts = [{delta: dv, eps: ev, m: mv} for dv in (1e-6, 1e-2, 1.0) for ev in (1e-6, 1.0) for mv in (1, 4)]
        if all(sp.N(a.subs(p)) > 0 for p in pts):
            return a
        raise ValueError(f"|{a}| is not of one sign")
    return e.replace(lambda x: isinstance(x, sp.Abs), lambda x: repl(x.args[0]))


def exact_solution():
    """Solve (55)-(56) exactly: v from the one combination free of φ, then φ.

    Both residuals are linear in (v, cos 2πφ, sin 2πφ) and their (cos, sin) block has
    rank one (the forcing averages out over a whole period), so one combination fixes v
    — eq. (63) — and the other is a sin(2πφ + θ) = A, whose two roots are the in-phase
    and out-of-phase orbits, eq. (65).
    """
    R = [sp.expand(_trig_reduce(r)).subs({sp.cos(2 * pi * phi): C, sp.sin(2 * pi * phi): S})
         for r in ITINERARY.residuals]
    A = sp.Matrix([[sp.expand(r).coeff(x) for x in (C, S)] for r in R])
    null = A.T.nullspace()
    assert len(null) == 1, "expected the (cos, sin) block to have rank one"
    comb = sp.simplify(sum(c * r for c, r in zip(null[0], R)))
    v_exact = sp.simplify(sp.solve(comb, v)[0])
    rest = sp.expand(R[0].subs(v, v_exact))
    a, b = rest.coeff(C), rest.coeff(S)
    d = sp.simplify(rest - a * C - b * S)
    # a C + b S = R sin(2πφ + θ) with R cos θ = b, R sin θ = a: θ = atan(a/b) and R
    # carries the sign of b (negative here: the damped part lags the forcing).
    sign_b = sp.sign(sp.N(b.subs({delta: sp.Rational(1, 10), eps: 1, m: 1})))
    amp = sign_b * sp.sqrt(sp.factor(a**2 + b**2))
    theta = sp.atan(sp.simplify(a / b))
    arg = sp.simplify(drop_positive_abs(-d / amp))
    return v_exact, arg, theta, (a, b)


def expansions(order=ORDER):
    """Eq. (66) and beyond: φ and v as power series in δ with ε = ε₁δ, both branches."""
    branches = solve_orders(
        ITINERARY.residuals, [Ansatz(phi, 0), Ansatz(v, 0)], {eps: eps1 * delta}, delta, order)
    out = {}
    for b in branches:
        phase = "in" if b[sp.Symbol("phi_0")] == 0 else "out"
        out[phase] = b
    return out


def coefficients(branch, name, order=ORDER):
    return [sp.simplify(branch.get(sp.Symbol(f"{name}_{k}"), 0)) for k in range(order + 1)]


def turning_point(itinerary, leg, known_of, scaling, order):
    """The minimum of y on a freeplay leg, t̂ = m/2 + … in the leg's local time, and
    y(t̂) − y(entry) there, for m odd and even: eq. (69) and the grazing (70)-(71).

    The freeplay leg has exactly one turning point, a minimum (eq. 37: y'' > 0 wherever
    y' = 0), so the grazing of y = −β is y(t̂) = −β. cos(πm) = ±1 splits the result by
    the parity of m; each parity is derived with m = 2j + p, j integer. ``known_of(mm)``
    gives the orbit's unknowns as series with m = mm; ``scaling`` maps parameters to
    monomials c·δⁿ. Returns {parity: (t̂ coefficients, Δy coefficients)}, δ⁰…δ^order.
    """
    out = {}
    j = sp.Symbol("j", integer=True, nonnegative=True)
    for parity, p in (("odd", 1), ("even", 0)):
        mm = 2 * j + p
        known = known_of(mm)
        y_leg, v_leg = [_trig_reduce(sp.expand(e.subs(m, mm))) for e in itinerary.leg_state(leg, tau)]
        res = solve_orders([v_leg], [Ansatz(tau, 0, fixed={0: mm / 2})], scaling, delta, order, known=known)
        taus = Series([res[0].get(sp.Symbol(f"tau_{k}"), mm / 2 if k == 0 else 0) for k in range(order + 1)],
                      0, order + 1)
        env = {delta: Series.var(), **known, tau: taus}
        for k, form in scaling.items():
            c, n = form.as_coeff_exponent(delta)  # exact monomials: no precision lost
            env[k] = Series([c], int(n))
        dy = expand(y_leg - beta, env, order + 3)
        back = {j: (m - p) / 2}
        out[parity] = ([sp.factor(taus.coeff(k).subs(back)) for k in range(order + 1)],
                       [sp.factor(dy.coeff(k).subs(back)) for k in range(order + 1)])
    return out


def minimum_displacement(branch, order=ORDER - 1):
    """Eq. (69) on the impacting orbit ``branch``: see :func:`turning_point`."""
    def known_of(mm):
        return {x: Series([c.subs(m, mm) for c in coefficients(branch, x.name)], 0, ORDER + 1) for x in (phi, v)}
    return turning_point(ITINERARY, 0, known_of, {eps: eps1 * delta}, order)


def build() -> Build:
    b = Build()
    mod = Module("p10_impact", "P(m,1,0) orbits, impacting model: paper section 6.1", "p10_impact.py")
    mod.constants.update(FAMILY="P10", MODEL="impact", UNKNOWNS=("phi", "v"), ORDER=ORDER,
                         LEG_REGIMES=("freeplay",), PHASES=("in", "out"),
                         SCALED_ARGS=("epsilon1", "m"), PARITY_SPLIT=False)
    R = ITINERARY.residuals
    b.heading("P(m,1,0), impacting model (section 6.1)")
    mod.add("residuals", [phi, v] + PARAMS, [cancellation_free(r, {delta}) for r in R],
            "Gluing residuals (55)-(56) at (φ, v): y(φ+m) − β and y'(φ+m) − v.", optimise=False)
    J = sp.Matrix(R).jacobian([phi, v])
    mod.add("jacobian", [phi, v] + PARAMS, J, "∂(residuals)/∂(φ, v), row-major.")
    mod.add("legs", [phi, v] + PARAMS,
            [ITINERARY.legs[0].start, ITINERARY.legs[0].y, ITINERARY.legs[0].v, ITINERARY.duration(0)],
            "Per leg: entry time, entry y, entry y', duration (flattened).")
    Mono = ITINERARY.monodromy.applyfunc(lambda e: sp.simplify(_trig_reduce(e)))
    mod.add("monodromy", [phi, v] + PARAMS, Mono,
            "Monodromy D(φ+m)·Φ₁(m) from just after the impact, eq. (72), row-major.")
    tr, det = sp.simplify(Mono.trace()), sp.simplify(Mono.det())
    mod.add("fold_condition", [phi, v] + PARAMS, tr - 1 - det, "tr − (1 + det): zero at a multiplier +1, eq. (78).")
    mod.add("pd_condition", [phi, v] + PARAMS, tr + 1 + det, "tr + (1 + det): zero at a multiplier −1, eq. (76).")
    b.formula("monodromy (72)", "A_1", Mono)

    # Exact solution (63), (65).
    v_exact, arg, theta, (ca, cb) = exact_solution()
    arg_stable = cancellation_free(arg, {delta})
    mod.add("exact_v", [delta, m], v_exact, "Impact velocity, exact: eq. (63).")
    mod.add("exact_sin_argument", [delta, eps, m], arg_stable,
            "sin(2πφ + θ) on the orbit, exact and cancellation-free: the arcsin argument of eq. (65).",
            optimise=False)
    mod.add("exact_theta", [delta], theta, "Phase lag θ of eq. (65): arctan(δ/2π).")
    fold_exact = cancellation_free(sp.simplify(arg * eps), {delta})
    mod.add("exact_fold_eps", [delta, m], fold_exact,
            "ε at the cyclic fold, exact: the arcsin argument of (65) equals 1.", optimise=False)
    b.formula("(63)", "v", v_exact)
    b.formula("(65)", r"\sin(2\pi\phi + \theta)", arg, note=f"with $\\theta = {sp.latex(theta)}$")
    b.formula("(65), cancellation-free", r"\sin(2\pi\phi + \theta)", arg_stable)
    b.formula("exact fold", r"\epsilon_{fold}", fold_exact)

    # Exact −1 / +1 conditions (77), (78) as cos 2πφ.
    cpd = sp.solve(sp.expand(_trig_reduce(tr + 1 + det)).subs(sp.cos(2 * pi * phi), C), C)
    cfold = sp.solve(sp.expand(_trig_reduce(tr - 1 - det)).subs(sp.cos(2 * pi * phi), C), C)
    cpd = sp.simplify(cpd[0].subs(v, v_exact))
    cfold = sp.simplify(cfold[0].subs(v, v_exact))
    b.formula("(77)", r"\cos 2\pi\phi\,|_{\lambda=-1}", cpd)
    b.formula("(78)", r"\cos 2\pi\phi\,|_{\lambda=+1}", cfold)

    # δ-expansions (66) and beyond.
    ex = expansions()
    for phase, br in sorted(ex.items()):
        for name in ("phi", "v"):
            cs = coefficients(br, name)
            mod.add(f"{name}_{phase}_coeffs", [eps1, m], cs,
                    f"Coefficients of δ⁰…δ^{ORDER} of {name} ({phase}-phase), ε = ε₁δ: eq. (66) and beyond.")
            b.formula(f"(66) {phase}-phase", name, sum(c * delta**k for k, c in enumerate(cs)) + sp.O(delta ** (ORDER + 1)))
        # Multipliers: trace and determinant of (72) as series on the branch.
        env = {delta: Series.var(), eps: Series([eps1], 1),
               phi: Series(coefficients(br, "phi"), 0, ORDER + 1), v: Series(coefficients(br, "v"), 0, ORDER + 1)}
        # 1/v and (1 − e^(−δm))/δ each cost an order: the trace is known to δ^(ORDER − 2).
        trs = expand(_trig_reduce(tr), env, ORDER + 1)
        dets = expand(det, env, ORDER + 1)
        nt = min(ORDER - 1, int(trs.prec))
        mod.add(f"trace_{phase}_coeffs", [eps1, m], [sp.factor(trs.coeff(k)) for k in range(nt)],
                f"Coefficients of δ⁰…δ^{nt - 1} of tr A₁ on the {phase}-phase orbit (ε = ε₁δ).")
        mod.add(f"det_{phase}_coeffs", [eps1, m], [sp.factor(dets.coeff(k)) for k in range(nt)],
                f"Coefficients of δ⁰…δ^{nt - 1} of det A₁ = e^(−δm).")
        T0 = trs.coeff(0)
        lam = [sp.simplify(T0 / 2 + sg * sp.sqrt(T0**2 / 4 - 1)) for sg in (1, -1)]
        b.formula(f"(73)-(75) {phase}-phase, leading order", r"\lambda_{1,2}", sp.Matrix(lam))
        # Minimum displacement and grazing, eqs. (69)-(71), by parity of m.
        for parity, (taus, dy) in sorted(minimum_displacement(br).items()):
            graze = [sp.factor(-c / 2) for c in dy]
            mod.add(f"graze_beta_{phase}_{parity}_coeffs", [eps1, m], graze,
                    f"β at which the {phase}-phase orbit (m {parity}) grazes y = −β: coefficients of "
                    f"δ⁰…δ^{ORDER - 1} with ε = ε₁δ; eqs. (70)-(71) and beyond.")
            mod.add(f"turning_time_{phase}_{parity}_coeffs", [eps1, m], taus,
                    f"Local time t̂ − φ of the minimum of y (m {parity}), coefficients of δ⁰…δ^{ORDER - 1}: eq. (69).")
            b.formula(f"(70)-(71) grazing, {phase}-phase, m {parity}", r"\beta_{graze}",
                      sum(c * delta**k for k, c in enumerate(graze)) + sp.O(delta**ORDER))
            ex[phase][f"_graze_{parity}"] = graze
        ex[phase]["_trace"] = trs
    fold_series = sp.series(sp.simplify(arg * eps), delta, 0, ORDER + 3).removeO()
    fold_c = [sp.simplify(fold_series.coeff(delta, k)) for k in range(ORDER + 3)]
    mod.add("fold_eps_coeffs", [m], fold_c, f"Exact fold ε(δ) as a series: coefficients of δ⁰…δ^{ORDER + 2}; eqs. (68), (79).")
    b.formula("(68)/(79) fold", r"\epsilon_{fold}", fold_series + sp.O(delta ** (ORDER + 3)))
    b.modules.append(mod)
    b.errata += errata(ex, v_exact, arg, theta, Mono, cpd, cfold, fold_c)
    return b


def _measured_phi_order(ex, arg, theta) -> str:
    """Fitted slope of the error of (66) against the exact root (65), at 40 digits."""
    import mpmath
    f = sp.lambdify((delta, eps, m), [arg, theta], "mpmath")
    out = []
    with mpmath.workdps(40):
        for phase in ("in", "out"):
            c = [sp.lambdify((eps1, m), ci, "mpmath") for ci in coefficients(ex[phase], "phi", 2)]
            ds = [mpmath.mpf(2) ** -k / 100 for k in range(5)]
            errs = []
            for d in ds:
                S, th = f(d, 2 * d, 2)
                a = mpmath.asin(S)
                exact = (a - th) / (2 * mpmath.pi) if phase == "in" else (mpmath.pi - a - th) / (2 * mpmath.pi)
                errs.append(abs(exact - sum(ci(2, 2) * d**k for k, ci in enumerate(c))))
            slope = (mpmath.log(errs[-1]) - mpmath.log(errs[0])) / (mpmath.log(ds[-1]) - mpmath.log(ds[0]))
            out.append(f"{phase}-phase slope {mpmath.nstr(slope, 4)}")
    return ("error of the printed two terms against the exact root (65), m = 2, ε = 2δ, δ = 1e-2 … 6.25e-4: "
            + ", ".join(out))


def errata(ex, v_exact, arg, theta, Mono, cpd, cfold, fold_c):
    from . import paper as P
    pt = {delta: sp.Rational(1, 1000), eps: sp.Rational(3, 1000), m: 3}
    rows = [compare("(63)", P.eq63, v_exact, pt),
            compare("(65)", P.eq65_arg, arg, pt, note="arcsin argument")]
    rows.append(compare("(65) phase", sp.atan(delta / (2 * pi)), theta, pt))
    ph = {k: sum(c * delta**i for i, c in enumerate(coefficients(ex[k], "phi", 2))).subs(eps1, eps / delta)
          for k in ("in", "out")}
    rows.append(compare("(66) in-phase", P.eq66_in, ph["in"], pt,
                        note="derived coefficients through δ² with ε = ε₁δ; the δ³ term is "
                             + sp.sstr(sp.simplify(coefficients(ex['in'], 'phi')[3]))))
    rows.append(compare("(66) out-of-phase", P.eq66_out, ph["out"], pt))
    rows.append(order_claim("(66) remainder", "O(δ³)", "O(δ³): the δ² coefficient vanishes (ε = ε₁δ)",
                            _measured_phi_order(ex, arg, theta), "agrees"))
    rows.append(compare("(67)", P.eq67, sp.series((arg * eps).subs(m, 3), delta, 0, 3).removeO().subs(delta, delta) / eps,
                        pt, note="leading term of the arcsin argument"))
    rows.append(compare("(68)/(79)", P.eq68, fold_c[2] * delta**2, pt,
                        note=f"fold series has no δ³ term; next is ({sp.sstr(fold_c[4])})δ⁴, so (79)'s O(δ⁴) holds"))
    rows.append(compare("6.1.3 prose: fold at ε = 2π³m²δ²/3", P.prose_fold, fold_c[2] * delta**2, pt,
                        verdict="typo: π³ should be π²", note="eq. (68) and (79) themselves print π²"))
    g = {(k, p): (ex[k][f"_graze_{p}"][1] * delta).subs(eps1, eps / delta)
         for k in ("in", "out") for p in ("odd", "even")}
    rows.append(compare("(70) m odd", P.eq70_odd, g["in", "odd"], pt, verdict="typo: sign of ε/(4π²)",
                        note="the in-phase orbit grazes at β = m²πδ/4 − ε/(4π²), as the prose of 6.1.3 "
                             "(ε = π³m²δ − 4π²β) and eq. (133) both have; checked against exact grazing roots in tests"))
    rows.append(compare("(70) m even", P.eq70_even, g["in", "even"], {**pt, m: 2}))
    rows.append(compare("(71) m odd", P.eq71_odd, g["out", "odd"], pt))
    rows.append(compare("(71) m even", P.eq71_even, g["out", "even"], {**pt, m: 2}))
    nxt = sp.sstr(sp.factor(ex["out"]["_graze_odd"][3].subs(eps1, eps / delta) * delta**3))
    rows.append(order_claim("(70)-(71) remainder", "± O(δ²)",
                            f"O(δ³): the δ² coefficient vanishes for both phases and parities; next (out, m odd) {nxt}",
                            "exact grazing roots (findroot on gluing + y'(t̂)=0, y(t̂)=−β) against the leading "
                            "term: fitted slope 3.0 (tests/test_p10_impact.py::test_grazing_line)",
                            "printed order is pessimistic"))
    rows.append(compare("6.1.3 prose: even-m grazing at δ = 4β/(m²π²)", P.prose_graze_even_delta,
                        sp.solve(g["in", "even"] - beta, delta)[0], {**pt, beta: sp.Rational(6, 10000), m: 2},
                        verdict="typo: π² should be π", note="from eq. (70)-(71) m even: β = m²πδ/4"))
    pt72 = {**pt, phi: sp.Rational(49, 100), v: v_exact.subs(pt)}
    rows.append(compare("(72)", P.eq72, Mono, pt72, verdict=None,
                        note="printed matrix equals D·Φ₁(m) (flow first, then impact); the label "
                             "'Φ₁(m)D' has the factors in the other order — same multipliers"))
    rows.append(compare("(77)", P.eq77, cpd, pt))
    rows.append(compare("(78)", P.eq78, cfold, pt))
    T0 = {k: ex[k]["_trace"].coeff(0).subs(eps1, eps / delta) for k in ("in", "out")}
    lam_in = [T0["in"] / 2 + sg * sp.sqrt(T0["in"] ** 2 / 4 - 1) for sg in (1, -1)]
    rows.append(compare("(73)", sp.Matrix(P.eq73), sp.Matrix(lam_in), pt,
                        note="leading order from the derived trace series; O(δ) error fitted in tests"))
    lam_out = [T0["out"] / 2 + sg * sp.sqrt(T0["out"] ** 2 / 4 - 1) for sg in (1, -1)]
    rows.append(compare("(74)-(75)", sp.Matrix([P.eq75[0] / (1 - m * delta / 2), P.eq75[1] / (1 - m * delta / 2)]),
                        sp.Matrix(lam_out), pt, note="f₁,₂ of (75) against the leading-order out-of-phase multipliers"))
    return rows
