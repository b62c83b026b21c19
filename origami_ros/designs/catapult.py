"""The parametric origami catapult of the paper's case study, on the authors' own topology.

The sheet, flat (metres; v1 at the origin, the spine v1-v5 along -y, the arm crease v1-v10 along +y;
v6, v7, v8 mirror v2, v3, v4 in x; the figure is docs/catapult_geometry.md)::

    v1 (0, 0)         v5 (0, -0.0748)       v4 (w, -0.0947), w = 0.0670    v3 (w + 0.0200, -0.0347)
    v2 (w, w / tan(theta / 2))              v10 (0, l)

Panels, as the authors' model has them (DESIGN.md section 6): (v1 v2 v4 v5), (v2 v3 v4), (v6 v7 v8),
(v1 v6 v8 v5), (v1 v6 v10), (v1 v10 v2). The one interior vertex is v1, of degree 4: the spine
v1-v5, the two mountain folds v1-v2 and v1-v6, and the arm crease v1-v10.

Flat-printable. The hardware is printed flat (2 mm PETG faces, 0.2 mm folds), so the sector angles
at v1 sum to 360 deg. The authors' 3D file does not quite (368 deg, and its |v1 v10| is 21.3 cm):
its body and wings are an exact fold of a flat sheet, only its arm is not. So the fixed key points
are the authors' body and wings unfolded (``AUTHORS_3D_M`` below, flattened once at import), and
the arm is placed on the sheet so that the sectors close to 360 deg.

Parameters (the paper: "Fold angle theta of the mountain fold, controlled by vertices 2 and 6",
[100, 226] deg; "Arm length l controlled by vertex 10", [8, 18] cm):
- fold_angle_deg (theta): the flat sector angle at v1 between the mountain folds v1-v2 and v1-v6,
  measured across the ARM (the sum of the arm's two sectors; each body sector is 180 - theta/2).
  Why the arm's side: (1) the authors' own file, flattened, has body sectors of 110.7 deg, which is
  theta = 138.7 deg on the arm's side, inside the paper's best group (100 to 142 deg), but 221 deg
  on the body's side, at the edge of the range among the designs the paper found poor; (2) the
  authors' mounted pose is a trough (the body halves rise from the spine to the baskets) with the
  arm raised over it, and a degree-4 vertex with body sectors b lifts its arm out of a trough only
  when b > 90 deg, that is theta < 180 deg on the arm's side: the paper's best group and its
  optimum (115.5 deg) are then designs whose arm rises, as its throw needs. On the body's side
  they would all be designs whose arm points down into the mount.
  theta is set by v2 and v6 only: each slides along its wing's crease (the line through v4 or v8
  parallel to the spine), which keeps the crease parallel to the motor axis (see Mounting).
- arm_length_m (l): |v1 v10|, the arm tip v10 on the sheet's symmetry line; [0.08, 0.18] m.
Every other key point (v1, v3, v4, v5, v7, v8) has the same flat and start position in every
design, as the paper keeps them (test/test_catapult.py checks it).

Mounting, as the hardware (the paper: two Dynamixel motors 90 mm apart, each holding a 2 cm
mounting basket to which the sheet is fastened with M2 screws, turning 75 deg outward together):
- Each basket carries a WING: v2 v3 v4 on the right motor, v6 v7 v8 on the left. A fastened panel
  moves with its basket as a whole, and the wings are the only panels that can be: the body halves
  share the spine (on two baskets they could not move apart) and the arm must be free to throw.
  The authors' wing is 2 cm deep (v3 lies 20.0 mm from the crease v2-v4), the basket's size; they
  actuate v3 (and mirror v7) laterally, the point our basket turns.
- Motor axes parallel to the wing creases (and so to the spine), at x = +-45 mm. The body halves are
  then a planar linkage in the cross-section (basket, body half, body half, basket): one degree of
  freedom, which the two motors drive. With an axis at any other direction a rigid-faced sheet would
  lock. The axes (and the sheet) descend toward v5 by the authors' 29.65 deg (their v1-v5 and v2-v4
  are parallel and descend so); that tilt is what lets the sphere rest on a raised arm at the
  paper's optimum, whose arm stands at least 64.5 deg above the spine in any trough.
- Home (motor angle 0): the wing crease 2 cm from the axis, straight above it across the tilt, so
  the first movement of the outward turn is purely lateral, as the authors' actuation of v3 is;
  the wing lies in its body half's plane, so the crease v2-v4 starts unfolded (a printed fold rests
  flat). The crease then sits right above the axis, x = 45 mm, and the body halves fold by
  acos(45 mm / w) = 47.8 deg (w = 67.0 mm, the authors' spine-to-crease width); turning 75 deg
  outward spreads the creases to 64.3 mm and flattens the body to 16.2 deg: the arm swings forward
  over v1, the throw. The body never reaches flat, where the vertex could change branch. (As a rigid
  linkage the arm turns at about the horns' own 2.09 rad/s, its tip at 0.4 m/s at most:
  docs/catapult_geometry.md says what that means for the throw.)
- Mirrored axes (the hardware's mirror signs, ``motors.throw``): the same positive angle is outward
  on both motors. Command range ``MOTOR_COMMAND_LIMITS``; the throw ``CATAPULT_THROW``.
- Key points off the baskets (v1, v5, v10) are free in x, y and z: the hardware has no slides.
Start pose: the rigid fold of the flat sheet at home (every edge keeps its flat length), with the
arm on the vertex's rising branch for theta < 180 deg. At theta >= 180 deg that branch points the
arm down through the mount; there the arm starts in line with the body (the mountain folds flat),
a valid sheet whose arm does not swing up, and the paper's sweep found the large angles poor.

A 1 g sphere of 1 cm radius starts just above the arm crease, 3/4 of the way to the tip, and
settles onto the arm. The task is ``throw``.

``CATAPULT`` is this family's entry in the design registry (``designs.registry``): the only place
theta's and l's defaults and ranges are written.
"""

