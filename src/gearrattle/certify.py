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

4. **Bifurcation points** (:func:`certify_point`; ``locate``/``continue --certify``): Krawczyk
   on the augmented system (gluing equations + the fold / period-doubling / grazing
   condition, the parameter free), its Jacobian over the box by forward-mode automatic
   differentiation on balls (:class:`_Dual`), which encloses the parameter value; then
   claims 2-3 for every point of that box, the grazing's one tangency allowed exactly.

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
        r = sh.r
        if isinstance(r, mpmath.mpf):
            # an mpf r would turn every ball it multiplies into an mpf (mpmath reads arb's _mpf_):
            # only an r that is a binary64 number exactly is taken, as that float.
            if mpmath.mpf(float(r)) != r:
                raise ValueError(f"certificates need r as a binary64 number (got {r})")
            r = float(r)
        super().__init__(sh.walls, sh.period, sh.params, r)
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
    event: str | None = None  # bifurcation points: "fold", "period-doubling" or "grazing"

    @property
    def message(self) -> str:
        head = "" if self.parameter is None or not self.parameter.certified else f"{self.parameter.message}; "
        if self.certified:
            return (f"certified at {self.prec} bits: {head}{self.root.message}; {self.admissibility.message}; "
                    f"{self.stability.message}")
        part = {"root": self.root, "admissibility": self.admissibility, "stability": self.stability}[self.failed]
        return f"not certified at {self.prec} bits: {head}{self.failed} — {part.message}"

    def as_json(self) -> dict:
        out = {"certified": bool(self.certified), "prec": int(self.prec), "failed": self.failed,
               "message": self.message, "params": self.params, "root": self.root.as_json(),
               "admissibility": None if self.admissibility is None else self.admissibility.as_json(),
               "stability": None if self.stability is None else self.stability.as_json(),
               "seconds": round(float(self.seconds), 4)}
        if self.parameter is not None:
            out["event"] = self.event
            out["parameter"] = self.parameter.as_json()
        return out

    def line(self) -> str:
        """One line for the text output."""
        if self.certified:
            r = self.root.data
            if self.parameter is not None:
                return (f"certificate: {self.event} proven at {self.prec} bits in {self.seconds:.2f} s — "
                        f"{self.parameter.message}; {self.admissibility.message}; {self.stability.message}")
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


