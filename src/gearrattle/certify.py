"""Certified orbits: proofs with ball arithmetic (python-flint ``arb``/``acb``).

For an orbit of any type (the engine's :class:`~gearrattle.engine.Shooting`: its unknowns
are the event times and speeds, its gluing equations the generated leg flows), three
claims are proven, each only when the whole ball satisfies it (docs/json.md,
"certificate"):

1. **Root.** The gluing equations f(x) = 0 have exactly one root in a stated box X
   (Krawczyk): with x̃ the midpoint, Y ≈ J(x̃)⁻¹ and J(X) the Jacobian enclosed over the
   box (the generated ``*_jacobian`` flows and eq. (14)'s field, evaluated on balls),

       K(X) = x̃ − Y f(x̃) + (I − Y J(X))(X − x̃) ⊂ int X

   proves existence and uniqueness in X, and the root lies in K(X). The parameters are
   balls around their decimal values (5e-5 is not a binary number), so the proof holds
   for the decimal parameters.
2. **Admissibility.** Every leg stays strictly in its regime between its events
   (freeplay |y| < β; contact beyond its wall) and every entry speed has its sign, for
   every point of the root box. Each leg [0, s] is cut into pieces P (bisected where a
   piece does not decide). On a piece, with τₘ its midpoint and D = P − τₘ,

       y'(P) ⊂ y'(τₘ) + y''(P) D,   y(P) ⊂ y(τₘ) + y'(τₘ) D + ½ y''(P) D²,

   y''(P) from eq. (14) in the leg's regime over crude enclosures (the closed-form flow
   evaluated on the ball P). A piece is decided when its y-enclosure lies inside the
   regime, or — at an end of the leg, where y is on the wall — when y' has the sign
   that moves y into the regime there (so y is strictly monotone, on the wall only at
   the end) and the enclosure clears the opposite wall.
3. **Stability.** The monodromy (flow Jacobians and saltations, section 5.3) enclosed
   over the root box; multipliers from its trace T and determinant Δ in ``acb``,
   λ = (T ± √(T² − 4Δ))/2; both inside the unit circle is proven by the Jury conditions
   |Δ| < 1, |T| < 1 + Δ holding over the whole ball, a multiplier outside by |T| > 1 + Δ
   or Δ > 1; otherwise the verdict is undecided at that precision.

When a proof does not close the certificate says which part failed and why: the
Krawczyk box did not contract (box too large, or the Jacobian too ill-conditioned for
the precision), a leg provably crosses a wall, a leg comes closer to a wall than the
enclosures can resolve at this precision (raise it), or the subdivision limit was hit.

python-flint is imported only here, and only when a proof is asked for.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from decimal import ROUND_CEILING, Decimal
from fractions import Fraction

import mpmath

from .engine import ExactOrbit, Shooting

DEFAULT_PREC = 128  # bits
MAX_DEPTH = 64  # bisections of one piece of a leg
MAX_PIECES = 4000  # pieces per leg


def _flint():
    try:
        import flint
    except ImportError:  # pragma: no cover - the optional extra
        from .errors import GearRattleError
        raise GearRattleError("certificates need python-flint: pip install 'gearrattle[certify]'") from None
    return flint


class _Prec:
    """Set flint's working precision (bits) for a block."""

    def __init__(self, bits: int):
        self.bits = bits

    def __enter__(self):
        ctx = _flint().ctx
        self.old = ctx.prec
        ctx.prec = self.bits
        return self

    def __exit__(self, *exc):
        _flint().ctx.prec = self.old


class _ArbCtx:
    """The ctx operations :class:`~gearrattle.engine.Shooting` uses, on arb balls."""

    def __init__(self):
        fl = _flint()
        self.arb, self.arb_mat = fl.arb, fl.arb_mat

    def mpf(self, x):
        return x if isinstance(x, self.arb) else self.arb(x)

    @property
    def pi(self):
        return self.arb.pi()

    def cos(self, x):
        return self.arb(x).cos()

    def matrix(self, *a):
        return self.arb_mat(a[0], a[1]) if len(a) == 2 else self.arb_mat(a[0])

    def eye(self, n):
        return self.arb_mat(n, n, [1 if i == j else 0 for i in range(n) for j in range(n)])


