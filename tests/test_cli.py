"""The command line: defaults run, --json parses, every bad input exits 2 with one clear line."""

import json
import subprocess
import sys

import pytest


def run(*args):
    return subprocess.run([sys.executable, "-m", "gearrattle.cli", *args], capture_output=True, text=True)


def test_default_run_is_fig17_orbits():
    r = run()
    assert r.returncode == 0, r.stderr
    assert "δ = 5e-05, ε = 0.0001, β = 0.0006" in r.stdout
    listed, _, refused = r.stdout.partition("refused: not orbits of their type")
    assert "P(3,1,0)" in listed and "P(4,1,0)" not in listed
    # (71): β > m²πδ/4 + ε/4π² fails for m = 4, so the root exists but its flight crosses −β.
    assert "P(4,1,0)   out-phase  itinerary broken" in refused


def test_orbits_json_schema():
    r = run("orbits", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d) == {"command", "params", "model", "warnings", "silent", "digits", "orbits", "refused"}
    assert d["command"] == "orbits" and d["model"] == "impact" and d["params"]["kappa"] is None
    assert d["warnings"] == []  # Fig. 17 parameters are inside the asymptotic regime
    o = d["orbits"][0]
    for key in ("type", "period", "phase", "model", "events", "multipliers", "stable", "verified", "margin",
                "unknowns"):
        assert key in o
    assert set(o["unknowns"]) == {"phi", "v"} and o["verified"] is True
    assert set(o["asymptotic"]) == {"phi", "v"}  # the δ-expansion alongside the exact root
    r2 = run("orbits", "--json")
    assert r2.stdout == r.stdout  # deterministic


def test_exact_orbits_and_locate_json():
    r = run("orbits", "--exact", "--digits", "40", "--json", "--m-max", "2")
    assert r.returncode == 0
    for o in json.loads(r.stdout)["orbits"]:  # > 17 digits: decimal strings with 40 digits
        assert o["digits"] == 40 and all(isinstance(v, str) for v in o["unknowns"].values())
    r = run("locate", "--m", "2", "--event", "fold", "--delta", "5e-5", "--beta", "6e-4", "--json")
    d = json.loads(r.stdout)
    assert d["free"] == "eps" and d["params"]["eps"] == d["value"]
    assert d["value"] == pytest.approx(2 * 3.141592653589793**2 * 4 * 25e-10 / 3, rel=1e-6)


@pytest.mark.parametrize("args,needle", [
    (["orbits", "--delta", "-1"], "--delta must be a finite number > 0"),
    (["orbits", "--eps", "abc"], "--eps must be a number"),
    (["orbits", "--beta", "nan"], "--beta must be a finite number"),
    (["orbits", "--kappa", "inf"], "--kappa must be a finite number"),
    (["orbits", "--m-max", "0"], "--m-max must be a whole number in [1, 64]"),
    (["orbits", "--digits", "5", "--exact"], "--digits must be a whole number in [15, 1000]"),
    (["locate", "--family", "P99", "--delta", "1e-3", "--beta", "1e-2"], "family must be P10"),
    (["locate", "--delta", "1e-3"], "give exactly two of --delta, --eps, --beta"),
    (["locate", "--delta", "1e-3", "--eps", "1e-3", "--beta", "1e-3"], "give exactly two"),
    (["locate", "--event", "fold", "--delta", "1e-3", "--eps", "1e-6"], "β does not enter the fold"),
    (["locate", "--event", "pd", "--delta", "1e-3", "--beta", "1e-2"], "no period doubling while ε < 4πδ"),
    (["loci", "--m", "-2"], "--m must be a whole number"),
    (["check", "--deltas", "1e-3", "2e-3"], "at least 3 values"),
    (["design", "--inertia", "1", "--damping", "1", "--mesh-stiffness", "1", "--pitch-radius-mm", "1",
      "--rpm", "60", "--ecc-x-um", "0", "--ecc-y-um", "0", "--backlash-mm", "1"], "effective eccentricity"),
    (["nonsense"], "invalid choice"),
])
def test_bad_input_exits_2_without_traceback(args, needle):
    r = run(*args)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert needle in r.stderr
    assert "Traceback" not in r.stderr


def test_help_teaches():
    r = run("--help")
    assert r.returncode == 0 and "y'' + δy' + 2B(y, β, κ)" in r.stdout
    for cmd in ("orbits", "locate", "loci", "check", "design", "errata", "silent"):
        assert cmd in r.stdout


def test_errata_lists_the_typos():
    r = run("errata")
    assert r.returncode == 0
    for eq in ("(17)", "(70) m odd", "π³ should be π²"):
        assert eq in r.stdout


def test_outside_the_regime_is_said():
    """κδ² = 2.5e-9 is far from the scaling κ ~ 1/δ² (eq. 25): the JSON says so."""
    # One family, m = 1: the warning is the parameters' (the orbit solve far off the scaling
    # costs a minute for m ≤ 3 and both families, and is not what this checks).
    r = run("orbits", "--kappa", "1", "--m-max", "1", "--family", "P10", "--json")
    assert r.returncode == 0, r.stderr
    assert any("kappa·delta²" in w for w in json.loads(r.stdout)["warnings"])