def _leg_pieces(sh, C, i, x, beta, touch=None):
    """Decide leg i over the root box: (ok, verdict dict). ``touch`` = (T, wall): the leg
    touches y = wall·β exactly once, at a time τ* ∈ T (a ball, from entry) where y' = 0
    (a grazing point, proven by the augmented system): on a neighbourhood N ⊃ T the
    curvature y'' must point into the regime, so y is on the wall at τ* only; the rest of
    the leg is decided as usual."""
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

    segs = [(arb(0), s, True, True)]
    pieces, lo, hi = 0, None, None
    touched = None
    if touch is not None:
        T, wt = touch
        into = -wt if side == 0 else side  # y'' must point away from the touched wall, into the regime
        # wide enough that y clears the wall by ½|y''|w² ≫ 2^−prec at its edges, narrow enough
        # for crude enclosures of y'' over it: w = s·2^(−prec/4)
        w_n = max(float(T.rad()) * 2 ** 10, float(s.mid()) * 2.0 ** (-_flint().ctx.prec / 4))
        a_n = T.lower() - w_n
        b_n = T.upper() + w_n
        end_lo, end_hi = a_n <= 0, b_n >= s.lower()
        Nlo = arb(0) if end_lo else a_n
        Nhi = s if end_hi else b_n
        N = Nlo.union(Nhi)
        yN, vN = st(N)
        _, AN = sh._field(C, leg, t0 + N, yN, vN)
        far_ok = (wt * yN > -beta) if side == 0 else True
        if not (into * AN > 0 and far_ok):
            return False, {"reason": "crosses the wall" if into * AN < 0 else "precision too low", "message": (
                               f"leg {i} ({leg.regime}): at its tangency to the wall {'+β' if wt > 0 else '−β'} the "
                               f"curvature y'' = {ball(AN, 6)} is not proven to point into the regime"
                               + ("" if far_ok else " or y reaches the opposite wall") + " near the touching point")}
        segs = ([] if end_lo else [(arb(0), a_n, True, False)]) + ([] if end_hi else [(b_n, s, False, True)])
        for e in (wt * beta, yN.upper() if wt < 0 else yN.lower()):
            lo = e.lower() if lo is None or e.lower() < lo else lo
            hi = e.upper() if hi is None or e.upper() > hi else hi
        touched = {"at": ball(t0 + T, _msg_digits()), "wall": "+" if wt > 0 else "-", "curvature": ball(AN, 6),
                   "neighbourhood": [_bounds(t0 + Nlo)[0], _bounds(t0 + Nhi)[1]]}
    stack = [(g, Fraction(k, 8), Fraction(k + 1, 8), 0) for g in range(len(segs) - 1, -1, -1)
             for k in range(7, -1, -1)]
    while stack:
        g, fa, fb, depth = stack.pop()
        sa, sb, sfirst, slast = segs[g]
        pieces += 1
        if pieces > MAX_PIECES:
            return False, {"reason": "subdivision limit", "message": f"leg {i} ({leg.regime}): undecided after "
                           f"{MAX_PIECES} pieces (a leg touching a wall?)"}
        fm = (fa + fb) / 2
        ta, tb, tm = (sa + arb(f.numerator) / f.denominator * (sb - sa) for f in (fa, fb, fm))
        P = ta.union(tb)
        D = P - tm
        yP, vP = st(P)
        ym, vm = st(tm)
        for _ in range(2):
            _, A = sh._field(C, leg, t0 + P, yP, vP)
            vP = (vm + A * D).intersection(vP)
            yP = (ym + vm * D + A * (D * D) / 2).intersection(ym + vP * D).intersection(yP)
        first, last = sfirst and fa == 0, slast and fb == 1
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
        stack.append((g, fm, fb, depth + 1))
        stack.append((g, fa, fm, depth + 1))
    y1, v1 = st(s)
    rng = [_bounds(lo)[0], _bounds(hi)[1]]
    out = {"regime": leg.regime, "wall": "+" if w > 0 else "-", "t_in": ball(t0, _msg_digits()),
           "duration": ball(s, _msg_digits()), "v_in": ball(v0, _msg_digits()), "v_out": ball(v1, _msg_digits()),
           "y_range": rng, "pieces": pieces}
    if touched is not None:
        out["touch"] = touched
    return True, out


def _msg_digits() -> int:
    """Digits that show a ball at the working precision."""
    return max(17, int(_flint().ctx.prec * 0.30103) - 1)


def _admissibility(sh: BallShooting, K, touches=None, zero=()) -> Part:
    """``touches`` {leg: (τ* ball, wall)} and ``zero`` (speed indices): the tangencies a
    grazing point has exactly (proven by its augmented system), allowed and nothing else."""
    C = _ArbCtx()
    beta = sh._p(C)[2]
    names = sh.names
    touches = touches or {}
    for j in range(1, sh.size, 2):  # speeds: entering a flight away from the wall, a contact into it
        if j in zero:
            continue  # exactly 0 at a grazing (its condition); the legs' curvature decides
        if not K[j] > 0:
            return Part(False, f"the speed {names[j]} = {ball(K[j], 12)} is not proven positive (wrong-way or "
                               "grazing junction)", {"reason": "junction sign"})
    legs = []
    for i in range(len(sh.legs)):
        ok, info = _leg_pieces(sh, C, i, K, beta, touches.get(i))
        if not ok:
            return Part(False, info["message"], {"reason": info["reason"], "leg": i, "legs": legs})
        legs.append(info)
    n = sum(leg["pieces"] for leg in legs)
    word = "leg inside its regime" if len(legs) == 1 else "legs inside their regimes"
    tang = ""
    if touches:
        tang = (f", touching the wall only at the grazing ({len(touches)} tangency point(s) on legs, y'' "
                "proven to point into the regime there)")
    return Part(True, f"admissible: {len(legs)} {word} ({n} pieces){tang}", {"legs": legs})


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



