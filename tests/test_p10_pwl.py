"""P(m,1,0) orbits of the PWL contact model (paper section 6.2) against exact computation.

Three checks of generated/p10_pwl_*, none of which trusts the expansion:

* fitted orders: 40-digit mpmath roots of the four exact gluing equations (83), (84),
  (92), (93) at a sequence of δ (ε = ε₁δ, β = β₁δ, κ = κ₁/δ², eq. 80), and the log-log
  slope of the error of every truncation of (96)-(103) and beyond, for κ₁ in {1, 10, 100};
* equivalence to the impacting model (104)-(108): at fixed δ and growing κ the exact PWL
  orbit approaches the exact impacting one (closed form, eqs. 63, 65) at the derived rate;
* stability from A₂: iterating the exact PWL flow (closed-form segments, boundary times
  by mpmath.findroot — no ODE solver) from a perturbed orbit grows or decays at the
  rate of the multipliers of the generated monodromy.
"""

from __future__ import annotations

import mpmath
import pytest

from gearrattle.generated import model_mpmath as MM
from gearrattle.generated import p10_impact_mpmath as IMP
from gearrattle.generated import p10_pwl_mpmath as G

DPS = 40
NAMES = G.UNKNOWNS
assert G.FAMILY == "P10" and G.MODEL == "pwl" and NAMES == ("phi", "sigma", "va", "vb")


def _mp(x):
    return mpmath.mpf(x) if not isinstance(x, int) else x


def series_value(name, phase, d, e1, b1, k1, m, upto=None):
    cs = getattr(G, f"{name}_{phase}_coeffs")(e1, b1, k1, m)
    upto = G.ORDER if upto is None else upto
    return sum(cs[k] * d**k for k in range(upto + 1))


def exact_orbit(phase, d, e, b, k, m, seed=None):
    """Root of the exact gluing equations, seeded by the generated expansion."""
    p = [_mp(d), _mp(e), _mp(b), _mp(k), m]
    if seed is None:
        seed = [series_value(n, phase, p[0], p[1] / p[0], p[2] / p[0], p[3] * p[0] ** 2, m) for n in NAMES]

    def J(*x):
        j = G.jacobian(*x, *p)
        return mpmath.matrix([list(j[4 * i:4 * i + 4]) for i in range(4)])

    x = mpmath.findroot(lambda *x: G.residuals(*x, *p), seed, J=J, tol=mpmath.mpf(10) ** (-2 * DPS + 10))
    return [x[i] for i in range(4)]


def slope(xs, ys):
    lx = [mpmath.log(abs(x)) for x in xs]
    ly = [mpmath.log(abs(y)) for y in ys]
    n = len(lx)
    mx, my = sum(lx) / n, sum(ly) / n
    return float(sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx))


# -- fitted orders ------------------------------------------------------------------------

# From 10^-2.5: at κ₁ = 1 the in-phase φ₃ is small against φ₄, and δ = 10⁻² is not yet asymptotic.
DELTAS = [mpmath.mpf(10) ** -e for e in (2.5, 3, 3.5, 4, 4.5)]
E1, B1, M_ = 2, 3, 1


@pytest.mark.parametrize("kappa1", [1, 10, 100])
@pytest.mark.parametrize("phase", ["in", "out"])
def test_fitted_orders(phase, kappa1):
    with mpmath.workdps(DPS):
        ds = [+d for d in DELTAS]
        roots = [exact_orbit(phase, d, E1 * d, B1 * d, kappa1 / d**2, M_) for d in ds]
        for i, name in enumerate(NAMES):
            cs = getattr(G, f"{name}_{phase}_coeffs")(E1, B1, kappa1, M_)
            for n in range(G.ORDER + 1):
                # Claimed order of the truncation through δⁿ: the next non-zero coefficient.
                claimed = next((k for k in range(n + 1, G.ORDER + 1) if abs(cs[k]) > 1e-25), G.ORDER + 1)
                errs = [r[i] - sum(cs[k] * d**k for k in range(n + 1)) for r, d in zip(roots, ds)]
                s = slope(ds, errs)
                assert abs(s - claimed) <= 0.3, (name, phase, kappa1, n, s, claimed)


def test_printed_order_terms_vanish_as_claimed():
    """(104): v_a − v_b = O(δ³) exactly in the derived series (coefficients of δ⁰…δ² are 0)."""
    for phase in G.PHASES:
        for k1 in (1, 10, 100):
            c = getattr(G, f"va_minus_vb_{phase}_coeffs")(E1, B1, k1, M_)
            assert all(abs(x) < 1e-30 for x in c[:3]) and abs(c[3]) > 1e-6


