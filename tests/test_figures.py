"""Figures are checked by their data: the counts and curves they plot."""

import math

import numpy as np
import pytest

from gearrattle import figures
from gearrattle.orbits import orbits
from gearrattle.params import Params

BETA = 6e-4


def test_fig15_counts_match_verified_orbits():
    """The shaded count of Fig. 15 equals the number of stable, exactly verified P(m,1,0)."""
    d = figures.fig15_data(BETA, n=120)
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(40):
        i, j = rng.integers(0, len(d["y"])), rng.integers(0, len(d["eps"]))
        eps, y = d["eps"][j], d["y"][i]
        delta = (eps + y) / (4 * math.pi)
        c = d["count"][i, j]
        # Skip cells next to a boundary, where the grid cell straddles a line.
        nb = d["count"][max(i - 1, 0): i + 2, max(j - 1, 0): j + 2]
        if (nb != c).any():
            continue
        found = [o for o in orbits(Params(delta, eps, BETA), 4, family="P10") if o.stable]
        assert len(found) == c, (delta, eps, c, [o.type for o in found])
        checked += 1
    assert checked >= 10


def test_fig9_exact_points_sit_on_asymptotic_lines(tmp_path):
    data = figures.fig9(tmp_path)
    assert (tmp_path / "fig9.png").exists() and (tmp_path / "fig9.pdf").exists()
    for m, lines in data.items():
        by = {(ln["event"], ln["phase"], ln.get("method")): ln for ln in lines if ln.get("x")}
        for (event, phase, method), ln in by.items():
            if method != "exact":
                continue
            asym = np.array(by[(event, phase, "asymptotic")]["eps"], float)
            ex = np.array(ln["eps"], float)
            ok = np.isfinite(ex)
            assert ok.sum() >= 3, (m, event, phase)
            rel = np.abs(ex[ok] - asym[ok]) / asym[ok]
            assert rel.max() < 0.05, (m, event, phase, rel.max())


def test_fig17_simulation_confirms_every_stable_orbit(tmp_path):
    """Each panel: a run started on an analytic stable orbit is classified as that orbit."""
    d = figures.fig17(tmp_path)
    assert (tmp_path / "fig17.png").exists()
    seeds = [p["seed"] for p in d["panels"]]
    assert {"P(1,1,0)", "P(2,1,0)", "P(3,1,0)"} <= set(seeds)
    for p in d["panels"]:
        assert p["attractor"] == p["seed"], p["seed"]
    if d["params"]["kappa"] is not None:
        assert "silent" in seeds  # the permanent-contact solution they all coexist with
