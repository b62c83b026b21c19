"""What a pattern's task measures, step by step: one class per kind of ``pattern.tasks.TASK_KINDS``.

A task object watches one episode of a Simulation: ``update`` after every physics step, ``decided``
once its metric can no longer change, ``metrics`` for the typed read-outs, ``progress`` for the
headline number so far (what a reinforcement-learning reward is the change of). ``controller_for``
says which closed-loop controller the kind needs (the balancer's), if any.

``TASKS`` maps every kind to its class, and is checked against ``TASK_KINDS`` at import, so a kind
without a class, or a class without a kind, fails as soon as the simulation package loads.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import ClassVar, Mapping, get_type_hints

import numpy as np

from ..model import names
from ..pattern.tasks import (
    TASK_KINDS,
    BalanceMetrics,
    FoldMetrics,
    LiftMetrics,
    LocomotionMetrics,
    NoMetrics,
    RollMetrics,
    TaskKind,
    TaskMetrics,
    ThrowMetrics,
)
from ..pattern.types import CreasePattern
from .controllers import TOP_PANEL, BalanceController, Controller
from .kernels import vertical_extent
from .simulation import TOUCHING_M, Simulation

# A thrown object counts as launched once it rises this far (m) above its start: a sphere that
# merely rolls off the arm never does, and scores no distance.
LAUNCH_HEIGHT_M = 0.01
# With until_decided, a throw that has not risen this long (s) after the actuation ends never will
# (on 60 random catapult designs, 0.1 s and 0.3 s gave identical distances).
NOT_LAUNCHED_AFTER_S = 0.1


class EpisodeTask:
    """The task of one episode. Build it right after ``sim.reset()``: it records the start state."""

    kind: ClassVar[TaskKind]

    def __init__(self, sim: Simulation):
        self.sim = sim

    @classmethod
    def controller_for(cls, pattern: CreasePattern) -> Controller | None:
        """The closed-loop controller this kind drives ``pattern`` with; None: its profile drives it."""
        return None

    def update(self) -> None:
        """Take this step's read-outs (called after every physics step)."""

    def decided(self) -> bool:
        """True once the metrics can no longer change, so a run may stop early."""
        return False

    def metrics(self) -> TaskMetrics:
        """The read-outs so far (final at the end of the episode)."""
        raise NotImplementedError

    def progress(self) -> float:
        """The headline read-out so far, in its unit (``metrics().score`` unless a kind knows an
        earlier estimate); equal to ``metrics().score`` once decided."""
        return self.metrics().score


class NoTask(EpisodeTask):
    kind = TASK_KINDS["none"]

    def metrics(self) -> NoMetrics:
        return NoMetrics()


class FoldTask(EpisodeTask):
    """The sheet's vertical extent (m), its largest value against its start."""

    kind = TASK_KINDS["fold"]

    def __init__(self, sim: Simulation):
        super().__init__(sim)
        self._vertices = sim.data.flexvert_xpos  # a view: (V, 3), updated by every step
        self.start_extent = vertical_extent(self._vertices)
        self.max_extent = self.start_extent

    def update(self) -> None:
        extent = vertical_extent(self._vertices)
        if extent > self.max_extent:
            self.max_extent = extent

    def metrics(self) -> FoldMetrics:
        return FoldMetrics(height_gain_m=self.max_extent - self.start_extent)


class LocomotionTask(EpisodeTask):
    """The sheet centroid's travel along +x (m)."""

    kind = TASK_KINDS["locomotion"]

    def __init__(self, sim: Simulation):
        super().__init__(sim)
        self.start_centroid = sim.sheet_centroid()

    def metrics(self) -> LocomotionMetrics:
        return LocomotionMetrics(forward_m=float(self.sim.sheet_centroid()[0] - self.start_centroid[0]))


class ObjectTask(EpisodeTask):
    """A task that watches ``pattern.task.object``: its start (3,) m and its highest z so far, m."""

    def __init__(self, sim: Simulation):
        super().__init__(sim)
        self.object = sim.pattern.task.object
        if self.object is None:  # validate_pattern refuses such a pattern; a hand-built one gets this
            raise ValueError(f"pattern '{sim.pattern.name}': a '{self.kind.name}' task needs an 'object'")
        self.start = sim.object_position(self.object)
        self.max_height = float(self.start[2])
        self._body = sim.model.body(names.object_body(self.object)).id
        self._geom = sim.model.geom(names.object_body(self.object)).id
        self._ground = sim.model.geom(names.GROUND).id
        # views into MjData (they stay put) and the height above which it cannot touch the ground:
        # the per-step read-outs take no lookups
        self._xpos, self._geom_xpos = sim.data.xpos, sim.data.geom_xpos
        self._ground_reach_z = sim.ground_reach_z(self._geom)

    def update(self) -> None:
        z = float(self._xpos[self._body, 2])
        if z > self.max_height:
            self.max_height = z

    def near_ground(self) -> bool:
        """Whether the object could touch the ground now (``Simulation.ground_reach_z``)."""
        return bool(self._geom_xpos[self._geom, 2] < self._ground_reach_z)

    def touching(self) -> tuple[bool, bool]:
        """(touching the ground, touching the sheet) for the object now, from this step's contacts."""
        d = self.sim.data
        n = d.ncon
        if not n:
            return False, False
        g1, g2 = d.contact.geom1[:n], d.contact.geom2[:n]
        mine = ((g1 == self._geom) | (g2 == self._geom)) & (d.contact.dist[:n] < TOUCHING_M)
        ground = bool(np.any(mine & ((g1 == self._ground) | (g2 == self._ground))))
        flex = d.contact.flex[:n]
        sheet = bool(np.any(mine & ((flex[:, 0] >= 0) | (flex[:, 1] >= 0))))
        return ground, sheet


