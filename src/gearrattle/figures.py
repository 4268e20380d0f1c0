"""The paper's figures, from the runtime's own data (matplotlib, Agg; PNG and PDF).

Each ``figN_data`` returns the curves/counts a figure plots, so tests check the data,
not the pixels; ``figN`` draws it. The two-parameter diagrams use the (ε, 4πδ − ε)
plane of Fig. 6 at fixed β, with exact loci (mpmath roots of the exact conditions)
overlaid on the asymptotic ones.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import families
from .params import FIG17

STYLE = {"fold": ("tab:blue", "cyclic fold"), "graze": ("tab:red", "grazing"), "pd": ("tab:green", "period doubling")}


def loci_data(family: str, ms, beta: float, exact: bool = True, kappa=None, progress=None):
    from .loci import loci
    return {m: loci(family, m, beta, kappa=kappa, exact=exact, progress=progress) for m in ms}


def _plot_loci(data, title, path, beta=FIG17["beta"]):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    ls = ["-", "--", "-.", ":"]
    for j, (m, lines) in enumerate(sorted(data.items())):
        for ln in lines:
            if not ln.get("x"):
                continue
            x, y = np.array(ln["x"], float), np.array(ln["y"], float)
            ok = np.isfinite(x)
            if not ok.any():
                continue
            color, name = STYLE[ln["event"]]
            if ln["method"] == "exact":
                ax.plot(x[ok], y[ok], "o", ms=3, color=color, mfc="none")
                continue
            # Where the orbit itself does not exist (v₂ < 0, eqs. 133-136) its bifurcation
            # line means nothing: draw that part faint, so the eye follows the real ones.
            real = np.array(ln.get("orbit_exists", [True] * len(x)), bool) & ok
            if real.any():
                ax.plot(np.where(real, x, np.nan), y, ls[j % 4], color=color, lw=1.2,
                        label=f"{name} m={m} ({ln['phase']})")
            if (ok & ~real).any():
                ax.plot(np.where(ok & ~real, x, np.nan), y, ":", color=color, lw=0.6, alpha=0.35,
                        label=f"{name} m={m} ({ln['phase']}), no orbit (v₂ < 0)")
    ax.set_xlabel("ε")
    ax.set_ylabel("4πδ − ε")
    # The lines of period m meet at (0, 16β/m²) (section 7.1.3): frame the smallest m's.
    top = 16 * beta / min(data) ** 2
    ax.set_xlim(0, 1.6 * top)
    ax.set_ylim(0, 1.25 * top)
    ax.set_title(title + "\nlines: asymptotic; circles: exact roots")
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def _save(fig, path):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path.with_suffix(".png"), dpi=120, metadata={"Software": None})
    fig.savefig(path.with_suffix(".pdf"), metadata={"CreationDate": None, "Producer": None, "Creator": None})


def _diagram(name, family, ms, label):
    """One two-parameter diagram (Figs. 9, 10, 13, 14): every line of ``family`` for ``ms``."""
    def draw(out, beta=FIG17["beta"], progress=None):
        data = loci_data(family, ms, beta, progress=progress)
        _plot_loci(data, f"Fig. {name[3:]}: {label}, β = {beta:g}", Path(out) / name, beta)
        return data
    draw.__name__ = name
    draw.__doc__ = f"{label}: fold, grazing and period-doubling lines, exact over asymptotic (Fig. {name[3:]})."
    return draw


fig9 = _diagram("fig9", "P10", (1, 3), "P(m,1,0), impacting model, m odd")
fig10 = _diagram("fig10", "P10", (2, 4), "P(m,1,0), impacting model, m even")
fig13 = _diagram("fig13", "P11", (1, 3), "P(m,1,1), impacting model, m odd")
fig14 = _diagram("fig14", "P11", (2, 4), "P(m,1,1), impacting model, m even")


def fig15_data(beta=FIG17["beta"], ms=(1, 2, 3, 4), n=160):
    """Count of coexisting stable P(m,1,0) orbits on a grid of the (ε, 4πδ − ε) plane.

    Out-of-phase P(m,1,0) orbits are the stable ones (section 6.1.2); each exists between
    its fold (eq. 68) and its grazing (eq. 71), both from the generated expansions.
    """
    fam = families.get("P10", "impact").np
    X = np.linspace(0, 16 * beta, n)[1:]  # ε
    Y = np.linspace(0, 16 * beta, n)[1:]  # 4πδ − ε
    E, Yg = np.meshgrid(X, Y)
    D = (E + Yg) / (4 * math.pi)
    count = np.zeros_like(E, dtype=int)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for m in ms:
            fold = sum(c * D**k for k, c in enumerate(fam.fold_eps_coeffs(m)))
            parity = "odd" if m % 2 else "even"
            g = getattr(fam, f"graze_beta_out_{parity}_coeffs")(E / D, m)
            graze = sum(c * D**k for k, c in enumerate(g))
            count += ((E > fold) & (beta > graze)).astype(int)
    return dict(eps=X, y=Y, count=count, beta=beta, ms=tuple(ms))


def fig15(out, beta=FIG17["beta"], progress=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = fig15_data(beta)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    pc = ax.pcolormesh(d["eps"], d["y"], d["count"], shading="auto", cmap="Greys", vmin=0, vmax=len(d["ms"]))
    fig.colorbar(pc, ax=ax, label="coexisting stable P(m,1,0), m ≤ 4")
    ax.set_xlabel("ε")
    ax.set_ylabel("4πδ − ε")
    ax.set_title(f"Fig. 15: stable rattling orbits, β = {beta:g} (from the generated expansions)")
    fig.tight_layout()
    _save(fig, Path(out) / "fig15")
    plt.close(fig)
    return d


def fig17_data(periods=3, progress=None):
    """Coexisting stable orbits at the Fig. 17 parameters, each simulated from its analytic orbit."""
    from .orbits import entry_state, orbits
    from .params import Params
    from .simulation import simulate

    kappa = FIG17["kappa"] if families.available() and any(f.model == "pwl" for f in families.available()) else None
    p = Params(FIG17["delta"], FIG17["eps"], FIG17["beta"], kappa)
    panels = []
    for o in orbits(p, 3):
        if not o.stable:
            continue
        if progress:
            progress(f"fig17: simulating {o.type} {o.phase}-phase")
        t0, y0, v0 = entry_state(o, p)
        tr = simulate(p.delta, p.eps, p.beta, p.kappa, y0=y0, v0=v0, t0=t0, periods=4 * o.m + 40, dense=400)
        panels.append(dict(seed=o.type, phase=o.phase, attractor=tr.attractor, dense=tr.dense, m=o.m))
    if p.kappa is not None:
        # The permanent-contact sinusoid of eq. (19), which all of the above coexist with.
        from .generated import model_numpy as F
        y0, v0 = (float(z) for z in F.contact_plus_particular(0.0, p.delta, p.eps, p.beta, p.kappa))
        tr = simulate(p.delta, p.eps, p.beta, p.kappa, y0=y0, v0=v0, t0=0.0, periods=44, dense=400)
        panels.append(dict(seed="silent", phase="", attractor=tr.attractor, dense=tr.dense, m=1))
    return dict(params=p.as_dict(), panels=panels)


def fig17(out, progress=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = fig17_data(progress=progress)
    n = max(len(d["panels"]), 1)
    fig, axes = plt.subplots(n, 1, figsize=(6.4, 1.8 * n + 0.6), sharex=False, squeeze=False)
    b = FIG17["beta"]
    for ax, pnl in zip(axes[:, 0], d["panels"]):
        t, y = pnl["dense"][:, 0], pnl["dense"][:, 1]
        keep = t >= t[-1] - 2 * pnl["m"] - 1
        ax.plot(t[keep], y[keep], lw=0.8)
        ax.axhline(b, color="k", lw=0.5)
        ax.axhline(-b, color="k", lw=0.5)
        ax.set_ylabel("y")
        seed = f"{pnl['seed']} {pnl['phase']}-phase" if pnl["phase"] else pnl["seed"]
        ax.set_title(f"seeded from {seed} → simulated: {pnl['attractor']}", fontsize=8)
    axes[-1, 0].set_xlabel("t")
    fig.suptitle("Fig. 17: coexisting stable rattling orbits, δ=5e-5, ε=1e-4, β=6e-4"
                 + (", κ=1e8" if d["params"]["kappa"] else ", impacting"), fontsize=9)
    fig.tight_layout()
    _save(fig, Path(out) / "fig17")
    plt.close(fig)
    return d


FIGURES = {"fig9": fig9, "fig10": fig10, "fig13": fig13, "fig14": fig14, "fig15": fig15, "fig17": fig17}