# -- 4. bifurcation points: the augmented system, Krawczyk with the parameter free ----------
#
# Unknowns u = (x, s…, p): the orbit's event times and speeds, for a turning-point graze the
# time s of the turning point on its leg, and the free parameter p. Equations: the gluing
# equations f(x, p) = 0 plus the condition — 1 − T + Δ = 0 (fold), 1 + T + Δ = 0 (period
# doubling), x_k = 0 (a speed grazing), or y'(s) = 0, y(s) = ±β (a turning point on a wall).
#
# The Jacobian over the box is an interval extension of the exact derivative: every
# residual (the generated arb flows, the field, the monodromy's trace and determinant) is
# evaluated in forward-mode automatic differentiation on balls (:class:`_Dual`: a ball value
# and a ball gradient, each operation's derivative rule applied in ball arithmetic). Each
# rule is the exact derivative of the operation, evaluated on balls, so the gradient at
# the box X encloses {∇g(u) : u ∈ X} — what Krawczyk's J(X) needs; no difference quotient
# is taken. The derivatives of T and Δ are those of the monodromy's product formula (flow
# Jacobians and saltations differentiated in the times, speeds and the parameter).


class _Dual:
    """A ball and its gradient (list of arb, or None for a constant)."""

    __slots__ = ("v", "g")

    def __init__(self, v, g=None):
        self.v, self.g = v, g

    @staticmethod
    def lift(o):
        return o if isinstance(o, _Dual) else _Dual(o)

    def _chain(self, v, d):  # unary op with derivative d
        return _Dual(v, None if self.g is None else [d * gi for gi in self.g])

    def __add__(self, o):
        o = _Dual.lift(o)
        if self.g is None or o.g is None:
            g = self.g if o.g is None else o.g
        else:
            g = [a + b for a, b in zip(self.g, o.g)]
        return _Dual(self.v + o.v, g)

    __radd__ = __add__

    def __neg__(self):
        return _Dual(-self.v, None if self.g is None else [-a for a in self.g])

    def __pos__(self):
        return self

    def __sub__(self, o):
        return self + (-_Dual.lift(o))

    def __rsub__(self, o):
        return _Dual.lift(o) + (-self)

    def __mul__(self, o):
        o = _Dual.lift(o)
        if self.g is None:
            g = None if o.g is None else [self.v * b for b in o.g]
        elif o.g is None:
            g = [a * o.v for a in self.g]
        else:
            g = [a * o.v + self.v * b for a, b in zip(self.g, o.g)]
        return _Dual(self.v * o.v, g)

    __rmul__ = __mul__

    def __truediv__(self, o):
        o = _Dual.lift(o)
        q = self.v / o.v
        if o.g is None:
            g = None if self.g is None else [a / o.v for a in self.g]
        elif self.g is None:
            g = [-q * b / o.v for b in o.g]
        else:
            g = [(a - q * b) / o.v for a, b in zip(self.g, o.g)]
        return _Dual(q, g)

    def __rtruediv__(self, o):
        return _Dual.lift(o) / self

    def __pow__(self, n):
        if not isinstance(n, int):
            raise TypeError("only integer powers on duals")
        if n == 0:
            return _Dual(self.v ** 0)
        return self._chain(self.v ** n, n * self.v ** (n - 1))

    def cos(self):
        return self._chain(self.v.cos(), -self.v.sin())

    def sin(self):
        return self._chain(self.v.sin(), self.v.cos())

    def exp(self):
        e = self.v.exp()
        return self._chain(e, e)

    def expm1(self):
        return self._chain(self.v.expm1(), self.v.exp())

    def sqrt(self):
        r = self.v.sqrt()
        return self._chain(r, 1 / (2 * r))

    def __float__(self):
        return float(self.v.mid())


