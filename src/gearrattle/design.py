"""A gear pair in engineering units: convert to eq. (14), then ask what it does.

The engine behind ``gearrattle design`` (cli_design.py prints; nothing here prints or
exits; bad input raises :class:`~gearrattle.errors.GearRattleError`).

Conversion (:func:`from_physical`), SI units in, the paper's section 2 (r_X = r_Y = r,
identical shafts):

* Θ = θ_X − θ_Y is a relative rotation in rad; at the pitch circle it is the relative
  arc length rΘ. Backlash ``backlash`` = j [m], the *full* circumferential (transverse)
  backlash at the pitch circle (what a drawing gives): the freeplay |Θ| < β of eq. (1)
  spans j/r rad, so **β = j / (2r)**.
* Eccentricity ``ecc_x``, ``ecc_y`` = e_X, e_Y [m], the offset of each gear's pitch
  circle centre from its axis of rotation (a dial gauge shows a radial runout of about
  2e): the pitch-circle angle then differs from the shaft angle by (e/r) cos(…), so the
  non-dimensional eccentricities of eq. (3) are **ε_X = e_X / r, ε_Y = e_Y / r**, and
  the effective one is ε₃ = √(ε_X² + ε_Y² − 2ε_Xε_Y cos ζ) (eq. 3), ζ [rad] their
  relative orientation.
* Forcing amplitude of eq. (14). With e(τ) = ε₃ cos 2πΩτ (eq. 2), the forcing ë of
  eq. (10) is −(2πΩ)² ε₃ cos 2πΩτ; eq. (11) prints Ω²ε₃ cos 2πΩτ, dropping (2π)² (the
  sign is a shift of the time origin by half a period and changes nothing here). Hence
  ``forcing="derived"`` (the default) uses **ε = 4π² ε₃** in eq. (14);
  ``forcing="paper"`` uses ε = ε₃ as eqs. (11)-(14) print it.
* Stiffness. In eq. (4) r·b is a torque, so b is a force [N] and the k of eqs. (1), (6)
  is in N per rad of Θ. A mesh stiffness k_m [N/m] (force per tooth deflection along
  the pitch line, deflection r(Θ − β)) gives b = k_m r (Θ − β), i.e. k = k_m r [N/rad];
  the equivalent torsional stiffness about each shaft is k_t = r k = k_m r² [N·m/rad].
  Eq. (13): **κ = r k / (Ω² I) = k_m r² / (Ω² I)**.
  (Check of eq. 10: (2r/I)·k·Θ has units m·(N/rad)·rad/(kg·m²) = 1/s², as ÿ has.)
* Damping c [N·m·s/rad] of each shaft, inertia I [kg·m²] of each shaft assembly, gross
  rotation rate Ω [rev/s] (θ̇ = 2πΩ rad/s; t = Ωτ, so one unit of t is one revolution):
  **δ = c / (Ω I)** (eq. 13); mean drive torque T̄ = 4πcΩ (eq. 9).

Back to physical units: y' = dy/dt = (1/Ω) dΘ/dτ, so a non-dimensional speed v is a
relative pitch-line (tooth impact) speed **r Ω v [m/s]**; n events per forcing period
are **n Ω [Hz]**; N periods last N/Ω s.

Worked example (tests/test_design.py): I = 0.01 kg·m², c = 1e-4 N·m·s/rad,
k_m = 1e8 N/m, r = 50 mm, 1800 rpm (Ω = 30 rev/s), e_X = e_Y = 5 µm at ζ = 60°,
j = 1e-5 mm: δ = 1e-4/(30·0.01) = 3.333e-4; κ = 1e8·0.05²/(900·0.01) = 27777.8;
β = 1e-8/(2·0.05) = 1e-7; ε₃ = 5e-6/0.05 = 1e-4 (equal eccentricities at 60°), so
ε = 4π²·1e-4 = 3.948e-3 (derived forcing) or 1e-4 (the paper's eq. 11).

What it does (:func:`assess`): the silent (permanent-contact) bound (22); the analytic
P(m,1,0) / P(m,1,1) orbits with m ≤ M (exact, verified: :func:`gearrattle.orbits.orbits`);
and a *sample* of the global dynamics: the event-driven simulator from a small fixed
set of starts (:func:`sample_starts`), each run for a bounded number of periods, with
what each settles to. A sample is not a census: "silent from every sampled start" does
not mean no disturbance makes the gears rattle.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from .errors import GearRattleError
from .params import Params, positive

__all__ = ["Gearbox", "from_physical", "Start", "sample_starts", "SampleRun", "run_sample",
           "Assessment", "assess", "FORCING"]

FORCING = ("derived", "paper")

#: Budget of one start, in boundary events (the simulator's cost is mostly per event;
#: a period without events costs about as much as 0.9 events). The number of periods a
#: start runs is set from the events of a short probe, so runs are deterministic; at
#: 1e4-6e4 events/s (shared cores) 5 starts take a few seconds.
EVENTS_PER_START = 15000
_PERIOD_COST = 0.9
_PROBE_PERIODS = 20.0
_MIN_PERIODS = 50.0


def _nonneg(name, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise GearRattleError(f"{name} must be a finite number ≥ 0 (got {value!r})") from None
    if not math.isfinite(x) or x < 0:
        raise GearRattleError(f"{name} must be a finite number ≥ 0 (got {value!r})")
    return x


@dataclass(frozen=True)
class Gearbox:
    """A gear pair in SI units (see the module docstring for each quantity).

    inertia I [kg·m²] and damping c [N·m·s/rad] of each shaft assembly; mesh_stiffness
    k_m [N/m]; pitch_radius r [m]; speed Ω [rev/s]; ecc_x, ecc_y: eccentricities e [m];
    ecc_phase ζ [rad]; backlash j [m], the full circumferential backlash at the pitch
    circle."""

    inertia: float
    damping: float
    mesh_stiffness: float
    pitch_radius: float
    speed: float
    ecc_x: float
    ecc_y: float
    ecc_phase: float
    backlash: float

    def __post_init__(self):
        for name in ("inertia", "damping", "mesh_stiffness", "pitch_radius", "speed", "backlash"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        for name in ("ecc_x", "ecc_y"):
            object.__setattr__(self, name, _nonneg(name, getattr(self, name)))
        try:
            zeta = float(self.ecc_phase)
        except (TypeError, ValueError):
            raise GearRattleError(f"ecc_phase must be an angle in rad (got {self.ecc_phase!r})") from None
        if not math.isfinite(zeta):
            raise GearRattleError(f"ecc_phase must be a finite angle (got {self.ecc_phase!r})")
        object.__setattr__(self, "ecc_phase", zeta)

    # back to physical units
    def speed_mps(self, v: float) -> float:
        """Relative pitch-line speed [m/s] of a non-dimensional y' = v: r Ω v."""
        return self.pitch_radius * self.speed * float(v)

    def hertz(self, per_period: float) -> float:
        """Events per forcing period → Hz (one forcing period is one revolution, 1/Ω s)."""
        return float(per_period) * self.speed

    def seconds(self, periods: float) -> float:
        return float(periods) / self.speed

    def as_dict(self) -> dict:
        return asdict(self)


