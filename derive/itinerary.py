"""An orbit type as data, and the one builder that turns it into equations (section 5).

An itinerary is the cyclic sequence of legs an orbit P(m, n⁺, n⁻) visits in one period:
each leg is one linear regime, entered at a boundary y = ±β at a (possibly unknown)
time with a (possibly unknown) velocity. Between two legs there is a boundary event:

* two freeplay legs meet at an *impact* (impacting model): y' ↦ −r y', eq. (50);
* a freeplay and a contact leg meet at a *crossing* (PWL model): state continuous.

From that data alone the builder produces the gluing residuals f(x, p) = 0 of section
5.2 (each leg's flow must land on the next leg's entry state) and the monodromy matrix
of section 5.3 (flow Jacobians and saltation matrices in the order the orbit visits
them). P(m,1,0), P(m,1,1), their PWL variants and any itinerary a user writes come out
of the same code.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import sympy as sp

from . import model as M


@dataclass(frozen=True)
class Leg:
    """One smooth segment: ``regime`` entered at time ``start`` in state (y, v)."""

    regime: str
    start: sp.Expr
    y: sp.Expr
    v: sp.Expr


@dataclass(frozen=True)
class Itinerary:
    """A periodic orbit type: legs in visiting order over one period ``period``."""

    name: str
    legs: tuple[Leg, ...]
    unknowns: tuple[sp.Symbol, ...]
    period: sp.Expr = M.m
    restitution: sp.Expr = sp.Integer(1)

    def end(self, i: int) -> sp.Expr:
        """Time leg i ends: the start of the next leg (one period on for the last)."""
        return self.legs[i + 1].start if i + 1 < len(self.legs) else self.legs[0].start + self.period

    def duration(self, i: int) -> sp.Expr:
        return sp.simplify(self.end(i) - self.legs[i].start)

    def next_leg(self, i: int) -> Leg:
        return self.legs[(i + 1) % len(self.legs)]

    def event(self, i: int) -> str:
        """'impact' or 'crossing' at the end of leg i."""
        a, b = self.legs[i].regime, self.next_leg(i).regime
        if a == b == "freeplay":
            return "impact"
        if "freeplay" in (a, b):
            return "crossing"
        raise ValueError(f"{self.name}: legs {a} → {b} share no boundary")

    def side(self, i: int) -> int:
        """Sign of the boundary y = ±β at the end of leg i."""
        y = self.next_leg(i).y
        return 1 if sp.simplify(y - M.beta) == 0 else -1

    def leg_state(self, i: int, local: sp.Expr | None = None) -> sp.Matrix:
        """(y, y') along leg i at local time ``local`` (its end by default)."""
        leg = self.legs[i]
        flow = M.segment_flow(leg.regime).state
        local = self.duration(i) if local is None else local
        return flow.subs({M.t0: leg.start, M.s: local, M.y0: leg.y, M.v0: leg.v})

    @cached_property
    def residuals(self) -> tuple[sp.Expr, ...]:
        """Gluing residuals, two per event: position and (reset) velocity."""
        out = []
        for i in range(len(self.legs)):
            y_end, v_end = self.leg_state(i)
            nxt = self.next_leg(i)
            out.append(y_end - nxt.y)
            if self.event(i) == "impact":
                out.append(self.restitution * v_end + nxt.v)  # v_out = −r v_in
            else:
                out.append(v_end - nxt.v)
        return tuple(out)

    def pre_event_velocity(self, i: int) -> sp.Expr:
        """y' just before the event ending leg i, written in the unknowns."""
        nxt = self.next_leg(i)
        return -nxt.v / self.restitution if self.event(i) == "impact" else nxt.v

    @cached_property
    def saltations(self) -> tuple[sp.Matrix, ...]:
        """Saltation matrix at the end of each leg, eq. (49) evaluated on the orbit."""
        out = []
        for i in range(len(self.legs)):
            nxt = self.next_leg(i)
            y_in = sp.Matrix([nxt.y, self.pre_event_velocity(i)])
            law = M.impact_law().subs(M.r, self.restitution) if self.event(i) == "impact" else None
            D = M.saltation(self.legs[i].regime, nxt.regime, self.side(i), self.end(i), y_in, law)
            out.append(D)
        return tuple(out)

    @cached_property
    def monodromy(self) -> sp.Matrix:
        """Jacobian of the period map from just after the first leg's entry (section 5.3)."""
        Mtot = sp.eye(2)
        for i, leg in enumerate(self.legs):
            Phi = M.segment_flow(leg.regime).jacobian.subs(M.s, self.duration(i))
            Mtot = self.saltations[i] * Phi * Mtot
        return Mtot

    def parameters(self, model: str) -> tuple[sp.Symbol, ...]:
        base = (M.delta, M.eps, M.beta)
        return base + ((M.kappa,) if model == "pwl" else ())
