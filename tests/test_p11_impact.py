"""Impacting P(m,1,1) orbits, section 7.1, measured against exact 50-digit roots.

Only the generated modules and mpmath are used (the runtime integrates the family
later). Key verified results (ε = ε₁δ, β = β₁δ, δ = 10⁻³ … 1.25·10⁻⁴):
- (117)-(132): every printed truncation has error O(δ³), not O(δ²): the δ²
  coefficients vanish, in all four cases, m = 1…4;
- (142)-(145): the exact −1 locus approaches the asymptotic line with ε-distance O(δ³);
- stability from the multipliers of (141) agrees with direct iteration of the exact
  impact map (closed-form freeplay flow, impact times by findroot).
"""

import mpmath
import pytest

from gearrattle.generated import model_mpmath as flow
from gearrattle.generated import p11_impact_mpmath as P

DPS = 50  # issue 4: fitted orders against 50-digit roots
DELTAS = ["1e-3", "5e-4", "2.5e-4", "1.25e-4"]
UNK = P.UNKNOWNS


def parity(m):
    return "odd" if m % 2 else "even"


def seed(phase, m, e1, b1, d):
    """Σ x_k δᵏ from the generated coefficients (ORDER terms)."""
    out = []
    for name in UNK:
        cs = getattr(P, f"{name}_{phase}_{parity(m)}_coeffs")(e1, b1, m)
        out.append(sum(c * d**k for k, c in enumerate(cs)))
    return out, {name: getattr(P, f"{name}_{phase}_{parity(m)}_coeffs")(e1, b1, m) for name in UNK}


def root(d, e, b, m, guess):
    f = lambda *x: P.residuals(*x, d, e, b, m)
    J = lambda *x: _jac(x, d, e, b, m)
    return list(mpmath.findroot(f, guess, J=J))


def _jac(x, d, e, b, m):
    vals = P.jacobian(*x, d, e, b, m)
    M = mpmath.matrix(4, 4)
    for i in range(4):
        for k in range(4):
            M[i, k] = vals[4 * i + k]
    return M


def slope(xs, ys):
    lx = [mpmath.log(x) for x in xs]
    ly = [mpmath.log(y) for y in ys]
    n = len(xs)
    mx, my = sum(lx) / n, sum(ly) / n
    return float(sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx))


@pytest.mark.parametrize("m", [1, 2, 3, 4])
@pytest.mark.parametrize("phase", ["in", "out"])
def test_expansion_orders(phase, m):
    """(117)-(132): truncations after δ¹ (printed) and δ² (generated) both err at O(δ³)."""
    e1, b1 = mpmath.mpf(3), mpmath.mpf(3 * m * m) / 2  # β₁ > πm²/4 + ε₁/4π²: v₂ > 0, a true orbit
    with mpmath.workdps(DPS):
        errs = {(n, k): [] for n in UNK for k in (1, 2)}
        ds = [mpmath.mpf(x) for x in DELTAS]
        for d in ds:
            guess, cs = seed(phase, m, e1, b1, d)
            x = root(d, e1 * d, b1 * d, m, guess)
            assert x[3] > 0 and x[2] > 0  # the itinerary (133)-(136) holds
            # ψ − φ → m/2 (the ansatz of derive/p11_impact.py): the gap is (ψ₁ − φ₁)δ
            assert abs(x[1] - x[0] - mpmath.mpf(m) / 2) < 15 * d
            for n, xv in zip(UNK, x):
                for k in (1, 2):
                    errs[(n, k)].append(abs(xv - sum(c * d**i for i, c in enumerate(cs[n][: k + 1]))))
        for (n, k), es in errs.items():
            assert slope(ds, es) == pytest.approx(3.0, abs=0.3), (n, k)


def _extended_root(d, b, m, phase, cond, e1_line):
    """Solve gluing (116) + cond(multiplier) = 0 for (x, ε) at β = b, seeded on the line."""
    e = e1_line * d
    guess, _ = seed(phase, m, e1_line, b / d, d)
    x = root(d, e, b, m, guess)

    def F(*z):
        return list(P.residuals(*z[:4], d, z[4], b, m)) + [cond(*z[:4], d, z[4], b, m)]

    z = mpmath.findroot(F, x + [e])
    return z


@pytest.mark.parametrize("m,phase", [(2, "in"), (1, "in"), (3, "in"), (2, "out"), (4, "out")])
def test_period_doubling_line(m, phase):
    """(142)-(145): the exact −1 locus at β = β₁δ tends to ε = ε₁*(β₁)δ.

    The leading-order line is derived with relative error O(δ), i.e. |Δε| = O(δ²); the
    exact locus is one order closer, |Δε| = O(δ³) (measured; like the δ² coefficients of
    the orbit, the δ¹ coefficient of the −1 condition vanishes). (144) is not tested: its
    positive root needs β < m²πδ/4, where (135) has v₂ < 0 — no such orbit exists.
    """
    b1 = mpmath.mpf(4 * m * m)
    with mpmath.workdps(DPS):
        lines = [r for r in getattr(P, f"pd_eps1_{phase}_{parity(m)}")(b1, m) if r > 0]
        e1 = max(lines)
        ds = [mpmath.mpf(x) for x in DELTAS]
        gaps = []
        for d in ds:
            z = _extended_root(d, b1 * d, m, phase, P.pd_condition, e1)
            assert z[3] > 0
            gaps.append(abs(z[4] - e1 * d))
        assert slope(ds, gaps) == pytest.approx(3.0, abs=0.3)