class BallShooting(Shooting):
    """The engine's gluing equations with the parameters as decimal strings ``values``,
    balls under :class:`_ArbCtx` (the generated arb flows), mpf under ``mpmath.mp``.

    ``convention``: "decimal" (default) reads each float parameter as the decimal it was
    typed as (its repr: the proof covers δ = 5e-5 itself); "binary" as the binary64 number
    the float solvers use (what ``locate`` computes bifurcation values for). ``values``
    (name → decimal string) override single parameters."""

    def __init__(self, sh: Shooting, values: dict | None = None, convention: str = "decimal"):
        super().__init__(sh.walls, sh.period, sh.params, sh.r)
        p = sh.params
        if convention not in ("decimal", "binary"):
            raise ValueError(f"convention is 'decimal' or 'binary' (got {convention!r})")
        txt = repr if convention == "decimal" else (lambda f: str(Decimal(f)))
        self.convention = convention
        self.values = {"delta": txt(p.delta), "eps": txt(p.eps), "beta": txt(p.beta),
                       "kappa": None if p.kappa is None else txt(p.kappa)}
        for k, v in (values or {}).items():
            if k not in self.values or (k == "kappa" and self.values["kappa"] is None):
                raise ValueError(f"no parameter {k!r} in the {p.model} model")
            self.values[k] = str(v)
        self._cache = {}

    def _p(self, ctx):
        if isinstance(ctx, _ArbCtx):
            key = _flint().ctx.prec
            if key not in self._cache:
                a = ctx.arb
                v = self.values
                self._cache[key] = (a(v["delta"]), a(v["eps"]), a(v["beta"]),
                                    None if v["kappa"] is None else a(v["kappa"]))
            return self._cache[key]
        if ctx is mpmath.mp:
            v = self.values
            return (mpmath.mpf(v["delta"]), mpmath.mpf(v["eps"]), mpmath.mpf(v["beta"]),
                    None if v["kappa"] is None else mpmath.mpf(v["kappa"]))
        return super()._p(ctx)

    @staticmethod
    def _flows(ctx):
        if isinstance(ctx, _ArbCtx):
            from .generated import model_arb
            return model_arb
        return Shooting._flows(ctx)


# -- printing balls -------------------------------------------------------------------------

def _up(x, sig: int = 3) -> str:
    """A decimal ≥ the arb ``x`` (its upper bound), ``sig`` significant digits, rounded up."""
    f = float(x.upper())
    if f == 0:
        return "0"
    f = math.nextafter(f, math.inf)  # float() rounds to nearest: one step up covers it
    d = Decimal(f)
    q = Decimal(1).scaleb(d.adjusted() - sig + 1)
    return f"{d.quantize(q, rounding=ROUND_CEILING):.{sig - 1}e}"


def ball(x, digits: int = 20) -> str:
    """"midpoint ± radius" of the arb ``x``: the printed ball contains it (the rounding of the
    midpoint to ``digits`` digits is added to the radius, which is rounded up)."""
    arb = _flint().arb
    m = x.mid()
    s = m.str(digits, radius=False)
    err = abs(arb(s) - m) + x.rad()
    return f"{s} ± {_up(err)}"


def _bounds(x) -> list[str]:
    """[lower, upper] of the arb ``x`` as decimals rounded outward."""
    lo, hi = x.lower(), x.upper()
    return [f"-{_up(-lo, 17)}" if lo < 0 else _down(lo), _up(hi, 17) if hi > 0 else f"-{_down(-hi)}"]


def _down(x) -> str:
    f = float(x)
    if f == 0:
        return "0"
    f = math.nextafter(f, 0.0)
    d = Decimal(f)
    q = Decimal(1).scaleb(d.adjusted() - 16)
    from decimal import ROUND_FLOOR
    return f"{d.quantize(q, rounding=ROUND_FLOOR):.16e}"


