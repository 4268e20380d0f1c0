"""What one derive module hands to the writer: emitted modules, report text, errata."""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from .emit import Module


@dataclass
class Erratum:
    """One printed formula set against the derivation (one row of generated/ERRATA.md)."""

    equation: str
    printed: str
    derived: str
    evidence: str
    verdict: str  # "agrees" | "typo" | "notation" | ...


@dataclass
class Build:
    modules: list[Module] = field(default_factory=list)
    report: list[str] = field(default_factory=list)
    errata: list[Erratum] = field(default_factory=list)

    def formula(self, label: str, lhs: str, expr, note: str = "") -> None:
        """Add one derived formula to the human-readable report, as LaTeX."""
        tex = sp.latex(expr) if not isinstance(expr, str) else expr
        line = f"- **{label}** — ${lhs} = {tex}$"
        self.report.append(line + (f"  \n  {note}" if note else ""))

    def heading(self, text: str) -> None:
        self.report.append(f"\n## {text}\n")

    def text(self, text: str) -> None:
        self.report.append(text)
