"""The audit of every numbered equation: the rows sections 2-5 still lacked, and the
definitions, assumptions and cited results that have nothing to compute.

:func:`rows` is called from the model's ``errata()`` (derive/model.py), so these rows go
to generated/ERRATA.md with the model's. Each derived row sets a printed formula
(derive/paper.py) against a derivation from eq. (14) — or, for section 2, from the
equations of motion (4)-(6) — at 40 digits (derive/errata.py ``compare``).
"""

from __future__ import annotations

import sympy as sp

from . import paper as P
from .errata import compare, not_checkable, order_claim
from .model import (_particular, backlash, beta, boundary, companion, delta, eps, impact_law, kappa, omega,
                    omega_expr, pi, r, regime_ode, s, saltation, segment_flow, silent_amplitude, t, v0, vector_field)


def rows(pt) -> list:
    """Rows for sections 2-5 (derived, at the model's point ``pt``) and the definitions."""
    return sections_2_to_5(pt) + definitions()


def sections_2_to_5(pt):
    """Rows for the remaining numbered equations and sentences of sections 2-5, each
    derived here from eq. (14) (or, for section 2, from (4)-(6)) and set against the print."""
    rows = []
    Y0, Y1, Y2, E1, E2, Bv = P.Y0, P.Y1, P.Y2, P.E1, P.E2, P.Bv
    Th = sp.Symbol("Theta", real=True)
    # (1): backlash() is 2B; on each piece B/k.
    rows.append(compare("(1)", sp.Matrix(P.eq1(Th, kappa)),
                        sp.Matrix([backlash(Th, g) / 2 for g in ("contact_plus", "freeplay", "contact_minus")]),
                        {**pt, Th: sp.Rational(7, 1000)},
                        note="pieces Θ > β, |Θ| < β, Θ < −β against derive/model.py backlash()/2 (k read as κ)"))
    # (3): the relative pitch-circle angle carries εX cos x − εY cos(x + ζ); its amplitude.
    x = sp.Symbol("x", real=True)
    comb = sp.expand(sp.expand_trig(P.epsX * sp.cos(x) - P.epsY * sp.cos(x + P.zeta)))
    amp3 = sp.sqrt(sp.simplify(comb.coeff(sp.cos(x)) ** 2 + comb.coeff(sp.sin(x)) ** 2))
    rows.append(compare("(3)", P.eq3, amp3, {P.epsX: sp.Rational(3, 1000), P.epsY: sp.Rational(1, 1000),
                                             P.zeta: sp.Rational(7, 10)},
                        note="amplitude of εX cos x − εY cos(x + ζ), the difference of the two shafts' "
                             "eccentric offsets (Θ = θX − θY); (2) itself is stated, not derived"))
    # (7), (8): (4) and (5) divided by I and averaged at constant mean speed (⟨θ̈⟩ = 0).
    avg = {P.thX2: 0, P.thY2: 0, P.thX1: P.thXbar, P.thY1: P.thYbar, P.b_: P.bbar}
    ptp = {P.I_: 3, P.c_: sp.Rational(1, 7), P.r_: sp.Rational(1, 20), P.Tbar: 2, P.thXbar: 5, P.thYbar: 4,
           P.bbar: sp.Rational(11, 10), P.Omega: 30, P.k_: 1000}
    rows.append(compare("(7)", P.eq7, P.eq4.subs(avg) / P.I_, ptp, note="(4)/I averaged over a period, ⟨θ̈_X⟩ = 0"))
    rows.append(compare("(8)", P.eq8, P.eq5.subs(avg) / P.I_, ptp, note="(5)/I averaged, ⟨θ̈_Y⟩ = 0"))
    (T9,) = sp.solve((P.eq7 + P.eq8).subs({P.thXbar: 2 * pi * P.Omega, P.thYbar: 2 * pi * P.Omega}), P.Tbar)
    rows.append(compare("(9)", P.eq9, T9, ptp, note="(7) + (8) with both mean speeds 2πΩ, solved for T̄"))
    # (10): (4) − (5) with θX − θY = y − e, divided by I, T̄ from (9).
    d45 = (P.eq4 - P.eq5).subs({P.thX2: Y2 - E2 + P.thY2, P.thX1: Y1 - E1 + P.thY1, P.b_: Bv, P.Tbar: T9})
    rows.append(compare("(10)", P.eq10, sp.expand(d45 / P.I_), {**ptp, Y1: 2, Y2: 3, E1: 5, E2: 7, Bv: 11},
                        note="(4) − (5) with θ_X − θ_Y = y − e(τ) (6), over I, T̄ from (9)"))
    # (12): t = Ωτ turns d/dτ into Ω d/dt; forcing (11) as printed; (c/I)ė dropped as in the text.
    d10 = P.eq10.subs({Y2: P.Omega**2 * Y2, Y1: P.Omega * Y1, E1: 0,
                       E2: P.eq11_forcing.subs(P.tau, t / P.Omega)}, simultaneous=True) / P.Omega**2
    rows.append(compare("(12)", P.eq12, sp.expand(d10), {**ptp, **pt, Y1: 2, Y2: 3, Bv: 11},
                        note="(10) in t = Ωτ with ë from (11) as printed and (c/I)ė neglected; with the "
                             "derived ë of the (11) row the ε of (12) is 4π² times the eccentricity"))
    # (13)-(14): B(y, β, k) = k·b₁ is linear in k; match (12) to the form of (14).
    b1 = sp.Symbol("b1", real=True)
    e12 = sp.expand(P.eq12.subs(Bv, P.k_ * b1))
    d13 = (e12.coeff(Y1), e12.coeff(b1) / 2)
    rows.append(compare("(13)", sp.Matrix(P.eq13), sp.Matrix(d13), ptp,
                        note="coefficients of y' and of 2B(y, β, ·)/k in (12): B is linear in its stiffness"))
    rows.append(compare("(14)", P.eq14(b1), e12.subs({P.c_: delta * P.I_ * P.Omega,
                                                      P.k_: kappa * P.Omega**2 * P.I_ / P.r_}),
                        {**ptp, **pt, Y1: 2, Y2: 3, b1: sp.Rational(1, 10)}, note="(12) with (13) substituted"))
    # (15), (16), (18): the regimes of (14) (eq. 17 has its own row).
    yf = sp.Function("y")(t)
    plain = lambda e: e.subs(yf.diff(t, 2), Y2).subs(yf.diff(t), Y1).subs(yf, Y0)
    pty = {**pt, Y0: sp.Rational(4, 1000), Y1: sp.Rational(1, 3), Y2: 5}
    rows.append(compare("(15)", P.eq15, plain(regime_ode("contact_plus")), pty))
    rows.append(compare("(16)", P.eq16, plain(regime_ode("freeplay")), pty))
    rows.append(compare("(18)", P.eq18, plain(regime_ode("contact_plus")), pty, note="(15) restated for y > β"))
    # (19): y = ŷ + β + 2πδ/κ in (18).
    d19 = P.eq18.subs(Y0, Y0 + beta + 2 * pi * delta / kappa)
    rows.append(compare("(19)", P.eq19, sp.expand(d19), pty,
                        note="y = ŷ + β + 2πδ/κ in (18); y > β is ŷ > −2πδ/κ"))
    # (20): ŷ = G e^{st} for the input e^{st} (zero initial data: the Laplace transform).
    G = sp.Symbol("G")
    st = sp.exp(P.s_lap * t)
    (G20,) = sp.solve(sp.diff(G * st, t, 2) + delta * sp.diff(G * st, t) + 2 * kappa * G * st - eps * st, G)
    rows.append(compare("(20)", P.eq20, G20, {**pt, P.s_lap: sp.Rational(3, 2)}))
    # (21): |G(2πi)| and the amplitude of the periodic particular solution.
    amp = silent_amplitude()
    rows.append(compare("(21)", P.eq21, amp, pt,
                        note=f"|G(2πi)| from (20) is {sp.sstr(sp.simplify(sp.Abs(G20.subs(P.s_lap, 2 * pi * sp.I))))}; "
                             "derived: amplitude of the periodic solution of (19)"))
    # (29)-(30): the printed general solution solves (15) for every C₁, C₂.
    res29 = regime_ode("contact_plus", P.eq29)
    pt29 = {**pt, P.C1: sp.Rational(1, 1000), P.C2: sp.Rational(-2, 1000)}
    rows.append(compare("(29)", res29, sp.Integer(0), pt29, note="residual of (15) on the printed (29) with P(t) of (30)"))
    rows[-1].printed, rows[-1].derived = f"${sp.latex(P.eq29 - P.eq30)} + P(t)$", "solves (15) for all C₁, C₂"
    # P(t) ~ O(1/κ); under (25) O(δ³).
    Pt = _particular("contact_plus") - beta
    kP = sp.limit(kappa * Pt, kappa, sp.oo)
    k1, e1 = sp.symbols("kappa1 epsilon1", positive=True)
    lead = sp.series(Pt.subs({kappa: k1 / delta**2, eps: e1 * delta}), delta, 0, 5).removeO()
    low = min(sp.Poly(lead, delta).monoms())[0]
    rows.append(order_claim("4.1 prose: P(t) ~ O(1/κ)", "P(t) ~ O(1/κ), so P → 0 as κ → ∞",
                            f"κ·P(t) → {sp.sstr(kP)} as κ → ∞",
                            "sympy limit of κ·P(t), P the derived particular solution (30)",
                            "agrees" if kP.is_finite is not False and kP != 0 else "differs"))
    rows.append(order_claim("4.2 prose: P(t) ~ O(δ³)", "with κ ~ 1/δ² (25), P(t) ~ O(δ³)",
                            f"lowest power of δ in P(t) with κ = κ₁/δ², ε = ε₁δ: δ^{low}; "
                            f"coefficient {sp.sstr(sp.factor(lead.coeff(delta, low)))}",
                            "sympy series of the derived P(t)", "agrees" if low == 3 else "differs"))
    # (31): √(2κ − δ²/4)/√(2κ) → 1.
    u = sp.Symbol("u", positive=True)
    ratio = sp.series((omega_expr / P.eq31).subs(kappa, 1 / u), u, 0, 2).removeO()
    rows.append(order_claim("(31)", "√(2κ − δ²/4) ~ √(2κ)", f"ratio = {sp.sstr(ratio.subs(u, 1 / kappa))} + O(κ⁻²)",
                            "sympy series in 1/κ", "agrees" if sp.limit(ratio, u, 0) == 1 else "differs"))
    # (32): the homogeneous part of the derived contact flow with P dropped, ω → √(2κ).
    Phi = segment_flow("contact_plus").jacobian.subs(s, t)
    hom = (beta + Phi[0, 0] * P.C1 + Phi[0, 1] * (omega * P.C2 - delta * P.C1 / 2)).subs(omega, omega_expr)
    rows.append(compare("(32)", P.eq32, hom, pt29, verdict="agrees to leading order",
                        note="derived: the flow (*) from y − β = C₁, y' = ωC₂ − δC₁/2 with P(t) = O(1/κ) dropped "
                             "and the exact ω = √(2κ − δ²/4); the gap is ω − √(2κ) = O(δ²/√κ) of (31)"))
    # (33): (32) with y(0) = β, y'(0) = v₀.
    sol = sp.solve([P.eq32.subs(t, 0) - beta, sp.diff(P.eq32, t).subs(t, 0) - v0], [P.C1, P.C2], dict=True)[0]
    d33 = P.eq32.subs(sol)
    rows.append(compare("(33)", P.eq33, d33, {**pt, v0: sp.Rational(1, 100), t: sp.Rational(1, 5000)},
                        verdict="typo: spurious factor 1/2",
                        note=f"(32) with y(0) = β, y'(0) = v₀ gives C₁ = {sp.sstr(sol[P.C1])}, C₂ = {sp.sstr(sol[P.C2])}; "
                             "the printed ½ would make y'(0) = v₀/2; (34)-(35) are unaffected"))
    # (37) and the sentence after it.
    d37 = sp.solve(P.eq16.subs(Y1, 0), Y2)[0]
    rows.append(compare("(37)", P.eq37, d37, pt, note="(16) at y' = 0"))
    tmin = sp.minimum(d37, t, sp.Interval(0, 1))
    rows.append(order_claim("5.2 prose: no maximum in |y| < β", "y'' > 0 at every freeplay turning point, given (23)",
                            f"min over t of y'' at y' = 0: {sp.sstr(tmin)}, positive iff ε < 4πδ (23)",
                            "sympy minimum of (37) over one period",
                            "agrees" if sp.simplify(tmin - (4 * pi * delta - eps)) == 0 else "differs"))
    # 5.3: a PWL crossing needs no correction (its saltation matrix is the identity).
    vin = sp.Symbol("v_in", real=True)
    Dc = saltation("freeplay", "contact_plus", 1, t, sp.Matrix([beta, vin]), None)
    rows.append(compare("5.3 prose: the PWL crossing needs no correction", sp.eye(2), Dc, {**pt, vin: sp.Rational(1, 100)},
                        note="eq. (49) with g = id at y = β, freeplay → contact: the vector fields agree on the "
                             "boundary, so D = I (derive/model.py saltation())"))
    rows.append(order_claim("3 prose: (23) keeps the right side of (18) positive", "with (23), 4πδ + ε cos 2πt > 0 for all t",
                            f"min over t = {sp.sstr(tmin)}", "sympy minimum of (37) over one period", "agrees"))
    # (38)-(41), (43)-(44).
    y1, y2 = sp.symbols("y1 y2", real=True)
    F = vector_field("freeplay", sp.Matrix([y1, y2]), t)
    pt38 = {**pt, y1: sp.Rational(1, 1000), y2: sp.Rational(1, 3)}
    rows.append(compare("(38)", P.eq38(y1, y2), F, pt38))
    z1, z2 = sp.symbols("z1 z2", real=True)
    A = F.jacobian([y1, y2])
    lin = vector_field("freeplay", sp.Matrix([y1 + z1, y2 + z2]), t) - F - A * sp.Matrix([z1, z2])
    rows.append(compare("(40)", sp.zeros(2, 1), sp.simplify(lin), {**pt38, z1: 1, z2: 2},
                        note="f(Y₀ + z) − f(Y₀) − A z vanishes identically: (38) is affine, the linearisation exact"))
    rows.append(compare("(41)", P.eq41, A, pt38, note=f"Jacobian of (38); derive/model.py companion(): "
                                                      f"{companion('freeplay').tolist()}"))
    Phi1 = segment_flow("freeplay").jacobian
    pts = {**pt, s: sp.Rational(7, 10)}
    rows.append(compare("(43)", Phi1.diff(s), companion("freeplay") * Phi1, pts,
                        note="Φ₁' = AΦ₁ for the derived Φ₁ = exp(As) (45)"))
    rows[-1].printed, rows[-1].derived = "$Z' = AZ$ (Z = Φ₁)", "$\\Phi_1'(s)$ against $A\\Phi_1(s)$"
    a_, b_ = sp.symbols("a b", positive=True)
    rows.append(compare("(44)", Phi1.subs(s, a_ + b_), Phi1.subs(s, a_) * Phi1.subs(s, b_),
                        {**pt, a_: sp.Rational(3, 10), b_: sp.Rational(1, 7)},
                        note=f"flow property Φ₁(a + b) = Φ₁(a)Φ₁(b) and Φ₁(0) = {sp.sstr(Phi1.subs(s, 0))}: "
                             "A is constant, so Z(t₁) depends on t₁ − t₀ only"))
    rows[-1].printed, rows[-1].derived = "$Z(t_1) = \\Phi_1(t_1 - t_0) Z(t_0)$", "$\\Phi_1(a)\\Phi_1(b) = \\Phi_1(a+b)$"
    ev1 = sorted(Phi1.eigenvals(), key=sp.default_sort_key)
    rows.append(compare("5.3.1 prose: det Φ₁, eigenvalues", sp.Matrix([sp.exp(-delta * s), 1, sp.exp(-delta * s)]),
                        sp.Matrix([sp.simplify(Phi1.det())] + sorted(ev1, key=lambda e: -sp.N(e.subs(pts)))), pts,
                        note="printed det Φ₁ = e^{−δ(t₁−t₀)}, eigenvalues 1 and e^{−δ(t₁−t₀)}"))
    # (46)-(48) and the sentences after (48).
    Phi2 = segment_flow("contact_plus").jacobian
    ptk = {**pt, s: sp.Rational(7, 10000)}
    rows.append(compare("(46)", P.eq46, companion("contact_plus"), ptk))
    rows.append(compare("(47)", P.eq47, Phi2.subs(omega, omega_expr), ptk,
                        note="printed V diag(e^{λ₁s}, e^{λ₂s}) V⁻¹ with λ of (48) against the derived real form"))
    lam = sp.symbols("lambda")
    roots = sp.solve(sp.Matrix(companion("contact_plus")).charpoly(lam).as_expr(), lam)
    roots = sorted(roots, key=lambda e: -sp.im(sp.N(e.subs(ptk))))
    pr48 = sorted(P.eq48, key=lambda e: -sp.im(sp.N(e.subs(ptk))))
    rows.append(compare("(48)", sp.Matrix(pr48), sp.Matrix(roots), ptk, note="roots of det(λ − A), A of (46)"))
    q = sp.Symbol("q", positive=True)  # κ = δ²/8 + q: the oscillatory case
    re_l = sp.simplify(sp.re(sp.expand_complex(roots[0].subs(kappa, delta**2 / 8 + q))))
    rows.append(compare("5.3.2 prose: det Φ₂ = e^{−δt}", sp.exp(-delta * s), sp.simplify(Phi2.det()), ptk))
    prod, ssum = sp.simplify(roots[0] * roots[1]), sp.simplify(roots[0] + roots[1])
    rows.append(order_claim("5.3.2 prose: κ ≫ δ keeps the eigenvalues e^{λt} inside the unit circle",
                            "as κ ≫ δ, |e^{λ₁,₂t}| < 1",
                            f"λ₁λ₂ = {sp.sstr(prod)} > 0 and λ₁ + λ₂ = {sp.sstr(ssum)} < 0: Re λ < 0 for every "
                            f"κ > 0, δ > 0 (Re λ = {sp.sstr(re_l)} when κ > δ²/8)",
                            "roots of (48) by sympy",
                            "agrees; κ ≫ δ is not needed: any κ > 0, δ > 0 contracts"))
    # (50), (51).
    rows.append(compare("(50)", P.eq50, impact_law().subs(r, 1), pt, note="restitution law y' ↦ −r y' at r = 1"))
    Yv = sp.symbols("Y1 Y2")
    rows.append(compare("(51)", sp.Matrix([P.eq51(Yv[0], 1), P.eq51(Yv[0], -1)]),
                        sp.Matrix([boundary(-1)[0], boundary(1)[0]]), {**pt, sp.Symbol("Y1"): sp.Rational(1, 10)},
                        note="h₊ vanishes on y = −β, h₋ on y = +β (derive/model.py boundary(∓1)); only the "
                             "gradient [1 0] enters (49)"))
    return rows



