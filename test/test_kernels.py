"""The compiled per-step kernels (sim/kernels.py) against the numpy and MuJoCo formulations they replace."""

from __future__ import annotations

import mujoco
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from origami_ros.motors.dynamixel import pwm_duty
from origami_ros.sim.kernels import deepest_contact, pwm_into
from origami_ros.sim.profile import ProfileTrack

finite = st.floats(-10, 10, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(0, 2, allow_nan=False), min_size=1, max_size=6),
       st.lists(finite, min_size=6, max_size=6), st.floats(-1, 3, allow_nan=False) | st.sampled_from([np.inf, -np.inf]))
def test_profile_targets_equal_numpy_interp_bit_for_bit(times, values, time):
    """Keyframes held before the first and after the last, repeated times included."""
    ts = np.sort(np.array(times))
    vs = np.array(values[:len(ts)])
    track = ProfileTrack({"a": (ts, vs), "one": (ts[:1], vs[:1])})
    got = track.targets_at(time, ("a", "one", "absent"))
    assert np.array_equal(got, [np.interp(time, ts, vs), np.interp(time, ts[:1], vs[:1]), 0.0])
    for t in ts:  # exactly on a keyframe
        assert track.targets_at(float(t), ("a",))[0] == np.interp(t, ts, vs)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 5), finite, finite), min_size=1, max_size=4))
def test_firmware_p_law_equals_pwm_duty(rows):
    gain, desired, present = (np.array(c) for c in zip(*rows))
    ctrl = np.full(len(rows) + 2, 7.0)
    actuators = np.arange(len(rows))[::-1] + 1  # scattered into ctrl, others untouched
    qpos = np.zeros(len(rows) + 3)
    adr = np.arange(len(rows)) + 2
    qpos[adr] = present
    pwm_into(ctrl, actuators, gain, desired, qpos, adr)
    assert np.array_equal(ctrl[actuators], pwm_duty(gain, desired, present))
    assert ctrl[0] == 7.0 and ctrl[-1] == 7.0


def test_deepest_contact_equals_the_contacts_own_distances():
    """Spheres dropped onto a plane and onto each other, pyramidal and elliptic cones, frictionless too."""
    for cone, condim in (("pyramidal", 3), ("elliptic", 3), ("pyramidal", 1), ("elliptic", 6)):
        xml = f"""<mujoco><option cone="{cone}" timestep="0.002"/><worldbody>
          <geom type="plane" size="1 1 .1" condim="{condim}"/>
          <body pos="0 0 .2"><freejoint/><geom size=".05" mass=".1" condim="{condim}"/></body>
          <body pos="0.03 0 .35"><freejoint/><geom size=".05" mass="1" condim="{condim}"/></body>
          </worldbody></mujoco>"""
        m = mujoco.MjModel.from_xml_string(xml)
        d = mujoco.MjData(m)
        seen = 0
        for _ in range(400):
            mujoco.mj_step(m, d)
            if d.ncon:
                seen += 1
                expected = max(0.0, -float(np.min(d.contact.dist[:d.ncon])))
                assert deepest_contact(d.efc_type, d.efc_pos) == expected
        assert seen > 100
