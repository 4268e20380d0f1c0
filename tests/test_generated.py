"""generated/ is what derive/ says: numpy = mpmath = math = sympy evalf at random points.

A byte-compare (make check-generated) breaks on the next sympy release; this numeric
equivalence does not (PyDy's test_cse_same_numerical_results is the model).
"""

import importlib
import inspect
import random

import mpmath
import numpy as np
import pytest
import sympy as sp

import gearrattle
import gearrattle.generated as G
from derive import model as M

RNG = random.Random(20261213)
ARG_RANGES = {
    "t0": (0, 2), "s": (0.01, 2), "y0": (-1e-3, 1e-3), "v0": (-1e-3, 1e-3), "delta": (1e-5, 1e-2),
    "epsilon": (1e-5, 1e-2), "beta": (1e-4, 1e-2), "kappa": (1e6, 1e9), "t_in": (0, 1), "v_in": (1e-4, 1e-2),
    "phi": (0, 1), "v": (1e-4, 1e-2), "epsilon1": (0.5, 5), "beta1": (1, 30), "m": (1, 4),
}


def _point(names):
    pt = {}
    for n in names:
        lo, hi = ARG_RANGES[n]
        pt[n] = RNG.randint(lo, hi) if n == "m" else RNG.uniform(lo, hi)
    return pt


@pytest.mark.parametrize("name", G.MODULES)
def test_flavours_agree(name):
    """Every emitted function gives the same numbers in its three flavours."""
    mods = {f: importlib.import_module(f"gearrattle.generated.{name}_{f}") for f in ("numpy", "mpmath", "math")}
    for fname, fn in inspect.getmembers(mods["numpy"], inspect.isfunction):
        if fn.__module__ != mods["numpy"].__name__:
            continue
        args = list(inspect.signature(fn).parameters)
        if not set(args) <= set(ARG_RANGES):
            continue
        for _ in range(3):
            pt = _point(args)
            with mpmath.workdps(30):
                ref = getattr(mods["mpmath"], fname)(**{k: (mpmath.mpf(v) if k != "m" else v) for k, v in pt.items()})
            ref = ref if isinstance(ref, tuple) else (ref,)
            for flavour in ("numpy", "math"):
                got = getattr(mods[flavour], fname)(**pt)
                got = got if isinstance(got, tuple) else (got,)
                for g, r in zip(got, ref):
                    r = complex(r)
                    assert abs(complex(g) - r) <= 1e-9 * abs(r) + 1e-300, (name, fname, flavour, pt)


def test_flows_match_sympy_evalf():
    """The emitted segment flows equal the sympy expressions they were printed from."""
    from gearrattle.generated import model_numpy as F
    for regime in M.REGIMES:
        state = M.segment_flow(regime).state
        for _ in range(3):
            pt = _point(["t0", "s", "y0", "v0", "delta", "epsilon", "beta", "kappa"])
            if regime != "freeplay":
                # A contact leg lasts about π/√(2κ) (eq. 34): sin(ωs) at ωs ~ 10⁴ would test
                # float64's argument reduction, not the formula.
                pt["s"] *= 3 * np.pi / np.sqrt(2 * pt["kappa"])
            exact = lambda x: sp.Float(x, 30)  # the binary value the float holds
            subs = {M.t0: exact(pt["t0"]), M.s: exact(pt["s"]), M.y0: exact(pt["y0"]), M.v0: exact(pt["v0"]),
                    M.delta: exact(pt["delta"]), M.eps: exact(pt["epsilon"]), M.beta: exact(pt["beta"]),
                    M.kappa: exact(pt["kappa"])}
            ref = [complex(sp.N(e.subs(subs), 30)) for e in state]
            args = [pt[k] for k in ("t0", "s", "y0", "v0", "delta", "epsilon")]
            if regime != "freeplay":
                args += [pt["beta"], pt["kappa"]]
            got = getattr(F, f"{regime}_state")(*args)
            for g, r in zip(got, ref):
                assert abs(g - r.real) <= 1e-10 * abs(r) + 1e-18


def test_generated_is_stamped_and_runtime_has_no_sympy():
    import subprocess
    import sys
    assert G.SYMPY_VERSION == sp.__version__
    assert len(G.SOURCE_HASH) == 16
    code = "import gearrattle.cli, gearrattle.orbits, gearrattle.loci, gearrattle.check, sys; print('sympy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
    for f in (G.__file__, *[importlib.import_module(f"gearrattle.generated.{n}_numpy").__file__ for n in G.MODULES]):
        assert "do not edit" in open(f).read(400)


def test_special_phi3():
    from gearrattle import special
    for a in [0.0, 1e-12, -1e-6, 0.3, -0.49, 0.51, -3.0, 7.0]:
        with mpmath.workdps(40):
            ref = special.mp_phi3(mpmath.mpf(a))
        assert special.phi3(a) == pytest.approx(float(ref), rel=1e-15)
        assert special.phi3_float(a) == pytest.approx(float(ref), rel=1e-15)
    arr = np.linspace(-2, 2, 9)
    assert np.allclose(special.phi3(arr), [special.phi3_float(x) for x in arr], rtol=1e-15)
