"""``gearrattle design``: a gear pair in engineering units in, what it does out (design.py)."""

from __future__ import annotations

import argparse
import contextlib
import json
import math

from .cli_args import number, whole

_DESCRIPTION = """\
A gear pair in the units an engineer has, converted to the non-dimensional (δ, ε, β, κ) of
eq. (14) by eqs. (2)-(3), (9), (13) (identical shafts, equal pitch radii r):

  β = j / (2r)                 j: full circumferential backlash at the pitch circle
  ε_X = e_X / r, ε_Y = e_Y / r  e: eccentricity (pitch-circle centre to axis), eq. (3) → ε₃
  ε = 4π² ε₃                   eq. (10): ë = −(2πΩ)² ε₃ cos 2πΩτ (eq. 11 prints Ω²ε₃;
                               --paper-forcing uses ε = ε₃ as printed)
  δ = c / (Ω I)                c, I of each shaft; Ω in rev/s (t = Ωτ: 1 unit = 1 rev)
  κ = k_m r² / (Ω² I)          k_m: mesh stiffness [N/m]; the paper's k = k_m r [N/rad]

Then: does the silent (permanent-contact) solution exist (eq. 22); which stable rattling
orbits P(m,1,0)/P(m,1,1) with m ≤ --m-max exist (exact, verified); and a SAMPLE of the
global dynamics: the event-driven simulator from 5 fixed starts (a few seconds), with what
each settles to: silent, P(m,n+,n-), other (not periodic), or undecided (not settled within
its budget; then whether it was still rattling, and for how long). A sample is not a
census: "silent from every sampled start" does not mean no disturbance makes it rattle.
Speeds are relative pitch-line (tooth impact) speeds r·Ω·y' in m/s; rattle frequency is
contact entries per second.

example (the tiny-backlash gearbox of issue 9):
  gearrattle design --inertia 0.01 --damping 1e-4 --mesh-stiffness 1e8 \\
      --pitch-radius-mm 50 --rpm 1800 --ecc-x-um 5 --ecc-y-um 5 --ecc-phase-deg 60 \\
      --backlash-mm 1e-5"""

#: Options of earlier versions whose unit or meaning changed: refused, with the new name.
_OLD = {
    "--backlash": "--backlash was HALF the backlash in rad; give --backlash-mm, the FULL circumferential "
                  "backlash at the pitch circle in mm (β = j/(2r))",
    "--stiffness": "--stiffness was the paper's k in N/rad; give --mesh-stiffness in N/m (k = k_m·r)",
    "--ecc-x": "--ecc-x was a non-dimensional eccentricity (rad); give --ecc-x-um, the eccentricity "
               "in µm (ε_X = e_X/r)",
    "--ecc-y": "--ecc-y was a non-dimensional eccentricity (rad); give --ecc-y-um in µm (ε_Y = e_Y/r)",
    "--ecc-phase": "--ecc-phase was in rad; give --ecc-phase-deg in degrees",
    "--radius": "--radius was in m; give --pitch-radius-mm in mm",
    "--speed": "--speed was in rev/s; give --rpm or --rev-per-s",
}