# -- the certificate ------------------------------------------------------------------------

@dataclass
class Part:
    """One proven (or not) claim: ``certified`` only with a proof; ``message`` says what
    was proven or what failed and why; ``data`` the enclosures (strings)."""

    certified: bool
    message: str
    data: dict = field(default_factory=dict)

    def as_json(self) -> dict:
        return {"certified": bool(self.certified), "message": self.message, **self.data}


@dataclass
class Certificate:
    certified: bool
    prec: int
    root: Part
    admissibility: Part | None
    stability: Part | None
    seconds: float
    params: dict
    failed: str | None = None
    parameter: Part | None = None  # bifurcation points: the enclosed parameter value

    @property
    def message(self) -> str:
        if self.certified:
            return (f"certified at {self.prec} bits: {self.root.message}; {self.admissibility.message}; "
                    f"{self.stability.message}")
        part = {"root": self.root, "admissibility": self.admissibility, "stability": self.stability}[self.failed]
        return f"not certified at {self.prec} bits: {self.failed} — {part.message}"

    def as_json(self) -> dict:
        out = {"certified": bool(self.certified), "prec": int(self.prec), "failed": self.failed,
               "message": self.message, "params": self.params, "root": self.root.as_json(),
               "admissibility": None if self.admissibility is None else self.admissibility.as_json(),
               "stability": None if self.stability is None else self.stability.as_json(),
               "seconds": round(float(self.seconds), 4)}
        return out

    def line(self) -> str:
        """One line for the text output."""
        if self.certified:
            r = self.root.data
            return (f"certificate: proven at {self.prec} bits in {self.seconds:.2f} s — unique root in a box of "
                    f"relative radius {r['box_radius']}, {self.admissibility.message}, {self.stability.message}")
        return f"certificate: NOT proven — {self.message}"


# -- 1. the root: Krawczyk ------------------------------------------------------------------

def _to_arb(v):
    """An mpf (or number) as an exact arb point (midpoint)."""
    arb = _flint().arb
    if isinstance(v, arb):
        return v.mid()
    sign, man, exp, _ = mpmath.mpf(v)._mpf_
    if not mpmath.isfinite(mpmath.mpf(v)):
        raise ValueError(f"not a finite number: {v!r}")
    return ((-1) ** sign * arb(int(man)) * arb(2) ** int(exp)).mid()


def _mids(m):
    arb_mat = _flint().arb_mat
    return arb_mat([[m[i, j].mid() for j in range(m.ncols())] for i in range(m.nrows())])


def _scale(sh, x):
    """Per-unknown size: |x_i|, at least β (speeds) or 1 (times)."""
    arb = _flint().arb
    beta = arb(sh.values["beta"])
    return [max(abs(float(v)), float(beta) if j % 2 else 1.0) for j, v in enumerate(x)]


def _newton(sh, C, x, prec):
    """A few Newton steps on midpoints at flint's precision: the box centre x̃."""
    arb_mat = _flint().arb_mat
    n = sh.size
    sc = _scale(sh, x)
    for _ in range(12):
        F = sh.residuals(C, x)
        J = _mids(sh.jacobian(C, x))
        try:
            dx = J.solve(arb_mat([[f.mid()] for f in F]))
        except ZeroDivisionError:
            break
        x = [(x[i] - dx[i, 0]).mid() for i in range(n)]
        if max(abs(float(dx[i, 0].mid())) / sc[i] for i in range(n)) < 2.0 ** (-prec + 8):
            break
    return x


