"""A Gymnasium environment over any pattern: the agent sets the targets, the task scores it.

The physics is the project's own: one ``sim.runner.Episode`` per episode steps the Simulation under
the stability guard and updates the pattern's task object (``sim.tasks``) after every physics step,
exactly as ``run_episode`` does; the environment only holds each action for a control period.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium
import mujoco
import numpy as np
from gymnasium import spaces

from ..model import names
from ..pattern.formats import load_any
from ..pattern.tasks import TaskMetrics
from ..pattern.types import CreasePattern
from ..resources import resolve_pattern
from ..sim.runner import Episode
from ..sim.simulation import Simulation

# 10 ms, 100 Hz: a Dynamixel position loop's usual command rate, and 20 physics steps at the
# default 0.5 ms timestep, so a 2 s catapult episode is 200 decisions.
CONTROL_PERIOD_S = 0.01
# per object: position (3) m, orientation quaternion (4) w x y z, linear velocity (3) m/s,
# angular velocity (3) rad/s, all in the world frame
OBJECT_STATE_SIZE = 13


class OrigamiEnv(gymnasium.Env):
    """One pattern's mechanism driven by target commands, rewarded by the pattern's task.

    pattern: a CreasePattern, a pattern file, or the name of a shipped example (``catapult``).
    preset: accuracy preset (None: the pattern file's choice). control_period_s: how long each
    action is held, s, rounded to whole physics steps (``physics_steps_per_action``).
    episode_seconds: episode length, s (None: the task's ``seconds``). object_jitter_m: half-width
    of a uniform jitter, drawn from the reset seed, of each free object's start (x, y), m; 0 (the
    default) starts every episode from the pattern's pose. render_mode: None or ``rgb_array``
    (offscreen; set MUJOCO_GL=egl before MuJoCo loads to render without a screen).

    Action: Box (N,) float32, the targets of the pattern's actuators (m, slide position) then its
    motors (rad, horn angle), in ``control_names`` order, each within its range; values outside
    the Box are clipped to it.

    Observation: Dict of float64 Boxes, world frame, SI units:
      ``joint_positions`` (N,) m or rad from the start pose, in action order;
      ``joint_velocities`` (N,) m/s or rad/s;
      ``key_points`` (K, 3) m, every key point of the pattern in its order (merged ones share a body);
      ``objects`` (M, 13) m, -, m/s, rad/s per scene object (OBJECT_STATE_SIZE), only when M > 0;
      ``time`` (1,) s since the episode began.

    Reward: the change over the control period of the task's ``progress()``, its headline read-out
    (m for throw, lift, roll, locomotion and fold; s for balance), so an episode's return is that
    read-out at its end: a catapult's return is the throw distance. terminated: the task is decided
    (a thrown object has landed) or the run diverged (``info["divergence"]``; the step's reward is
    then 0). truncated: the episode length was reached. info: ``metrics`` (the task's dataclass,
    None after a divergence) and ``progress``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": int(round(1.0 / CONTROL_PERIOD_S))}

    def __init__(self, pattern: CreasePattern | str | Path, *, preset: str | None = None,
                 control_period_s: float = CONTROL_PERIOD_S, episode_seconds: float | None = None,
                 object_jitter_m: float = 0.0, render_mode: str | None = None, width: int = 480, height: int = 360):
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"OrigamiEnv: render_mode '{render_mode}' is not one of None, "
                             f"{', '.join(self.metadata['render_modes'])}")
        if not control_period_s > 0:
            raise ValueError(f"OrigamiEnv: control_period_s must be > 0 s, got {control_period_s}")
        if not object_jitter_m >= 0:
            raise ValueError(f"OrigamiEnv: object_jitter_m must be >= 0 m, got {object_jitter_m}")
        if not isinstance(pattern, CreasePattern):
            pattern = load_any(resolve_pattern(pattern))
        self.sim = Simulation.from_preset(pattern, preset)
        self.pattern = pattern
        self.render_mode = render_mode
        self._width, self._height = int(width), int(height)
        self.object_jitter_m = float(object_jitter_m)
        timestep = float(self.sim.model.opt.timestep)
        self.physics_steps_per_action = max(1, int(round(control_period_s / timestep)))
        self.control_period_s = self.physics_steps_per_action * timestep
        # one frame per decision plays back in real time
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.control_period_s))}
        seconds = float(episode_seconds if episode_seconds is not None else pattern.task.seconds)
        # as run_episode counts them, so a full episode steps exactly as many times
        self.episode_steps = int(round(seconds / timestep))

        lo = np.array([c.ctrl_range[0] for c in self.sim.controls], dtype=np.float64)
        hi = np.array([c.ctrl_range[1] for c in self.sim.controls], dtype=np.float64)
        self._ctrl_low, self._ctrl_high = lo, hi
        self.action_space = spaces.Box(lo.astype(np.float32), hi.astype(np.float32), dtype=np.float32)
        n, k, m = len(self.sim.controls), len(pattern.key_points), len(pattern.objects)
        unbounded = {"joint_positions": (n,), "joint_velocities": (n,), "key_points": (k, 3), "time": (1,)}
        if m:
            unbounded["objects"] = (m, OBJECT_STATE_SIZE)
        self.observation_space = spaces.Dict(
            {key: spaces.Box(-np.inf, np.inf, shape, dtype=np.float64) for key, shape in unbounded.items()})

        model = self.sim.model
        self._key_point_bodies = np.array(
            [model.body(b).id for b in self.sim.built.vertex_bodies[:k]], dtype=int)
        # qpos address of each free object's position (its free joint's first three entries)
        self._free_object_qpos = np.array(
            [model.jnt_qposadr[model.joint(names.object_joint(o.name)).id] for o in pattern.objects if o.free],
            dtype=int)
        self._episode: Episode | None = None
        self._recorder = None
        # the Simulation settled its built start on construction; a jittered start must settle anew,
        # and so must the next unjittered one after it
        self._settled_start_jittered = False

    @property
    def control_names(self) -> tuple[str, ...]:
        """The action's entries: the pattern's actuator names, then its motor names."""
        return self.sim.control_names

    def profile_action(self, time_s: float) -> np.ndarray:
        """(N,) float32: the pattern's scripted targets at ``time_s`` s (its file's profile, e.g.
        the catapult's 75 deg outward turn at 2.09 rad/s), a scripted policy to compare with."""
        targets = self.sim.track.targets_at(float(time_s), self.control_names)
        return np.clip(targets, self._ctrl_low, self._ctrl_high).astype(np.float32)

    # --- gymnasium API -----------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        start = None
        if self.object_jitter_m > 0 and self._free_object_qpos.size:
            start = np.array(self.sim.model.qpos0, copy=True)
            jitter = self.np_random.uniform(-self.object_jitter_m, self.object_jitter_m,
                                            (self._free_object_qpos.size, 2))
            for adr, (dx, dy) in zip(self._free_object_qpos, jitter):
                start[adr:adr + 2] += (dx, dy)
        self.sim.start_qpos = start
        if self.sim.pattern.task.settled_start and (start is not None or self._settled_start_jittered):
            self.sim.settle()   # from this episode's start: the jittered sphere comes to rest too
            self._settled_start_jittered = start is not None
        # targets are the agent's from now on: no scripted profile, no built-in controller
        self._episode = Episode(self.sim, follow_profile=False)
        self._progress = self._episode.task.progress()
        return self._observation(), self._info()

    def step(self, action):
        if self._episode is None:
            raise RuntimeError("OrigamiEnv: call reset() before step()")
        episode = self._episode
        targets = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), self._ctrl_low, self._ctrl_high)
        self.sim.set_targets(targets)
        episode.run(min(episode.steps + self.physics_steps_per_action, self.episode_steps), until_decided=True)
        if not episode.stable:
            reward, terminated = 0.0, True
        else:
            progress = episode.task.progress()
            reward, self._progress = progress - self._progress, progress
            terminated = episode.task.decided()
        truncated = not terminated and episode.steps >= self.episode_steps
        return self._observation(), float(reward), terminated, truncated, self._info()

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._recorder is None:
            from ..sim.render import Recorder  # the renderer needs a GL context: only when asked

            # one renderer for the env's life, its camera framing the state of the first render
            self._recorder = Recorder(self.sim, width=self._width, height=self._height)
        return self._recorder.snapshot()

    def close(self) -> None:
        if self._recorder is not None:
            self._recorder.close()
            self._recorder = None

    # --- read-outs ---------------------------------------------------------------------------
    def _observation(self) -> dict[str, np.ndarray]:
        sim = self.sim
        obs = {
            "joint_positions": sim.joint_positions(),
            "joint_velocities": sim.joint_velocities(),
            "key_points": np.array(sim.data.xpos[self._key_point_bodies]),
            "time": np.array([sim.time]),
        }
        if self.pattern.objects:
            obs["objects"] = np.array([np.concatenate(self._object_state(o.name)) for o in self.pattern.objects])
        return obs

    def _object_state(self, name: str) -> tuple[np.ndarray, ...]:
        sim = self.sim
        velocity = np.zeros(6)
        body = sim.model.body(names.object_body(name)).id
        # (angular, linear) in the world frame with flg_local = 0
        mujoco.mj_objectVelocity(sim.model, sim.data, mujoco.mjtObj.mjOBJ_BODY, body, velocity, 0)
        return sim.object_position(name), sim.object_quaternion(name), velocity[3:], velocity[:3]

    def _info(self) -> dict[str, Any]:
        episode = self._episode
        metrics: TaskMetrics | None = episode.task.metrics() if episode.stable else None
        info: dict[str, Any] = {"metrics": metrics, "progress": self._progress}
        if episode.divergence is not None:
            info["divergence"] = str(episode.divergence)
        return info
