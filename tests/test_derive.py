"""The derive pipeline itself: deterministic bytes, atomic writes, the engine's arithmetic."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
import sympy as sp

from derive import emit
from derive.series import Ansatz, Series, expand, solve_orders

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.long  # a long run: make bench runs it (pytest -m long), make test does not
def test_emitted_bytes_do_not_depend_on_the_hash_seed():
    """sympy set iteration follows PYTHONHASHSEED; the emitted code must not (sympy#19675)."""
    code = ("import hashlib; from derive import model, emit; b = model.build(); "
            "print(hashlib.sha256(''.join(emit.module_code(m, f) for m in b.modules for f in emit.PRINTERS)"
            ".encode()).hexdigest())")
    outs = set()
    for seed in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, check=True)
        outs.add(r.stdout.strip())
    assert len(outs) == 1


def test_interrupted_write_leaves_previous_tree(tmp_path):
    out = tmp_path / "generated"
    good = emit.Module("demo", "demo", "test")
    good.add("f", [sp.Symbol("x")], sp.Symbol("x") ** 2, "x²")
    emit.write_tree([good], {}, out)
    before = {p.name: p.read_text() for p in out.iterdir()}
    bad = emit.Module("demo", "demo", "test")
    bad.functions.append(emit.Function("g", [sp.Symbol("x")], [object()], "not an expression"))
    with pytest.raises(Exception):
        emit.write_tree([bad], {}, out)
    assert {p.name: p.read_text() for p in out.iterdir()} == before
    assert not list(tmp_path.glob(".generated-*"))


def test_series_engine_against_sympy_series():
    """exp, sin, cos, rational powers with symbolic constant terms and a δ⁻¹ factor."""
    d, a, k = sp.symbols("delta a kappa1", positive=True)
    e = sp.exp(-d * a) * sp.cos(2 * sp.pi * (a + d)) + sp.sqrt(2 * k / d**2 - d**2 / 4) * sp.sin(d**2)
    s = expand(e, {d: Series.var()}, 6)
    # √(2κ₁/δ² − …) costs an order: the engine must say so (prec 5), not invent δ⁵.
    assert s.prec == 5
    ref = sp.series(e, d, 0, int(s.prec)).removeO()
    assert sp.simplify(s.as_expr(d) - ref) == 0


def test_solve_orders_recovers_a_known_root():
    """x(δ) solving x − δ cos x = 0 to δ⁴, against the Lagrange-inversion series."""
    d, x = sp.symbols("delta x")
    sol = solve_orders([x - d * sp.cos(x)], [Ansatz(x, 0)], {}, d, 4)
    assert len(sol) == 1
    series = sum(sol[0][sp.Symbol(f"x_{k}")] * d**k for k in range(5))
    assert sol[0][sp.Symbol("x_3")] == sp.Rational(-1, 2)
    exact = sp.nsolve(sp.Symbol("X") - sp.Rational(1, 100) * sp.cos(sp.Symbol("X")), 0.01)
    assert abs(series.subs(d, sp.Rational(1, 100)) - exact) < 1e-9  # O(δ⁵) = 13δ⁵/24 remainder
