"""``gearrattle design``: engineering units in (design.py conversion), what the gear pair does out.

Worked example (hand-checkable, also in design.py's docstring): I = 0.01 kg·m², c = 1e-4 N·m·s/rad,
k_m = 1e8 N/m, r = 50 mm, 1800 rpm (Ω = 30 rev/s), e_X = e_Y = 5 µm at ζ = 60°, full backlash
j = 1e-5 mm:
    δ = c/(ΩI) = 1e-4/(30·0.01) = 1/3000        κ = k_m r²/(Ω²I) = 1e8·0.0025/(900·0.01) = 250000/9
    β = j/(2r) = 1e-8/0.1 = 1e-7                ε₃ = e/r = 1e-4 (equal e at 60°: √(a² + a² − a²) = a)
    ε = 4π²ε₃ = 3.9478e-3 (eq. 10), or ε₃ with --paper-forcing (eq. 11 as printed)
At ζ = 1 rad with --paper-forcing this is the tiny-backlash gearbox of issue 9 (ε = 9.58851e-5),
which rattles (the analytic families have no stable orbit there).
"""

import json
import math
import subprocess
import sys

import pytest

from gearrattle import schema
from gearrattle.design import Gearbox, from_physical
from gearrattle.errors import GearRattleError

GEARBOX = ["--inertia", "0.01", "--damping", "1e-4", "--mesh-stiffness", "1e8", "--pitch-radius-mm", "50",
           "--rpm", "1800", "--ecc-x-um", "5", "--ecc-y-um", "5", "--ecc-phase-deg", "60", "--backlash-mm", "1e-5"]
SI = dict(inertia=0.01, damping=1e-4, mesh_stiffness=1e8, pitch_radius=0.05, speed=30.0, ecc_x=5e-6,
          ecc_y=5e-6, ecc_phase=math.pi / 3, backlash=1e-8)


def run(*args):
    return subprocess.run([sys.executable, "-m", "gearrattle.cli", "design", *args], capture_output=True, text=True)


def test_conversion_worked_example():
    nd = from_physical(**SI)
    assert nd["delta"] == pytest.approx(1 / 3000, rel=1e-12)
    assert nd["kappa"] == pytest.approx(250000 / 9, rel=1e-12)
    assert nd["beta"] == pytest.approx(1e-7, rel=1e-12)  # half of j/r
    assert nd["eps_eq3"] == pytest.approx(1e-4, rel=1e-12)
    assert nd["eps"] == pytest.approx(4 * math.pi**2 * 1e-4, rel=1e-12)
    assert nd["k_force"] == pytest.approx(5e6) and nd["k_torsional"] == pytest.approx(2.5e5)
    assert from_physical(**SI, forcing="paper")["eps"] == pytest.approx(1e-4, rel=1e-12)
    g = Gearbox(**SI)
    assert g.speed_mps(2 * math.pi / 3000) == pytest.approx(0.05 * 30 * 2 * math.pi / 3000)  # r Ω y'
    assert g.hertz(74) == pytest.approx(74 * 30)


def test_cli_units_and_json_schema():
    r = run(*GEARBOX, "--no-sample", "--m-max", "1", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert schema.validate(d) == [] and d["command"] == "design" and d["model"] == "pwl"
    p = d["params"]
    assert p["delta"] == pytest.approx(1 / 3000) and p["kappa"] == pytest.approx(250000 / 9)
    assert p["beta"] == pytest.approx(1e-7) and p["eps"] == pytest.approx(4 * math.pi**2 * 1e-4)
    assert d["physical"]["speed_rev_per_s"] == pytest.approx(30) and d["physical"]["backlash_m"] == pytest.approx(1e-8)
    assert d["checked"] == "no stable P(m,1,0) or P(m,1,1) orbit with m ≤ 1"
    assert "no rattle" not in d["verdict"].lower()


def test_tiny_backlash_gearbox_reports_the_rattle():
    # issue 9: at these (δ, ε, β, κ) the old design said "silent running is possible, no stable
    # rattling orbit"; a simulation rattles. ζ = 1 rad, the paper's forcing: the issue's values.
    args = GEARBOX[:-4] + ["--ecc-phase-deg", str(math.degrees(1.0)), "--backlash-mm", "1e-5", "--paper-forcing"]
    r = run(*args, "--m-max", "1", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert schema.validate(d) == []
    assert d["params"]["eps"] == pytest.approx(9.58851e-5, rel=1e-5)
    assert d["rattle"] == "yes" and d["verdict"].startswith("The gears rattle")
    assert d["silent"]["exists"] and d["stable_orbits"] == []
    assert len(d["sample"]) == 5 and all(s["rattling"] for s in d["sample"])
    assert all(s["physical"]["rattle_hz"] > 100 for s in d["sample"])
    t = run(*GEARBOX, "--m-max", "1")  # text, derived forcing: the same gearbox rattles
    assert t.returncode == 0, t.stderr
    assert "Verdict: The gears rattle" in t.stdout and "not a census" in t.stdout
    assert "impacts/s" in t.stdout and "mm/s" in t.stdout


def _replace(opt, value):
    a = list(GEARBOX)
    a[a.index(opt) + 1] = value
    return a


@pytest.mark.parametrize("opt,value", [
    ("--inertia", "-1"), ("--damping", "0"), ("--mesh-stiffness", "nan"), ("--pitch-radius-mm", "-1e-3"),
    ("--rpm", "0"), ("--ecc-x-um", "-5"), ("--ecc-y-um", "inf"), ("--backlash-mm", "0"),
    ("--backlash-mm", "nan"), ("--ecc-phase-deg", "nan"), ("--inertia", "abc"),
])
def test_bad_input_exits_2_naming_the_option(opt, value):
    from gearrattle.cli import main
    with pytest.raises(SystemExit) as exc:
        main(["design", *_replace(opt, value), "--no-sample"])
    assert exc.value.code == 2


def test_bad_input_message(capsys):
    from gearrattle.cli import main
    for opt, value in (("--backlash-mm", "-1e-5"), ("--rpm", "nan"), ("--mesh-stiffness", "0")):
        with pytest.raises(SystemExit):
            main(["design", *_replace(opt, value), "--no-sample"])
        err = capsys.readouterr().err
        assert opt in err and "Traceback" not in err and err.count("\n") == 1


@pytest.mark.parametrize("old,new", [("--backlash", "--backlash-mm"), ("--stiffness", "--mesh-stiffness"),
                                     ("--ecc-x", "--ecc-x-um"), ("--speed", "--rpm"), ("--radius", "--pitch-radius-mm")])
def test_old_options_are_refused_with_the_new_name(old, new, capsys):
    from gearrattle.cli import main
    with pytest.raises(SystemExit) as exc:
        main(["design", *GEARBOX, old, "1"])
    assert exc.value.code == 2
    assert new in capsys.readouterr().err


def test_engine_raises_for_bad_input():
    for bad in (dict(backlash=-1e-8), dict(speed=0.0), dict(mesh_stiffness=math.nan), dict(ecc_x=-1e-6)):
        with pytest.raises(GearRattleError, match=next(iter(bad))):
            from_physical(**(SI | bad))
    with pytest.raises(GearRattleError, match="effective eccentricity"):
        from_physical(**(SI | dict(ecc_x=0.0, ecc_y=0.0)))
    with pytest.raises(GearRattleError, match="forcing"):
        from_physical(**SI, forcing="other")
