"""Material presets for the sheet and its creases, with where their numbers come from.

Crease stiffness follows from treating a fold as a short strip of thin plate: bending rigidity
D = E t^3 / (12 (1 - nu^2)) (N m) spread over the fold's width w gives a torsional stiffness per
metre of crease k = D / w (N m/rad per m = N/rad).
"""

from __future__ import annotations

from dataclasses import dataclass

from .types import CreaseDefaults, Material


@dataclass(frozen=True)
class MaterialPreset:
    """A named sheet: its Material, its crease defaults, and the sources of the numbers."""

    name: str
    material: Material
    creases: CreaseDefaults
    source: str


def _crease_stiffness(young: float, poisson: float, fold_thickness: float, fold_width: float) -> float:
    """k = E t^3 / (12 (1 - nu^2) w), N/rad per metre of crease."""
    return young * fold_thickness ** 3 / (12.0 * (1.0 - poisson ** 2) * fold_width)


# PETG: E about 2.0 GPa, nu about 0.38, density 1270 kg/m^3 (typical PETG filament datasheets).
# The paper's prototypes: 2 mm faces, 0.2 mm folds; we take a 1 mm wide printed fold strip.
_PETG_E, _PETG_NU, _PETG_RHO = 2.0e9, 0.38, 1270.0
# Copy paper, 80 g/m^2, about 0.1 mm thick, E about 4 GPa in-plane, nu about 0.3 (handbook values
# for machine-made paper); a scored crease is modelled as a 0.5 mm strip at full thickness.
_PAPER_E, _PAPER_NU, _PAPER_T, _PAPER_GSM = 4.0e9, 0.3, 1.0e-4, 0.080

PRESETS: dict[str, MaterialPreset] = {
    "petg_prototype": MaterialPreset(
        "petg_prototype",
        Material(areal_density=_PETG_RHO * 0.002, young=_PETG_E, poisson=_PETG_NU, thickness=0.002),
        CreaseDefaults(stiffness=_crease_stiffness(_PETG_E, _PETG_NU, 0.0002, 0.001), damping=1e-4),
        "the paper's prototypes: PETG faces 2 mm, folds 0.2 mm (E 2.0 GPa, nu 0.38, 1270 kg/m^3 from "
        "filament datasheets; fold strip width 1 mm assumed); damping 1e-4 N s/rad per m assumed",
    ),
    "paper_80gsm": MaterialPreset(
        "paper_80gsm",
        Material(areal_density=_PAPER_GSM, young=_PAPER_E, poisson=_PAPER_NU, thickness=_PAPER_T),
        CreaseDefaults(stiffness=_crease_stiffness(_PAPER_E, _PAPER_NU, _PAPER_T, 0.0005), damping=2e-6),
        "80 g/m^2 copy paper, 0.1 mm, E 4 GPa, nu 0.3 (handbook values); scored crease as a 0.5 mm strip; "
        "damping 2e-6 N s/rad per m assumed",
    ),
}
