"""``gearrattle figure NAME --out DIR``: the paper's figures (PNG and PDF)."""

from __future__ import annotations

import sys
import time


def add_parser(sub):
    p = sub.add_parser("figure", help="draw the paper's figures (fig9, fig10, fig13, fig14, fig15, fig17, all)",
                       description="Figures from the runtime's own data: two-parameter diagrams with exact "
                       "loci over asymptotic lines, the stable-orbit count of Fig. 15, and Fig. 17's "
                       "coexisting orbits simulated from the analytic ones. Writes NAME.png and NAME.pdf.")
    p.add_argument("name", choices=("fig9", "fig10", "fig13", "fig14", "fig15", "fig17", "all"))
    p.add_argument("--out", default="figures", help="output folder (default ./figures)")
    p.set_defaults(func=run)


def run(a) -> int:
    from .errors import GearRattleError
    from .figures import FIGURES
    names = list(FIGURES) if a.name == "all" else [a.name]
    progress = lambda msg: print(msg, file=sys.stderr, flush=True)
    for name in names:
        t = time.perf_counter()
        try:
            FIGURES[name](a.out, progress=progress)
        except GearRattleError as exc:
            print(f"figure {name}: skipped: {exc}", file=sys.stderr)
            continue
        print(f"figure {name}: {a.out}/{name}.png, .pdf ({time.perf_counter() - t:.1f} s)")
    return 0
