"""The errata table audits the whole paper, and its evidence is computed.

Key verified results:
- every equation number (1)-(152) printed in the paper has a row in generated/ERRATA.md;
- every row has a verdict of a known class, and the summary at the top counts the table;
- ``gearrattle errata`` classifies the verdicts exactly as the writer does;
- no evidence string in derive/ carries a fitted order typed by hand.

The paper is read from ``../shared/paper/backlash-oscillators.txt`` beside the clone (as
in CI); the coverage test is skipped, saying so, only when that file is absent.
"""

import ast
import re
from pathlib import Path

import pytest

from derive.errata import KINDS, verdict_kind
from gearrattle.cli import _verdict_kind

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT.parent / "shared" / "paper" / "backlash-oscillators.txt"
ERRATA = ROOT / "generated" / "ERRATA.md"

#: A numbered display equation of the paper ends in "\quad (N)$$".
EQUATION = re.compile(r"\\quad\s*\((\d+)\)\s*\$\$")
#: In a row label, "(N)" names equation N and "(a)-(b)" the short range a…b (b − a ≤ 3:
#: a range label may cover a system like (142)-(145), not stand in for a section).
SINGLE = re.compile(r"\((\d{1,3})\)")
RANGE = re.compile(r"\((\d{1,3})\)\s*-\s*\((\d{1,3})\)")
MAX_SPAN = 3


def _table():
    lines = ERRATA.read_text().splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("| equation "))
    cols = ("equation", "printed", "derived", "evidence", "verdict")
    return [dict(zip(cols, [c.strip() for c in ln.strip().strip("|").split(" | ")]))
            for ln in lines[start + 2:] if ln.startswith("| ")]


def covered(label: str) -> set[int]:
    """Equation numbers a row label names (see SINGLE, RANGE)."""
    out = {int(n) for n in SINGLE.findall(label)}
    for a, b in RANGE.findall(label):
        a, b = int(a), int(b)
        if 0 < b - a <= MAX_SPAN:
            out |= set(range(a, b + 1))
    return out


def test_label_rule():
    assert covered("(142)-(145) remainder") == {142, 143, 144, 145}
    assert covered("(117)-(132) remainder") == {117, 132}  # too wide to stand for the range
    assert covered("(68)/(79)") == {68, 79}
    assert covered("6.2.3 case 1: det A₂") == set()


def test_every_numbered_equation_has_a_row():
    if not PAPER.exists():
        pytest.skip(f"the paper text is not beside the clone ({PAPER} is absent)")
    numbers = [int(n) for n in EQUATION.findall(PAPER.read_text())]
    assert numbers == list(range(1, len(numbers) + 1)) and len(numbers) == 152
    have = set().union(*(covered(r["equation"]) for r in _table()))
    missing = [n for n in numbers if n not in have]
    assert not missing, f"equations without a row in generated/ERRATA.md: {missing}"


def test_every_verdict_is_classified_alike_by_writer_and_cli():
    for r in _table():
        k = verdict_kind(r["verdict"])
        assert k in KINDS, (r["equation"], r["verdict"])
        assert _verdict_kind(r["verdict"]) == k, r["equation"]


def test_summary_counts_the_table():
    text = ERRATA.read_text()
    summary = text[text.index("## Summary"):text.index("## What disagrees")]
    listed = {k: int(n) for k, n in re.findall(r"^- (.+): (\d+)$", summary, re.M)}
    counts = {}
    for r in _table():
        counts[verdict_kind(r["verdict"])] = counts.get(verdict_kind(r["verdict"]), 0) + 1
    assert listed == counts


#: The hand-typed-evidence rule. A fitted order is computed, so in derive/ it only ever
#: appears as a replacement field ("slope {s:.2f}"). A string literal (or the literal text
#: of an f-string) that puts a number right after "slope(s)", "fitted" or "order(s)" —
#: "fitted slope 3.00", "orders 2.9" — typed it. Docstrings explain methods and are exempt.
HAND_TYPED = re.compile(r"\b(?:slopes?|fitted|orders?)\s*(?:of|=|≈|~)?\s*\d")


def _literals(tree):
    doc = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                doc.add(id(body[0].value))
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in doc:
            yield node.lineno, node.value


def test_no_hand_typed_fitted_order_in_derive():
    bad = []
    for path in sorted((ROOT / "derive").glob("*.py")):
        for line, text in _literals(ast.parse(path.read_text())):
            if HAND_TYPED.search(text):
                bad.append(f"{path.name}:{line}: {text[:80]!r}")
    assert not bad, "evidence numbers typed by hand (compute them in derive/):\n" + "\n".join(bad)


def test_rule_catches_a_typed_slope():
    tree = ast.parse('x = "fitted slope 3.00 (tests)"\ny = f"fitted slope {s:.2f}"\n')
    assert [t for _, t in _literals(tree) if HAND_TYPED.search(t)] == ["fitted slope 3.00 (tests)"]


def test_evidence_citing_tests_names_the_test():
    """A number owned by a test must say which test: 'in tests' alone is not enough."""
    for r in _table():
        if re.search(r"\btests?\b", r["evidence"]):
            assert "tests/test_" in r["evidence"], (r["equation"], r["evidence"][:120])