from __future__ import annotations

import math

import numpy as np

from ..motors.limits import MOTOR_COMMAND_LIMITS
from ..motors.throw import CATAPULT_THROW
from ..pattern.errors import PatternError, Problem
from ..pattern.materials import DEFAULT_FOLD_SET, FOLD_SETS, with_fold_set
from ..pattern.materials import PRESETS as MATERIAL_PRESETS
from ..pattern.types import CreasePattern, KeyPoint, Line, Motor, PanelSpec, SceneObject, Task
from ..sim.profile import ramp_keyframes
from .parameters import DesignFamily, DesignParameter

# the paper's design space; the defaults are the grounded model's best design of the 2880-design
# sweep (docs/catapult_study.md), so the shipped pattern is the one that throws furthest
FOLD_ANGLE = DesignParameter(
    "fold_angle_deg", 160.0, (100.0, 226.0), "deg",
    "theta: flat sector angle at v1 between the mountain folds v1-v2 and v1-v6, across the arm")
ARM_LENGTH = DesignParameter(
    "arm_length_m", 0.18, (0.08, 0.18), "m", "l: distance from v1 to the arm tip v10")
FOLD_ANGLE_RANGE_DEG = FOLD_ANGLE.bounds
ARM_LENGTH_RANGE_M = ARM_LENGTH.bounds

# The authors' pre-folded catapult (DESIGN.md section 6), m: the source of every fixed key point.
# Only its body and wings are used (v2 only for the direction of the wing crease v2-v4), not its arm.
AUTHORS_3D_M: dict[str, tuple[float, float, float]] = {
    "v1": (0.000, 0.011, 0.100), "v2": (0.060, 0.018, 0.139), "v3": (0.080, -0.034, 0.109),
    "v4": (0.060, -0.086, 0.079), "v5": (0.000, -0.054, 0.063),
}

MOTOR_SPACING_M = 0.090          # between the two motor axes (the paper's hardware)
BASKET_M = 0.020                 # the mounting basket: motor axis to the wing crease (the paper's hardware)
BALL_RADIUS_M = 0.010            # the paper's projectile
BALL_MASS_KG = 0.001
BALL_CLEARANCE_M = 0.001         # the sphere starts this far above the arm and settles onto it
BALL_AT_ARM_FRACTION = 0.75      # the sphere starts this far along the arm from v1 ("near the tip")
SHEET = MATERIAL_PRESETS["petg_prototype"].material   # the paper's prototypes: 2 mm PETG faces
FOLDS = MATERIAL_PRESETS["petg_prototype"].creases    # and 0.2 mm PETG folds, printed flat


