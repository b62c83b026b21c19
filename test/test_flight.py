"""The closed-form flight (sim/flight.py) against the simulated one, and its refusals."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from origami_ros.model import names
from origami_ros.model.mjcf import build_model
from origami_ros.pattern import pattern_from_dict
from origami_ros.resources import patterns_dir
from origami_ros.sim import Simulation, run_episode

KICK_AT_S = 0.1
# the sphere's velocity after the kick, m/s: up and away from the sheet (which spans x 0 to 0.2 m)
KICK = (-1.5, 0.2, 2.0)


def kicked_scene(extra_objects: tuple[dict, ...] = ()) -> dict:
    """The two-panel fold with a throw task: a sphere resting on the fixed base panel."""
    data = yaml.safe_load((patterns_dir() / "two_panel_fold.yaml").read_text())
    data = copy.deepcopy(data)
    data["name"] = "kicked"
    data["objects"] = [{"name": "ball", "shape": "sphere", "size": [0.01], "mass": 0.001,
                        "position": [0.05, 0.05, 0.011]}, *extra_objects]
    data["task"] = {"kind": "throw", "object": "ball", "seconds": 2.0}
    return data


class Kicker:
    """A controller that, at KICK_AT_S, gives the ball the KICK velocity (what a launcher would)."""

    def __init__(self):
        self.done = False

    def __call__(self, sim: Simulation) -> None:
        if not self.done and sim.time >= KICK_AT_S:
            joint = sim.model.body(names.object_body("ball")).jntadr[0]
            dof = sim.model.jnt_dofadr[joint]
            sim.data.qvel[dof:dof + 3] = KICK
            self.done = True


def throw(data: dict, all_effects: bool):
    pattern = pattern_from_dict(data)
    return run_episode(Simulation(build_model(pattern, all_effects=all_effects)), controller=Kicker(),
                       until_decided=True)


def test_closed_form_flight_lands_where_the_simulated_one_does():
    closed, full = throw(kicked_scene(), False), throw(kicked_scene(), True)
    assert full.flight is None and full.metrics.landed
    assert closed.flight is not None and closed.flight.landing is not None, "the flight was not handed over"
    assert closed.flight.steps_skipped > 100
    assert closed.steps + closed.flight.steps_skipped == full.steps
    assert closed.metrics.distance_m == pytest.approx(full.metrics.distance_m, abs=1e-9)
    assert closed.metrics.peak_height_m == pytest.approx(full.metrics.peak_height_m, abs=1e-9)
    np.testing.assert_allclose(closed.objects["ball"], full.objects["ball"], atol=1e-9)
    assert closed.flight.landed_s == pytest.approx(full.seconds, abs=1e-9)
    assert "closed form" in closed.summary()


def test_a_wall_in_the_path_keeps_the_flight_simulated():
    wall = {"name": "wall", "shape": "box", "size": [0.01, 0.3, 0.3], "mass": 1.0, "position": [-0.35, 0.05, 0.3],
            "free": False}
    closed, full = throw(kicked_scene((wall,)), False), throw(kicked_scene((wall,)), True)
    assert closed.flight is None
    assert closed.metrics.distance_m == full.metrics.distance_m
    clear = throw(kicked_scene(), True)
    assert abs(full.metrics.distance_m - clear.metrics.distance_m) > 0.01, "the wall is not in the path"


def test_a_second_body_above_keeps_the_flight_simulated():
    above = {"name": "block", "shape": "box", "size": [0.02, 0.02, 0.02], "mass": 0.01, "position": [0.15, 0.05, 0.3]}
    closed = throw(kicked_scene((above,)), False)
    assert closed.flight is None
    assert closed.metrics.distance_m == throw(kicked_scene((above,)), True).metrics.distance_m


def test_the_catapults_sphere_stays_in_the_arms_reach_and_is_simulated():
    """The grounded catapult throws its sphere back over the sheet: the arm could still reach it all
    the way down, so the rule never hands its flight over."""
    from origami_ros.designs import catapult

    report = run_episode(Simulation.from_pattern(catapult(160.0, 0.18)), until_decided=True)
    assert report.metrics.distance_m > 0.1 and report.flight is None


def test_the_effect_switched_off_in_the_file_simulates_the_flight_and_round_trips():
    from origami_ros.pattern import pattern_to_dict

    data = kicked_scene()
    data["effects"] = {"closed_form_flight": False}
    pattern = pattern_from_dict(data)
    assert pattern.effects.closed_form_flight is False
    assert pattern_from_dict(pattern_to_dict(pattern)).effects.closed_form_flight is False
    report = run_episode(Simulation.from_pattern(pattern), controller=Kicker(), until_decided=True)
    assert report.flight is None and report.metrics.landed


def test_a_non_boolean_effect_is_refused_in_one_line():
    from origami_ros.pattern import PatternError

    data = kicked_scene()
    data["effects"] = {"closed_form_flight": "maybe"}
    with pytest.raises(PatternError, match="effects.closed_form_flight"):
        pattern_from_dict(data)