class _Refuse(argparse.Action):
    def __call__(self, parser, namespace, values, option_string=None):
        parser.error(f"{_OLD[self.option_strings[0]]}")


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "design", help="a gear pair in engineering units: silent bound, stable orbits, a simulated sample",
        description=_DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = p.add_argument_group("the gear pair (two identical shafts, equal pitch radii)")
    g.add_argument("--inertia", metavar="KG_M2", type=number("--inertia"), required=True,
                   help="moment of inertia I of each shaft assembly [kg·m²]")
    g.add_argument("--damping", metavar="N_M_S_PER_RAD", type=number("--damping"), required=True,
                   help="viscous damping c of each shaft [N·m·s/rad]")
    g.add_argument("--mesh-stiffness", metavar="N_PER_M", type=number("--mesh-stiffness"), required=True,
                   help="mesh stiffness k_m [N/m]: tooth force per deflection along the pitch line")
    g.add_argument("--pitch-radius-mm", metavar="MM", type=number("--pitch-radius-mm"), required=True,
                   help="pitch radius r [mm]")
    sp = g.add_mutually_exclusive_group(required=True)
    sp.add_argument("--rpm", type=number("--rpm"), help="shaft speed [rev/min]")
    sp.add_argument("--rev-per-s", metavar="HZ", type=number("--rev-per-s"), help="shaft speed Ω [rev/s]")
    g.add_argument("--ecc-x-um", metavar="UM", type=number("--ecc-x-um", strict=False), required=True,
                   help="eccentricity e_X of gear X [µm]: pitch-circle centre to axis of rotation "
                        "(a dial gauge shows a radial runout of about 2e)")
    g.add_argument("--ecc-y-um", metavar="UM", type=number("--ecc-y-um", strict=False), required=True,
                   help="eccentricity e_Y of gear Y [µm]")
    g.add_argument("--ecc-phase-deg", metavar="DEG", type=number("--ecc-phase-deg", lo=-math.inf),
                   default=180.0, help="relative orientation ζ of the two eccentricities [deg] "
                   "(eq. 3; default 180: they add)")
    g.add_argument("--backlash-mm", metavar="MM", type=number("--backlash-mm"), required=True,
                   help="FULL circumferential (transverse) backlash at the pitch circle [mm] "
                        "(for normal backlash j_n, give j_n / cos α)")
    p.add_argument("--paper-forcing", action="store_true",
                   help="forcing amplitude ε = ε₃ as eq. (11) prints it, instead of ε = 4π²ε₃ derived from eq. (10)")
    p.add_argument("--m-max", type=whole("--m-max", 1, 64), default=4,
                   help="largest period m of the analytic P(m,1,0)/P(m,1,1) search (default 4)")
    p.add_argument("--sample-periods", type=number("--sample-periods", hi=1e7), default=None,
                   help="periods to simulate from each sampled start (default: what 15000 boundary "
                        "events cost, judged from a short probe: a few seconds in all)")
    p.add_argument("--no-sample", action="store_true", help="skip the simulated sample")
    p.add_argument("--progress", action="store_true", help="show progress bars even when stderr is not a terminal")
    p.add_argument("--json", action="store_true")
    for old in _OLD:
        p.add_argument(old, nargs="?", action=_Refuse, help=argparse.SUPPRESS)
    p.set_defaults(func=run)
    return p


def gearbox_from_args(a):
    from .design import Gearbox
    speed = a.rev_per_s if a.rev_per_s is not None else a.rpm / 60.0
    return Gearbox(inertia=a.inertia, damping=a.damping, mesh_stiffness=a.mesh_stiffness,
                   pitch_radius=a.pitch_radius_mm * 1e-3, speed=speed, ecc_x=a.ecc_x_um * 1e-6,
                   ecc_y=a.ecc_y_um * 1e-6, ecc_phase=math.radians(a.ecc_phase_deg),
                   backlash=a.backlash_mm * 1e-3)


def _bar(a, desc):
    try:
        from .cli import _progress
        return _progress(a, desc=desc)
    except ImportError:  # pragma: no cover - the bar is optional (tqdm)
        return contextlib.nullcontext(None)


class _Ticks:
    """One bar for both stages: the orbit search (done/total tries), then the starts."""

    def __init__(self, bar, n_starts):
        self.bar, self.n_starts, self.orbit_total = bar, n_starts, 0

    def _set(self, n, total):
        if self.bar is not None:
            self.bar.total = total
            self.bar.update(n - self.bar.n)

    def orbits(self, done, total):
        self.orbit_total = total
        self._set(done, total + self.n_starts)

    def sample(self, done, total, *_):
        self._set(self.orbit_total + done, self.orbit_total + total)


def _fmt_decay(s, g, delta):
    if s.decay is None:
        return "trend not measurable"
    if math.isinf(s.decay):
        return "no clear trend in the impact speed over the run"
    if s.decay > 0:
        return (f"impact speed decaying, e-fold every {s.decay:.3g} periods ({g.seconds(s.decay):.3g} s; "
                f"free decay time 2/δ = {2 / delta:.3g} periods)")
    return f"impact speed growing, e-fold every {-s.decay:.3g} periods"


def _sample_json(r, s):
    d = s.as_dict()
    dec = d.pop("decay")
    d["decay_periods"] = None if dec is None or not math.isfinite(dec) else dec
    d["trend"] = (None if dec is None else "none" if not math.isfinite(dec) else
                  "decaying" if dec > 0 else "growing")
    d["physical"] = r.sample_physical(s)
    return d