def from_physical(*, inertia, damping, mesh_stiffness, pitch_radius, speed, ecc_x, ecc_y,
                  ecc_phase, backlash, forcing: str = "derived") -> dict:
    """(δ, ε, β, κ) of eq. (14) from a gear pair in SI units, eqs. (2)-(3), (9), (13).

    β = j/(2r); ε_X = e_X/r, ε_Y = e_Y/r, ε₃ by eq. (3); ε = 4π²ε₃ (``forcing="derived"``,
    from eq. 10: ë = −(2πΩ)²ε₃ cos 2πΩτ) or ε = ε₃ (``forcing="paper"``, eq. 11 as printed);
    k = k_m r [N/rad], k_t = k_m r² [N·m/rad]; δ = c/(ΩI); κ = rk/(Ω²I) = k_m r²/(Ω²I);
    T̄ = 4πcΩ. See the module docstring for the derivation and a worked example.
    Returns delta, eps, beta, kappa plus the intermediate quantities (eps_x, eps_y,
    eps_eq3, k_force [N/rad], k_torsional [N·m/rad], drive_torque [N·m], forcing).
    """
    g = Gearbox(inertia, damping, mesh_stiffness, pitch_radius, speed, ecc_x, ecc_y, ecc_phase, backlash)
    if forcing not in FORCING:
        raise GearRattleError(f"forcing must be one of {', '.join(FORCING)} (got {forcing!r})")
    I, c, km, r, om = g.inertia, g.damping, g.mesh_stiffness, g.pitch_radius, g.speed
    ex, ey = g.ecc_x / r, g.ecc_y / r
    eps3 = math.sqrt(max(ex * ex + ey * ey - 2 * ex * ey * math.cos(g.ecc_phase), 0.0))  # eq. (3)
    if not eps3 > 1e-15 * max(ex, ey, 1e-300):
        raise GearRattleError("the effective eccentricity of eq. (3) is 0: no forcing, nothing rattles "
                              "(give eccentricities > 0 that do not cancel)")
    k = km * r  # N per rad of Θ: b = k (Θ − β) is a force (eq. 4 multiplies it by r)
    return dict(delta=c / (om * I),  # eq. (13)
                eps=(4 * math.pi**2 if forcing == "derived" else 1.0) * eps3,
                beta=g.backlash / (2 * r),
                kappa=r * k / (om**2 * I),  # eq. (13) = k_m r² / (Ω² I)
                eps_x=ex, eps_y=ey, eps_eq3=eps3, k_force=k, k_torsional=km * r * r,
                drive_torque=4 * math.pi * c * om,  # eq. (9)
                forcing=forcing)


