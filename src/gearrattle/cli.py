"""gearrattle — rattling orbits of a gear pair with backlash (eq. 14 of the paper).

    y'' + δy' + 2B(y, β, κ) = 4πδ + ε cos 2πt

δ: damping, ε: eccentricity forcing, β: half the backlash, κ: mesh stiffness (omit
--kappa for the impacting model, κ → ∞ with restitution 1). Every command takes
--json for scripts. Defaults are the paper's Fig. 17 parameters
(δ = 5e-5, ε = 1e-4, β = 6e-4, κ = 1e8 where a stiffness is wanted).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import textwrap

from .params import FIG17  # the paper's Fig. 17 parameters: the defaults


def _number(name, lo=0.0, strict=True):
    def parse(text):
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number > {lo:g} (got {text!r})") from None
        if not math.isfinite(x) or (x <= lo if strict else x < lo):
            raise argparse.ArgumentTypeError(f"{name} must be a finite number {'>' if strict else '≥'} {lo:g} (got {text!r})")
        return x
    return parse


def _whole(name, lo, hi):
    def parse(text):
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a whole number in [{lo}, {hi}] (got {text!r})") from None
        if not lo <= n <= hi:
            raise argparse.ArgumentTypeError(f"{name} must be a whole number in [{lo}, {hi}] (got {text!r})")
        return n
    return parse


def _family(text):
    t = text.upper().replace("(", "").replace(")", "").replace(",", "").replace("M", "")
    if t not in ("P10", "P11"):
        raise argparse.ArgumentTypeError(f"family must be P10 (P(m,1,0)) or P11 (P(m,1,1)) (got {text!r})")
    return t


def _params_args(p, kappa_default=None, need_beta=True):
    p.add_argument("--delta", type=_number("--delta"), default=FIG17["delta"], help="damping δ > 0 (default 5e-5)")
    p.add_argument("--eps", type=_number("--eps"), default=FIG17["eps"], help="forcing ε > 0 (default 1e-4)")
    if need_beta:
        p.add_argument("--beta", type=_number("--beta"), default=FIG17["beta"], help="half-backlash β > 0 (default 6e-4)")
    p.add_argument("--kappa", type=_number("--kappa"), default=kappa_default,
                   help="contact stiffness κ > 0: PWL model; omit for the impacting model")


def _json_out(obj):
    print(json.dumps(obj, indent=2, ensure_ascii=False, allow_nan=True))


def _warn(params):
    for w in params.regime_warnings():
        print(f"warning: {w}", file=sys.stderr)


def _fmt_mult(lam):
    return ", ".join(f"{z.real:+.6g}{z.imag:+.6g}i" if abs(z.imag) > 0 else f"{z.real:+.6g}" for z in lam)


# -- commands ------------------------------------------------------------------------

def cmd_silent(a):
    from .orbits import silent
    from .params import Params
    p = Params(a.delta, a.eps, FIG17["beta"], a.kappa)
    s = silent(p)
    if a.json:
        _json_out({"params": {"delta": p.delta, "eps": p.eps, "kappa": p.kappa}, "silent": s})
    else:
        verdict = "exists" if s["exists"] else "does NOT exist"
        print(f"permanent-contact (silent) solution {verdict}: ε = {p.eps:.6g} {'<' if s['exists'] else '≥'} "
              f"ε_max = {s['eps_max']:.6g} ({s['note']})")
    return 0


def cmd_orbits(a):
    from .orbits import orbits, silent
    from .params import Params
    p = Params(a.delta, a.eps, a.beta, a.kappa)
    _warn(p)
    found = orbits(p, a.m_max, exact=a.exact, digits=a.digits, family=a.family)
    s = silent(p)
    if a.json:
        _json_out({"params": {"delta": p.delta, "eps": p.eps, "beta": p.beta, "kappa": p.kappa},
                   "silent": {"exists": s["exists"], "eps_max": s["eps_max"]},
                   "orbits": [o.as_json() for o in found], "warnings": p.regime_warnings()})
        return 0
    model = "impacting model (κ → ∞)" if p.kappa is None else f"PWL contact model, κ = {p.kappa:g}"
    print(f"δ = {p.delta:g}, ε = {p.eps:g}, β = {p.beta:g}; {model}")
    print(f"silent solution: {'exists' if s['exists'] else 'does not exist'} (ε_max = {s['eps_max']:.6g})")
    if not found:
        print(f"no rattling orbits P(m,1,0) or P(m,1,1) with m ≤ {a.m_max} here")
        return 0
    n_stable = sum(o.stable for o in found)
    methods = sorted({o.method for o in found})
    print(f"{len(found)} rattling orbits ({n_stable} stable); method: {', '.join(methods)}"
          + ("" if a.exact else "; every orbit verified by an exact solve and an itinerary check"))
    for o in found:
        vals = "  ".join(f"{k} = {v:.10g}" for k, v in o.values.items())
        print(f"  {o.type:10s} {o.phase + '-phase':10s} {'stable  ' if o.stable else 'unstable'}  {vals}")
        print(f"  {'':10s} multipliers {_fmt_mult(o.multipliers)};  {o.check}")
    return 0


def cmd_locate(a):
    from .loci import locate
    r = locate(a.family, a.m, a.phase, a.event, delta=a.delta, eps=a.eps, beta=a.beta, kappa=a.kappa,
               digits=a.digits)
    if a.json:
        _json_out(r)
        return 0
    free = next(k for k in ("delta", "eps", "beta") if k in r and k not in r["given"])
    given = ", ".join(f"{k} = {v:g}" for k, v in r["given"].items())
    print(f"{r['event']} of {r['type']} {r['phase']}-phase at {given}:")
    print(f"  {free} = {r['exact']}   (asymptotic line: {r['asymptotic']:.10g})")
    print("  orbit there: " + ", ".join(f"{k} = {v:.10g}" for k, v in r["orbit"].items()))
    print(f"  verified: {r['check']}")
    if r["event"] == "plus1":
        print(f"  a cyclic fold of an imperfect pitchfork: ψ − φ − m/2 = {r['asymmetry']:.6g} there "
              "(the symmetric expansion (119)-(120) is singular on (146))")
    if not r["in_regime"]:
        eps = r["eps"] if free == "eps" else r["given"]["eps"]
        delta = r["given"]["delta"]
        print(f"  note: ε = {eps:.6g} ≥ 4πδ = {4 * math.pi * delta:.6g}, outside the paper's regime "
              "0 < ε < 4πδ (exact and verified all the same)")
    return 0


def _counts(by):
    return ", ".join(f"{k}: {n}" for k, n in sorted(by.items(), key=lambda kv: -kv[1]))


def cmd_loci(a):
    from .loci import EVENTS, LINE_EVENTS, loci
    progress = (lambda msg: print(msg, file=sys.stderr)) if a.exact and not a.json else None
    # P(m,1,0) has no +1 line of its own: its multiplier +1 is the fold line (eq. 78).
    events = EVENTS if a.family == "P11" else LINE_EVENTS
    lines = loci(a.family, a.m, a.beta, kappa=a.kappa, exact=a.exact, events=events, progress=progress)
    if a.json:
        _json_out({"family": a.family, "m": a.m, "beta": a.beta, "kappa": a.kappa, "plane": "(eps, 4*pi*delta - eps)",
                   "lines": lines})
        return 0
    if a.csv:
        print("event,phase,method,delta,eps,x_eps,y_4pidelta_minus_eps")
        for ln in lines:
            for d, e, x, y in zip(ln.get("delta", []), ln.get("eps", []), ln.get("x", []), ln.get("y", [])):
                if math.isfinite(e):
                    print(f"{ln['event']},{ln['phase']},{ln['method']},{d:.12g},{e:.12g},{x:.12g},{y:.12g}")
        return 0
    for ln in lines:
        if not ln.get("points", True) and "note" in ln:
            print(f"{ln['event']:6s} {ln['phase']:5s}: {ln['note']}")
            continue
        pts = [(d, e) for d, e in zip(ln["delta"], ln["eps"]) if math.isfinite(e) and math.isfinite(d)]
        if not pts:
            print(f"{ln['event']:6s} {ln['phase']:5s} {ln['method']:10s}: no points in 0 < ε < 4πδ")
        else:
            print(f"{ln['event']:6s} {ln['phase']:5s} {ln['method']:10s}: {len(pts)} points, δ from {pts[0][0]:.4g} "
                  f"to {pts[-1][0]:.4g}, ε from {min(e for _, e in pts):.4g} to {max(e for _, e in pts):.4g}")
        if ln["method"] == "exact":
            print(f"{'':24s}{ln['tried']} tried: {ln['verified']} verified, {ln['rejected']} rejected"
                  + (f" ({_counts(ln['rejected_by'])})" if ln["rejected"] else "")
                  + f", {ln['unsolved']} unsolved" + (f" ({_counts(ln['unsolved_by'])})" if ln["unsolved"] else "")
                  + (f"; {ln['continued']} solved by continuing from the previous point" if ln.get("continued") else ""))
        elif "note" in ln:
            print(f"{'':24s}note: {ln['note']}")
    return 0


def cmd_check(a):
    from .check import DEFAULT_DELTAS, check
    deltas = a.deltas or list(DEFAULT_DELTAS)
    r = check(a.family, a.m, a.phase, eps1=a.eps1, beta1=a.beta1, kappa1=a.kappa1, eps2=a.eps2, deltas=deltas,
              digits=a.digits)
    if a.json:
        _json_out(r)
        return 0
    scale = f"ε = {a.eps1:g}δ" if a.eps2 is None else f"ε = {a.eps2:g}δ² (fold scaling, eq. 137)"
    print(f"{r['type']} {r['phase']}-phase, {r['model']} model: {scale}, β = {a.beta1:g}δ"
          + (f", κ = {a.kappa1:g}/δ²" if a.kappa1 else "") + f"; exact roots at {a.digits} digits")
    head = "unknown  truncated  " + "  ".join(f"δ={d:<9.3g}" for d in deltas) + "  fitted order"
    print(head)
    for row in r["rows"]:
        errs = "  ".join(f"{e:<11.3e}" for e in row["errors"])
        print(f"{row['unknown']:8s} δ^{row['truncation']:<8d} {errs}  {row['fitted_order']:.3f}")
    return 0


def cmd_design(a):
    from .orbits import orbits, silent
    from .params import Params, from_physical
    nd = from_physical(inertia=a.inertia, damping=a.damping, stiffness=a.stiffness, radius=a.radius,
                       speed=a.speed, ecc_x=a.ecc_x, ecc_y=a.ecc_y, ecc_phase=a.ecc_phase, backlash=a.backlash)
    p = Params(nd["delta"], nd["eps"], nd["beta"], nd["kappa"])
    s = silent(p)
    found = orbits(p, a.m_max)
    warns = p.regime_warnings()
    if a.json:
        _json_out({"nondimensional": nd, "silent": s, "orbits": [o.as_json() for o in found], "warnings": warns})
        return 0
    print("Non-dimensional parameters (eqs. 3, 9, 13):")
    print(f"  δ = c/(ΩI) = {p.delta:.6g}   ε = {p.eps:.6g}   β = {p.beta:.6g}   κ = rk/(Ω²I) = {p.kappa:.6g}")
    print(f"  mean drive torque T = 4πcΩ = {nd['drive_torque']:.6g} N·m (eq. 9)")
    for w in warns:
        print(f"  note: {w}")
    if s["exists"]:
        print(f"Silent running is possible: ε = {p.eps:.3g} is below ε_max = {s['eps_max']:.3g} (eq. 22).")
    else:
        print(f"Silent running is NOT possible: ε = {p.eps:.3g} exceeds ε_max = {s['eps_max']:.3g} (eq. 22); "
              "reduce eccentricity or increase damping.")
    stable = [o for o in found if o.stable]
    if stable:
        print(f"But {len(stable)} stable rattling orbit(s) coexist with it; a large enough disturbance can "
              "lock the gears into one of them:")
        for o in stable:
            v = o.values.get("v", o.values.get("va", o.values.get("v1", float("nan"))))
            print(f"  {o.type} {o.phase}-phase, impact velocity ≈ {v:.3g} (non-dimensional)")
    else:
        print("No stable rattling orbit of types P(m,1,0)/P(m,1,1) was found.")
    return 0


def cmd_compare(a):
    """PWL and impacting orbits side by side: the equivalence claims (104)-(108)."""
    from .orbits import orbits
    from .params import Params
    pw = Params(a.delta, a.eps, a.beta, a.kappa)
    im = Params(a.delta, a.eps, a.beta, None)
    _warn(pw)
    P = {(o.m, o.phase): o for o in orbits(pw, a.m, exact=True, family=a.family) if o.m == a.m}
    I = {(o.m, o.phase): o for o in orbits(im, a.m, exact=True, family=a.family) if o.m == a.m}
    rows = []
    for key in sorted(set(P) | set(I)):
        p, i = P.get(key), I.get(key)
        row = {"m": key[0], "phase": key[1], "pwl": p.as_json() if p else None, "impact": i.as_json() if i else None}
        if p and i and a.family == "P10":
            x, y = p.values, i.values
            row["differences"] = {
                "va - vb": {"value": x["va"] - x["vb"], "predicted": "O(δ³), eq. (104)"},
                "va - v_imp": {"value": x["va"] - y["v"], "predicted": "→ 0 as κ → ∞, eq. (105); O(δ²) at κ = κ₁/δ²"},
                "phi + sigma/2 - phi_imp": {"value": x["phi"] + x["sigma"] / 2 - y["phi"],
                                            "predicted": "O(δ²), eqs. (106)-(107)"},
                "sigma": {"value": x["sigma"], "predicted": "→ 0 as κ → ∞, eq. (108); π/√(2κ) to leading order"},
            }
        rows.append(row)
    if a.json:
        _json_out({"params": pw.as_dict(), "rows": rows})
        return 0
    print(f"{a.family} m = {a.m}: PWL (κ = {a.kappa:g}) against impacting model, δ = {a.delta:g}, "
          f"ε = {a.eps:g}, β = {a.beta:g} (exact roots)")
    for row in rows:
        print(f"  {row['phase']}-phase: PWL {'found' if row['pwl'] else 'absent'}, impacting "
              f"{'found' if row['impact'] else 'absent'}")
        for name, d in row.get("differences", {}).items():
            print(f"    {name:26s} = {d['value']:+.6e}   predicted {d['predicted']}")
    return 0


def cmd_errata(a):
    from importlib.resources import files
    text = (files("gearrattle.generated") / "ERRATA.md").read_text()
    if a.json:
        rows = [ln.strip("|").split(" | ") for ln in text.splitlines()
                if ln.startswith("| ") and not ln.startswith(("| equation ", "|---"))]
        _json_out([dict(zip(("equation", "printed", "derived", "evidence", "verdict"), [c.strip() for c in r])) for r in rows])
    else:
        print(text)
    return 0


# -- parser --------------------------------------------------------------------------

def build_parser():
    ap = argparse.ArgumentParser(prog="gearrattle", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("silent", help="does the permanent-contact (silent) solution exist? eqs. (22)-(23)")
    _params_args(p, need_beta=False)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_silent)

    p = sub.add_parser("orbits", help="rattling P(m,1,0)/P(m,1,1) orbits at given parameters",
                       description="Every rattling orbit of the implemented families with m ≤ --m-max: "
                       "impact phase φ (eq. 53), velocities, Floquet multipliers and stability. Each orbit "
                       "is verified a posteriori (exact root, correct itinerary) before it is listed.")
    _params_args(p)
    p.add_argument("--m-max", type=_whole("--m-max", 1, 64), default=4, help="largest period m (1..64, default 4)")
    p.add_argument("--family", type=_family, default=None, help="P10 or P11 (default: all)")
    p.add_argument("--exact", action="store_true", help="report the exact roots of the gluing equations")
    p.add_argument("--digits", type=_whole("--digits", 15, 1000), default=30, help="digits for --exact (15..1000)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_orbits)

    p = sub.add_parser("locate", help="solve the exact fold/graze/pd/plus1 condition for one parameter",
                       description="Give two of --delta, --eps, --beta; the third is found from the exact "
                       "gluing equations plus the bifurcation condition, seeded by the asymptotic line. "
                       "Events: fold (multiplier +1; P(m,1,1): the ε ~ δ² cyclic fold, eqs. 139-140), graze "
                       "(eqs. 69-71, 133-136), pd (multiplier −1, eqs. 142-145), plus1 (P(m,1,1) only: the "
                       "multiplier +1 near the line (146), found by continuation in ψ − φ − m/2 because the "
                       "expansion is singular there; also beyond ε = 4πδ, since inside 0 < ε < 4πδ that "
                       "line has v₂ < 0). Every point's orbit is verified a posteriori (impact velocities "
                       "> 0, correct itinerary, no extra boundary crossing); a point whose orbit fails is "
                       "rejected with the reason (exit 2).")
    p.add_argument("--family", type=_family, default="P10")
    p.add_argument("--m", type=_whole("--m", 1, 64), default=1)
    p.add_argument("--phase", choices=("in", "out"), default="out")
    p.add_argument("--event", choices=("fold", "graze", "pd", "plus1"), default="fold",
                   help="fold, graze, pd or plus1 (default fold)")
    for name in ("delta", "eps", "beta"):
        p.add_argument(f"--{name}", type=_number(f"--{name}"), default=None)
    p.add_argument("--kappa", type=_number("--kappa"), default=None, help="contact stiffness: PWL model")
    p.add_argument("--digits", type=_whole("--digits", 15, 500), default=30)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_locate)

    p = sub.add_parser("loci", help="fold, grazing, period-doubling and +1 lines in the (ε, 4πδ−ε) plane",
                       description="Asymptotic lines at fixed β for period m (P11: fold (139)-(140), grazing "
                       "(133)-(136), period doubling (142)-(145), +1 (146)-(149)); --exact adds exact points "
                       "along each line, drops those whose orbit fails the a-posteriori check and reports "
                       "how many were rejected or not solved, and why.")
    p.add_argument("--family", type=_family, default="P10")
    p.add_argument("--m", type=_whole("--m", 1, 64), default=1)
    p.add_argument("--beta", type=_number("--beta"), default=FIG17["beta"])
    p.add_argument("--kappa", type=_number("--kappa"), default=None)
    p.add_argument("--exact", action="store_true",
                   help="also solve the exact conditions along each line (verified points only)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--json", action="store_true")
    g.add_argument("--csv", action="store_true")
    p.set_defaults(func=cmd_loci)

    p = sub.add_parser("check", help="expansion errors against exact roots, with fitted orders in δ",
                       description=textwrap.fill("Solves the exact gluing equations with mpmath.findroot at --digits digits for "
                       "each δ of --deltas, with ε = eps1·δ, β = beta1·δ (and κ = kappa1/δ² for the PWL model), "
                       "eqs. (26)-(28), and prints the error of every unknown's expansion truncated after δⁿ with "
                       "the fitted log-log slope: the order the truncation actually achieves (n + 1, or more where "
                       "the next coefficient vanishes). --eps2 uses the fold scaling ε = eps2·δ² of eq. (137) "
                       "instead (P11: leading-order orbit with φ₀ from eq. 138).", 78),
                       epilog="examples:\n  gearrattle check --family P10 --m 2 --phase out\n"
                              "  gearrattle check --family P11 --m 1 --phase in --eps1 3 --beta1 2\n"
                              "  gearrattle check --family P11 --m 1 --phase in --eps2 2000 --beta1 2 --kappa1 10",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--family", type=_family, default="P10")
    p.add_argument("--m", type=_whole("--m", 1, 64), default=1)
    p.add_argument("--phase", choices=("in", "out"), default="out")
    p.add_argument("--eps1", type=_number("--eps1"), default=2.0, help="ε = eps1·δ (default 2)")
    p.add_argument("--beta1", type=_number("--beta1"), default=12.0, help="β = beta1·δ (default 12)")
    p.add_argument("--kappa1", type=_number("--kappa1"), default=None, help="κ = kappa1/δ² (PWL model)")
    p.add_argument("--eps2", type=_number("--eps2"), default=None,
                   help="ε = eps2·δ² instead of eps1·δ: the fold scaling (137), P11 only")
    p.add_argument("--deltas", type=_number("--deltas"), nargs="+", default=None, help="δ values (≥ 3)")
    p.add_argument("--digits", type=_whole("--digits", 20, 500), default=40)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("design", help="a machine designer's entry point: physical units in, verdict out",
                       description="Converts a gear pair's physical data to (δ, ε, β, κ) by eqs. (3), (9), (13) "
                       "and reports whether silent running is possible and which rattling orbits coexist.")
    p.add_argument("--inertia", type=_number("--inertia"), required=True, help="I of each shaft assembly [kg·m²]")
    p.add_argument("--damping", type=_number("--damping"), required=True, help="c [N·m·s/rad]")
    p.add_argument("--stiffness", type=_number("--stiffness"), required=True, help="k [N/rad]")
    p.add_argument("--radius", type=_number("--radius"), required=True, help="pitch radius r [m]")
    p.add_argument("--speed", type=_number("--speed"), required=True, help="gross rotation rate Ω [rev/s]")
    p.add_argument("--ecc-x", type=_number("--ecc-x", strict=False), required=True, help="eccentricity ε_X [rad]")
    p.add_argument("--ecc-y", type=_number("--ecc-y", strict=False), required=True, help="eccentricity ε_Y [rad]")
    p.add_argument("--ecc-phase", type=float, default=math.pi, help="phase ζ between them [rad] (default π)")
    p.add_argument("--backlash", type=_number("--backlash"), required=True, help="half-backlash β [rad]")
    p.add_argument("--m-max", type=_whole("--m-max", 1, 64), default=4)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_design)

    p = sub.add_parser("compare", help="PWL and impacting orbits side by side, with predicted differences")
    p.add_argument("--family", type=_family, default="P10")
    p.add_argument("--m", type=_whole("--m", 1, 64), default=1)
    _params_args(p, kappa_default=FIG17["kappa"])
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("errata", help="the paper's printed formulas set against the derivation")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_errata)

    for extra in ("cli_simulate", "cli_figures"):
        try:
            mod = __import__(f"gearrattle.{extra}", fromlist=["add_parser"])
        except ImportError:
            continue
        mod.add_parser(sub)
    return ap


def main(argv=None) -> int:
    ap = build_parser()
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        argv = ["orbits"]  # the main job on the paper's Fig. 17 parameters
    a = ap.parse_args(argv)
    if a.command is None:
        ap.print_help()
        return 2
    from .errors import GearRattleError
    try:
        return int(a.func(a) or 0)
    except GearRattleError as exc:
        print(f"gearrattle {a.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