def run(a) -> int:
    from . import schema
    from .design import assess
    g = gearbox_from_args(a)
    forcing = "paper" if a.paper_forcing else "derived"
    # Converted first so that bad physical data fails before any work.
    from .design import from_physical, sample_starts
    from .params import Params
    nd = from_physical(**g.as_dict(), forcing=forcing)
    n_starts = 0 if a.no_sample else len(sample_starts(Params(nd["delta"], nd["eps"], nd["beta"], nd["kappa"])))
    with _bar(a, "design") as bar:
        t = _Ticks(bar, n_starts)
        r = assess(g, m_max=a.m_max, forcing=forcing, sample=not a.no_sample,
                   sample_periods=a.sample_periods, orbit_progress=t.orbits, sample_progress=t.sample)
    p, nd = r.params, r.nd
    if a.json:
        out = schema.envelope(
            "design", p,
            physical={"inertia_kg_m2": g.inertia, "damping_N_m_s_per_rad": g.damping,
                      "mesh_stiffness_N_per_m": g.mesh_stiffness, "pitch_radius_m": g.pitch_radius,
                      "speed_rev_per_s": g.speed, "ecc_x_m": g.ecc_x, "ecc_y_m": g.ecc_y,
                      "ecc_phase_rad": g.ecc_phase, "backlash_m": g.backlash},
            conversion={k: nd[k] for k in ("eps_x", "eps_y", "eps_eq3", "k_force", "k_torsional",
                                           "drive_torque", "forcing")},
            silent=r.silent, orbits=r.orbits, m_max=r.m_max, checked=r.checked,
            stable_orbits=[r.orbit_physical(o) for o in r.stable],
            sample=[_sample_json(r, s) for s in r.sample],
            sample_note="a sample of fixed starts, not a census of attractors",
            rattle=r.rattle, verdict=r.verdict, notes=r.notes)
        print(json.dumps(out, indent=2, ensure_ascii=False, allow_nan=False, default=_jsonable))
        return 0
    print("Non-dimensional parameters of eq. (14) (eqs. 2-3, 9, 13):")
    print(f"  δ = c/(ΩI) = {p.delta:.6g}   β = j/(2r) = {p.beta:.6g} rad   κ = k_m r²/(Ω²I) = {p.kappa:.6g}")
    fx = "4π²·ε₃ (eq. 10)" if forcing == "derived" else "ε₃ (eq. 11 as printed)"
    print(f"  ε = {fx} = {p.eps:.6g}, with ε_X = e_X/r = {nd['eps_x']:.4g}, ε_Y = e_Y/r = {nd['eps_y']:.4g}, "
          f"ε₃ = {nd['eps_eq3']:.4g} (eq. 3)")
    print(f"  Ω = {g.speed:.6g} rev/s; mean drive torque T = 4πcΩ = {nd['drive_torque']:.4g} N·m (eq. 9); "
          f"k = k_m r = {nd['k_force']:.4g} N/rad")
    for w in r.notes:
        print(f"  note: {w}")
    s = r.silent
    if s["exists"]:
        print(f"Silent solution: exists (ε = {p.eps:.3g} < ε_max = {s['eps_max']:.3g}, eq. 22); it need not "
              "be the only motion.")
    else:
        print(f"Silent solution: does NOT exist (ε = {p.eps:.3g} ≥ ε_max = {s['eps_max']:.3g}, eq. 22): "
              "reduce eccentricity or increase damping.")
    print(f"Analytic orbits: {r.checked}" + (":" if r.stable else " (exact solves, verified)."))
    for o in r.stable:
        ph = r.orbit_physical(o)
        v = ", ".join(f"{x * 1e3:.3g}" for x in ph["impact_speed_mps"])
        print(f"  {o.type} {o.phase}-phase: impact speed {v} mm/s, rattle {ph['rattle_hz']:.3g} Hz")
    if r.sample:
        print(f"Simulated sample ({len(r.sample)} fixed starts, not a census):")
        for x in r.sample:
            ph = r.sample_physical(x)
            line = f"  {x.start.name:18s} {x.label:10s} after {x.periods:.4g} periods ({ph['run_s']:.3g} s)"
            if x.rattling:
                line += (f": rattling, {ph['rattle_hz']:.4g} impacts/s, impact speed mean "
                         f"{ph['impact_speed_mean_mps'] * 1e3:.3g} mm/s, max {ph['impact_speed_max_mps'] * 1e3:.3g} mm/s"
                         f"; {_fmt_decay(x, g, p.delta)}")
            elif x.label == "silent":
                line += f": silent (last loss of contact after {ph['rattled_for_s']:.3g} s)"
            print(line)
            print(f"  {'':18s} start: {x.start.what}")
    print(f"Verdict: {r.verdict}")
    return 0


def _jsonable(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if hasattr(x, "real") and hasattr(x, "imag"):
        return [float(x.real), float(x.imag)]
    return str(x)