def _dphi3(a):
    """φ₃'(a) = Σ_{k≥0} (k+1) aᵏ/(k+4)! on the arb ``a``: for |a| ≤ 2 the sum with its tail
    as a radius (consecutive terms shrink by (k+2)/(k+1)·|a|/(k+5) ≤ 4/5, so the tail is at
    most 5 times its first term); elsewhere (φ₂ − 3φ₃)/a, φ₂ = (eᵃ − 1 − a)/a²."""
    from flint import arb, ctx
    from .special import arb_phi3
    m = a.abs_upper()
    if m <= 2:
        acc, k = arb(0), 0
        term, bound = arb(1) / 24, arb(1) / 24  # (k+1)aᵏ/(k+4)! and its bound at |a| = m
        while True:
            acc += term
            k += 1
            term = term * a * (k + 1) / (k * (k + 4))
            bound = bound * m * (k + 1) / (k * (k + 4))
            if bound.upper() * 5 < arb(2) ** (-ctx.prec - 8):
                break
        return acc + arb(0, (5 * bound).upper())
    phi2 = (a.exp() - 1 - a) / (a * a)
    return (phi2 - 3 * arb_phi3(a)) / a


class _Special:
    """The generated arb flows call ``_special.arb_phi3``; on a dual the chain rule."""

    def __init__(self, orig):
        self._orig = orig

    def arb_phi3(self, a):
        if isinstance(a, _Dual):
            return a._chain(self._orig.arb_phi3(a.v), _dphi3(a.v))
        return self._orig.arb_phi3(a)

    def __getattr__(self, name):
        return getattr(self._orig, name)


def _dual_flows():
    from .generated import model_arb
    if not isinstance(model_arb._special, _Special):
        model_arb._special = _Special(model_arb._special)  # arb inputs: unchanged
    return model_arb


class _DMat:
    """A small dense matrix of duals (or arbs, ints): what Shooting builds monodromies with."""

    def __init__(self, rows):
        self.a = [list(r) for r in rows]

    def __getitem__(self, ij):
        return self.a[ij[0]][ij[1]]

    def __setitem__(self, ij, v):
        self.a[ij[0]][ij[1]] = v

    def __mul__(self, o):
        n, k, m = len(self.a), len(o.a), len(o.a[0])
        return _DMat([[sum((self.a[i][l] * o.a[l][j] for l in range(1, k)), self.a[i][0] * o.a[0][j])
                       for j in range(m)] for i in range(n)])


class _DualCtx(_ArbCtx):
    def mpf(self, x):
        if isinstance(x, (_Dual, self.arb)):
            return x
        if isinstance(x, mpmath.mpf):
            return _to_arb(x)
        return self.arb(x)

    def cos(self, x):
        return x.cos() if isinstance(x, _Dual) else self.arb(x).cos()

    def matrix(self, *a):
        if len(a) == 2:
            return _DMat([[0] * a[1] for _ in range(a[0])])
        return _DMat(a[0])

    def eye(self, n):
        return _DMat([[1 if i == j else 0 for j in range(n)] for i in range(n)])


class _ParamShooting(BallShooting):
    """BallShooting with the free parameter set per evaluation: a dual (augmented system) or
    a ball (the orbit's certificate at the enclosed point)."""

    def __init__(self, sh, free, values=None, convention="decimal"):
        super().__init__(sh, values, convention)
        self.free = free
        self.point = None  # the free parameter's arb / dual

    def _p(self, ctx):
        if isinstance(ctx, _ArbCtx):
            pv = list(BallShooting._p(self, _ArbCtx() if isinstance(ctx, _DualCtx) else ctx))
            if self.point is not None:
                pv[("delta", "eps", "beta", "kappa").index(self.free)] = self.point
            return tuple(pv)
        return super()._p(ctx)

    @staticmethod
    def _flows(ctx):
        if isinstance(ctx, _ArbCtx):
            return _dual_flows()
        return Shooting._flows(ctx)


