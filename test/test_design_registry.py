"""The design registry is the only place a design parameter's default and range are written; the
optimizer's bounds, the sweep grid and the node's config come from it. (The sim node's descriptor
ranges are checked over DDS in test_sim_node.py.) Evaluation round-trips through its dict and
refuses malformed ones; the objective's unknown preset is a failure with its reason."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import yaml

from origami_ros.designs import CATAPULT, DESIGNS, DesignParameter, design_family, family_for_pattern
from origami_ros.designs.catapult import FOLD_ANGLE
from origami_ros.optimize.objective import BOUNDS, PARAMETER_NAMES, CatapultObjective, Evaluation, evaluate
from origami_ros.optimize.sweep import Grid
from origami_ros.resources import config_dir

PACKAGE = Path(__file__).resolve().parents[1] / "origami_ros"


def test_the_optimizer_bounds_and_the_sweep_grid_are_the_registrys():
    assert PARAMETER_NAMES == CATAPULT.names == ("fold_angle_deg", "arm_length_m")
    assert BOUNDS == CATAPULT.bounds == tuple(p.bounds for p in CATAPULT.parameters)
    grid = Grid(7, 5)
    (theta_lo, theta_hi), (length_lo, length_hi) = CATAPULT.bounds
    assert (grid.thetas()[0], grid.thetas()[-1]) == (theta_lo, theta_hi)
    assert (grid.lengths()[0], grid.lengths()[-1]) == (length_lo, length_hi)


def test_no_range_is_written_outside_the_registry():
    """No code or config outside designs/ spells a design parameter's bounds."""
    patterns = [re.compile(rf"{re.escape(repr(lo))}\s*,\s*{re.escape(repr(hi))}|{lo:g}\s*,\s*{hi:g}")
                for family in DESIGNS.values() for lo, hi in family.bounds]
    offenders = []
    files = [*PACKAGE.rglob("*.py"), *config_dir().glob("*.yaml")]
    for path in files:
        if path.parent == PACKAGE / "designs":
            continue
        text = path.read_text()
        offenders += [f"{path.name}: {m.group(0)}" for p in patterns for m in p.finditer(text)]
    assert not offenders, offenders


def test_the_catapult_config_leaves_the_design_to_the_registry():
    params = yaml.safe_load((config_dir() / "sim_catapult.yaml").read_text())["sim_node"]["ros__parameters"]
    assert "design" not in params


def test_lookups_and_checks():
    assert design_family("catapult") is CATAPULT and family_for_pattern("catapult") is CATAPULT
    assert family_for_pattern("walker") is None
    with pytest.raises(KeyError, match="no design family 'kite'"):
        design_family("kite")
    assert CATAPULT.problem("fold_angle_deg", 150) == ""
    assert "outside [100, 226] deg" in CATAPULT.problem("fold_angle_deg", 300.0)
    assert "nan is outside" in CATAPULT.problem("arm_length_m", float("nan"))
    assert "finite number" in CATAPULT.problem("arm_length_m", "long")
    assert "no design parameter 'span'" in CATAPULT.problem("span", 1.0)
    # an integer past a float's range, and a huge value of the wrong type: a short reason, no exception
    assert "integer of about 401 digits is outside" in CATAPULT.problem("fold_angle_deg", 10 ** 400)
    assert len(CATAPULT.problem("arm_length_m", list(range(100_000)))) < 200
    assert CATAPULT.design({"arm_length_m": 0.12}) == {"fold_angle_deg": FOLD_ANGLE.default, "arm_length_m": 0.12}
    with pytest.raises(ValueError, match="default 5.0 must lie in bounds"):
        DesignParameter("x", 5.0, (0.0, 1.0), "m", "")


# --- Evaluation --------------------------------------------------------------------------------

GOOD = Evaluation(130.0, 0.11, 0.41, True, True, 0.66, 0.8, "default", "")


def test_an_evaluation_survives_its_json_and_ignores_context_keys():
    data = json.loads(json.dumps({**GOOD.to_dict(), "metrics": {"distance_m": 0.41}, "rebuilt": True}))
    assert Evaluation.from_dict(data) == GOOD


def test_a_null_float_reads_as_nan():
    back = Evaluation.from_dict({**GOOD.to_dict(), "distance_m": None})
    assert back.distance_m != back.distance_m


@pytest.mark.parametrize("data, reason", [
    ([1, 2], "expected a JSON object"),
    ({k: v for k, v in GOOD.to_dict().items() if k != "stable"}, "field 'stable' is missing"),
    ({**GOOD.to_dict(), "stable": "yes"}, "field 'stable' must be a bool"),
    ({**GOOD.to_dict(), "distance_m": "far"}, "field 'distance_m' must be a number"),
    ({**GOOD.to_dict(), "launched": 1}, "field 'launched' must be a bool"),
])
def test_a_malformed_evaluation_is_refused_with_its_reason(data, reason):
    with pytest.raises(ValueError, match=reason):
        Evaluation.from_dict(data)


def test_an_unknown_preset_is_a_failed_evaluation_and_is_refused_by_the_objective():
    result = evaluate(130.0, 0.11, "bogus")   # the docstring's promise: it never raises
    assert result.failed and not result.stable and result.distance_m == 0.0
    assert "unknown accuracy preset 'bogus'" in result.error
    with pytest.raises(ValueError, match="unknown accuracy preset 'bogus'"):
        CatapultObjective("bogus")


def test_the_objective_scores_an_evaluation_by_its_distance():
    assert CatapultObjective().outcome(GOOD) == (0.41, GOOD.to_dict())
    nan = Evaluation(130.0, 0.11, float("nan"), False, False, 0.0, 0.0)
    assert CatapultObjective().outcome(nan)[0] == 0.0
