"""The types of the design registry: a family of patterns and its named parameters (no ROS, no MuJoCo)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

from ..pattern.limits import shown
from ..pattern.types import CreasePattern


@dataclass(frozen=True)
class DesignParameter:
    """One design parameter: the only place its range and default are written.

    name: the keyword of the family's builder (and ``design.<name>`` on the sim node).
    default: the value a fresh node or pattern uses, in ``unit``. bounds: (lo, hi), ends included,
    in ``unit``. unit: as the name says (deg for angles the paper states in degrees, m otherwise).
    description: one line for tools and help texts.
    """

    name: str
    default: float
    bounds: tuple[float, float]
    unit: str
    description: str

    def __post_init__(self) -> None:
        lo, hi = self.bounds
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi and lo <= self.default <= hi):
            raise ValueError(f"design parameter '{self.name}': default {self.default} must lie in bounds "
                             f"[{lo}, {hi}] with lo < hi")

    def problem(self, value: Any) -> str:
        """'' when ``value`` is a valid value of this parameter, else the reason (no name prefix)."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return f"expected a finite number, got {shown(value)}"
        lo, hi = self.bounds
        # an integer past a float's range is out of range too (math.isfinite would raise on it)
        if isinstance(value, int) and not lo <= value <= hi:
            return f"{shown(value)} is outside [{lo:g}, {hi:g}] {self.unit}"
        if not (math.isfinite(value) and lo <= float(value) <= hi):
            return f"{value:g} is outside [{lo:g}, {hi:g}] {self.unit}"
        return ""


@dataclass(frozen=True)
class DesignFamily:
    """A parametric pattern: ``build(**design)`` over ``parameters`` (in the builder's keyword order)."""

    name: str
    build: Callable[..., CreasePattern]
    parameters: tuple[DesignParameter, ...]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    @property
    def bounds(self) -> tuple[tuple[float, float], ...]:
        """Per parameter, (lo, hi), in ``names`` order: the optimizer's box and the sweep's extent."""
        return tuple(tuple(p.bounds) for p in self.parameters)

    def defaults(self) -> dict[str, float]:
        return {p.name: p.default for p in self.parameters}

    def parameter(self, name: str) -> DesignParameter:
        """The parameter called ``name``; KeyError naming the family and its parameters."""
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError(f"{self.name} has no design parameter '{name}' (known: {', '.join(self.names)})")

    def problem(self, name: str, value: Any) -> str:
        """'' when ``value`` is valid for parameter ``name``, else the reason, prefixed with the name."""
        try:
            reason = self.parameter(name).problem(value)
        except KeyError as error:
            return str(error.args[0])
        return f"{name}: {reason}" if reason else ""

    def design(self, values: Mapping[str, float] | None = None) -> dict[str, float]:
        """The defaults overridden by ``values``; ValueError naming the first bad entry."""
        out = self.defaults()
        for name, value in (values or {}).items():
            reason = self.problem(name, value)
            if reason:
                raise ValueError(f"design of {self.name}: {reason}")
            out[name] = float(value)
        return out