def _krawczyk(sh: BallShooting, x_mid, prec: int, digits: int) -> tuple[Part, list | None]:
    fl = _flint()
    arb, arb_mat = fl.arb, fl.arb_mat
    C = _ArbCtx()
    n = sh.size
    x = _newton(sh, C, [_to_arb(v) for v in x_mid], prec)
    F = sh.residuals(C, x)
    try:
        Y = _mids(_mids(sh.jacobian(C, x)).inv())
    except ZeroDivisionError:
        return Part(False, "the Jacobian of the gluing equations is singular at the root (a fold?)"), None
    Fm = arb_mat([[f] for f in F])
    YF = Y * Fm
    sc = _scale(sh, x)
    eye = C.eye(n)
    names = sh.names
    rad = [4 * float(abs(YF[i, 0]).upper()) + sc[i] * 2.0 ** (-prec + 12) for i in range(n)]
    worst = None
    for attempt in range(4):
        X = [arb(x[i], rad[i]) for i in range(n)]
        JX = sh.jacobian(C, X)
        M = eye - Y * JX
        dX = arb_mat([[X[i] - x[i]] for i in range(n)])
        K = arb_mat([[x[i]] for i in range(n)]) - YF + M * dX
        bad = [i for i in range(n) if not X[i].contains_interior(K[i, 0])]
        q = max(sum(float(abs(M[i, j]).upper()) * rad[j] for j in range(n)) / rad[i] for i in range(n))
        if not bad:
            K = [K[i, 0] for i in range(n)]
            box = max(r / s for r, s in zip(rad, sc))
            data = {"method": "Krawczyk", "unknowns": {nm: ball(k, digits) for nm, k in zip(names, K)},
                    "box": {nm: ball(xi, 6) for nm, xi in zip(names, X)},
                    "box_radius": f"{box:.3g}", "contraction": f"{q:.3g}"}
            return Part(True, f"unique root of the {n} gluing equations in the box (Krawczyk, contraction "
                              f"{q:.2g})", data), K
        worst = (bad, q)
        rad = [r * 256 for r in rad]
    bad, q = worst
    why = ("the box is too large or the Jacobian too ill-conditioned: ‖I − Y J(X)‖ ≈ "
           f"{q:.3g} ≥ 1" if q >= 1 else
           f"K(X) is not inside X for {', '.join(names[i] for i in bad)} although ‖I − Y J(X)‖ ≈ {q:.3g}: "
           "the residual's enclosure is too wide — precision too low")
    return Part(False, f"Krawczyk's test failed: {why}",
                {"method": "Krawczyk", "failed_unknowns": [names[i] for i in bad], "contraction": f"{q:.3g}"}), None


# -- 2. admissibility: each leg inside its regime -------------------------------------------

_SIDE = {"freeplay": 0, "contact_plus": 1, "contact_minus": -1}


