"""``gearrattle simulate``: one exact event-driven run of eq. (14) (see simulation.py)."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

from .errors import GearRattleError
from .params import FIG17

# Runs longer than this print a progress line to stderr (chunks of the run).
_PROGRESS_PERIODS = 2000


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "simulate",
        help="integrate eq. (14) exactly, leg by leg, and classify the attractor",
        description="Event-driven integration of eq. (14) with closed-form segment flows. "
                    "Defaults: the Fig. 17 parameters and start y=0, y'=2*pi*delta.")
    p.add_argument("--delta", type=float, default=FIG17["delta"], help="damping δ (eq. 13)")
    p.add_argument("--eps", type=float, default=FIG17["eps"], help="forcing amplitude ε")
    p.add_argument("--beta", type=float, default=FIG17["beta"], help="half backlash β")
    p.add_argument("--kappa", type=float, default=FIG17["kappa"],
                   help="contact stiffness κ (eq. 13); 'inf' selects the impacting model")
    p.add_argument("--y0", type=float, default=0.0, help="initial y")
    p.add_argument("--v0", type=float, default=None, help="initial y' (default 2πδ)")
    p.add_argument("--t0", type=float, default=0.0, help="initial time")
    p.add_argument("--periods", type=float, default=200, help="forcing periods to integrate")
    p.add_argument("--r", type=float, default=1.0, help="restitution (impacting model), (0, 1]")
    p.add_argument("--seed-orbit", metavar="ORBIT", default=None,
                   help="start on an analytic orbit instead of --y0/--v0: 'P(2,1,0) out', 'P(1,1,1) in' "
                        "(exact solution of its gluing equations) or 'silent' (the permanent-contact sinusoid)")
    p.add_argument("--plot", metavar="FILE", default=None, help="write a PNG of y(t)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=run)
    return p


def _run_chunked(kw, periods, progress):
    from .simulation import simulate

    """Long runs in chunks so that progress can be reported; each chunk restarts from the
    previous chunk's exact final state (an exact leg split: no accuracy lost beyond ulp)."""
    dense = kw.pop("dense", False)
    if periods <= _PROGRESS_PERIODS:
        return simulate(**kw, periods=periods, dense=dense), []
    t0, y0, v0 = kw.pop("t0"), kw.pop("y0"), kw.pop("v0")
    done, start, pieces = 0.0, time.perf_counter(), []
    while done < periods:
        step = min(_PROGRESS_PERIODS, periods - done)
        tr = simulate(**kw, t0=t0 + done, y0=y0, v0=v0, periods=step, dense=dense)
        pieces.append(tr)
        done += step
        _, y0, v0 = tr.final
        n_ev = sum(len(p.events) for p in pieces)
        print(f"simulate: {done:g}/{periods:g} periods, {n_ev} events, "
              f"{time.perf_counter() - start:.1f} s", file=progress, flush=True)
        if tr.status != "ok":
            break
    return pieces[-1], pieces[:-1]


def seed_state(text, delta, eps, beta, kappa):
    """(t0, y0, y'0) on the named analytic orbit: the entry of its first leg (exact root)."""
    import re

    from .orbits import entry_state, orbits
    from .params import Params
    p = Params(delta, eps, beta, kappa)
    if text.strip().lower() == "silent":
        if kappa is None:
            raise GearRattleError("--seed-orbit silent needs --kappa: the impacting model has no "
                                  "permanent-contact solution (section 4.2)")
        from .generated import model_numpy as F
        y, v = F.contact_plus_particular(0.0, delta, eps, beta, kappa)
        return 0.0, float(y), float(v), "silent"
    mt = re.fullmatch(r"\s*P\((\d+),\s*1,\s*([01])\)\s*(in|out)\s*", text)
    if not mt:
        raise GearRattleError(f"--seed-orbit must look like 'P(2,1,0) out', 'P(1,1,1) in' or 'silent' (got {text!r})")
    m, fam, phase = int(mt.group(1)), "P1" + mt.group(2), mt.group(3)
    found = [o for o in orbits(p, m, exact=True, digits=30, family=fam) if o.m == m and o.phase == phase]
    if not found:
        raise GearRattleError(f"no {text.strip()} orbit exists at these parameters (see `gearrattle orbits`)")
    t0, y0, v0 = entry_state(found[0], p)
    return t0, y0, v0, found[0].type


def run(args) -> int:
    kappa = args.kappa
    if kappa is not None and math.isinf(kappa):
        kappa = None
    kw = dict(delta=args.delta, eps=args.eps, beta=args.beta, kappa=kappa, y0=args.y0,
              v0=args.v0, t0=args.t0, r=args.r, dense=bool(args.plot))
    seeded = None
    try:
        if args.seed_orbit:
            kw["t0"], kw["y0"], kw["v0"], seeded = seed_state(args.seed_orbit, args.delta, args.eps,
                                                               args.beta, kappa)
        tr, earlier = _run_chunked(kw, args.periods, sys.stderr)
    except GearRattleError as exc:
        print(f"gearrattle simulate: {exc}", file=sys.stderr)
        return 2
    events = [e for p in earlier for e in p.events] + list(tr.events)
    counts: dict = {}
    for _, kind, side, _ in events:
        key = f"{kind}{'+' if side > 0 else '-'}"
        counts[key] = counts.get(key, 0) + 1
    out = {
        "model": "impacting" if kappa is None else "pwl",
        "params": tr.params,
        "attractor": tr.attractor,
        "status": tr.status,
        "final": [float(x) for x in tr.final],
        "events": len(events),
        "event_counts": counts,
    }
    if seeded:
        out["seed_orbit"] = seeded
        out["matches_seed"] = out["attractor"] == seeded
    if args.plot:
        _plot(args.plot, earlier + [tr], out)
        out["plot"] = args.plot
    if args.json:
        print(json.dumps(out, indent=1))
    else:
        t, y, v = out["final"]
        print(f"attractor: {out['attractor']}  ({out['model']}, {out['events']} events, "
              f"status {out['status']})")
        print(f"final: t = {t:.12g}  y = {y:.17g}  y' = {v:.17g}")
    return 0


def _plot(path, pieces, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    dense = np.vstack([p.dense for p in pieces if p.dense is not None])
    beta = out["params"]["beta"]
    fig, ax = plt.subplots(figsize=(8, 3.2))
    ax.plot(dense[:, 0], dense[:, 1] / beta, lw=0.7)
    ax.axhline(1, color="k", lw=0.5, ls="--")
    ax.axhline(-1, color="k", lw=0.5, ls="--")
    ax.set_xlabel("t (forcing periods)")
    ax.set_ylabel("y / β")
    ax.set_title(f"eq. (14), {out['model']}: {out['attractor']}")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