# -- direct iteration of the exact impact map ------------------------------------------

def impact_map(t0, w, d, e, b, m_guess_dt):
    """From y = +β at t0 with y' = −w (just after the impact): next impact at +β.

    Leg a is the closed-form freeplay flow until y = −β (findroot from the previous
    duration), reflected there; leg b likewise up to +β. Returns (t1, w1) with the
    outgoing velocity −w1 after the second impact, and both durations.
    """
    da, db = m_guess_dt
    ya = lambda s: flow.freeplay_state(t0, s, b, -w, d, e)
    sa = mpmath.findroot(lambda s: ya(s)[0] + b, da)
    y1, u1 = ya(sa)
    assert u1 < 0
    t1 = t0 + sa
    yb = lambda s: flow.freeplay_state(t1, s, -b, -u1, d, e)
    sb = mpmath.findroot(lambda s: yb(s)[0] - b, db)
    y2, u2 = yb(sb)
    assert u2 > 0
    return t0 + sa + sb, u2, (sa, sb)


@pytest.mark.parametrize("m,phase", [(1, "in"), (1, "out"), (2, "in"), (2, "out"), (3, "in")])
def test_stability_by_iteration(m, phase):
    """Multipliers of the generated A₃ (141) equal those of the exact impact map on the
    section y = +β (finite differences of one iterate, 40 digits); a stable orbit
    attracts a perturbed start over 100 iterates, an unstable one repels it."""
    d = mpmath.mpf("1e-3")
    e1, b1 = mpmath.mpf(3), mpmath.mpf(3 * m * m) / 2
    with mpmath.workdps(DPS):
        e, b = e1 * d, b1 * d
        guess, _ = seed(phase, m, e1, b1, d)
        phi, psi, v1, v2 = root(d, e, b, m, guess)
        A = P.monodromy(phi, psi, v1, v2, d, e, b, m)
        lam = sorted(mpmath.eig(mpmath.matrix([[A[0], A[1]], [A[2], A[3]]]))[0], key=lambda z: (z.real, z.imag))
        durs = (psi - phi, m - (psi - phi))
        step = lambda t, w: impact_map(t, w, d, e, b, durs)[:2]
        h = mpmath.mpf("1e-15")
        t0, w0 = step(phi, v1)
        assert abs(t0 - m - phi) < mpmath.mpf("1e-30") and abs(w0 - v1) < mpmath.mpf("1e-30")
        cols = []
        for dt, dw in ((h, 0), (0, h)):
            t1, w1 = step(phi + dt, v1 + dw)
            cols.append(((t1 - t0) / h, (w1 - w0) / h))
        J = mpmath.matrix([[cols[0][0], cols[1][0]], [cols[0][1], cols[1][1]]])
        mu = sorted(mpmath.eig(J)[0], key=lambda z: (z.real, z.imag))
        for a in lam:
            assert min(abs(a - c) for c in mu) < mpmath.mpf("1e-10") * max(1, abs(a)), (lam, mu)
        r = max(abs(z) for z in lam)
        # Iterate from a perturbed start. A stable pair has |λ| = e^(−δm/2) (det A₃ =
        # e^(−δm)) and turns by arg λ per iterate, so compare the largest deviation over
        # a window of iterates (a whole turn) at the start and at the end.
        t, w = phi + mpmath.mpf("1e-12"), v1
        devs = []
        for _ in range(200):
            t, w = step(t, w)
            t -= m
            devs.append(abs(t - phi) + abs(w - v1) / v1)
            if devs[-1] > mpmath.mpf("1e-7"):
                break  # unstable: stop before the itinerary breaks
        first, last = max(devs[:20]), max(devs[-20:])
        assert (last < first) == (r < 1), (r, first, last, len(devs))
        if r < 1:
            assert float(last / first) == pytest.approx(float(r ** (len(devs) - 20)), rel=0.5)


# -- section 7.2: the PWL P(m,1,1) orbit tends to the impacting one as κ → ∞ ----------

@pytest.mark.parametrize("m,phase", [(1, "in"), (2, "out")])
def test_pwl_converges_to_impacting(m, phase):
    """Roots of the eight PWL gluing equations (151), seeded from the impacting orbit
    with half-oscillation contacts σ = π/ω (eq. 34), approach it as κ grows."""
    from gearrattle.generated import p11_pwl_mpmath as W

    d = mpmath.mpf("1e-3")
    e1, b1 = mpmath.mpf(3), mpmath.mpf(3 * m * m) / 2
    with mpmath.workdps(30):
        e, b = e1 * d, b1 * d
        guess, _ = seed(phase, m, e1, b1, d)
        phi, psi, v1, v2 = root(d, e, b, m, guess)
        gaps = []
        kappas = [mpmath.mpf(10) ** k for k in (6, 7, 8)]
        for kap in kappas:
            sig = mpmath.pi / mpmath.sqrt(2 * kap - d**2 / 4)
            x0 = [phi, psi, sig, sig, v1, v1, v2, v2]
            z = mpmath.findroot(lambda *x: W.residuals(*x, d, e, b, kap, m), x0)
            assert z[2] > 0 and z[3] > 0 and all(z[k] > 0 for k in range(4, 8))
            gaps.append(max(abs(z[0] - phi), abs(z[1] - psi)))
        # The contact time π/ω ~ κ^(−1/2) shifts the impact instants: gap = O(κ^(−1/2)).
        s = slope(kappas, gaps)
        assert s == pytest.approx(-0.5, abs=0.2), gaps