def _cond_kind(cond) -> str:
    name = type(cond).__name__
    if name == "Multiplier":
        return "period-doubling" if cond.sigma > 0 else "fold"
    if name in ("Speed", "Turning"):
        return "grazing"
    raise TypeError(f"no certificate for a condition {cond!r}")


def _aug_eval(sh: _ParamShooting, cond, u, grad=True):
    """The augmented residuals at u (arb balls): a list of duals (gradient over u)."""
    C = _DualCtx()
    N = len(u)
    if grad:
        du = [_Dual(ui, [ui.__class__(1) if j == i else ui.__class__(0) for j in range(N)]) for i, ui in enumerate(u)]
    else:
        du = [_Dual(ui) for ui in u]
    n = sh.size
    x, p = du[:n], du[-1]
    sh.point = p
    try:
        out = [_Dual.lift(r) for r in sh.residuals(C, x)]
        kind = type(cond).__name__
        if kind == "Multiplier":
            M = sh.monodromy(C, x)
            tr = M[0, 0] + M[1, 1]
            det = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
            out.append(_Dual.lift(1 + cond.sigma * tr + det))
        elif kind == "Speed":
            out.append(x[cond.index])
        else:  # Turning
            t0, _, y0, v0 = sh._span(C, x, cond.leg)
            y, v = sh._state(C, sh.legs[cond.leg], t0, du[n], y0, v0)
            out += [_Dual.lift(v), _Dual.lift(y - cond.wall * sh._p(C)[2])]
    finally:
        sh.point = None
    zero = u[0].__class__(0)
    return [(r.v, r.g if r.g is not None else [zero] * N) for r in out]


def _aug_names(sh, cond, free):
    return list(sh.names) + (["s"] if type(cond).__name__ == "Turning" else []) + [free]


def _aug_scale(sh, cond, u):
    beta = float(_flint().arb(sh.values["beta"]))
    sc = [max(abs(float(v)), beta if j % 2 else 1.0) for j, v in enumerate(u[:sh.size])]
    if type(cond).__name__ == "Turning":
        sc.append(max(abs(float(u[sh.size])), 1e-3))
    sc.append(abs(float(u[-1])))
    return sc


