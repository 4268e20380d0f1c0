"""Certified orbits (issue 12, item 1): ball-arithmetic proofs with python-flint.

* every orbit at the Fig. 17 parameters (both models) and P(20,7,0) is proven: a unique
  root in a box, every leg in its regime, the stability verdict; the enclosures contain
  the engine's mpmath values;
* near grazing the proof fails for the right reason: P(1,1,0) out-of-phase at δ = 2e-3,
  ε = 5e-3 and β = β* ± 1e-25 (β* from ``locate --event graze``, for the binary64 δ, ε):
  at 64 bits admissibility is undecided ("precision too low"), at 128 bits β* + 1e-25 is
  proven and β* − 1e-25 is proven to cross the wall;
* the arb flavour and arb φ₃ enclose the mpmath values; the CLI does not import flint.
"""

import json
import subprocess
import sys

import mpmath
import pytest

flint = pytest.importorskip("flint")

from gearrattle import cli, engine  # noqa: E402
from gearrattle.certify import certify  # noqa: E402
from gearrattle.orbits import orbits  # noqa: E402
from gearrattle.params import FIG17, Params  # noqa: E402
from gearrattle.schema import validate  # noqa: E402

FIG = {"impact": Params(FIG17["delta"], FIG17["eps"], FIG17["beta"]),
       "pwl": Params(FIG17["delta"], FIG17["eps"], FIG17["beta"], FIG17["kappa"])}
#: Strobe states at t0 = 0 of the P(20,7,0) attractor, from `gearrattle simulate --settle --refine --json`.
P20 = {"impact": (8.820837083270579e-07, 0.00031786789500425907),
       "pwl": (9.819077165767868e-07, 0.0003178662386537851)}
BSTAR = "0.00169744595081669910249461797472"  # locate --family P10 --m 1 --phase out --event graze --digits 30


def _contains(text: str, value) -> bool:
    mid, rad = text.split(" ± ")
    with mpmath.workdps(60):
        return abs(mpmath.mpf(mid) - mpmath.mpf(value)) <= mpmath.mpf(rad)


@pytest.mark.parametrize("model", ["impact", "pwl"])
def test_every_fig17_orbit_is_certified(model):
    found = orbits(FIG[model], 3, exact=True, digits=30)
    assert len(found) == 12
    for o in found:
        c = certify(o)
        assert c.certified, (o.type, o.phase, c.message)
        js = c.as_json()
        assert js["stability"]["verdict"] == ("stable" if o.stable else "unstable")
        # At the engine's own (binary64) parameters the enclosures agree with its 30-digit root.
        cb = certify(o, convention="binary").as_json()
        for name, val in o.orbit.unknowns().items():
            with mpmath.workdps(50):
                mid = mpmath.mpf(cb["root"]["unknowns"][name].split(" ± ")[0])
                assert abs(mid - val) < 1e-27 * max(abs(val), 1e-3), (o.type, name)
        for (re, im), z in zip(js["stability"]["multipliers"], o.multipliers):
            assert abs(float(re.split()[0]) - z.real) < 1e-13 and abs(float(im.split()[0]) - z.imag) < 1e-13


@pytest.mark.parametrize("model", ["impact", "pwl"])
def test_p20_7_0_is_certified(model):
    orb = engine.refine(FIG[model], *P20[model], 0.0, 20)
    assert str(orb.type) == "P(20,7,0)"
    c = certify(orb)
    assert c.certified and c.stability.data["verdict"] == "stable", c.message
    assert len(c.admissibility.data["legs"]) == (7 if model == "impact" else 14)
    assert c.seconds < 5
    # det M = e^(−20δ) (section 6.1.3) lies in the certified determinant's ball.
    with mpmath.workdps(50):
        assert _contains(c.stability.data["det"], mpmath.exp(-20 * mpmath.mpf("5e-5")))


def _near_graze():
    """P(1,1,0) out-of-phase just clear of its grazing (a float β: the seed)."""
    p = Params(2e-3, 5e-3, float(BSTAR) + 1e-9)
    (o,) = [o for o in orbits(p, 1, exact=True, family="P10") if o.phase == "out"]
    return o


def _beta(offset: str) -> str:
    with mpmath.workdps(50):
        return mpmath.nstr(mpmath.mpf(BSTAR) + mpmath.mpf(offset), 40)


def test_near_grazing_proof_fails_at_low_precision():
    o = _near_graze()
    c = certify(o, prec=64, values={"beta": _beta("1e-25")}, convention="binary")
    assert not c.certified and c.failed == "admissibility"
    assert c.root.certified  # the root is proven; what fails is the leg's clearance of −β
    assert c.admissibility.data["reason"] == "precision too low"
    assert "wall −β" in c.message and "raise the precision" in c.message
    good = certify(o, prec=128, values={"beta": _beta("1e-25")}, convention="binary")
    assert good.certified, good.message
    bad = certify(o, prec=128, values={"beta": _beta("-1e-25")}, convention="binary")
    assert not bad.certified and bad.admissibility.data["reason"] == "crosses the wall"
    assert "proven: not an orbit of this type" in bad.message


def test_cli_certify_json_and_text(capsys):
    assert cli.main(["orbits", "--m-max", "1", "--family", "P10", "--certify", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert validate(d) == []
    assert all(o["certificate"]["certified"] for o in d["orbits"])
    assert cli.main(["orbits", "--m-max", "1", "--family", "P10", "--certify"]) == 0
    out = capsys.readouterr().out
    assert out.count("certificate: proven at 128 bits") == 2


def _encloses(g, r) -> bool:
    """The ball g holds the 40-digit r, up to r's own rounding."""
    mid = mpmath.mpf(g.mid().str(45, radius=False))
    return abs(mid - r) <= mpmath.mpf(g.rad().str(5, radius=False)) * 2 + mpmath.mpf(10) ** -36 * abs(r)


def test_arb_flavour_encloses_mpmath():
    from flint import arb, ctx

    from gearrattle.generated import model_arb, model_mpmath
    from gearrattle.special import arb_phi3, mp_phi3
    args = dict(t0="0.3", s="0.7", y0="6e-4", v0="-3e-4", delta="5e-5", epsilon="1e-4", beta="6e-4", kappa="1e8")
    old = ctx.prec
    ctx.prec = 128
    try:
        with mpmath.workdps(40):
            for name in ("freeplay_state", "contact_plus_state", "contact_minus_jacobian"):
                fa, fm = getattr(model_arb, name), getattr(model_mpmath, name)
                keys = fa.__code__.co_varnames[:fa.__code__.co_argcount]
                got = fa(*(arb(args[k]) for k in keys))
                ref = fm(*(mpmath.mpf(args[k]) for k in keys))
                for g, r in zip(got, ref):
                    assert _encloses(arb(g), r), name
            for a in ("1e-7", "-0.4", "1.9", "-5"):
                assert _encloses(arb_phi3(arb(a)), mp_phi3(mpmath.mpf(a)))
    finally:
        ctx.prec = old


def test_cli_does_not_import_flint():
    code = "import sys, gearrattle.cli; sys.exit(any(m.split('.')[0] == 'flint' for m in sys.modules))"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
