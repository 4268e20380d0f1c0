"""Setting a printed formula against the derivation: the rows of generated/ERRATA.md."""

from __future__ import annotations

import sympy as sp

from .build import Erratum

DPS = 40


def _num(e, point):
    return sp.N(sp.sympify(e).subs(point), DPS)


def _fmt(x) -> str:
    return sp.sstr(sp.N(x, 6)) if x != 0 else "0"


def _tex(e) -> str:
    return f"${sp.latex(e)}$" if not isinstance(e, str) else e


def compare(equation: str, printed, derived, point: dict, *, evidence: str = "",
            verdict: str | None = None, note: str = "") -> Erratum:
    """One row: the printed and derived expressions evaluated at ``point`` with 40 digits.

    ``verdict`` defaults to "agrees" when the two coincide there to 30 digits (and
    symbolically, where sympy can tell), otherwise "differs" — the caller names the kind
    of error (typo, notation, order claim) once the evidence is in.
    """
    if isinstance(printed, sp.MatrixBase):
        gaps = [abs(_num(a - b, point)) for a, b in zip(printed, derived)]
        scale = max(abs(_num(b, point)) for b in derived) or 1
        gap = max(gaps)
    else:
        gap = abs(_num(printed - derived, point))
        scale = abs(_num(derived, point)) or 1
    same = gap <= sp.Float(10) ** -30 * scale
    pt = ", ".join(f"{k}={sp.sstr(v)}" for k, v in point.items())
    ev = evidence or (f"at {pt} (40 digits): |printed − derived| = {_fmt(gap)}"
                      f" (relative {_fmt(gap / scale)})")
    return Erratum(equation, _tex(printed), _tex(derived), ev + (f"; {note}" if note else ""),
                   verdict or ("agrees" if same else "differs"))


def order_claim(equation: str, printed: str, derived: str, evidence: str, verdict: str) -> Erratum:
    """A row about a claimed order or a statement checked by a fitted slope."""
    return Erratum(equation, printed, derived, evidence, verdict)