# -- the sample of starts ---------------------------------------------------------------

@dataclass(frozen=True)
class Start:
    """A start (t, y, y') of eq. (14), non-dimensional, with what it stands for."""

    name: str
    t0: float
    y0: float
    v0: float
    what: str


def sample_starts(p: Params) -> list[Start]:
    """The fixed, deterministic set of starts of the sample (PWL model)."""
    d, b = p.delta, p.beta
    kick = 2 * math.pi * d
    out = [Start("default", 0.0, 0.0, kick, "simulate's default: mid-gap, y' = 2πδ, t = 0"),
           Start("rest", 0.0, 0.0, 0.0, "mid-gap at relative rest, t = 0"),
           Start("rest-half", 0.5, 0.0, 0.0, "mid-gap at relative rest, half a period later")]
    if p.kappa is not None:
        from .generated import model_numpy as F
        ys, vs = (float(x) for x in F.contact_plus_particular(0.0, d, p.eps, b, p.kappa))
        out.append(Start("kicked-off-silent", 0.0, ys, vs - kick,
                         "on the permanent-contact sinusoid (the silent solution, where it exists) at t = 0, knocked back by y' −= 2πδ"))
    out.append(Start("reversal", 0.25, -b, -kick, "on the −β flank moving in (torque reversal), t = 1/4"))
    return out


@dataclass
class SampleRun:
    """What one start settles to within its budget.

    label — "silent", "P(m,n+,n-)", "other" (not periodic with m ≤ m_max after ≥ 3
    damping times: quasi-periodic, chaotic or longer period) or "undecided" (not
    settled within the budget, or stopped early; ``reason`` says which); rattling —
    contact was still being lost at the end of the run; rattled_for — periods from the
    start to the last loss of contact; entries_per_period, speed_mean, speed_max — over
    the final stretch of the run (``tail`` periods), speeds non-dimensional |y'| at
    contact entry; decay — e-folding time (periods) of the mean entry speed over the
    run (a trend, positive = decaying, None = not measurable), against the free
    decay time 2/δ."""

    start: Start
    label: str
    reason: str
    periods: float
    events: int
    rattling: bool
    rattled_for: float
    tail: float
    entries_per_period: float
    speed_mean: float | None
    speed_max: float | None
    decay: float | None
    status: str

    def as_dict(self) -> dict:
        out = asdict(self)
        out["start"] = asdict(self.start)
        return out


def _periods_for(p: Params, st: Start, budget: float) -> float:
    """Periods one start may run for ``budget`` events, from the events of a short probe."""
    from .simulation import default_settle_periods, simulate
    tr = simulate(p.delta, p.eps, p.beta, p.kappa, y0=st.y0, v0=st.v0, t0=st.t0, periods=_PROBE_PERIODS)
    cost = len(tr.events) / _PROBE_PERIODS + _PERIOD_COST
    return float(min(max(budget / cost, _MIN_PERIODS), default_settle_periods(p.delta)))