# -- equivalence with the impacting model, κ → ∞ at fixed δ ----------------------------------

def impact_phi(phase, d, e, m):
    """Eq. (65): φ = (arcsin A − θ)/2π, the out-of-phase root is (π − arcsin A − θ)/2π."""
    a = mpmath.asin(IMP.exact_sin_argument(d, e, m))
    th = IMP.exact_theta(d)
    return (a - th) / (2 * mpmath.pi) if phase == "in" else (mpmath.pi - a - th) / (2 * mpmath.pi)


@pytest.mark.parametrize("phase", ["in", "out"])
def test_equivalence_with_impacting_model(phase):
    with mpmath.workdps(DPS):
        d, m = mpmath.mpf("1e-3"), 1
        e, b = 2 * d, 3 * d
        kappas = [mpmath.mpf(10) ** j for j in (7, 8, 9, 10)]
        v_imp = IMP.exact_v(d, m)
        phi_imp = impact_phi(phase, d, e, m)
        diffs = {q: [] for q in ("va_minus_impact", "vb_minus_impact", "va_minus_vb", "midcontact_minus_impact", "sigma")}
        for k in kappas:
            ph, sg, a, bb = exact_orbit(phase, d, e, b, k, m)
            diffs["va_minus_impact"].append(a - v_imp)
            diffs["vb_minus_impact"].append(bb - v_imp)
            diffs["va_minus_vb"].append(a - bb)
            diffs["midcontact_minus_impact"].append(ph + sg / 2 - phi_imp)
            diffs["sigma"].append(sg)
        for q, ys in diffs.items():
            # Derived rate: q ≈ κ^(−1/2) Σ cₖ δ^(k−1) (eqs. 105-108 as series, κ₁ = κδ²).
            c = getattr(G, f"{q}_kappa_{phase}_coeffs")(e / d, m)
            pred = sum(ck * d ** (k - 1) for k, ck in enumerate(c))
            s = slope(kappas, ys)
            assert abs(s + 0.5) <= 0.3, (q, s)
            ratio = ys[-1] * mpmath.sqrt(kappas[-1]) / pred
            assert abs(ratio - 1) < 1e-3, (q, ratio)  # observed ≤ 7e-5


# -- stability: the exact flow, iterated -----------------------------------------------------

class ExactFlow:
    """Time-m map of eq. (14) (PWL), from the middle of the orbit's freeplay leg.

    Closed-form segments (generated/model_*: the flow (*) of derive/model.py); every
    boundary time is a bracketed mpmath.findroot of y − β on the current segment.
    """

    def __init__(self, d, e, b, k, m, orbit):
        self.p = (d, e, b, k, m)
        self.phi, self.sigma, self.va, self.vb = orbit
        self.t_s = self.phi + self.sigma + (m - self.sigma) / 2  # section time
        self.X = list(MM.freeplay_state(self.phi + self.sigma, (m - self.sigma) / 2, b, -self.vb, d, e))

    def period_map(self, X):
        d, e, b, k, m = self.p
        t0, half = self.t_s, (m - self.sigma) / 2
        # freeplay until y = β (y' > 0 and increasing there, eq. 37: one crossing in the bracket)
        yfp = lambda s: MM.freeplay_state(t0, s, X[0], X[1], d, e)[0] - b
        s1 = mpmath.findroot(yfp, (half / 2, half + self.sigma / 2), solver="anderson")
        Xc = MM.freeplay_state(t0, s1, X[0], X[1], d, e)
        # contact until y = β again (y − β changes sign once in (σ/2, 3σ/2))
        yc = lambda s: MM.contact_plus_state(t0 + s1, s, b, Xc[1], d, e, b, k)[0] - b
        s2 = mpmath.findroot(yc, (self.sigma / 2, 3 * self.sigma / 2), solver="anderson")
        Xf = MM.contact_plus_state(t0 + s1, s2, b, Xc[1], d, e, b, k)
        out = MM.freeplay_state(t0 + s1 + s2, m - s1 - s2, b, Xf[1], d, e)
        return [out[0], out[1]]


def _orbit_and_flow(phase):
    d = mpmath.mpf("0.01")
    e, b, k, m = 2 * d, 3 * d, 10 / d**2, 1
    orbit = exact_orbit(phase, d, e, b, k, m)
    return (d, e, b, k, m), orbit, ExactFlow(d, e, b, k, m, orbit)