def _aug_krawczyk(sh, cond, free, u_seed, prec, digits):
    fl = _flint()
    arb, arb_mat = fl.arb, fl.arb_mat
    N = len(u_seed)
    names = _aug_names(sh, cond, free)
    u = [_to_arb(v) for v in u_seed]
    sc = _aug_scale(sh, cond, u)
    for _ in range(12):  # Newton on midpoints: the box centre
        ev = _aug_eval(sh, cond, u)
        J = arb_mat([[g.mid() for g in r[1]] for r in ev])
        try:
            du = J.solve(arb_mat([[r[0].mid()] for r in ev]))
        except ZeroDivisionError:
            return Part(False, "the augmented Jacobian is singular at the point (a degenerate bifurcation, or the "
                               "condition does not cut the branch transversally)", {"method": "Krawczyk"}), None
        u = [(u[i] - du[i, 0]).mid() for i in range(N)]
        if max(abs(float(du[i, 0].mid())) / sc[i] for i in range(N)) < 2.0 ** (-prec + 8):
            break
    ev = _aug_eval(sh, cond, u)
    try:
        Y = _mids(_mids(arb_mat([[g.mid() for g in r[1]] for r in ev])).inv())
    except ZeroDivisionError:
        return Part(False, "the augmented Jacobian is singular at the point", {"method": "Krawczyk"}), None
    YF = Y * arb_mat([[r[0]] for r in ev])
    eye = _ArbCtx().eye(N)
    rad = [4 * float(abs(YF[i, 0]).upper()) + sc[i] * 2.0 ** (-prec + 12) for i in range(N)]
    worst = None
    for attempt in range(4):
        X = [arb(u[i], rad[i]) for i in range(N)]
        JX = arb_mat([r[1] for r in _aug_eval(sh, cond, X)])
        M = eye - Y * JX
        dX = arb_mat([[X[i] - u[i]] for i in range(N)])
        K = arb_mat([[u[i]] for i in range(N)]) - YF + M * dX
        bad = [i for i in range(N) if not X[i].contains_interior(K[i, 0])]
        q = max(sum(float(abs(M[i, j]).upper()) * rad[j] for j in range(N)) / rad[i] for i in range(N))
        if not bad:
            K = [K[i, 0] for i in range(N)]
            box = max(r / s for r, s in zip(rad, sc))
            data = {"method": "Krawczyk (augmented system, parameter free; Jacobian by ball automatic "
                              "differentiation)",
                    "unknowns": {nm: ball(k, digits) for nm, k in zip(names, K)},
                    "box": {nm: ball(xi, 6) for nm, xi in zip(names, X)},
                    "box_radius": f"{box:.3g}", "contraction": f"{q:.3g}"}
            return Part(True, f"unique solution of the {N} augmented equations (gluing + {_cond_kind(cond)} "
                              f"condition, {free} free) in the box (Krawczyk, contraction {q:.2g})", data), K
        worst = (bad, q)
        rad = [r * 256 for r in rad]
    bad, q = worst
    why = ("the enclosures blew up (not finite): precision too low for this system" if not q == q else
           "the box is too large or the augmented Jacobian too ill-conditioned: ‖I − Y J(X)‖ ≈ "
           f"{q:.3g} ≥ 1" if q >= 1 else
           f"K(X) is not inside X for {', '.join(names[i] for i in bad)} although ‖I − Y J(X)‖ ≈ {q:.3g}: "
           "the residual's enclosure is too wide — precision too low")
    return Part(False, f"Krawczyk's test on the augmented system failed: {why}",
                {"method": "Krawczyk", "failed_unknowns": [names[i] for i in bad], "contraction": f"{q:.3g}"}), None


def _touches(sh, cond, K):
    """The tangency the grazing condition imposes exactly: ({leg: (τ* ball, wall)}, zero speed indices)."""
    kind = type(cond).__name__
    if kind == "Turning":
        return {cond.leg: (K[sh.size], cond.wall)}, ()
    if kind == "Speed":
        C = _ArbCtx()
        L = len(sh.legs)
        i = next(k for k, leg in enumerate(sh.legs) if leg.v == cond.index)
        prev = (i - 1) % L
        s_prev = sh._span(C, K[:sh.size], prev)[1]
        zero = C.arb(0)
        return {i: (zero, sh.legs[i].wall), prev: (s_prev, sh.legs[i].wall)}, (cond.index,)
    return {}, ()


def _bif_stability(sh, K, cond, digits) -> Part:
    """At a fold / period doubling one multiplier is exactly −σ (the condition, proven with
    the root); the other is −σΔ: proven inside the unit circle when |Δ| < 1. At a grazing the
    orbit's own stability (Jury), or — a zero-speed impact — none (the saltation is singular)."""
    kind = type(cond).__name__
    if kind == "Speed" and sh.impacting:
        return Part(False, "not applicable: at a zero-speed impact the saltation matrix (eq. 52) is singular",
                    {"verdict": "undecided", "trace": "", "det": "", "multipliers": [], "moduli": [], "inside": [],
                     "outside": []})
    st = _stability(sh, K, digits)
    if kind != "Multiplier":
        return st
    C = _ArbCtx()
    M = sh.monodromy(C, K)
    det = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    other = -cond.sigma * det
    lam = "+1" if cond.sigma < 0 else "−1"
    d = dict(st.data)
    d["verdict"] = _cond_kind(cond)
    d["multipliers"] = [[("1" if cond.sigma < 0 else "-1") + " ± 0", "0 ± 0"], [ball(other, digits), "0 ± 0"]]
    d["moduli"] = ["1 ± 0", ball(abs(other), digits)]
    ok = bool(abs(other) < 1)
    d["inside"], d["outside"] = [False, ok], [False, bool(abs(other) > 1)]
    if ok:
        return Part(True, f"a multiplier {lam} exactly (the condition), the other −σΔ = {ball(other, 6)} proven "
                          "inside the unit circle: a simple multiplier on the circle", d)
    return Part(False, f"the second multiplier −σΔ = {ball(other, 6)} is not proven inside the unit circle", d)