def _authors_sheet() -> tuple[dict[str, tuple[float, float]], float, float]:
    """The authors' body and wings unfolded: flat (x, y) of v1, v3, v4, v5 (m), the spine tilt (rad)
    and v1's height (m).

    Flat frame: v1 at the origin, the spine v1-v5 along -y, the right half at +x. A body point's
    flat x is its distance from the spine line; the wing tip v3 unfolds about the crease v2-v4 (its
    flat x is the crease's x plus v3's distance from the crease line).
    """
    p = {k: np.asarray(v) for k, v in AUTHORS_3D_M.items()}
    spine = p["v5"] - p["v1"]
    along = spine / np.linalg.norm(spine)

    def unfold(q: np.ndarray) -> tuple[float, float]:
        r = q - p["v1"]
        a = float(r @ along)
        return float(np.linalg.norm(r - a * along)), -a

    crease = (p["v4"] - p["v2"]) / np.linalg.norm(p["v4"] - p["v2"])
    foot = p["v2"] + float((p["v3"] - p["v2"]) @ crease) * crease
    width, _ = unfold(p["v4"])
    flat = {"v1": (0.0, 0.0), "v4": unfold(p["v4"]), "v5": (0.0, -float(np.linalg.norm(spine))),
            "v3": (width + float(np.linalg.norm(p["v3"] - foot)), unfold(foot)[1])}
    return flat, math.asin(-float(along[2])), float(p["v1"][2])


FLAT_FIXED_M, TILT_RAD, V1_HEIGHT_M = _authors_sheet()
BODY_WIDTH_M = FLAT_FIXED_M["v4"][0]          # spine to wing crease, flat: 67.0 mm
# home: the wing crease right above the motor axis, so each body half folds by acos(x / w)
HOME_FOLD_RAD = math.acos((MOTOR_SPACING_M / 2.0) / BODY_WIDTH_M)
# world directions: AXIS_DIR along the spine from v5 toward the arm (the right motor's axis: a
# positive turn moves a point above it outward, +x); UP_DIR across the spine in the symmetry plane
AXIS_DIR = np.array([0.0, math.cos(TILT_RAD), math.sin(TILT_RAD)])
UP_DIR = np.array([0.0, -math.sin(TILT_RAD), math.cos(TILT_RAD)])
V1_START = np.array([0.0, 0.0, V1_HEIGHT_M])


def catapult(fold_angle_deg: float = FOLD_ANGLE.default, arm_length_m: float = ARM_LENGTH.default,
             seconds: float = 2.0, fold_set: str = DEFAULT_FOLD_SET) -> CreasePattern:
    """A valid catapult pattern for any theta (deg) and l (m) inside FOLD_ANGLE's and ARM_LENGTH's bounds.

    fold_set: how far the printed-flat folds have set plastically in the mounted pose, one of
    ``pattern.materials.FOLD_SETS`` (a physical parameter with bounds, not a design parameter).
    The sheet settles on its baskets with the sphere on the arm before the motors start
    (``Task.settled_start``), so the profile starts at t = 0 of the run.
    """
    if fold_set not in FOLD_SETS:
        raise PatternError(Problem("catapult.fold_set", f"unknown '{fold_set}'; known: {', '.join(FOLD_SETS)}"))
    for parameter, value in ((FOLD_ANGLE, fold_angle_deg), (ARM_LENGTH, arm_length_m)):
        reason = parameter.problem(value)
        if reason:
            raise PatternError(Problem(f"catapult.{parameter.name}", reason))
    half = math.radians(fold_angle_deg) / 2.0     # each arm sector at v1
    w = BODY_WIDTH_M
    # v2 slides along the crease line x = w: the arm sector between v1-v10 (+y) and v1-v2 is theta/2
    flat = dict(FLAT_FIXED_M, v2=(w, w / math.tan(half)), v10=(0.0, arm_length_m))
    for name in ("v2", "v3", "v4"):
        x, y = flat[name]
        flat[{"v2": "v6", "v3": "v7", "v4": "v8"}[name]] = (-x, y)
    start = {name: _body_start(xy) for name, xy in flat.items() if name != "v10"}
    start["v10"] = V1_START + arm_length_m * _arm_direction(half)

    free = ("x", "y", "z")
    carried = {"v2", "v3", "v4", "v6", "v7", "v8"}
    order = ("v1", "v2", "v3", "v4", "v5", "v6", "v7", "v8", "v10")
    key_points = tuple(KeyPoint(n, flat[n], tuple(float(c) for c in start[n]), () if n in carried else free)
                       for n in order)
    lines = (
        Line("v1", "v5", "crease", "mountain"),     # spine
        Line("v1", "v2", "crease", "mountain"),     # the mountain folds theta is measured between
        Line("v1", "v6", "crease", "mountain"),
        Line("v1", "v10", "crease", "valley"),      # arm
        Line("v2", "v4", "crease", "valley"),       # wing creases, on the baskets
        Line("v6", "v8", "crease", "valley"),
        Line("v2", "v3", "boundary"),
        Line("v3", "v4", "boundary"),
        Line("v4", "v5", "boundary"),
        Line("v5", "v8", "boundary"),
        Line("v8", "v7", "boundary"),
        Line("v7", "v6", "boundary"),
        Line("v6", "v10", "boundary"),
        Line("v10", "v2", "boundary"),
    )
    panels = (
        PanelSpec("body_right", key_points=("v1", "v2", "v4", "v5")),
        PanelSpec("wing_right", key_points=("v2", "v3", "v4")),
        PanelSpec("wing_left", key_points=("v6", "v7", "v8")),
        PanelSpec("body_left", key_points=("v1", "v6", "v8", "v5")),
        PanelSpec("arm_left", key_points=("v1", "v6", "v10")),
        PanelSpec("arm_right", key_points=("v1", "v10", "v2")),
    )
    left, right = CATAPULT_THROW.motors
    motors = tuple(
        Motor(mount.name, tuple(float(c) for c in _pivot(side)), tuple(float(c) for c in mount.mirror_sign * AXIS_DIR),
              wing, MOTOR_COMMAND_LIMITS.range_rad)
        for mount, side, wing in ((left, -1.0, ("v6", "v7", "v8")), (right, 1.0, ("v2", "v3", "v4"))))
    positions = {k.name: k.position for k in key_points}
    panel_corners = [[positions[n] for n in p.key_points] for p in panels]
    ball = SceneObject("ball", "sphere", (BALL_RADIUS_M,), BALL_MASS_KG,
                       _ball_start(positions["v1"], positions["v10"], panel_corners))
    profile = ramp_keyframes(CATAPULT_THROW.targets(), CATAPULT_THROW.speed_rad_s)
    return CreasePattern(
        name="catapult", key_points=key_points, lines=lines, panels=panels,
        material=SHEET, creases=with_fold_set(FOLDS, fold_set), motors=motors, objects=(ball,),
        profile=profile, task=Task("throw", "ball", seconds, settled_start=True),
        metadata={"design": {"fold_angle_deg": fold_angle_deg, "arm_length_m": arm_length_m},
                  "fold_set": fold_set,
                  "description": f"Origami catapult: two motors turn {math.degrees(CATAPULT_THROW.angle_rad):g} deg "
                                 f"outward at {CATAPULT_THROW.speed_rad_s:g} rad/s and the arm throws a 1 g sphere "
                                 f"of 1 cm radius."},
    )