def _leg_pieces(sh, C, i, x, beta):
    """Decide leg i over the root box: (ok, verdict dict)."""
    arb = C.arb
    leg = sh.legs[i]
    nxt = sh.legs[(i + 1) % len(sh.legs)]
    t0, s, y0, v0 = sh._span(C, x, i)
    side = _SIDE[leg.regime]
    w, w2 = leg.wall, nxt.wall  # entered on w·β, left on w2·β (a contact leg: w2 = w)

    def st(tau):
        return sh._state(C, leg, t0, tau, y0, v0)

    def inside(Y):
        return (Y < beta and Y > -beta) if side == 0 else side * Y > beta

    def outside(Y):
        return (Y > beta or Y < -beta) if side == 0 else side * Y < beta

    def decided(Y, V, first, last):
        if inside(Y):
            return True
        if side == 0:
            if first and last:
                return w2 == -w and -w * V > 0
            if first:
                return -w * V > 0 and w * Y > -beta
            if last:
                return w2 * V > 0 and w2 * Y > -beta
            return False
        if first and last:
            return False
        if first:
            return side * V > 0
        if last:
            return side * V < 0
        return False

    stack = [(Fraction(k, 8), Fraction(k + 1, 8), 0) for k in range(7, -1, -1)]
    pieces, lo, hi = 0, None, None
    while stack:
        fa, fb, depth = stack.pop()
        pieces += 1
        if pieces > MAX_PIECES:
            return False, {"reason": "subdivision limit", "message": f"leg {i} ({leg.regime}): undecided after "
                           f"{MAX_PIECES} pieces (a leg touching a wall?)"}
        fm = (fa + fb) / 2
        ta, tb, tm = (arb(f.numerator) / f.denominator * s for f in (fa, fb, fm))
        P = ta.union(tb)
        D = P - tm
        yP, vP = st(P)
        ym, vm = st(tm)
        for _ in range(2):
            _, A = sh._field(C, leg, t0 + P, yP, vP)
            vP = (vm + A * D).intersection(vP)
            yP = (ym + vm * D + A * (D * D) / 2).intersection(ym + vP * D).intersection(yP)
        first, last = fa == 0, fb == 1
        if decided(yP, vP, first, last):
            if not inside(yP):
                # y is monotone on this end piece: its range is between the wall and the inner end.
                ends = ([w * beta] if first else []) + ([w2 * beta] if last else [])
                ends += [] if first and last else [st(tb if first else ta)[0]]
            else:
                ends = [yP]
            # Track the exact end points (a ball's union rounds its radius outward).
            for e in ends:
                el, eu = e.lower(), e.upper()
                lo = el if lo is None or el < lo else lo
                hi = eu if hi is None or eu > hi else hi
            continue
        t_here = float((t0 + tm).mid())
        wall = ("+β" if float(ym.mid()) > 0 else "−β") if side == 0 else ("+β" if side > 0 else "−β")
        if outside(ym):
            return False, {"reason": "crosses the wall", "message": f"leg {i} ({leg.regime}) leaves its regime "
                           f"near t = {t_here:.9g}: y = {ball(ym, _msg_digits())} is beyond the wall {wall} (proven: not an "
                           "orbit of this type)"}
        if not inside(ym) and not (first or last):
            gap = beta - abs(ym) if side == 0 else side * ym - beta
            return False, {"reason": "precision too low", "message": (
                f"leg {i} ({leg.regime}) comes within {_up(abs(gap) + ym.rad())} of the wall {wall} near t = "
                f"{t_here:.9g} (y = {ball(ym, _msg_digits())}): at {_flint().ctx.prec} bits the enclosure of y itself "
                f"(radius {_up(ym.rad())}) reaches the wall, so no subdivision can decide — a leg touching the wall "
                "to within the precision; raise the precision")}
        if depth >= MAX_DEPTH:
            return False, {"reason": "subdivision limit", "message": f"leg {i} ({leg.regime}): undecided near t = "
                           f"{t_here:.9g} after {MAX_DEPTH} bisections (y = {ball(yP, _msg_digits())}): a leg touching the wall"}
        stack.append((fm, fb, depth + 1))
        stack.append((fa, fm, depth + 1))
    y1, v1 = st(s)
    rng = [_bounds(lo)[0], _bounds(hi)[1]]
    return True, {"regime": leg.regime, "wall": "+" if w > 0 else "-", "t_in": ball(t0, _msg_digits()),
                  "duration": ball(s, _msg_digits()), "v_in": ball(v0, _msg_digits()), "v_out": ball(v1, _msg_digits()),
                  "y_range": rng, "pieces": pieces}


def _msg_digits() -> int:
    """Digits that show a ball at the working precision."""
    return max(17, int(_flint().ctx.prec * 0.30103) - 1)


def _admissibility(sh: BallShooting, K) -> Part:
    C = _ArbCtx()
    beta = sh._p(C)[2]
    names = sh.names
    for j in range(1, sh.size, 2):  # speeds: entering a flight away from the wall, a contact into it
        if not K[j] > 0:
            return Part(False, f"the speed {names[j]} = {ball(K[j], 12)} is not proven positive (wrong-way or "
                               "grazing junction)", {"reason": "junction sign"})
    legs = []
    for i in range(len(sh.legs)):
        ok, info = _leg_pieces(sh, C, i, K, beta)
        if not ok:
            return Part(False, info["message"], {"reason": info["reason"], "leg": i, "legs": legs})
        legs.append(info)
    n = sum(leg["pieces"] for leg in legs)
    word = "leg inside its regime" if len(legs) == 1 else "legs inside their regimes"
    return Part(True, f"admissible: {len(legs)} {word} ({n} pieces)", {"legs": legs})