def _trend(entries, t_lo, t_hi, windows=8):
    """E-folding time (periods) of the mean entry speed, fitted over ``windows`` equal
    windows of [t_lo, t_hi]: positive decaying, negative growing, inf when the slope is
    within 3 standard errors of 0 (no clear trend); None if too few entries."""
    import numpy as np
    if t_hi - t_lo <= 0 or len(entries) < 4 * windows:
        return None
    t = np.array([e[0] for e in entries])
    v = np.abs(np.array([e[1] for e in entries]))
    edges = np.linspace(t_lo, t_hi, windows + 1)
    idx = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, windows - 1)
    xs, ys = [], []
    for w in range(windows):
        sel = v[idx == w]
        if sel.size >= 4:
            xs.append(0.5 * (edges[w] + edges[w + 1]))
            ys.append(math.log(float(np.mean(sel))))
    if len(xs) < 5:
        return None
    coef, cov = np.polyfit(xs, ys, 1, cov=True)
    slope, se = float(coef[0]), math.sqrt(max(float(cov[0, 0]), 0.0))
    if slope == 0 or abs(slope) < 3 * se:
        return math.inf
    return -1.0 / slope


def run_one(p: Params, st: Start, periods: float, m_max: int = 60) -> SampleRun:
    from .simulation import simulate_long
    res = simulate_long(p.delta, p.eps, p.beta, p.kappa, y0=st.y0, v0=st.v0, t0=st.t0,
                        periods=periods, settle=True, keep=True, m_max=m_max)
    tr = res.traj
    cl = tr.classification
    label = cl.label
    reason = cl.reason
    if label == "transient":
        label = "undecided"
        reason = f"not settled within the sample's budget of {res.periods:.4g} periods: {cl.reason}"
    evs = [e for piece in res.pieces + [tr] for e in piece.events]
    t_end = float(tr.final[0])
    exits = [float(e[0]) for e in evs if e[1] == "contact_exit"]
    entries = [(float(e[0]), float(e[3])) for e in evs if e[1] == "contact_entry"]
    span = t_end - st.t0
    tail = max(min(span / 8, 100.0), min(span, 10.0))
    rattling = label != "silent" and bool(exits) and exits[-1] >= t_end - tail
    last = [v for (t, v) in entries if t >= t_end - tail]
    speeds = [abs(v) for v in last]
    return SampleRun(
        start=st, label=label, reason=reason, periods=res.periods, events=res.events,
        rattling=rattling, rattled_for=(exits[-1] - st.t0) if exits else 0.0, tail=tail,
        entries_per_period=len(last) / tail if tail > 0 else 0.0,
        speed_mean=sum(speeds) / len(speeds) if speeds else None,
        speed_max=max(speeds) if speeds else None,
        decay=_trend(entries, st.t0, t_end) if rattling else None, status=tr.status)


def run_sample(p: Params, starts: list[Start] | None = None, periods: float | None = None,
               events_per_start: float = EVENTS_PER_START, progress=None) -> list[SampleRun]:
    """Simulate each start (``periods`` each, or as many as ``events_per_start`` buys,
    judged from a short probe: deterministic); ``progress(done, total, run)`` after each."""
    if p.kappa is None:
        raise GearRattleError("the design sample needs a finite stiffness (PWL model)")
    starts = sample_starts(p) if starts is None else starts
    if periods is not None:
        periods = positive("sample periods", periods)
        if periods > 1e7:
            raise GearRattleError(f"sample periods must be ≤ 1e7 (got {periods:g})")
    out = []
    for i, st in enumerate(starts):
        n = periods if periods is not None else _periods_for(p, st, events_per_start)
        out.append(run_one(p, st, n))
        if progress is not None:
            progress(i + 1, len(starts), out[-1])
    return out


# -- the assessment ---------------------------------------------------------------------

#: Regime notes that concern the orbit search's seeds (δ-expansions in the paper's
#: scalings, eqs. 24-25): they matter only where the search found nothing stable.
_SEED_NOTES = ("the scaling δ ~ β ~ ε", "the scaling κ ~ 1/δ²", "is not small")


@dataclass
class Assessment:
    """Everything ``design`` reports. ``verdict``: one sentence (never "no rattle" from
    the analytic families alone); ``checked``: exactly what the analytic search covered;
    ``notes``: regime notes that bear on an answer given here."""

    gearbox: Gearbox
    nd: dict
    params: Params
    silent: dict
    m_max: int
    orbits: list
    stable: list
    sample: list
    rattle: str  # "yes" | "possible" | "not seen"
    verdict: str
    checked: str
    notes: list = field(default_factory=list)

    def orbit_physical(self, o) -> dict:
        """Impact speeds [m/s] and rattle frequency [Hz] of an analytic orbit."""
        from . import families, schema
        ev = schema.events(families.get(o.family, o.model), o.unknowns(), o.m, self.params)
        v = [e["v_in"] for e in ev]
        return {"type": o.type, "phase": o.phase, "stable": bool(o.stable),
                "impact_speed_mps": [self.gearbox.speed_mps(x) for x in v],
                "rattle_hz": self.gearbox.hertz(len(ev) / o.m)}

    def sample_physical(self, s: SampleRun) -> dict:
        g = self.gearbox
        return {"rattle_hz": g.hertz(s.entries_per_period),
                "impact_speed_mean_mps": None if s.speed_mean is None else g.speed_mps(s.speed_mean),
                "impact_speed_max_mps": None if s.speed_max is None else g.speed_mps(s.speed_max),
                "run_s": g.seconds(s.periods), "rattled_for_s": g.seconds(s.rattled_for),
                "decay_s": None if s.decay is None or not math.isfinite(s.decay) else g.seconds(s.decay)}


