"""Stepping in chunks inside MuJoCo (``sim.chunks``) gives exactly the per-step loop's results.

Every comparison here is bit for bit: the same step counts, read-outs, divergences and the same
full physics state at the end, with ``Simulation.chunked`` on and off.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import threading

import mujoco
import numpy as np
import pytest

from origami_ros.designs import catapult
from origami_ros.model.mjcf import build_model
from origami_ros.model.presets import resolve
from origami_ros.pattern import load_pattern, pattern_from_dict
from origami_ros.resources import patterns_dir
from origami_ros.sim import Simulation, chunks, run_episode
from origami_ros.sim.flight import CHECK_EVERY_STEPS
from origami_ros.sim.guard import GuardLimits
from origami_ros.sim.runner import Episode
from origami_ros.sim.tasks import LAUNCH_HEIGHT_M

from test_flight import Kicker, kicked_scene

# random catapult designs (fold angle deg, arm length m) of seed 1: the sphere rolls off in most, one throws
DESIGNS = [(float(t), float(a)) for t, a in zip(*np.random.default_rng(1).uniform((100, 0.08), (170, 0.18),
                                                                                    (6, 2)).T)]


def both(built, run):
    """run(sim) on a per-step and on a chunked Simulation of ``built``: the two results."""
    out = []
    for chunked in (False, True):
        sim = Simulation(built, settle=False)
        sim.chunked = chunked
        out.append((run(sim), sim))
    return out


def assert_same_run(a, b, sim_a, sim_b):
    assert a.steps == b.steps
    assert a.divergence == b.divergence
    assert a.metrics == b.metrics
    assert a.max_edge_strain == b.max_edge_strain and a.max_penetration_m == b.max_penetration_m
    assert a.settling == b.settling
    assert a.warnings == b.warnings
    assert (a.flight is None) == (b.flight is None)
    if a.flight is not None:
        for field in ("handed_over_s", "landed_s", "steps_skipped", "peak_height_m"):
            assert getattr(a.flight, field) == getattr(b.flight, field)
        np.testing.assert_array_equal(a.flight.landing, b.flight.landing)
    for name in a.objects:
        np.testing.assert_array_equal(a.objects[name], b.objects[name])
    np.testing.assert_array_equal(sim_a.state(), sim_b.state())


def test_this_mujoco_steps_in_chunks():
    # the layout check passed, so the tests below compare two different loops
    assert chunks.available()


def settle_and_throw(sim: Simulation):
    sim.settle()
    return run_episode(sim, until_decided=True)


@pytest.mark.parametrize("design", DESIGNS)
def test_a_catapult_design_settles_and_throws_exactly_as_step_by_step(design):
    (a, sim_a), (b, sim_b) = both(build_model(catapult(*design)), settle_and_throw)
    assert_same_run(a, b, sim_a, sim_b)
    np.testing.assert_array_equal(sim_a.creases._last, sim_b.creases._last)


def test_the_designs_cover_a_throw_and_a_fall():
    # the comparison above means something only if it covers both ways an episode ends
    outcomes = set()
    for design in DESIGNS:
        sim = Simulation(build_model(catapult(*design)))
        report = run_episode(sim, until_decided=True)
        outcomes.add(("throw" if report.metrics.distance_m > 0 else "no throw",
                      "fell" if sim.settling.fell_to_ground else "settled"))
    assert ("throw", "settled") in outcomes and ("no throw", "fell") in outcomes


@pytest.mark.parametrize("name", sorted(p.stem for p in patterns_dir().glob("*.yaml")))
def test_every_mechanism_runs_its_whole_task_exactly_as_step_by_step(name):
    pattern = load_pattern(patterns_dir() / f"{name}.yaml")

    def run(sim):
        if pattern.task.settled_start:
            sim.settle()
        from origami_ros.sim.controllers import controller_for
        return run_episode(sim, 1.0, controller=controller_for(pattern))

    (a, sim_a), (b, sim_b) = both(build_model(pattern), run)
    assert_same_run(a, b, sim_a, sim_b)


@pytest.mark.parametrize("limits", [GuardLimits(max_strain=2e-5), GuardLimits(max_speed=30.0),
                                    GuardLimits(max_kinetic_energy=7e-4)], ids=["strain", "speed", "energy"])
def test_a_divergence_is_reported_at_the_same_step_and_place(limits):
    def run(sim):
        sim.settle()
        return run_episode(sim, until_decided=True, limits=limits)

    (a, sim_a), (b, sim_b) = both(build_model(catapult(*DESIGNS[3])), run)
    assert a.divergence is not None, "the limits should trip the guard"
    assert_same_run(a, b, sim_a, sim_b)


def test_a_mujoco_warning_mid_run_is_reported_as_step_by_step():
    def run(sim):
        sim.settle()
        # MuJoCo refuses an acceleration past 1e10 (mjWARN_BADQACC) and resets: the guard reports it
        sim.model.opt.gravity[:] = (0.0, 0.0, -2e10)
        return run_episode(sim, until_decided=True)

    (a, sim_a), (b, sim_b) = both(build_model(catapult(*DESIGNS[3])), run)
    assert a.divergence is not None and "BADQACC" in a.divergence.reason
    assert_same_run(a, b, sim_a, sim_b)


def test_a_flight_is_handed_to_the_closed_form_at_the_same_step():
    pattern = pattern_from_dict(kicked_scene())

    def run(sim):
        steps = int(round(sim.pattern.task.seconds / sim.model.opt.timestep))
        kicker = Kicker()
        episode = Episode(sim, controller=kicker, closed_form_flight_steps=steps)
        while not kicker.done:
            episode.step()
        episode.controller = None  # the kick is over: the rest runs as run_episode runs it
        stepper = sim.chunk_stepper()
        if stepper is None:
            while episode.step() and not (episode.task.decided() or episode.finished):
                pass
        else:
            stepper.episode(episode, steps, True, chunks.TASK_THROW, LAUNCH_HEIGHT_M, CHECK_EVERY_STEPS)
        return episode.report()

    (a, sim_a), (b, sim_b) = both(build_model(pattern), run)
    assert a.flight is not None and a.flight.landing is not None
    assert_same_run(a, b, sim_a, sim_b)


def test_steps_with_the_profile_playing_match_step_by_step():
    built = build_model(catapult(*DESIGNS[3]))
    states = []
    for chunked in (False, True):
        sim = Simulation(built, settle=False)
        sim.chunked = chunked
        sim.settle()
        for n in (7, 100, 333, 1):  # across goal writes and the motors' profile pieces
            sim.step(n, follow_profile=True)
        states.append((sim.state(), sim.fold_target, sim.creases.last_damping_power))
    np.testing.assert_array_equal(states[0][0], states[1][0])
    assert states[0][1:] == states[1][1:]


def test_simulations_stepping_in_threads_at_once_keep_to_themselves():
    built = [build_model(catapult(*d)) for d in DESIGNS[2:5]]
    alone = []
    for b in built:
        sim = Simulation(b)
        sim.step(3000)
        alone.append(sim.state())
    sims = [Simulation(b) for b in built]
    threads = [threading.Thread(target=s.step, args=(3000,)) for s in sims]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for sim, state in zip(sims, alone):
        np.testing.assert_array_equal(sim.state(), state)
    assert not chunks._registry[0::2].any(), "a finished chunk left its simulation registered"


def test_a_fresh_process_loads_the_compiled_callback_and_steps_the_same():
    script = ("import numpy as np; from origami_ros.designs import catapult; from origami_ros.sim import Simulation;"
              "from origami_ros.model.mjcf import build_model;"
              f"s = Simulation(build_model(catapult{DESIGNS[3]})); s.step(500); print(s.state().tobytes().hex())")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    sim = Simulation(build_model(catapult(*DESIGNS[3])), settle=False)
    sim.chunked = False
    sim.settle()
    sim.step(500)
    assert bytes.fromhex(out.stdout.strip()) == sim.state().tobytes()


def test_rk4_steps_the_per_step_way():
    # RK4 runs four forward passes a step, each of which would call the callback
    pattern = load_pattern(patterns_dir() / "two_panel_fold.yaml")
    sim = Simulation(build_model(pattern, dataclasses.replace(resolve(pattern).settings, integrator="RK4")))
    assert sim.chunk_stepper() is None
    euler = Simulation(build_model(pattern, dataclasses.replace(resolve(pattern).settings, integrator="Euler")))
    assert euler.chunk_stepper() is not None


def live_runs(built, chunked: bool, blow_up_after: int | None = None):
    """A paused LiveSimulation stepped by ``step`` through its profile (337 steps at a time, across
    its guard's 10-step looks); with ``blow_up_after`` steps, gravity MuJoCo refuses then."""
    from origami_ros.sim.live import LiveSimulation

    sim = Simulation(built, settle=False)
    sim.chunked = chunked
    sim.settle()
    live = LiveSimulation(sim, 0.0)
    live.start_profile()
    live.set_paused(True)
    said = []
    for _ in range(4):
        if blow_up_after is not None and live.stepped_s >= blow_up_after * live.dt:
            sim.model.opt.gravity[:] = (0.0, 0.0, -2e10)
        try:
            said.append(live.step(337))
        except ValueError as error:
            said.append(str(error))
            break
    return said, sim.state(), live


@pytest.mark.parametrize("blow_up_after", [None, 600], ids=["profile", "divergence"])
def test_the_live_loop_steps_and_trips_as_step_by_step(blow_up_after):
    built = build_model(catapult(*DESIGNS[3]))
    said_a, state_a, live_a = live_runs(built, False, blow_up_after)
    said_b, state_b, live_b = live_runs(built, True, blow_up_after)
    assert said_a == said_b
    np.testing.assert_array_equal(state_a, state_b)
    assert live_a.last_divergence == live_b.last_divergence
    assert (blow_up_after is not None) == bool(live_a.last_divergence)


def test_a_wall_budget_ends_a_live_chunk_at_a_guard_look_past_it():
    from origami_ros.sim.live import GUARD_EVERY_STEPS, LiveSimulation

    now = [0.0]
    sim = Simulation(build_model(catapult(*DESIGNS[3])))
    live = LiveSimulation(sim, 0.0, clock=lambda: now[0])
    stepper = sim.chunk_stepper()
    run = stepper._run

    def slow_run(n):  # each step takes 1 ms of the (fake) wall clock
        now[0] += 1e-3 * n
        return run(n)

    stepper._run = slow_run
    taken = live.advance_due(budget_s=0.025)
    assert taken % GUARD_EVERY_STEPS == 0 and 25 <= taken <= 25 + chunks.LONG_CHUNK_STEPS


def flat(observation) -> np.ndarray:
    """An environment's observation (a dict of arrays) as one vector."""
    return np.concatenate([np.ravel(observation[key]) for key in sorted(observation)])


@pytest.mark.parametrize("name", ["catapult", "balancer"])
def test_an_environment_steps_its_control_periods_as_step_by_step(name):
    from origami_ros.envs import OrigamiEnv

    runs = []
    for chunked in (False, True):
        env = OrigamiEnv(name, object_jitter_m=0.002)
        env.sim.chunked = chunked
        env.action_space.seed(4)
        observation, _ = env.reset(seed=4)
        seen = [flat(observation)]
        for _ in range(25):
            observation, reward, terminated, truncated, _ = env.step(env.action_space.sample())
            seen.append(np.append(flat(observation), (reward, terminated, truncated)))
            if terminated or truncated:
                break
        runs.append((seen, env.sim.state()))
    (seen_a, state_a), (seen_b, state_b) = runs
    assert len(seen_a) == len(seen_b)
    for a, b in zip(seen_a, seen_b):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(state_a, state_b)


def test_a_replaced_control_callback_is_refused_not_stepped_around():
    sim = Simulation(build_model(catapult(*DESIGNS[3])))
    try:
        mujoco.set_mjcb_control(lambda m, d: None)
        with pytest.raises(RuntimeError, match="mjcb_control"):
            sim.step(10)
    finally:
        mujoco.set_mjcb_control(chunks._control_callback.ctypes)
    sim.step(10)  # ours again: it steps


@pytest.mark.parametrize("steps", [(16, 50), (64, 200)], ids=["halved", "doubled"])
def test_the_chunk_lengths_change_nothing(steps, monkeypatch):
    # how long a chunk may run is a matter of speed only: halved and doubled, the same results
    monkeypatch.setattr(chunks, "CHUNK_STEPS", steps[0])
    monkeypatch.setattr(chunks, "LONG_CHUNK_STEPS", steps[1])
    built = build_model(catapult(*DESIGNS[3]))
    (a, sim_a), (b, sim_b) = both(built, settle_and_throw)
    assert_same_run(a, b, sim_a, sim_b)
    states = []
    for chunked in (False, True):
        sim = Simulation(built)
        sim.chunked = chunked
        sim.step(777, follow_profile=True)
        states.append(sim.state())
    np.testing.assert_array_equal(*states)
