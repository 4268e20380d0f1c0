"""Argument parsing shared by every ``gearrattle`` command: one set of validated parsers.

Every numeric option is read by :func:`number` or :func:`whole`: a value that is not a
number, not finite (``nan``, ``inf``, ``1e400``), or outside the option's range is an
argparse error naming the option and its valid range. :class:`Parser` makes argparse
take negative numbers in any notation (``--eps -1e-4``, ``--kappa -inf``) as values,
so that they reach those parsers instead of failing with "expected one argument", and
prints every usage error as one line.
"""

from __future__ import annotations

import argparse
import math
import re

# A value that looks like a negative number, in any notation float() accepts for one
# (argparse's own pattern, r'^-\d+$|^-\d*\.\d+$', misses '-1e-4', '-5.' and '-inf').
# Safe because no option of gearrattle looks like a number.
_NEGATIVE_NUMBER = re.compile(r"^-(?:\d[\d_]*\.?\d*|\.\d+)(?:e[-+]?\d+)?$|^-(?:inf|infinity|nan)$",
                              re.IGNORECASE)


class Parser(argparse.ArgumentParser):
    """ArgumentParser that reads '-1e-4' as a value and reports errors in one line."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message):
        # One line (no usage block): the message names the option; --help has the rest.
        # "argument --eps: --eps must be ..." (a type error) reads "--eps must be ...".
        m = re.match(r"argument (\S+): (\1 .*)", message, re.DOTALL)
        message = " ".join((m.group(2) if m else message).split())
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


#: Upper bound of the model's parameters (δ, ε, β, κ and their scaled forms) on the command
#: line: beyond it their squares and products overflow float64 (OverflowError, not an answer).
HUGE = 1e100


def fmt(x) -> str:
    """A range bound as a user types it: 0, 1, 1e7, -1e7, 0.5, ∞."""
    if math.isinf(x):
        return "∞" if x > 0 else "-∞"
    if x == int(x) and abs(x) < 1e5:
        return str(int(x))
    m, _, e = f"{x:g}".partition("e")
    return f"{m}e{int(e)}" if e else m


def range_text(lo=0.0, hi=math.inf, lo_open=True, hi_open=False) -> str:
    """'> 0', '≥ 0', 'in (0, 1e7]', 'in [-1e7, 1e7]'."""
    if math.isinf(hi):
        if math.isinf(lo):
            return ""
        return f"{'>' if lo_open else '≥'} {fmt(lo)}"
    if math.isinf(lo):
        return f"{'<' if hi_open else '≤'} {fmt(hi)}"
    if hi == HUGE:
        return f"{'>' if lo_open else '≥'} {fmt(lo)} and ≤ {fmt(hi)}"
    return f"in {'(' if lo_open else '['}{fmt(lo)}, {fmt(hi)}{')' if hi_open else ']'}"


def number(name, lo=0.0, strict=True, *, hi=math.inf, hi_strict=False, inf_ok=False, why=""):
    """Parser of a finite float in the range lo < x (≥ with strict=False) ≤ hi (< with
    hi_strict); ``inf_ok`` also accepts +inf (e.g. κ = inf: the impacting model); ``why``
    is appended to the message (the reason for the range)."""
    rng = range_text(lo, hi, strict, hi_strict) + (" or inf" if inf_ok else "")
    rng = f" {rng}" if rng else ""
    tail = f"; {why}" if why else ""

    def parse(text):
        try:
            x = float(text)
        except (TypeError, ValueError):
            raise argparse.ArgumentTypeError(f"{name} must be a number{rng} (got {text!r}){tail}") from None
        if inf_ok and x == math.inf and str(text).strip().lower().lstrip("+") in ("inf", "infinity"):
            return x  # the literal 'inf' only: '1e400' is an overflow, not a choice of model
        if (not math.isfinite(x) or (x <= lo if strict else x < lo)
                or (x >= hi if hi_strict else x > hi)):
            raise argparse.ArgumentTypeError(f"{name} must be a {'' if inf_ok else 'finite '}number{rng} "
                                             f"(got {text!r}){tail}")
        return x
    return parse


def whole(name, lo, hi):
    """Parser of a whole number in [lo, hi] ('3' or '3.0' or '3e0'; not '3.5')."""
    def parse(text):
        try:
            n = int(text)
        except (TypeError, ValueError):
            try:
                x = float(text)
            except (TypeError, ValueError):
                x = math.nan
            if not (math.isfinite(x) and x == int(x)):
                raise argparse.ArgumentTypeError(f"{name} must be a whole number in [{lo}, {hi}] "
                                                 f"(got {text!r})") from None
            n = int(x)
        if not lo <= n <= hi:
            raise argparse.ArgumentTypeError(f"{name} must be a whole number in [{lo}, {hi}] (got {text!r})")
        return n
    return parse


def version() -> str:
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as _v
    try:
        return _v("gearrattle")
    except PackageNotFoundError:
        return "unknown (not installed)"
