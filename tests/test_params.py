"""Parameters: validation, regime warnings, the physical converter of eqs. (3), (9), (13)."""

import math

import pytest

from gearrattle.errors import GearRattleError
from gearrattle.design import from_physical
from gearrattle.params import Params


def test_validation_names_the_parameter():
    for bad in (dict(delta=0), dict(delta=-1), dict(eps=float("nan")), dict(beta="x"), dict(kappa=-5)):
        kw = dict(delta=1e-4, eps=1e-4, beta=1e-3) | bad
        with pytest.raises(GearRattleError, match=next(iter(bad))):
            Params(**kw)


def test_regime_warnings():
    assert Params(5e-5, 1e-4, 6e-4, 1e8).regime_warnings() == []
    assert any("4πδ" in w for w in Params(1e-4, 2e-3, 1e-3).regime_warnings())
    assert any("δ ~ β ~ ε" in w for w in Params(1e-4, 1e-4, 1.0).regime_warnings())


def test_physical_conversion():
    # k_m = 1e9 N/m at r = 0.1 m; j = 1.2e-4 m full backlash; e = 30, 40 µm at ζ = π/2.
    nd = from_physical(inertia=2.0, damping=0.01, mesh_stiffness=1e9, pitch_radius=0.1, speed=50.0,
                       ecc_x=3e-5, ecc_y=4e-5, ecc_phase=math.pi / 2, backlash=1.2e-4, forcing="paper")
    assert nd["delta"] == pytest.approx(0.01 / (50 * 2))  # eq. (13)
    assert nd["kappa"] == pytest.approx(1e9 * 0.1**2 / (50**2 * 2))  # κ = k_m r²/(Ω²I)
    assert nd["eps"] == pytest.approx(5e-4)  # eq. (3) with ζ = π/2, ε_X = e_X/r
    assert nd["beta"] == pytest.approx(6e-4)  # β = j/(2r)
    assert nd["drive_torque"] == pytest.approx(4 * math.pi * 0.01 * 50)  # eq. (9)