CATAPULT = DesignFamily("catapult", catapult, (FOLD_ANGLE, ARM_LENGTH))


def _body_start(xy: tuple[float, float]) -> np.ndarray:
    """Start position (m, world) of a flat body or wing point (x, y) (m): each half folded up from
    the spine by HOME_FOLD_RAD, a trough; a wing continues its body half's plane."""
    x, y = xy
    return (V1_START + y * AXIS_DIR + x * math.cos(HOME_FOLD_RAD) * np.array([1.0, 0.0, 0.0])
            + abs(x) * math.sin(HOME_FOLD_RAD) * UP_DIR)


def _arm_direction(half: float) -> np.ndarray:
    """Unit vector (world) from v1 to the arm tip in the start pose, for an arm sector ``half`` (rad).

    The arm crease stays in the symmetry plane at angle psi from the spine direction (v1 toward v5),
    toward UP_DIR. Keeping the flat angle theta/2 between it and the mountain fold v1-v2 leaves two
    solutions (the two branches of a degree-4 vertex): psi = pi (the arm in line with the body) and
    tan(psi / 2) = cot(theta / 2) / sin(fold), with fold the body halves' fold from flat. The second
    is the rising arm; for theta >= 180 deg it points down (psi <= 0), through the mount, so those
    designs take the first.
    """
    toward_v5 = -AXIS_DIR
    if half >= math.pi / 2.0:
        return -toward_v5
    psi = 2.0 * math.atan(1.0 / (math.tan(half) * math.sin(HOME_FOLD_RAD)))
    return math.cos(psi) * toward_v5 + math.sin(psi) * UP_DIR


def _pivot(side: float) -> np.ndarray:
    """A point (m, world) on the motor axis of ``side`` (+1 right, -1 left): BASKET_M below the wing
    crease across the tilt, at the flat y of the wing tip (the basket's middle along the crease)."""
    crease = _body_start((side * BODY_WIDTH_M, FLAT_FIXED_M["v3"][1]))
    return crease - BASKET_M * UP_DIR