# -- 3. stability --------------------------------------------------------------------------

def _stability(sh: BallShooting, K, digits: int) -> Part:
    fl = _flint()
    acb = fl.acb
    C = _ArbCtx()
    M = sh.monodromy(C, K)
    tr = M[0, 0] + M[1, 1]
    det = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    disc = tr * tr - 4 * det
    if disc < 0:
        sq = acb(0, (-disc).sqrt())
    elif disc > 0:
        sq = acb(disc.sqrt())
    else:
        sq = acb(disc).sqrt()
    lam = [(acb(tr) + sq) / 2, (acb(tr) - sq) / 2]  # a complex pair: +imag first, as the engine
    if disc > 0 and tr < 0:
        lam.reverse()  # real: largest modulus first
    one = 1 + det
    if abs(det) < 1 and abs(tr) < one:
        verdict, msg = "stable", "stable: both |λ| < 1 proven (Jury: |Δ| < 1, |T| < 1 + Δ)"
    elif abs(tr) > one or det > 1:
        verdict, msg = "unstable", "unstable: a multiplier with |λ| > 1 proven (Jury: |T| > 1 + Δ or Δ > 1)"
    else:
        verdict, msg = "undecided", ("stability undecided at this precision: the multipliers' enclosures reach the "
                                     "unit circle")
    mods = [abs(z) for z in lam]
    data = {"verdict": verdict, "trace": ball(tr, digits), "det": ball(det, digits),
            "multipliers": [[ball(z.real, digits), ball(z.imag, digits)] for z in lam],
            "moduli": [ball(m, digits) for m in mods],
            "inside": [bool(m < 1) for m in mods], "outside": [bool(m > 1) for m in mods]}
    return Part(verdict != "undecided", msg, data)


# -- the entry point -----------------------------------------------------------------------

def certify(orbit, *, prec: int = DEFAULT_PREC, values: dict | None = None, convention: str = "decimal",
            digits: int | None = None) -> Certificate:
    """Prove root, admissibility and stability of ``orbit`` (an engine
    :class:`~gearrattle.engine.ExactOrbit`, or an :class:`gearrattle.orbits.Orbit`, whose
    ``orbit`` is one) at ``prec`` bits. ``values``: parameters as decimal strings
    overriding the orbit's (e.g. β to 40 digits); the orbit's root is then refined there;
    ``convention``: how the float parameters are read (:class:`BallShooting`).
    ``digits``: digits of the printed midpoints (default: what ``prec`` bits hold)."""
    eo = getattr(orbit, "orbit", orbit)
    if not isinstance(eo, ExactOrbit):
        raise TypeError("certify needs an engine ExactOrbit or an orbits.Orbit with its engine orbit")
    start = time.perf_counter()
    if digits is None:
        digits = max(17, int(int(prec) * 0.30103) - 2)
    sh = BallShooting(eo.shooting, values, convention)
    with _Prec(int(prec)):
        C = _ArbCtx()
        pv = sh._p(C)
        params = {k: ball(v, max(digits, 25)) for k, v in zip(("delta", "eps", "beta", "kappa"), pv) if v is not None}
        params["convention"] = convention
        root, K = _krawczyk(sh, eo.x, int(prec), digits)
        adm = stab = None
        failed = None
        if K is None:
            failed = "root"
        else:
            adm = _admissibility(sh, K)
            stab = _stability(sh, K, digits)
            if not adm.certified:
                failed = "admissibility"
            elif not stab.certified:
                failed = "stability"
    return Certificate(failed is None, int(prec), root, adm, stab, time.perf_counter() - start, params, failed)