def _eig_A2(p, orbit):
    A = G.monodromy(*orbit, *p)
    ev, _ = mpmath.eig(mpmath.matrix([[A[0], A[1]], [A[2], A[3]]]))
    return sorted(ev, key=lambda z: -abs(z))


@pytest.mark.parametrize("phase", ["in", "out"])
def test_monodromy_is_the_linearised_exact_flow(phase):
    with mpmath.workdps(DPS):
        p, orbit, fl = _orbit_and_flow(phase)
        X0 = fl.X
        P0 = fl.period_map(X0)
        assert max(abs(a - b) for a, b in zip(P0, X0)) < mpmath.mpf(10) ** -30  # it is a fixed point
        h = mpmath.mpf(10) ** -15
        cols = []
        for j in range(2):
            Xp = list(X0); Xp[j] += h
            Xm = list(X0); Xm[j] -= h
            a, b = fl.period_map(Xp), fl.period_map(Xm)
            cols.append([(a[i] - b[i]) / (2 * h) for i in range(2)])
        DP = mpmath.matrix([[cols[0][0], cols[1][0]], [cols[0][1], cols[1][1]]])
        A = G.monodromy(*orbit, *p)
        # DP is A₂ conjugated by the flow from φ to the section: same trace and determinant.
        assert abs(DP[0, 0] + DP[1, 1] - (A[0] + A[3])) < 1e-20
        assert abs(mpmath.det(DP) - (A[0] * A[3] - A[1] * A[2])) < 1e-20
        assert abs(A[0] * A[3] - A[1] * A[2] - mpmath.exp(-p[0] * p[4])) < 1e-30  # 6.2.3 (1)
        # fold / pd conditions are tr ∓ (1 + det)
        tr, det = A[0] + A[3], A[0] * A[3] - A[1] * A[2]
        assert abs(G.fold_condition(*orbit, *p) - (tr - 1 - det)) < 1e-30
        assert abs(G.pd_condition(*orbit, *p) - (tr + 1 + det)) < 1e-30


def test_in_phase_orbit_is_unstable_by_iteration():
    with mpmath.workdps(DPS):
        p, orbit, fl = _orbit_and_flow("in")
        lam = _eig_A2(p, orbit)
        assert abs(mpmath.im(lam[0])) < 1e-30 and mpmath.re(lam[0]) > 1  # A₂: real multiplier > 1
        X = [fl.X[0] + mpmath.mpf(10) ** -20, fl.X[1]]
        gaps = []
        for _ in range(10):
            X = fl.period_map(X)
            gaps.append(mpmath.sqrt(sum((a - b) ** 2 for a, b in zip(X, fl.X))))
        assert abs(gaps[-1] / gaps[-2] - mpmath.re(lam[0])) < 1e-3 * mpmath.re(lam[0])


def test_out_of_phase_orbit_is_stable_by_iteration():
    with mpmath.workdps(DPS):
        p, orbit, fl = _orbit_and_flow("out")
        lam = _eig_A2(p, orbit)
        d, m = p[0], p[4]
        assert abs(mpmath.im(lam[0])) > 1e-6  # complex pair ...
        assert abs(abs(lam[0]) - mpmath.exp(-d * m / 2)) < 1e-30  # ... of modulus e^(−δm/2) < 1
        # Left eigenvector w of the linearised map: w·(X_n − X*) is multiplied by λ each period.
        h = mpmath.mpf(10) ** -15
        cols = []
        for j in range(2):
            Xp = list(fl.X); Xp[j] += h
            Xm = list(fl.X); Xm[j] -= h
            a, b = fl.period_map(Xp), fl.period_map(Xm)
            cols.append([(a[i] - b[i]) / (2 * h) for i in range(2)])
        DP = mpmath.matrix([[cols[0][0], cols[1][0]], [cols[0][1], cols[1][1]]])
        ev, wl = mpmath.eig(DP.T)
        w = wl.column(0)
        z = lambda X: w[0] * (X[0] - fl.X[0]) + w[1] * (X[1] - fl.X[1])
        X = [fl.X[0], fl.X[1] + mpmath.mpf(10) ** -20]
        z0, N = z(X), 40
        for _ in range(N):
            X = fl.period_map(X)
        rate = abs(z(X) / z0) ** (mpmath.mpf(1) / N)
        assert rate < 1
        assert abs(rate - abs(lam[0])) < 1e-8
