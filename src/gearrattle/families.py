"""The orbit families the runtime knows, read from the generated modules' contract.

Every family module ``gearrattle.generated.<name>_{numpy,mpmath,math}`` emitted by
derive/ follows one contract, so that one runtime serves them all:

* constants ``FAMILY`` ("P10", "P11"), ``MODEL`` ("impact", "pwl"), ``UNKNOWNS``
  (names, in argument order), ``ORDER``, ``LEG_REGIMES``, ``PHASES``,
  ``SCALED_ARGS`` (the O(1) parameters the expansion coefficients take, e.g.
  ("epsilon1", "m")) and ``PARITY_SPLIT`` (coefficients differ for m odd / even);
* ``residuals(*x, delta, epsilon, beta[, kappa], m)``: the gluing equations f(x, p);
  ``jacobian`` (row-major ∂f/∂x); ``legs`` (per leg: entry time, y, y', duration);
  ``monodromy`` (row-major 2×2); ``fold_condition`` and ``pd_condition``;
* ``<unknown>_<phase>[_<parity>]_coeffs(*SCALED_ARGS)``: coefficients of δ⁰, δ¹, …
  of the δ-expansion of each unknown;
* optionally ``<unknown>_<phase>_<parity>_eps2_coeffs(*SCALED2_ARGS)``: the same in the
  fold scaling ε = ε₂δ², β = β₁δ of eq. (137) (``scaling=2`` below);
* ``graze_beta_<phase>[_<parity>]_coeffs(epsilon1, m)``: β = Σ c_k δᵏ on the grazing line.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass
from functools import cached_property

from .errors import GearRattleError

#: Generated family modules, by (family, model).
REGISTRY = {
    ("P10", "impact"): "p10_impact",
    ("P10", "pwl"): "p10_pwl",
    ("P11", "impact"): "p11_impact",
    ("P11", "pwl"): "p11_pwl",
}

LABELS = {"P10": "P({m},1,0)", "P11": "P({m},1,1)"}


def horner(coeffs, d):
    """Σ c_k dᵏ by Horner's rule (one multiply-add per order; works on arrays and mpf)."""
    acc = 0
    for c in reversed(coeffs):
        acc = acc * d + c
    return acc


@dataclass(frozen=True)
class Family:
    family: str
    model: str
    module: str

    def _load(self, flavour: str):
        return importlib.import_module(f"gearrattle.generated.{self.module}_{flavour}")

    @cached_property
    def np(self):
        return self._load("numpy")

    @cached_property
    def mp(self):
        return self._load("mpmath")

    @property
    def unknowns(self) -> tuple[str, ...]:
        return tuple(self.np.UNKNOWNS)

    @property
    def order(self) -> int:
        return int(self.np.ORDER)

    def label(self, m: int) -> str:
        return LABELS[self.family].format(m=m)

    def parity(self, m: int) -> str | None:
        return ("odd" if m % 2 else "even") if getattr(self.np, "PARITY_SPLIT", False) else None

    def coeff_name(self, unknown: str, phase: str, m: int, scaling: int = 1) -> str:
        p = self.parity(m)
        tail = "_eps2_coeffs" if scaling == 2 else "_coeffs"
        return f"{unknown}_{phase}_{p}{tail}" if p else f"{unknown}_{phase}{tail}"

    def scaled_args(self, params, m: int, scaling: int = 1) -> list:
        sc = {**params.scaled(), "m": m}
        return [sc[a] for a in (self.np.SCALED2_ARGS if scaling == 2 else self.np.SCALED_ARGS)]

    def coefficients(self, unknown: str, phase: str, m: int, params, flavour="np", scaling: int = 1):
        mod = self.np if flavour == "np" else self.mp
        fn = getattr(mod, self.coeff_name(unknown, phase, m, scaling))
        args = self.scaled_args(params, m, scaling)
        if flavour == "mp":
            import mpmath
            args = [mpmath.mpf(a) if not isinstance(a, int) else a for a in args]
        c = fn(*args)
        return c if isinstance(c, tuple) else (c,)

    def expansion(self, unknown, phase, m, params, order=None, flavour="np", scaling: int = 1):
        """Σ_{k ≤ order} c_k δᵏ: the asymptotic value of one unknown (eq. 36)."""
        cs = self.coefficients(unknown, phase, m, params, flavour, scaling)
        order = len(cs) - 1 if order is None else min(order, len(cs) - 1)
        d = params.delta
        if flavour == "mp":
            import mpmath
            d = mpmath.mpf(d)
        return horner(cs[: order + 1], d)

    def has_expansion(self, phase: str, m: int, scaling: int = 1) -> bool:
        return hasattr(self.np, self.coeff_name(self.unknowns[0], phase, m, scaling))

    def seed_from_impact(self, phase: str, m: int, params) -> dict:
        """A PWL seed from the impacting orbit of the same type (section 6.2: the two agree
        to leading order, each impact time being mid-contact, eqs. 105-108)."""
        imp = get(self.family, "impact")
        x = {u: float(imp.expansion(u, phase, m, params)) for u in imp.unknowns}
        sig = math.pi / math.sqrt(2 * params.kappa)  # eq. (34)
        if self.family == "P10":
            return dict(phi=x["phi"] - sig / 2, sigma=sig, va=x["v"], vb=x["v"])
        return dict(phi=x["phi"] - sig / 2, psi=x["psi"] - sig / 2, sigma1=sig, sigma2=sig,
                    v1=x["v1"], v2=x["v1"], v3=x["v2"], v4=x["v2"])

    def param_args(self, params, m, flavour="np"):
        vals = [params.delta, params.eps, params.beta] + ([params.kappa] if self.model == "pwl" else [])
        if flavour == "mp":
            import mpmath
            vals = [mpmath.mpf(x) for x in vals]
        return vals + [m]


def available() -> list[Family]:
    """Families whose generated modules exist (derive may not have emitted all yet)."""
    out = []
    for (fam, model), mod in REGISTRY.items():
        try:
            importlib.import_module(f"gearrattle.generated.{mod}_numpy")
        except ImportError:
            continue
        out.append(Family(fam, model, mod))
    return out


def get(family: str, model: str) -> Family:
    fam = family.upper().replace("(", "").replace(")", "").replace(",", "")
    fam = {"P10": "P10", "P11": "P11", "PM10": "P10", "PM11": "P11"}.get(fam, fam)
    for f in available():
        if f.family == fam and f.model == model:
            return f
    known = sorted({f"{f.family} ({f.model})" for f in available()})
    raise GearRattleError(f"family must be one of {', '.join(known)} (got {family!r} with the {model} model)")
