"""Setting a printed formula against the derivation: the rows of generated/ERRATA.md."""

from __future__ import annotations

import re
from dataclasses import replace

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


def not_checkable(equation: str, printed: str, reason: str, kind: str = "definition") -> Erratum:
    """A row for an equation or sentence with nothing to compute: a definition, notation,
    a modelling assumption, a cited result or a figure. ``reason`` is one line."""
    return Erratum(equation, printed, "—", reason, f"not checkable: {kind}")


def slope(ds, errs) -> float:
    """Least-squares slope of log|err| against log δ: the fitted order of ``errs``."""
    import mpmath
    xs = [mpmath.log(d) for d in ds]
    ys = [mpmath.log(abs(e)) for e in errs]
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    return float(sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs))


#: Verdict classes of the summary, in the order the summary lists them. A verdict is
#: written "<class>[: detail]" or "agrees[; remark]"; see :func:`verdict_kind`.
KINDS = ("agrees", "agrees to the stated order", "agrees, with a remark", "typo", "differs", "incomplete",
         "imprecise", "not checkable")
#: Classes that do not set the paper right. The others (typo, differs, incomplete,
#: imprecise) are the rows listed under "What disagrees". A remark that finds the paper's
#: text wrong is not an "agrees; …" remark: such a row is classed by what is wrong.
AGREEING = ("agrees", "agrees to the stated order", "agrees, with a remark", "not checkable")


def verdict_kind(verdict: str) -> str:
    """The class of a verdict (src/gearrattle/cli.py ``_verdict_kind`` mirrors this; the
    audit test checks the two agree on every row). "agrees; <remark>" is "agrees, with a
    remark"; "agrees (<note>)" and "agrees: <detail>" are "agrees"."""
    v = verdict.strip()
    if v.startswith("agrees to"):
        return "agrees to the stated order"
    if v.startswith("agrees"):
        return "agrees, with a remark" if v.startswith("agrees;") else "agrees"
    for kind in KINDS[3:]:
        if v.startswith(kind):
            return kind
    return v.split(";")[0].split(":")[0].strip()


_EQ = re.compile(r"\((\d{1,3})\)")
_AFTER = re.compile(r"after \((\d{1,3})\)")
_SECTION = re.compile(r"^(\d(?:\.\d)*)\s")
_FIG = re.compile(r"^Fig\. (\d+)")
#: Where a sentence of a section, or a figure caption, sits: after this equation.
SECTION_AT = {"3": 23, "4.1": 30, "4.2": 35, "5.2": 37, "5.3": 37, "5.3.1": 45, "5.3.2": 48, "5.3.3": 52,
              "6.1.2": 75, "6.1.3": 79, "6.2.1": 108, "6.2.2": 108, "6.2.3": 110, "7.1.3": 149, "7.2.1": 151,
              "7.2.2": 152}
FIGURE_AT = {9: 79, 10: 79, 13: 149, 14: 149, 15: 149, 17: 152}


def _anchor(label: str):
    """(equation, rank) a row sorts by: an equation row at its first number (rank 0); a
    sentence or a caption after the equation it follows (rank 1); None if neither shows."""
    after, sec, fig = _AFTER.search(label), _SECTION.search(label), _FIG.search(label)
    if after:
        return int(after.group(1)), 1
    if sec and sec.group(1) in SECTION_AT:
        return SECTION_AT[sec.group(1)], 1
    if fig and int(fig.group(1)) in FIGURE_AT:
        return FIGURE_AT[int(fig.group(1))], 1
    eq = _EQ.search(label)
    return (int(eq.group(1)), 0) if eq else None


def paper_order(rows):
    """Rows in the paper's order (see :func:`_anchor`); a row with no anchor stays after the
    row before it. Stable, so the order depends only on the sources."""
    keyed, last = [], (0, 0)
    for i, r in enumerate(rows):
        last = _anchor(r.equation) or last
        keyed.append((last, i, r))
    return [r for _, _, r in sorted(keyed, key=lambda x: (x[0], x[1]))]


def quoted(rows):
    """The rows with the paper's text, verbatim, in the "printed" column (derive/paper.py
    ``quote``: a display or the sentence the row checks). The transcription the evidence was
    computed from, where it differs, opens the evidence: "read as …"."""
    from . import paper
    out = []
    for r in rows:
        q = paper.quote(r.equation)
        read = r.printed not in ("", "—", q)
        out.append(replace(r, printed=q, evidence=(f"read as {r.printed}; " if read else "") + r.evidence))
    return out