def certify_point(shooting, x, free: str, value, condition, *, s=None, prec: int = DEFAULT_PREC,
                  values: dict | None = None, convention: str = "decimal", digits: int | None = None) -> Certificate:
    """Prove a bifurcation point: the augmented system (gluing equations + ``condition`` — a
    :mod:`gearrattle.continuation` ``Multiplier``, ``Speed`` or ``Turning`` — with ``free``
    free, seeded at the orbit unknowns ``x``, the turning time ``s`` and ``value``) has a
    unique solution in a box (Krawczyk), which encloses the parameter value; then the orbit
    there: admissible for every point of the box with exactly the condition's tangency
    allowed (grazing), and its multipliers (:func:`_bif_stability`)."""
    start = time.perf_counter()
    if digits is None:
        digits = max(17, int(int(prec) * 0.30103) - 2)
    kind = _cond_kind(condition)
    if free not in ("delta", "eps", "beta", "kappa"):
        raise ValueError(f"a certified bifurcation point needs δ, ε, β or κ free (got {free!r})")
    sh = _ParamShooting(shooting, free, values, convention)
    with _Prec(int(prec)):
        C = _ArbCtx()
        pv = sh._p(C)
        params = {k: ball(v, max(digits, 25)) for k, v in zip(("delta", "eps", "beta", "kappa"), pv)
                  if v is not None and k != free}
        params["convention"] = convention
        seed = list(x) + ([] if s is None else [s]) + [mpmath.mpf(value) if isinstance(value, str) else value]
        if type(condition).__name__ == "Turning" and s is None:
            raise ValueError("a turning-point graze needs the seed s of its time on the leg")
        root, K = _aug_krawczyk(sh, condition, free, seed, int(prec), digits)
        adm = stab = par = None
        failed = None
        if K is None:
            failed = "root"
            par = Part(False, f"no enclosure of {free}: {root.message}", {"name": free})
        else:
            P = K[-1]
            rel = P.rad() / abs(P.mid()) if P.mid() != 0 else P.rad()
            par = Part(True, f"{free} = {ball(P, digits)} at the {kind} (relative radius {_up(rel)})",
                       {"name": free, "kind": kind, "value": ball(P, digits), "bounds": _bounds(P),
                        "radius": _up(P.rad()), "relative_radius": _up(rel)})
            sh.point = P
            Kx = K[:sh.size]
            touch, zero = _touches(sh, condition, K)
            adm = _admissibility(sh, Kx, touch, zero)
            stab = _bif_stability(sh, Kx, condition, digits)
            sh.point = None
            if not adm.certified:
                failed = "admissibility"
            elif not stab.certified and not (type(condition).__name__ == "Speed" and sh.impacting):
                failed = "stability"
    return Certificate(failed is None, int(prec), root, adm, stab, time.perf_counter() - start, params, failed, par,
                       kind)


# -- bifurcation points from `locate` and `continue` -------------------------------------------

_LOCATE_KIND = {"fold": "fold", "pd": "period-doubling", "graze": "grazing", "plus1": "fold"}


