"""``gearrattle simulate``: one exact event-driven run of eq. (14) (see simulation.py)."""

from __future__ import annotations

import argparse
import json
import math
import sys

from .errors import GearRattleError
from .params import FIG17

# Runs longer than this report progress to stderr (about once a second).
_PROGRESS_PERIODS = 2000

_DESCRIPTION = """\
Event-driven integration of eq. (14) with closed-form segment flows, then a verdict on
what the run settles on. Defaults: the Fig. 17 parameters and start y=0, y'=2*pi*delta.

The verdict ("attractor") is one of:
  silent       permanent contact at +beta (Sec. 3), or stuck on +beta (impacting);
  P(m,n+,n-)   the strobe (y, y') at integer t repeats with period m <= --m-max to
               --rtol, with n+ / n- contacts (PWL) or impacts at +beta / -beta per m
               periods (Sec. 5.1);
  transient    not settled yet: the run is too short to decide;
  other        not silent nor periodic, although the run is long enough;
  undecided    the run stopped early (see "status").
Transients die out like exp(-delta*t/2), i.e. over the damping time 2/delta periods
(4e4 at Fig. 17), and shrinking to --rtol can take ~16 damping times. A run shorter
than 3 damping times, or whose residual is still shrinking, is therefore called
"transient", with the closest candidate orbit, its residual and an estimate of the
periods still needed, rather than "other". --settle integrates until the verdict is
no longer "transient" (the simulator does ~1e5 periods/s; the Fig. 17 start settles
on P(20,7,0) after about 5.2e5 periods, in the PWL and the impacting model).

Long runs go in chunks, each restarted from the previous chunk's exact final state;
they report progress to stderr about once a second (never on stdout, so --json output
stays clean). --json has the fields of earlier versions plus attractor_reason,
classification (period, counts, residual, decay rate, periods still needed), periods
and, with --settle, settled."""


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "simulate",
        help="integrate eq. (14) exactly, leg by leg, and classify the attractor",
        description=_DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--delta", type=float, default=FIG17["delta"], help="damping δ (eq. 13)")
    p.add_argument("--eps", type=float, default=FIG17["eps"], help="forcing amplitude ε")
    p.add_argument("--beta", type=float, default=FIG17["beta"], help="half backlash β")
    p.add_argument("--kappa", type=float, default=FIG17["kappa"],
                   help="contact stiffness κ (eq. 13); 'inf' selects the impacting model")
    p.add_argument("--y0", type=float, default=0.0, help="initial y")
    p.add_argument("--v0", type=float, default=None, help="initial y' (default 2πδ)")
    p.add_argument("--t0", type=float, default=0.0, help="initial time")
    p.add_argument("--periods", type=float, default=None,
                   help="forcing periods to integrate (default 200); with --settle the most "
                        "to integrate (default 20 damping times, 40/δ, at most 5e6)")
    p.add_argument("--settle", action="store_true",
                   help="integrate in chunks until the verdict is no longer 'transient' "
                        "(or --periods is used up)")
    p.add_argument("--rtol", type=float, default=1e-7,
                   help="strobe repeat tolerance for P(m,n+,n-), relative to β and max|y'| "
                        "(default 1e-7)")
    p.add_argument("--m-max", type=int, default=60, help="largest period m tried (default 60)")
    p.add_argument("--r", type=float, default=1.0, help="restitution (impacting model), (0, 1]")
    p.add_argument("--seed-orbit", metavar="ORBIT", default=None,
                   help="start on an analytic orbit instead of --y0/--v0: 'P(2,1,0) out', 'P(1,1,1) in' "
                        "(exact solution of its gluing equations) or 'silent' (the permanent-contact sinusoid)")
    p.add_argument("--plot", metavar="FILE", default=None,
                   help="write a PNG of y(t) (with --settle: of the last chunk only)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=run)
    return p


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
    from .simulation import simulate_long

    kappa = args.kappa
    if kappa is not None and math.isinf(kappa):
        kappa = None
    kw = dict(delta=args.delta, eps=args.eps, beta=args.beta, kappa=kappa, y0=args.y0,
              v0=args.v0, t0=args.t0, r=args.r)
    seeded = None
    try:
        if not (args.rtol > 0 and math.isfinite(args.rtol)):
            raise GearRattleError(f"--rtol must be a positive number, got {args.rtol!r}")
        if args.m_max < 1:
            raise GearRattleError(f"--m-max must be a whole number >= 1, got {args.m_max!r}")
        if args.seed_orbit:
            kw["t0"], kw["y0"], kw["v0"], seeded = seed_state(args.seed_orbit, args.delta, args.eps,
                                                               args.beta, kappa)
        periods = args.periods
        long_run = args.settle or (periods is not None and periods > _PROGRESS_PERIODS)
        progress = None
        if long_run and not args.quiet:
            progress = lambda line: print(line, file=sys.stderr, flush=True)  # noqa: E731
        res = simulate_long(**kw, periods=periods, settle=args.settle, dense=bool(args.plot),
                            keep=bool(args.plot) and not args.settle, progress=progress,
                            m_max=args.m_max, rtol=args.rtol)
    except GearRattleError as exc:
        print(f"gearrattle simulate: {exc}", file=sys.stderr)
        return 2
    tr = res.traj
    cl = tr.classification
    out = {
        "model": "impacting" if kappa is None else "pwl",
        "params": tr.params,
        "attractor": cl.label,
        "status": tr.status,
        "final": [float(x) for x in tr.final],
        "events": res.events,
        "event_counts": res.event_counts,
        # Added fields: why the verdict is what it is, and how long the run was.
        "attractor_reason": cl.reason,
        "classification": cl.as_dict(),
        "periods": res.periods,
    }
    if args.settle:
        out["settled"] = res.settled
    if seeded:
        out["seed_orbit"] = seeded
        out["matches_seed"] = out["attractor"] == seeded
    if args.plot:
        _plot(args.plot, res.pieces + [tr], out)
        out["plot"] = args.plot
    if args.json:
        print(json.dumps(out, indent=1))
    else:
        t, y, v = out["final"]
        print(f"attractor: {out['attractor']}  ({out['model']}, {out['periods']:.6g} periods, "
              f"{out['events']} events, status {out['status']})")
        print(f"  {cl.reason}")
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
