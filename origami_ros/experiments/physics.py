"""The physical parameters a calibration may adjust, each within bounds stated with their reason.

A parameter maps one value (SI) onto a catapult pattern built by ``designs.catapult``. Its nominal
value is the one the pattern is built with (``pattern.materials``' ``petg_prototype`` preset and the
sphere's contact), so a calibration that keeps every nominal value reproduces ``origami evaluate``.
The fold's stiffness, damping and elastic limit follow the closed forms of ``pattern.materials``
(k = E t^3 / (12 (1 - nu^2) w), c = eta k / omega with omega ~ sqrt(k), phi_el = 2 eps_y w / t), applied
here as ratios to the preset's values so the formulas keep their one home.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable, Mapping

from ..designs.catapult import SHEET
from ..pattern.materials import PETG_FOLD_WIDTH_M
from ..pattern.types import CreasePattern


@dataclass(frozen=True)
class PhysicalParameter:
    """name: as on the command line. nominal: the built pattern's value. bounds: (lo, hi) in SI.
    unit: SI unit. reason: why the bounds are where they are (the physical range, with its source)."""

    name: str
    nominal: float
    bounds: tuple[float, float]
    unit: str
    reason: str
    apply: Callable[[CreasePattern, float], CreasePattern]


def _fold_width(pattern: CreasePattern, width: float) -> CreasePattern:
    # k ~ 1 / w; omega ~ sqrt(k) so c = eta k / omega ~ sqrt(k); the elastic limit ~ w
    ratio = PETG_FOLD_WIDTH_M / width
    creases = pattern.creases
    limit = None if creases.elastic_limit is None else creases.elastic_limit / ratio
    return replace(pattern, creases=replace(creases, stiffness=creases.stiffness * ratio,
                                            damping=creases.damping * math.sqrt(ratio), elastic_limit=limit))


def _young(pattern: CreasePattern, young: float) -> CreasePattern:
    # faces: E itself; folds: k ~ E, c ~ sqrt(k)
    ratio = young / pattern.material.young
    creases = pattern.creases
    return replace(pattern, material=replace(pattern.material, young=young),
                   creases=replace(creases, stiffness=creases.stiffness * ratio,
                                   damping=creases.damping * math.sqrt(ratio)))


def _loss_factor(pattern: CreasePattern, eta: float) -> CreasePattern:
    # faces: the loss tangent itself; folds: c ~ eta
    ratio = eta / pattern.material.loss_factor
    return replace(pattern, material=replace(pattern.material, loss_factor=eta),
                   creases=replace(pattern.creases, damping=pattern.creases.damping * ratio))


def _sphere_friction(pattern: CreasePattern, mu: float) -> CreasePattern:
    return replace(pattern, objects=tuple(replace(o, friction=mu) for o in pattern.objects))


def _horn_mass(pattern: CreasePattern, mass: float) -> CreasePattern:
    return replace(pattern, motors=tuple(replace(m, horn_mass=mass) for m in pattern.motors))


PARAMETERS: dict[str, PhysicalParameter] = {p.name: p for p in (
    PhysicalParameter("fold_width_m", PETG_FOLD_WIDTH_M, (0.0004, 0.002), "m",
                      "the printed 0.2 mm fold strip's width, not stated in the paper: at least one 0.4 mm "
                      "nozzle line, at most the 2 mm face thickness it joins", _fold_width),
    PhysicalParameter("young_pa", SHEET.young, (1.5e9, 2.1e9), "Pa",
                      "PETG filament datasheets' tensile modulus, 1.5 to 2.1 GPa (e.g. Prusament PETG)", _young),
    PhysicalParameter("loss_factor", SHEET.loss_factor, (0.005, 0.08), "1",
                      "glassy amorphous polymers at room temperature: tan(delta) 0.005 to 0.08 (the preset's "
                      "0.02 is an order-of-magnitude value)", _loss_factor),
    PhysicalParameter("sphere_friction", 0.8, (0.2, 1.0), "1",
                      "dry polymer-on-polymer sliding friction, 0.2 to 1.0 (the sphere's material is not "
                      "stated; 0.8 is the pattern's default)", _sphere_friction),
    PhysicalParameter("horn_mass_kg", 0.005, (0.002, 0.012), "kg",
                      "a Dynamixel horn with its 2 cm basket and M2 screws, 2 to 12 g (not weighed in the paper)",
                      _horn_mass),
    # not the mechanism's: the measurement's. A tape laid along the throw has its zero somewhere near
    # the sphere's start (the paper's lay in the background of the video); every measured distance
    # carries that offset, which the simulation's distance (from the sphere's start) does not
    PhysicalParameter("tape_offset_m", 0.0, (-0.05, 0.05), "m",
                      "where the tape's zero lies behind (+) or ahead of (-) the sphere's start along the throw: "
                      "within 5 cm when laid at the catapult's base", lambda pattern, value: pattern),
)}
# the parameters that shift the measured distance rather than change the mechanism
MEASUREMENT_PARAMETERS = ("tape_offset_m",)

def parameter(name: str) -> PhysicalParameter:
    """The parameter ``name``; ValueError naming the known ones."""
    try:
        return PARAMETERS[name]
    except KeyError:
        raise ValueError(f"no physical parameter '{name}' (known: {', '.join(PARAMETERS)})") from None


def distance_offset(values: Mapping[str, float]) -> float:
    """m to add to a simulated distance to predict a measured one (MEASUREMENT_PARAMETERS)."""
    return float(sum(values.get(name, 0.0) for name in MEASUREMENT_PARAMETERS))


def apply_physics(pattern: CreasePattern, values: Mapping[str, float]) -> CreasePattern:
    """``pattern`` with each named parameter set (measurement parameters leave it as it is: see
    ``distance_offset``); ValueError for an unknown name or a value out of bounds."""
    for name, value in values.items():
        p = parameter(name)
        lo, hi = p.bounds
        if not (math.isfinite(value) and lo <= value <= hi):
            raise ValueError(f"{name}: {value:g} {p.unit} is outside [{lo:g}, {hi:g}] ({p.reason})")
        pattern = p.apply(pattern, float(value))
    return pattern