# where _ball_start samples each fan triangle: corner 0 + u (corner k - corner 0) + v (corner k+1 - corner 0)
# on a 41 x 41 grid with u + v <= 1, (S,) each (made once: the grid is the same every call)
_FAN_U, _FAN_V = np.meshgrid(np.linspace(0, 1, 41), np.linspace(0, 1, 41))
_FAN_U, _FAN_V = _FAN_U[(_FAN_U + _FAN_V) <= 1.0], _FAN_V[(_FAN_U + _FAN_V) <= 1.0]
# the sphere's height steps by this (m) until it clears the panels
_BALL_RISE_M = 0.0005
# a squared distance (m^2) this far from the clearance squared decides a sample's side for certain:
# 1e-15 is about 1e-11 of the clearance squared, where float64 round-off is below 1e-19
_SURE_M2 = 1e-15


def _ball_start(v1, tip, panel_corners) -> tuple[float, float, float]:
    """Sphere centre above the arm crease at BALL_AT_ARM_FRACTION, raised until it clears every
    panel by BALL_CLEARANCE_M (a deep trough holds the sphere higher than a shallow one).

    panel_corners: per panel, its key points' start positions (m); each polygon is sampled as a
    fan of triangles, which covers it (and for a non-convex panel a little more: conservative).
    """
    # every fan triangle's corner 0 and its two edge vectors (F, 3), sampled all at once, one
    # coordinate at a time, with the same arithmetic per sample as one triangle at a time
    fans = [(c[0], c[k] - c[0], c[k + 1] - c[0]) for c in (np.asarray(p, dtype=float) for p in panel_corners)
            for k in range(1, len(c) - 1)]
    origin, edge_u, edge_v = (np.array(part) for part in zip(*fans))

    def coordinate(j: int) -> np.ndarray:
        """(F * S,) coordinate j of every sample, triangle by triangle."""
        return (origin[:, j, None] + _FAN_U * edge_u[:, j, None] + _FAN_V * edge_v[:, j, None]).reshape(-1)

    v1, tip = np.asarray(v1, dtype=float), np.asarray(tip, dtype=float)
    centre = v1 + BALL_AT_ARM_FRACTION * (tip - v1)
    clearance = BALL_RADIUS_M + BALL_CLEARANCE_M
    # the sphere only rises, so samples already a clearance away sideways can never hold it: dropping
    # them keeps the answer and makes the search about 8x cheaper (it ran on every evaluation)
    x, y = coordinate(0), coordinate(1)
    sideways2 = (x - centre[0]) ** 2 + (y - centre[1]) ** 2
    keep = np.sqrt(sideways2) < clearance
    surface = np.stack([x[keep], y[keep], coordinate(2)[keep]], axis=1)
    sideways2 = sideways2[keep]
    # The rise is the first height of the sequence z, z + rise, ... at which no sample is within the
    # clearance: ``_holds`` asked at every height. Sample i surely holds the sphere while its height
    # differs from the centre's by less than sqrt(clearance^2 - sideways^2 - _SURE_M2), so heights
    # inside the union of those intervals are stepped over without asking; every other height is
    # asked exactly as before, so the answer is the same to the bit.
    reach2 = clearance * clearance - sideways2 - _SURE_M2
    sure = reach2 > 0.0
    half = np.sqrt(reach2[sure])
    lows, highs = surface[sure, 2] - half, surface[sure, 2] + half
    order = np.argsort(lows)
    lows, reach_to = lows[order], np.maximum.accumulate(highs[order])
    # merged into disjoint open intervals: a new one starts where a low lies past all highs before it
    first = np.append(True, lows[1:] >= reach_to[:-1])[:len(lows)]
    starts, ends = lows[first].tolist(), reach_to[np.append(first[1:], True)[:len(lows)]].tolist()
    z = float(centre[2])
    at = 0
    while len(surface):
        while at < len(ends) and ends[at] <= z:
            at += 1
        surely_held = at < len(ends) and starts[at] < z
        if not surely_held and not _holds(surface, centre[:2], z, clearance):
            break
        z += _BALL_RISE_M
    return (0.0, float(centre[1]), z)


def _holds(surface: np.ndarray, centre_xy: np.ndarray, z: float, clearance: float) -> bool:
    """Whether a sample of surface (S, 3), m, lies within clearance (m) of the centre (x, y, z)."""
    centre = np.array([centre_xy[0], centre_xy[1], z])
    return bool(np.min(np.linalg.norm(surface - centre, axis=1)) < clearance)