def _grazing_condition(sh, x, params, digits):
    """The tangency of an orbit at (numerically) a grazing: a continuation ``Speed`` or
    ``Turning`` condition and, for a turning point, its time's seed (from the exact
    itinerary check with the tangency allowed)."""
    from types import SimpleNamespace

    from .admissibility import check_legs
    from .continuation import Turning, _event_condition
    with mpmath.workdps(digits + 10):
        xm = [mpmath.mpf(v) for v in x]
        adm = check_legs(sh.raw_legs(mpmath.mp, xm), params, digits=digits, grazing=True)
    cond = _event_condition(None, SimpleNamespace(kind="grazing", orbit=SimpleNamespace(admissibility=adm,
                                                                                     shooting=sh)))
    s = None
    if isinstance(cond, Turning):
        t_in = sh._span(mpmath.fp, [float(v) for v in x], cond.leg)[0]
        s = mpmath.mpf(float(adm.grazing_time) - t_in)
    return cond, s


def _condition_for(kind, sh, x, params, digits):
    from .continuation import Multiplier
    if kind == "fold":
        return Multiplier(-1), None
    if kind == "period-doubling":
        return Multiplier(1), None
    return _grazing_condition(sh, x, params, digits)


def certify_located(r: dict, orbit_json: dict, *, kappa=None, restitution: float = 1.0, prec: int = DEFAULT_PREC,
                    digits: int | None = None) -> Certificate:
    """The certificate of a ``locate`` result ``r`` (its free parameter at r["exact"], the
    given ones as typed: convention "decimal"), seeded by the orbit object's events."""
    from .engine import Shooting
    from .itinerary import Event
    from .params import Params
    free = next(k for k in ("delta", "eps", "beta") if k in r and k not in r["given"])
    solved = {**{k: v for k, v in r["given"].items() if k != "kappa"}, free: r[free]}
    p = Params(solved["delta"], solved["eps"], solved["beta"], kappa)
    events = sorted((Event(**e) for e in orbit_json["events"]), key=lambda e: float(e.t))
    walls = [1 if e.wall == "+" else -1 for e in events]
    sh = Shooting(walls, int(r["m"]), p, restitution)
    x = sh.seed(events)
    kind = _LOCATE_KIND[r["event"]]
    dg = int(r.get("digits") or 30)
    with mpmath.workdps(dg + 10):
        value = mpmath.mpf(r["exact"])
        cond, s = _condition_for(kind, sh, x, p, dg)
        return certify_point(sh, x, free, value, cond, s=s, prec=prec, digits=digits)


def certify_event(ev_point, sys, param: str, *, prec: int = DEFAULT_PREC, digits: int | None = None) -> Certificate:
    """The certificate of a branch event (a continuation ``Point`` and its ``System``)."""
    from .continuation import Turning, _event_condition
    orb = ev_point.orbit
    cond = _event_condition(sys, ev_point)
    x, _, q = sys.split(ev_point.u)
    s = None
    if isinstance(cond, Turning):
        t_in = orb.shooting._span(mpmath.fp, [float(v) for v in x], cond.leg)[0]
        s = mpmath.mpf(float(orb.admissibility.grazing_time) - t_in)
    if param == "r":
        raise ValueError("certificates of events in r are not implemented (r is not a ball parameter here)")
    fixed = {k: _exact_text(v) for k, v in sys.setting.base.items() if k in ("delta", "eps", "beta", "kappa")
             and v is not None and k != param}
    return certify_point(orb.shooting, x, param, q[0], cond, s=s, prec=prec, values=fixed, digits=digits)


def _exact_text(v) -> str:
    """A parameter of a continuation setting as the decimal it stands for: a float as typed
    (its repr), an mpf in full."""
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, mpmath.mpf):
        with mpmath.workprec(v.context.prec + 10):
            return mpmath.nstr(v, int(v.context.prec * 0.30103) + 5, strip_zeros=False)
    return str(v)


def certify_branch_point(value, orbit, param: str, *, prec: int = DEFAULT_PREC, digits: int = 30) -> Certificate:
    """The certificate of a branch point: the orbit at ``param`` = ``value`` (its decimal at
    ``digits`` digits, the fixed parameters as typed)."""
    from .schema import fmt
    if param == "r":
        raise ValueError("certificates along r are not implemented")
    return certify(orbit, prec=prec, values={param: fmt(value, digits)})
