"""`origami trial`: typed distances refused when they are not distances, a trial on the emulated
motors and one in the simulation recording bags of the same topics and types, and a trial killed
mid-way that keeps every finished throw and goes on when run again."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from origami_ros.experiments.bag import JointSeries, read_joint_states
from origami_ros.experiments.trial import (
    Trial, distance_from_source, load_trial, parse_distance_cm, summarize_motion,
)
from origami_ros.motors.throw import CATAPULT_THROW
from ros_harness import REPO, domain_for_this_run, ros_env, wait_for
from test_record import read_with_mcap


def origami(args: list[str], domain: int, timeout: float = 240) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "origami_ros.cli", *args], cwd=REPO, env=ros_env(domain),
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("text, reason", [("abc", "not a number"), ("-3", "positive"), ("0", "positive"),
                                          ("nan", "positive"), ("inf", "positive"), ("5290", "typed in mm")])
def test_a_typed_distance_that_is_not_one_is_refused(text, reason):
    with pytest.raises(ValueError, match=reason):
        parse_distance_cm(text)


def test_distances_come_typed_in_cm_or_from_a_tracking_result(tmp_path):
    assert parse_distance_cm(" 52.9 cm") == pytest.approx(0.529)
    (tmp_path / "track.json").write_text(json.dumps({"landing_distance_m": 0.4321}))
    assert distance_from_source(str(tmp_path)) == (pytest.approx(0.4321), f"track:{tmp_path / 'track.json'}")
    (tmp_path / "left.json").write_text(json.dumps({"landing_distance_m": None, "refusal": "left the frame"}))
    with pytest.raises(ValueError, match="left the frame"):
        distance_from_source(str(tmp_path / "left.json"))


def test_the_motion_summary_measures_a_known_lagging_ramp():
    t = np.arange(0.0, 1.5, 0.01)
    start, lag = 0.2, 0.03
    angle = np.clip((t - start - lag) * CATAPULT_THROW.speed_rad_s, 0.0, CATAPULT_THROW.angle_rad)
    series = JointSeries(("l", "r"), t, np.stack([angle, angle], axis=1),
                         np.full((len(t), 2), CATAPULT_THROW.speed_rad_s), np.full((len(t), 2), 0.25))
    summary = summarize_motion(series, currents_in_amperes=True)
    # the start is found from the first moving sample, so a pure delay reads as a start 30 ms later
    assert summary.tracking_rms_rad < 0.011
    assert summary.time_to_angle_s == pytest.approx(CATAPULT_THROW.duration_s, abs=0.02)
    assert summary.peak_current_a == 0.25 and summary.peak_velocity_rad_s == pytest.approx(2.09)
    assert summarize_motion(series).peak_current_a is None


def test_a_trial_folder_refuses_another_setup(tmp_path):
    Trial(tmp_path, "sim", False, {"fold_angle_deg": 120.0})
    with pytest.raises(ValueError, match="another setup"):
        Trial(tmp_path, "sim", False, {"fold_angle_deg": 121.0})
    with pytest.raises(ValueError, match="outside"):
        Trial(tmp_path / "b", "sim", False, {"fold_angle_deg": 300.0})


def test_a_trial_on_the_emulator_and_one_in_the_simulation_record_the_same_topics(tmp_path):
    domain = domain_for_this_run(140)
    hardware, sim = tmp_path / "hardware", tmp_path / "sim"
    done = origami(["trial", "--mode", "hardware", "--emulate", "--design", "fold_angle_deg=115.5",
                    "arm_length_m=0.102", "--throws", "2", "--distances", "56", "58", "--out", str(hardware)], domain)
    assert done.returncode == 0, done.stderr
    record = load_trial(hardware)
    assert record.mode == "hardware" and record.emulated
    assert dict(record.design) == {"fold_angle_deg": 115.5, "arm_length_m": 0.102}
    assert [t.distance_m for t in record.throws] == [0.56, 0.58]
    for throw in record.throws:
        motion = throw.motion
        # the emulated XL430 turns at its Profile Velocity (87 units = 2.086 rad/s) and arrives
        assert motion.peak_velocity_rad_s == pytest.approx(2.086, abs=0.03)
        assert motion.time_to_angle_s == pytest.approx(CATAPULT_THROW.duration_s, abs=0.2)
        assert motion.final_angle_rad == pytest.approx(CATAPULT_THROW.angle_rad, abs=0.01)
        assert motion.peak_current_a is None          # the XL430-W250 has no current sensor
    done = origami(["trial", "--mode", "sim", "--design", "fold_angle_deg=115.5", "arm_length_m=0.102",
                    "--throws", "1", "--distances", "47", "--out", str(sim), "--preset", "fast"], domain)
    assert done.returncode == 0, done.stderr
    types_hw, messages_hw = read_with_mcap(hardware / load_trial(hardware).throws[0].bag)
    types_sim, messages_sim = read_with_mcap(sim / load_trial(sim).throws[0].bag)
    assert types_hw == types_sim == {"/joint_states": "sensor_msgs/msg/JointState",
                                     "/commands": "std_msgs/msg/Float64MultiArray",
                                     "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray"}
    for messages, strictly in ((messages_hw, True), (messages_sim, False)):
        joint_stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for _, m in messages["/joint_states"]]
        # wall time on the hardware; sim time may repeat a stamp when the physics lags the publish rate
        assert len(joint_stamps) > 10 and all(b > a if strictly else b >= a
                                              for a, b in zip(joint_stamps, joint_stamps[1:]))
        assert joint_stamps[-1] > joint_stamps[0]
        assert list(messages["/joint_states"][0][1].name) == list(CATAPULT_THROW.motor_names)
    # the simulated horns turn too: the profile is in the sim bag
    assert np.max(read_joint_states(sim / "throw_01").position) > 1.0


def test_a_killed_trial_keeps_its_finished_throws_and_goes_on(tmp_path):
    domain = domain_for_this_run(150)
    out = tmp_path / "trial"
    args = [sys.executable, "-m", "origami_ros.cli", "trial", "--mode", "hardware", "--emulate", "--throws", "6",
            "--distances", "30", "31", "32", "33", "34", "35", "--out", str(out)]
    proc = subprocess.Popen(args, cwd=REPO, env=ros_env(domain), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)

    def throws() -> int:
        try:
            return len(json.loads((out / "trial.json").read_text())["throws"])
        except (OSError, ValueError, KeyError):
            return 0

    try:
        wait_for(lambda: throws() >= 1, 120, what="a first finished throw")
        time.sleep(0.6)           # into the next throw: its bag is open
    finally:
        proc.kill()               # no handler runs; the nodes follow their parent (PR_SET_PDEATHSIG)
        proc.wait(10)
    kept = load_trial(out)
    assert 1 <= len(kept.throws) < 6
    assert [t.distance_m for t in kept.throws] == [0.30, 0.31, 0.32, 0.33, 0.34][:len(kept.throws)]
    for throw in kept.throws:
        assert read_joint_states(out / throw.bag).position.shape[1] == 2
    done = origami(["trial", "--mode", "hardware", "--emulate", "--throws", "1", "--distances", "40", "--out",
                    str(out)], domain)
    assert done.returncode == 0, done.stderr
    again = load_trial(out)
    assert len(again.throws) == len(kept.throws) + 1 and again.throws[-1].distance_m == 0.40
    assert again.throws[-1].bag == f"throw_{len(again.throws):02d}"
    assert read_joint_states(out / again.throws[-1].bag).position.size
    assert not math.isnan(again.throws[-1].motion.tracking_rms_rad)


def test_trial_refuses_bad_input_with_one_line(tmp_path):
    domain = domain_for_this_run(160)
    for argv, reason in ((["--mode", "hardware", "--throws", "1"], "needs --port"),
                         (["--mode", "sim", "--throws", "2", "--distances", "30"], "for --throws 2"),
                         (["--mode", "sim", "--throws", "1", "--distances", "-4"], "positive"),
                         (["--mode", "sim", "--design", "arm_length_m=2", "--throws", "1"], "outside")):
        done = origami(["trial", *argv, "--out", str(tmp_path / "t")], domain, timeout=60)
        assert done.returncode == 2 and reason in done.stderr and "Traceback" not in done.stderr, done.stderr


def test_a_prompted_distance_is_asked_again_until_it_is_one(tmp_path):
    done = subprocess.run([sys.executable, "-m", "origami_ros.cli", "trial", "--mode", "hardware", "--emulate",
                           "--throws", "1", "--out", str(tmp_path / "t")], cwd=REPO,
                          env=ros_env(domain_for_this_run(180)), input="fifty\n-2\n5290\n48.5\n", capture_output=True,
                          text=True, timeout=240)
    assert done.returncode == 0, done.stderr
    refusals = [line for line in done.stderr.splitlines() if "refused:" in line]
    assert len(refusals) == 3 and "not a number" in refusals[0] and "typed in mm" in refusals[2]
    assert [t.distance_m for t in load_trial(tmp_path / "t").throws] == [0.485]


def test_the_experiments_core_imports_without_ros():
    code = ("import sys\n"
            "import origami_ros.experiments.bag, origami_ros.experiments.trial, origami_ros.experiments.compare\n"
            "import origami_ros.experiments.calibrate, origami_ros.experiments.track\n"
            "import origami_ros.experiments.synthetic_video, origami_ros.cli.experiments\n"
            "ros = sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'std_srvs', 'sensor_msgs'))\n"
            "assert not ros, ros\n")
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
