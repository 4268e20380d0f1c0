"""Bifurcation loci of the two-parameter figures: each line asymptotic, and exact along it.

:func:`loci` draws every line a family has for period m at fixed β in the (ε, 4πδ − ε)
plane of Fig. 6 — the asymptotic line from :mod:`gearrattle.lines`, and with ``exact``
exact points along it from :mod:`gearrattle.locate`, each verified a posteriori, with
the rejected and unsolved ones counted by cause. ``locate`` and the asymptotic
functions are re-exported here, where callers have always found them.
"""

from __future__ import annotations

import math
import re

import numpy as np

from . import families
from .errors import GearRattleError
from .lines import (EVENTS, LINE_EVENTS, asymptotic_condition, asymptotic_line,  # noqa: F401 (re-exported)
                    asymptotic_line_by_eps, itinerary_note, solve_free)
from .locate import locate, verify_point  # noqa: F401 (re-exported)
from .params import positive, whole


def _cause(msg: str) -> str:
    """A solver failure message without its numbers, to count failures by cause."""
    # Drop parenthesised details, but not orbit labels such as P(1,1,0).
    msg = re.sub(r"\((?!\d+,\d+,\d+\))[^()]*\)", "", msg.split(":")[0] if msg.startswith("no multiplier") else msg)
    # Numbers with a point or an exponent are values; small integers (leg numbers, +1) are words.
    return re.sub(r"[-+]?\d+(\.\d*(e[-+]?\d+)?|e[-+]?\d+)", "#", msg).strip()


def loci(family: str, m: int, beta: float, *, kappa=None, exact=False, deltas=None, events=LINE_EVENTS,
         digits: int = 20, progress=None) -> list[dict]:
    """Every available line of ``family`` for period m at fixed β, as (ε, 4πδ − ε) points.

    ``events``: which lines (default :data:`LINE_EVENTS`; the CLI asks for all of
    :data:`EVENTS`, the +1 lines included). With ``exact``, each exact line drops the
    points whose orbit fails the a-posteriori check and says how many and why
    (``rejected``, ``rejected_by``), and likewise for points the solver did not find
    (``unsolved``, ``unsolved_by``).
    """
    m = whole("m", m, 1, 64)
    beta = positive("beta", beta)
    fam = families.get(family, "impact" if kappa is None else "pwl")
    if deltas is None:
        # Every line of the paper's diagrams meets the δ axis below δ = 16β/(πm²)·… (Figs.
        # 9-14 are organised by (ε, 4πδ − ε) = (0, 16β/m²)); sample densely up to there.
        deltas = np.geomspace(beta * 1e-3, beta * 32 / (math.pi * m * m), 240)
    out = []
    for event in events:
        for phase in fam.phases:
            if event == "fold" and phase == "out":
                continue  # one fold line: both branches are born there
            try:
                eps = asymptotic_line(fam, m, phase, event, beta, deltas, kappa)
            except GearRattleError as exc:
                out.append({"event": event, "phase": phase, "note": str(exc), "points": []})
                continue
            line_d = deltas
            fin = np.flatnonzero(np.isfinite(eps))
            if not len(fin) and event == "graze":
                # Even m: the grazing lines (71), (134), (136) are δ = 4β/(πm²) + …, the same
                # for every ε — no ε solves them at a given δ. Parametrise by ε instead.
                out += _graze_by_eps(fam, family, m, phase, beta, kappa, exact, digits, progress)
                continue
            if len(fin) and len(fin) < 40:
                # Grazing lines live in a narrow band of δ: resample it.
                lo = deltas[max(fin[0] - 1, 0)]
                hi = deltas[min(fin[-1] + 1, len(deltas) - 1)]
                line_d = np.geomspace(lo, hi, 60)
                eps = asymptotic_line(fam, m, phase, event, beta, line_d, kappa)
            line = {"event": event, "phase": phase if event != "fold" else "both", "method": "asymptotic",
                    "delta": line_d.tolist(), "eps": eps.tolist(), "x": eps.tolist(),
                    "y": (4 * math.pi * line_d - eps).tolist()}
            note, exists = itinerary_note(fam, m, phase, event, beta, line_d, eps)
            if note:
                line["note"] = note
                line["orbit_exists"] = exists
            out.append(line)
            if exact:
                out.append(_exact_line(family, m, phase, event, beta, kappa, digits, line_d, eps, line["phase"],
                                       progress))
    return out