class ThrowTask(ObjectTask):
    """Where the object first touches the ground, counted only if it flew (rose LAUNCH_HEIGHT_M) first."""

    kind = TASK_KINDS["throw"]

    def __init__(self, sim: Simulation):
        super().__init__(sim)
        self.launched = False
        self.thrown = False
        self.first_ground: np.ndarray | None = None
        self._give_up_s = sim.track.duration + NOT_LAUNCHED_AFTER_S  # sim s: not launched by then, never

    def update(self) -> None:
        super().update()
        if not self.launched and self.max_height - self.start[2] > LAUNCH_HEIGHT_M:
            self.launched = True
        if self.first_ground is None and self.near_ground() and self.touching()[0]:
            self.first_ground = self.sim.object_position(self.object)
            # only a sphere that flew before it first touched the ground was thrown
            self.thrown = self.launched

    def decided(self) -> bool:
        """The object has touched the ground (thrown or rolled off), or the actuation ended
        NOT_LAUNCHED_AFTER_S ago and it never rose."""
        if self.first_ground is not None:
            return True
        return not self.launched and self.sim.data.time > self._give_up_s

    def metrics(self) -> ThrowMetrics:
        landed = self.first_ground is not None
        distance = float(np.linalg.norm((self.first_ground - self.start)[:2])) if landed else 0.0
        return ThrowMetrics(distance_m=distance if self.thrown else 0.0, launched=self.launched, landed=landed,
                            peak_height_m=self.max_height - float(self.start[2]))

    def progress(self) -> float:
        """Horizontal travel (m) of a launched object still in flight; the distance once it landed."""
        if self.first_ground is not None or not self.launched:
            return self.metrics().distance_m
        return float(np.linalg.norm((self.sim.object_position(self.object) - self.start)[:2]))


class LiftTask(ObjectTask):
    """The object's rise above its start (m): the highest, and at the end."""

    kind = TASK_KINDS["lift"]

    def metrics(self) -> LiftMetrics:
        position = self.sim.object_position(self.object)
        return LiftMetrics(peak_lift_m=self.max_height - float(self.start[2]),
                           final_lift_m=float(position[2] - self.start[2]))


class RollTask(ObjectTask):
    """The object's horizontal distance from its start at the end (m)."""

    kind = TASK_KINDS["roll"]

    def metrics(self) -> RollMetrics:
        return RollMetrics(rolled_m=float(np.linalg.norm((self.sim.object_position(self.object) - self.start)[:2])))


class BalanceTask(ObjectTask):
    """Time (s) the object rests on the sheet without touching the ground."""

    kind = TASK_KINDS["balance"]

    def __init__(self, sim: Simulation):
        super().__init__(sim)
        self.on_top_time = 0.0

    @classmethod
    def controller_for(cls, pattern: CreasePattern) -> Controller | None:
        """A BalanceController over every actuator when the pattern has one, an object and a panel
        named ``top``; motors keep their scripted targets."""
        if pattern.task.object is None or not pattern.actuators:
            return None
        if not any(p.name == TOP_PANEL and p.key_points for p in pattern.panels):
            return None
        return BalanceController(pattern, pattern.task.object)

    def update(self) -> None:
        super().update()
        ground, sheet = self.touching()
        if sheet and not ground:
            self.on_top_time += self.sim.model.opt.timestep

    def metrics(self) -> BalanceMetrics:
        return BalanceMetrics(time_on_top_s=self.on_top_time)


def _by_kind(classes: tuple[type[EpisodeTask], ...]) -> Mapping[str, type[EpisodeTask]]:
    """{kind name: class} in TASK_KINDS order, refusing a kind without a class, a class whose kind is
    not in TASK_KINDS, two classes for one kind, and a class at odds with its kind's declared facts
    (its metrics type, whether it watches an object)."""
    table: dict[str, type[EpisodeTask]] = {}
    for cls in classes:
        name = cls.kind.name
        if TASK_KINDS.get(name) is not cls.kind:
            raise TypeError(f"sim.tasks: {cls.__name__}'s kind '{name}' is not an entry of pattern.tasks.TASK_KINDS")
        if name in table:
            raise TypeError(f"sim.tasks: kind '{name}' has two classes, {table[name].__name__} and {cls.__name__}")
        if get_type_hints(cls.metrics).get("return") is not cls.kind.metrics:
            raise TypeError(f"sim.tasks: {cls.__name__}.metrics must return {cls.kind.metrics.__name__}")
        if issubclass(cls, ObjectTask) != cls.kind.needs_object:
            raise TypeError(f"sim.tasks: {cls.__name__} watches an object only if kind '{name}' needs one")
        table[name] = cls
    missing = sorted(set(TASK_KINDS) - set(table))
    if missing:
        raise TypeError(f"sim.tasks: no class for task kind(s) {', '.join(missing)} of pattern.tasks.TASK_KINDS")
    return MappingProxyType({name: table[name] for name in TASK_KINDS})


TASKS: Mapping[str, type[EpisodeTask]] = _by_kind(
    (NoTask, ThrowTask, LiftTask, LocomotionTask, BalanceTask, FoldTask, RollTask))


def task_class(pattern: CreasePattern) -> type[EpisodeTask]:
    """The class of the pattern's task kind; ValueError naming the pattern for an unknown kind."""
    try:
        return TASKS[pattern.task.kind]
    except KeyError:
        raise ValueError(f"pattern '{pattern.name}': task kind '{pattern.task.kind}' is not one of "
                         f"{', '.join(TASKS)}") from None


def task_for(sim: Simulation) -> EpisodeTask:
    """The task object for one episode of ``sim``, built from its current (just reset) state."""
    return task_class(sim.pattern)(sim)