def definitions():
    """Equations that define, assume or cite: one line each on why nothing is computed."""
    D = not_checkable
    return [
        D("(2)", "$\\Theta_{outer} = \\Theta_{shaft} + \\epsilon\\cos(2\\pi\\Omega\\tau)$",
          "stated for two circular gears of equal radii ('it can be shown'); the gear geometry is not modelled: "
          "the model starts from the mesh force (6)", "modelling result"),
        D("(4)", "$I\\ddot\\theta_X + c\\dot\\theta_X + rb = \\bar T$",
          "Newton's law for the X-shaft, posited (rigid shafts, linear damping, constant torque); (7), (9), (10) "
          "are derived from it", "modelling assumption"),
        D("(5)", "$I\\ddot\\theta_Y + c\\dot\\theta_Y - rb = 0$", "Newton's law for the Y-shaft, posited",
          "modelling assumption"),
        D("(6)", "$b = B(\\theta_X - \\theta_Y + e(\\tau), \\beta, k)$",
          "the mesh force: defines y of (10) through (1)"),
        D("(24)", "$\\delta \\sim \\beta \\sim \\epsilon$",
          "scaling assumption; every δ-expansion of derive/ uses it through (26)-(28)", "modelling assumption"),
        D("(25)", "$\\kappa \\sim O(1/\\delta^2)$",
          "scaling assumption; derive/ writes it κ = κ₁/δ² (28); the 4.2 prose row checks what it implies for P(t)",
          "modelling assumption"),
        D("(26)", "$\\beta = \\beta_1\\delta$", "names β₁ (the scaled backlash of the expansions)"),
        D("(27)", "$\\epsilon = \\epsilon_1\\delta$", "names ε₁"),
        D("(28)", "$\\kappa = \\kappa_1/\\delta^2$", "names κ₁"),
        D("(36)", "$\\mathbf{x} = \\dots + \\mathbf{x}_{-1}\\delta^{-1} + \\mathbf{x}_0 + \\mathbf{x}_1\\delta + \\dots$",
          "the expansion ansatz; derive/series.py Ansatz implements it (lowest order per unknown)"),
        D("(39)", "$\\mathbf{y} = \\mathbf{Y}_0 + \\mathbf{z}$", "names the perturbation z"),
        D("(42)", "$Z = [z_1\\ z_2]$", "names the fundamental matrix; (43)-(44) are checked"),
        D("(49)", "$D = g_y + (f_{out} - g_y f_{in})h_y/(h_y f_{in})$",
          "cited discontinuity-mapping result [26]; derive/model.py saltation() implements it as printed, and "
          "its value (52) is checked", "cited result"),
        D("(69)", "$\\hat t = \\phi + m/2 + \\hat t_0 + \\hat t_1\\delta + \\dots$",
          "the ansatz of the turning point; derive/p10_impact.py turning_point uses it with t̂₀ = 0, and (70)-(71) "
          "check its outcome"),
        D("(80)", "$\\mathbf{p} = [\\delta, \\epsilon_1\\delta, \\beta_1\\delta, \\kappa_1/\\delta^2]^T$",
          "restates (26)-(28) for the PWL model (derive/p10_pwl.py SCALING)"),
        D("(81)", "$\\mathbf{x} = \\mathbf{x}_0 + \\mathbf{x}_1\\delta + \\mathbf{x}_2\\delta^2 + \\dots$",
          "the ansatz (36) for x = (v_a, v_b, φ, σ); (94)-(103) check its outcome"),
        D("(137)", "$\\epsilon = \\epsilon_2\\delta^2,\\ \\beta = \\beta_1\\delta$",
          "the second scaling, near the fold (derive/p11_impact.py SCALING2); (138)-(140) check its outcome"),
    ]