def assess(gearbox: Gearbox, *, m_max: int = 4, forcing: str = "derived", sample: bool = True,
           sample_periods: float | None = None, events_per_start: float = EVENTS_PER_START,
           orbit_progress=None, sample_progress=None) -> Assessment:
    """Convert, check the silent bound, list the analytic orbits, simulate the sample."""
    from .orbits import orbits, silent
    from .params import whole
    m_max = whole("m_max", m_max, 1, 64)
    nd = from_physical(**gearbox.as_dict(), forcing=forcing)
    p = Params(nd["delta"], nd["eps"], nd["beta"], nd["kappa"])
    s = silent(p)
    found = orbits(p, m_max, progress=orbit_progress)
    stable = [o for o in found if o.stable]
    runs = run_sample(p, periods=sample_periods, events_per_start=events_per_start,
                      progress=sample_progress) if sample else []
    checked = (f"no stable P(m,1,0) or P(m,1,1) orbit with m ≤ {m_max}" if not stable else
               f"{len(stable)} stable P(m,1,0)/P(m,1,1) orbit(s) with m ≤ {m_max}")
    rattling = [r for r in runs if r.rattling]
    n = len(runs)
    if not s["exists"]:
        rattle = "yes"
        verdict = ("The gears rattle: no silent (permanent-contact) solution exists (ε ≥ ε_max of "
                   "eq. 22), so every motion loses contact.")
    elif rattling:
        rattle = "yes"
        settled = [r for r in rattling if r.label.startswith("P(") or r.label == "other"]
        longest = max(r.rattled_for for r in rattling)
        verdict = (f"The gears rattle: {len(rattling)} of {n} sampled starts were still rattling at the end "
                   f"of their runs" + (f" ({len(settled)} settled on a rattling motion)" if settled else
                                       ", none settled yet")
                   + f"; rattle seen for {gearbox.seconds(longest):.3g} s. A silent solution exists too "
                   "(eq. 22): which one a gear pair runs in depends on how it was disturbed.")
        decays = [r.decay for r in rattling if r.label == "undecided"]
        if decays and len(decays) == len(rattling) and all(x is not None and 0 < x < math.inf for x in decays):
            slow = max(decays)
            verdict += (f" Every rattling run was still decaying (impact speed e-fold every ≤ {slow:.3g} periods, "
                        f"{gearbox.seconds(slow):.3g} s; free decay 2/δ = {2 / p.delta:.3g} periods): the rattle "
                        "may be a long transient that ends in silence; --sample-periods follows it further.")
    elif stable:
        rattle = "possible"
        verdict = (f"Every sampled start ({n}) went silent, but {checked} coexist with the silent "
                   "solution: a large enough disturbance can lock the gears into one of them.")
    else:
        und = [r for r in runs if r.label not in ("silent",)]
        rattle = "not seen"
        verdict = ((f"Silent from the {n - len(und)} of {n} sampled starts that settled" if und else
                    f"Silent from all {n} sampled starts") if runs else "No simulation sample was run") + \
            (f"; {checked}. A sample is not a census: other disturbances, or orbits of other types, "
             "may still rattle.")
    notes = []
    for w in p.regime_warnings():
        if any(k in w for k in _SEED_NOTES):
            if not stable:  # the search, seeded in these scalings, may have missed orbits
                notes.append(w.split("; expansions")[0] + "; the orbit search starts from expansions in "
                             "that scaling and may miss orbits that exist")
        else:
            notes.append(w)
    return Assessment(gearbox=gearbox, nd=nd, params=p, silent=s, m_max=m_max, orbits=found,
                      stable=stable, sample=runs, rattle=rattle, verdict=verdict, checked=checked,
                      notes=notes)
