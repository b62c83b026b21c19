"""LiveSimulation without ROS: paced stepping, commands, profiles relative to their start, pause and
step, and the divergence policy; and the Simulation's profile clock underneath it."""

from __future__ import annotations

import dataclasses
import math
import threading

import numpy as np
import pytest
import yaml

from origami_ros.designs.catapult import catapult
from origami_ros.motors.throw import CATAPULT_THROW
from origami_ros.pattern import load_pattern
from origami_ros.pattern.types import FOLD_CONTROL, Keyframe
from origami_ros.resources import patterns_dir
from origami_ros.sim import Simulation
from origami_ros.sim.live import CHUNK_STEPS, GUARD_EVERY_STEPS, MAX_LAG_S, PROFILE_SETTLE_S, LiveSimulation

FOLD_SECONDS = 1.0     # the test schedule folds from 0 to 1 over this long


class FakeClock:
    """A wall clock the test moves by hand, s."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def _folding_pattern():
    """two_panel_fold with a fold schedule on top of its lift profile: fold fraction 0 -> 1 over 1 s."""
    pattern = load_pattern(patterns_dir() / "two_panel_fold.yaml")
    frames = pattern.profile + (Keyframe(0.0, {FOLD_CONTROL: 0.0}), Keyframe(FOLD_SECONDS, {FOLD_CONTROL: 1.0}))
    return dataclasses.replace(pattern, profile=frames)


@pytest.fixture(scope="module")
def folding_pattern():
    return _folding_pattern()


@pytest.fixture(scope="module")
def catapult_pattern():
    return catapult()


def _stiff_pattern(tmp_path):
    """The two-panel fold with actuators far too stiff for the timestep: a command to 1 m diverges."""
    data = yaml.safe_load((patterns_dir() / "two_panel_fold.yaml").read_text())
    data["name"] = "stiff_two_panel"
    data["actuators"] = [dict(a, kp=1.0e7, kv=0.0, range=[0.0, 1.0]) for a in data["actuators"]]
    data["profile"] = [{"t": 0.0, "targets": {"lift_e": 0.0, "lift_f": 0.0}},
                       {"t": 0.5, "targets": {"lift_e": 1.0, "lift_f": 1.0}}]
    path = tmp_path / "stiff_two_panel.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_pattern(path)


# --- the Simulation's profile clock ------------------------------------------------------------

def _recording(sim: Simulation) -> list[float]:
    """The fold fraction the creases are handed at each step, recorded."""
    handed: list[float] = []
    sim.chunked = False  # the recording wraps the per-step call, which chunks of steps leave out
    apply = sim.creases.apply
    sim.creases.apply = lambda fraction: (handed.append(float(fraction)), apply(fraction))[1]
    return handed


def test_without_follow_profile_the_fold_schedule_does_not_run(folding_pattern):
    held = Simulation.from_pattern(folding_pattern)
    played = Simulation.from_pattern(folding_pattern)
    held_fractions, played_fractions = _recording(held), _recording(played)
    steps = int(round(0.2 / held.model.opt.timestep))
    held.step(steps)
    played.step(steps, follow_profile=True)
    assert held_fractions == [0.0] * steps
    assert played_fractions[-1] == pytest.approx(0.2 / FOLD_SECONDS, abs=1e-3)
    assert held.fold_target == 0.0


def test_the_fold_schedule_plays_relative_to_the_profile_start(folding_pattern):
    sim = Simulation.from_pattern(folding_pattern)
    handed = _recording(sim)
    dt = sim.model.opt.timestep
    sim.step(int(round(0.3 / dt)))
    sim.profile_start_s = sim.time
    sim.step(int(round(0.2 / dt)), follow_profile=True)
    # 0.2 s into the profile, not 0.5 s into the run
    assert handed[-1] == pytest.approx(0.2 / FOLD_SECONDS, abs=1e-3)
    assert sim.targets() == pytest.approx([0.0, 0.0])   # the lift keyframes hold 0 until 0.3 s of profile


def test_reset_restarts_the_profile_clock(folding_pattern):
    sim = Simulation.from_pattern(folding_pattern)
    sim.profile_start_s = 5.0
    sim.step(100, follow_profile=True)
    sim.reset()
    assert sim.profile_start_s == 0.0 and sim.time == 0.0 and sim.fold_target == 0.0


# --- pacing ------------------------------------------------------------------------------------

def test_paced_stepping_follows_the_clock_at_the_real_time_factor(catapult_pattern):
    clock = FakeClock()
    live = LiveSimulation(Simulation.from_preset(catapult_pattern, "default"), 0.5, clock=clock)
    dt = live.dt
    assert live.advance_due() == 0           # the first call anchors the pacing
    clock.now += 0.02                        # 20 ms wall at 0.5: 10 ms sim, whole steps only
    taken = live.advance_due()
    # pacing floors the owed time to whole steps, and 0.01 / 0.0005 may come out as 19.999...
    assert int(round(0.01 / dt)) - 1 <= taken <= int(round(0.01 / dt))
    assert live.sim.time <= 0.01 + 1e-12
    clock.now += 0.02
    assert live.sim.time < 0.02 and live.advance_due() >= int(round(0.01 / dt))
    assert live.sim.time == pytest.approx(0.02, abs=dt + 1e-12)
    assert live.advance_due() == 0           # nothing more owed until the clock moves
    clock.now += 2 * MAX_LAG_S / 0.5         # far behind: the backlog is dropped, one chunk runs
    assert live.advance_due() == CHUNK_STEPS
    assert live.advance_due() == 0


def test_flat_out_steps_a_chunk_per_call_and_paused_steps_nothing(catapult_pattern):
    live = LiveSimulation(Simulation.from_preset(catapult_pattern, "default"), 0.0, start_paused=True)
    assert live.advance_due() == 0 and live.sim.time == 0.0
    live.set_paused(False)
    assert live.advance_due() == CHUNK_STEPS
    assert live.sim.time == pytest.approx(CHUNK_STEPS * live.dt)


def test_a_wall_budget_cuts_a_chunk_at_the_next_guard_check(catapult_pattern):
    clock = FakeClock()
    live = LiveSimulation(Simulation.from_preset(catapult_pattern, "default"), 0.0, clock=clock)
    live.sim.chunked = False  # the fake clock ticks in Simulation.step, which chunks of steps go around
    ticking = live.sim.step

    def slow_step(n, **kwargs):          # each step takes 1 ms of the (fake) wall clock
        clock.now += 1e-3 * n
        ticking(n, **kwargs)

    live.sim.step = slow_step
    # 25 ms of budget: the guard blocks of 10 steps end at 10, 20, 30 ms; the one past 25 ms is the last
    assert live.advance_due(budget_s=0.025) == 3 * GUARD_EVERY_STEPS
    assert live.advance_due(budget_s=0.0) == GUARD_EVERY_STEPS      # at least one block per call
    assert live.advance_due(budget_s=10.0) == CHUNK_STEPS           # never more than a chunk
    assert live.sim.time == pytest.approx((4 * GUARD_EVERY_STEPS + CHUNK_STEPS) * live.dt)


# --- pause and step ----------------------------------------------------------------------------

def test_step_advances_exactly_n_steps_while_paused_and_refuses_while_running(catapult_pattern):
    live = LiveSimulation(Simulation.from_preset(catapult_pattern, "default"), 0.0, start_paused=True)
    message = live.step(450)
    assert live.sim.time == pytest.approx(450 * live.dt, abs=1e-12)
    assert "advanced 450 steps" in message
    live.set_paused(False)
    with pytest.raises(ValueError, match="while paused"):
        live.step(1)


# --- commands ----------------------------------------------------------------------------------

def test_commands_apply_and_bad_ones_are_counted_and_never_applied(catapult_pattern):
    live = LiveSimulation(Simulation.from_preset(catapult_pattern, "default"), 0.0)
    live.command(np.array([0.3, 0.3]))
    assert live.sim.targets() == pytest.approx([0.3, 0.3])
    with pytest.raises(ValueError, match="outside its range"):
        live.command(np.array([2.5, 0.5]))
    assert live.sim.targets() == pytest.approx([0.3, 0.3])
    assert live.rejected == 1 and "outside" in live.last_rejection


def test_commands_are_refused_while_a_profile_runs(catapult_pattern):
    live = LiveSimulation(Simulation.from_preset(catapult_pattern, "default"), 0.0)
    live.start_profile()
    with pytest.raises(ValueError, match="run_profile is in progress"):
        live.command(np.array([0.3, 0.3]))
    assert live.rejected == 1


# --- profiles ----------------------------------------------------------------------------------

def test_a_profile_plays_relative_to_its_start_and_ends_on_its_targets(catapult_pattern):
    live = LiveSimulation(Simulation.from_preset(catapult_pattern, "default"), 0.0)
    while live.sim.time < 0.3:                   # idle first: the profile must not start at t = 0
        live.advance_due()
    profile = live.start_profile()
    start = profile.start_s
    assert profile.end_s == pytest.approx(start + live.sim.track.duration + PROFILE_SETTLE_S)
    live.set_paused(True)                        # step by hand: a flat-out chunk is 0.1 s
    live.step(int(round(0.1 / live.dt)))
    # 0.1 s into the profile the horns have turned at most 0.1 s worth of 2.09 rad/s (less the
    # motor's lag behind its profile), far from the 0.84 rad that 0.4 s of sim time would give
    turned = live.sim.joint_positions()
    assert np.all((turned > 0.05) & (turned < 0.21)), f"the profile plays from its start: {turned}"
    live.set_paused(False)
    while live.profile is not None:
        live.advance_due()
    assert profile.done.is_set() and profile.success, profile.message
    throw_deg = math.degrees(CATAPULT_THROW.angle_rad)
    # a position P controller holds a loaded horn short of its goal: the sheet's folds push back with
    # about a tenth of the stall torque, which the XL430's default P gain answers with ~3 deg of error
    assert np.degrees(live.sim.joint_positions()) == pytest.approx([throw_deg, throw_deg], abs=3.5)
    assert f"{throw_deg:.1f}" in profile.message


def test_the_fold_schedule_of_a_live_profile_starts_with_the_profile(folding_pattern):
    live = LiveSimulation(Simulation.from_pattern(folding_pattern), 0.0)
    handed = _recording(live.sim)
    while live.sim.time < 0.3:
        live.advance_due()
    assert set(handed) == {0.0}, "outside a profile the fold schedule holds"
    profile = live.start_profile()
    while live.sim.time < profile.start_s + 0.2:
        live.advance_due()
    played = live.sim.time - profile.start_s
    assert handed[-1] == pytest.approx(played / FOLD_SECONDS, abs=2e-3)


def test_profile_refusals_and_reset_cancels_a_running_profile(catapult_pattern, folding_pattern):
    paused = LiveSimulation(Simulation.from_preset(catapult_pattern, "default"), 0.0, start_paused=True)
    with pytest.raises(ValueError, match="paused"):
        paused.start_profile()
    live = LiveSimulation(Simulation.from_preset(catapult_pattern, "default"), 0.0)
    profile = live.start_profile()
    with pytest.raises(ValueError, match="already in progress"):
        live.start_profile()
    live.reset()
    assert profile.done.is_set() and not profile.success and "reset" in profile.message
    assert live.profile is None and live.sim.time == 0.0
    still = load_pattern(patterns_dir() / "two_panel_fold.yaml")
    with pytest.raises(ValueError, match="no actuation profile"):
        LiveSimulation(Simulation.from_pattern(dataclasses.replace(still, profile=())), 0.0).start_profile()


def test_wait_profile_gives_up_and_cancels_when_nothing_steps(catapult_pattern):
    live = LiveSimulation(Simulation.from_preset(catapult_pattern, "default"), 0.0)
    profile = live.start_profile()
    success, message = live.wait_profile(profile, 0.1, threading.Event())   # no loop is stepping it
    assert not success and "gave up" in message and live.profile is None


# --- divergence policy -------------------------------------------------------------------------

def test_a_divergence_fails_the_profile_resets_pauses_and_reports(tmp_path):
    seen: list[str] = []
    live = LiveSimulation(Simulation.from_pattern(_stiff_pattern(tmp_path)), 0.0, on_divergence=seen.append)
    profile = live.start_profile()
    for _ in range(200):
        if live.advance_due() == 0:
            break
    assert live.divergences == 1 and live.diverged and live.paused
    assert live.sim.time == 0.0, "the policy resets the simulation"
    assert seen == [live.last_divergence] and "diverged" in live.last_divergence
    assert profile.done.is_set() and not profile.success and "profile stopped" in profile.message
    live.set_paused(False)
    assert not live.diverged