def _graze_by_eps(fam, family, m, phase, beta, kappa, exact, digits, progress):
    """A grazing line sampled in ε (for lines of nearly constant δ), asymptotic and exact."""
    # The lines of period m end on x + y = 4πδ = 16β/m² (section 7.1.3): sample ε below that.
    epss = np.geomspace(16 * beta / m**2 * 1e-3, 16 * beta / m**2 * 0.999, 60)
    d = asymptotic_line_by_eps(fam, m, phase, "graze", beta, epss, kappa)
    line = {"event": "graze", "phase": phase, "method": "asymptotic", "delta": d.tolist(), "eps": epss.tolist(),
            "x": epss.tolist(), "y": (4 * math.pi * d - epss).tolist(), "parametrised_by": "eps"}
    out = [line]
    if exact:
        ex = _exact_line(family, m, phase, "graze", beta, kappa, digits, d, epss, phase, progress, free="delta")
        out.append(ex)
    return out


def _exact_line(family, m, phase, event, beta, kappa, digits, line_d, eps, label, progress, free="eps"):
    """Exact points on a subsample of where the asymptotic line exists; rejected and
    unsolved points are dropped (NaN) and counted by cause. ``free``: the parameter
    solved for at each point ("eps" at the line's δ, or "delta" at its ε)."""
    ex, rejected, unsolved = [], {}, {}
    last, continued = None, 0  # the previous verified exact orbit, and how often it seeded a point
    keep = np.flatnonzero(np.isfinite(eps) & np.isfinite(line_d))
    keep = set(keep[np.linspace(0, len(keep) - 1, min(len(keep), 24)).astype(int)].tolist()) if len(keep) else set()
    for i, (d, e) in enumerate(zip(line_d, eps)):
        if i not in keep or not math.isfinite(e):
            ex.append(math.nan)
            continue
        if progress:
            progress(f"loci: exact {event} {phase} {i + 1}/{len(line_d)}")
        at = dict(delta=float(d)) if free == "eps" else dict(eps=float(e))
        try:
            try:
                r = locate(family, m, phase, event, **at, beta=beta, kappa=kappa, digits=digits, reject=False)
            except GearRattleError:
                if last is None:
                    raise
                # Continue along the line: start from the neighbouring exact orbit.
                r = locate(family, m, phase, event, **at, beta=beta, kappa=kappa, digits=digits, reject=False,
                           seed=last)
                continued += 1
        except GearRattleError as exc:
            key = _cause(str(exc))
            unsolved[key] = unsolved.get(key, 0) + 1
            ex.append(math.nan)
            continue
        if r["verified"]:
            last = r["orbit"]
        if not r["verified"]:
            rejected[r["reason"]] = rejected.get(r["reason"], 0) + 1
            ex.append(math.nan)
            continue
        ex.append(r[free])
    ex = np.array(ex)
    if free == "delta":
        dd, ee = ex, np.asarray(eps, float)
    else:
        dd, ee = np.asarray(line_d, float), ex
    return {"event": event, "phase": label, "method": "exact", "delta": dd.tolist(),
            "eps": ee.tolist(), "x": ee.tolist(), "y": (4 * math.pi * dd - ee).tolist(),
            "tried": len(keep), "verified": int(np.isfinite(ex).sum()),
            "rejected": sum(rejected.values()), "rejected_by": rejected,
            "unsolved": sum(unsolved.values()), "unsolved_by": unsolved, "continued": continued}
