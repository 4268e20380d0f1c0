"""Attractor census and basins (census.py, executor.py, store.py; issue 11 items 1, 2, 5).

Key verified results: at δ = 1e-2, ε = 2e-2, β = 0.12 (impacting model) a small grid of
starts reaches at least two coexisting stable rattling orbits; each attractor's exact
orbit (engine refinement) returns to its strobe point after m periods of the exact
simulator; a sweep interrupted after some chunks and run again recomputes none of them
and gives the same labels; in-process, two local processes and a Dask local cluster
give identical labels.
"""

import math

import numpy as np
import pytest

pytest.importorskip("xarray")
pytest.importorskip("zarr")

from gearrattle.census import basins, wilson  # noqa: E402
from gearrattle.params import Params  # noqa: E402
from gearrattle.simulation import simulate  # noqa: E402

P = Params(1e-2, 2e-2, 0.12, None)
KW = dict(grid=(8, 8), y_range=(-0.12, 0.12), v_range=(-0.25, 0.25), periods=1200, m_max=12, rows_per_chunk=2)


def _run(tmp_path, name, **kw):
    return basins(P, KW["grid"], KW["y_range"], KW["v_range"], store=str(tmp_path / name), periods=KW["periods"],
                  m_max=KW["m_max"], rows_per_chunk=KW["rows_per_chunk"], **kw)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    return _run(tmp_path_factory.mktemp("census"), "ref.zarr")


def test_coexisting_attractors_with_exact_orbits(reference):
    res = reference
    periodic = [(n, a) for n, a in zip(res["names"], res["attractors"]) if a.get("orbit")]
    assert len(periodic) >= 2, res["fractions"]
    for name, a in periodic:
        orb = a["orbit"]
        assert orb["stable"] and orb["verified"]
        m, t0 = orb["period"], orb["t0"]
        y, v = orb["strobe"]
        tr = simulate(P.delta, P.eps, P.beta, None, y0=y, v0=v, t0=t0, periods=m)
        assert abs(float(tr.final[1]) - y) <= 1e-9 * P.beta, name
        assert abs(float(tr.final[2]) - v) <= 1e-9 * max(abs(v), P.beta), name
    lab = res["labels"]
    assert lab.dims == ("y", "v") and lab.shape == (8, 8)
    n = lab.size
    total = sum(res["counts"]) + res["undecided"]
    assert total == n
    assert math.isclose(sum(res["fractions"].values()) + res["undecided"] / n, 1.0)
    for name, (lo, hi) in res["intervals"].items():
        assert lo <= res["fractions"][name] <= hi


def test_wilson_interval():
    lo, hi = wilson(50, 100)
    assert lo < 0.5 < hi and math.isclose(lo + hi, 1.0)
    assert wilson(0, 10)[0] == 0.0


def test_kill_and_resume(tmp_path, reference):
    """Stop after 2 of 4 chunks; the rerun computes only the other 2 and labels agree."""
    class Stop(Exception):
        pass

    seen = []

    def stop_after_two(key):
        seen.append(key)
        if len(seen) == 2:
            raise Stop

    with pytest.raises(Stop):
        _run(tmp_path, "kill.zarr", on_chunk=stop_after_two)
    res = _run(tmp_path, "kill.zarr")
    assert res["chunks"] == 4 and res["computed"] == 2
    again = _run(tmp_path, "kill.zarr")
    assert again["computed"] == 0
    np.testing.assert_array_equal(res["labels"].values, reference["labels"].values)
    assert res["names"] == reference["names"]


def test_store_of_another_sweep_is_refused(tmp_path, reference):
    from gearrattle.errors import GearRattleError
    with pytest.raises(GearRattleError, match="another sweep"):
        basins(P, (4, 4), KW["y_range"], KW["v_range"], store=reference["store"], periods=KW["periods"],
               m_max=KW["m_max"], rows_per_chunk=KW["rows_per_chunk"])


def test_processes_and_dask_give_identical_labels(tmp_path, reference):
    pytest.importorskip("distributed")
    pool = _run(tmp_path, "pool.zarr", workers=2)
    np.testing.assert_array_equal(pool["labels"].values, reference["labels"].values)
    dsk = _run(tmp_path, "dask.zarr", workers=2, scheduler="local")
    np.testing.assert_array_equal(dsk["labels"].values, reference["labels"].values)
    assert pool["names"] == dsk["names"] == reference["names"]
