"""Builds that reuse work between designs give exactly what a fresh build gives.

What the builder keeps between designs (``model.mjcf.mjcf_template``, the MJCF text less what moves
with the key points; ``sim.creases.vertex_index``, how the vertices reach their dofs; the mesh's edge
map) is compared, design after design, with a build that keeps nothing: the MJCF text written
through ElementTree with every value in place, and the Simulation's set-up with every cache
emptied. The designs are random ones, the sweep grid's corners, and a sequence whose mesh topology
changes from one design to the next. The comparison is shown to catch a stale cache.
"""

from __future__ import annotations

import sys
import threading
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest

from origami_ros.designs import catapult
from origami_ros.designs.catapult import ARM_LENGTH, FOLD_ANGLE
from origami_ros.model import compile as model_compile
from origami_ros.model import mjcf
from origami_ros.mesh.triangulate import Refinement
from origami_ros.model.mjcf import build_model
from origami_ros.pattern import load_pattern
from origami_ros.resources import patterns_dir
from origami_ros.sim import Simulation, creases

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from build_share import model_bytes, without_reuse  # noqa: E402  (the bench's fresh builds)
from build_speed import digest  # noqa: E402  (the benches' bit-exact fingerprint)
from timing import random_designs  # noqa: E402  (the benches' random designs)

CORNERS = [(t, l) for t in FOLD_ANGLE.bounds for l in ARM_LENGTH.bounds]


def _clear_caches() -> None:
    mjcf.mjcf_template.cache_clear()
    creases.vertex_index.cache_clear()
    creases._edges_of.cache_clear()
    model_compile._kept.__dict__.pop("specs", None)  # this thread's kept specs


def _setup_digest(sim: Simulation) -> str:
    """A hash of the compiled model and everything the Simulation's set-up derived from it."""
    c = sim.creases
    arrays = (c.body_ids, c._slide_dofs, c._general, c._general_root, c._general_chain, c._dof_parent,
              c._seedable, c._interior, c.start_angles, c.rest, c.weights, c.dampers,
              *(getattr(c.table, f) for f in c.table.__dataclass_fields__),
              sim._actuator_ids, sim._qpos_adr, sim._dof_adr, sim._home, sim.data.qpos, sim._edge_rest)
    return digest(np.frombuffer(model_bytes(sim.model), dtype=np.uint8), *arrays)


def _reused(design: tuple[float, float]) -> tuple[str, str, tuple]:
    """(MJCF text, set-up digest, mesh topology) built with whatever the caches hold."""
    built = build_model(catapult(*design))
    topology = tuple(p.triangles.tobytes() for p in built.mesh.panels)
    return built.xml, _setup_digest(Simulation(built, settle=False)), topology


def _fresh(design: tuple[float, float]) -> tuple[str, str]:
    """(MJCF text, set-up digest) built keeping nothing (``without_reuse``)."""
    with without_reuse():
        built = build_model(catapult(*design))
        return built.xml, _setup_digest(Simulation(built, settle=False))


def _differences(designs) -> list[tuple[float, float]]:
    """The designs whose reused build differs from the fresh one. All reused builds run first, one
    after another, so each finds the caches as the designs before it left them."""
    _clear_caches()
    reused = [_reused(d) for d in designs]
    fresh = [_fresh(d) for d in designs]
    return [d for d, r, f in zip(designs, reused, fresh) if r[:2] != f]


def test_reused_builds_are_fresh_builds_over_random_designs_and_the_grid_corners():
    designs = random_designs(40, 11) + CORNERS
    assert _differences(designs) == []
    # the caches were used: one template per mesh topology, not one per design
    assert mjcf.mjcf_template.cache_info().currsize < len(designs) / 10


def test_reused_builds_follow_the_mesh_topology_changing_between_designs():
    # small angles mesh the body panels across the other diagonal from large ones
    designs = [CORNERS[0], CORNERS[3], CORNERS[1], CORNERS[2], (120.0, 0.12), (200.0, 0.12), CORNERS[0]]
    _clear_caches()
    topologies = [_reused(d)[2] for d in designs]
    assert all(a != b for a, b in zip(topologies, topologies[1:]))
    assert _differences(designs) == []


def test_a_template_cache_keyed_on_a_guess_is_caught(monkeypatch):
    """A template cache keyed on the structure less its flexes (the guess that the mesh stays as it
    was) hands the first topology's template to designs of the other: the comparison reports exactly
    those designs."""
    guessed: dict = {}
    uncached = mjcf.mjcf_template.__wrapped__

    def by_guess(structure: mjcf.MjcfStructure):
        key = replace(structure, flexes=())
        if key not in guessed:
            guessed[key] = uncached(structure)
        return guessed[key]

    by_guess.cache_clear = guessed.clear
    monkeypatch.setattr(mjcf, "mjcf_template", by_guess)
    # the first and third mesh one way, the second and fourth the other
    designs = [CORNERS[0], CORNERS[3], CORNERS[1], CORNERS[2]]
    assert _differences(designs) == [CORNERS[3], CORNERS[2]]


def test_a_stale_vertex_index_is_caught(monkeypatch):
    """The vertex index of one model handed to a model of another tree (the catapult with its spine
    end v5 held in z: one joint fewer, every later dof shifted) is caught by the set-up's comparison
    with a fresh one."""
    base = catapult()
    held = replace(base, key_points=tuple(replace(kp, axes=("x", "y")) if kp.name == "v5" else kp
                                          for kp in base.key_points))
    base_sim = Simulation(build_model(base), settle=False)
    kept = creases.vertex_index(creases.ModelTree.of(base_sim.model, base_sim.built.vertex_bodies))
    _clear_caches()
    fresh = Simulation(build_model(held), settle=False)
    with monkeypatch.context() as patch:
        patch.setattr(creases, "vertex_index", lambda tree: kept)
        stale = Simulation(build_model(held), settle=False)
    assert _setup_digest(stale) != _setup_digest(fresh)
    assert not np.array_equal(stale.creases._slide_dofs, fresh.creases._slide_dofs)


def test_a_kept_spec_of_another_mesh_is_caught():
    """A spec kept from one mesh topology, given another topology's values, compiles (the slots
    match one for one) into a model other than that text's: the model comparison catches it, and
    passes the same spec given a design of its own topology."""
    own, other, same_mesh = (build_model(catapult(*d)) for d in (CORNERS[0], CORNERS[3], CORNERS[1]))
    assert own.structure != other.structure and own.structure == same_mesh.structure

    def kept_spec_given(built) -> bytes:
        spec = mujoco.MjSpec.from_string(own.xml)
        for (element, field, parse), text in zip(model_compile._targets(spec, own.structure), built.values):
            setattr(element, field, parse(text))
        return model_bytes(spec.compile())

    assert kept_spec_given(other) != model_bytes(mujoco.MjModel.from_xml_string(other.xml))
    assert kept_spec_given(same_mesh) == model_bytes(mujoco.MjModel.from_xml_string(same_mesh.xml))


def test_the_kept_index_is_read_only_and_every_simulation_has_its_own_arrays():
    first = Simulation(build_model(catapult(*CORNERS[0])), settle=False)
    second = Simulation(build_model(catapult(*CORNERS[1])), settle=False)
    kept = creases.vertex_index(creases.ModelTree.of(first.model, first.built.vertex_bodies))
    with pytest.raises(ValueError):
        kept.slide_dofs[0, 0] = 7
    assert first.creases._slide_dofs.flags.writeable
    assert not np.shares_memory(first.creases._slide_dofs, second.creases._slide_dofs)


def test_the_caches_are_bounded():
    # a new pattern name is a new structure: more of them than the cache holds
    base = catapult()
    for i in range(mjcf.TEMPLATE_CACHE_SIZE + 5):
        build_model(replace(base, name=f"catapult_{i}"))
    info = mjcf.mjcf_template.cache_info()
    assert info.maxsize == mjcf.TEMPLATE_CACHE_SIZE and info.currsize == mjcf.TEMPLATE_CACHE_SIZE
    for cached in (creases.vertex_index, creases._edges_of):
        assert cached.cache_info().maxsize is not None


def test_builds_in_threads_at_once_are_the_sequential_builds():
    designs = random_designs(12, 5) + CORNERS
    _clear_caches()
    results: dict[int, tuple[str, str]] = {}

    def work(offset: int) -> None:
        for k in range(offset, len(designs), 4):
            results[k] = _reused(designs[k])[:2]

    threads = [threading.Thread(target=work, args=(n,)) for n in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert [results[k] for k in range(len(designs))] == [_fresh(d) for d in designs]


def test_a_model_mujoco_refuses_gets_mujocos_own_message_through_a_kept_spec():
    built = build_model(catapult(*CORNERS[0]))
    model_compile.compile_built(built)  # this thread now keeps the spec of its structure
    values = list(built.values)
    values[built.structure.slot_fields().index(("body", "kp_v1", "mass"))] = "-1"
    refused = replace(built, xml=mjcf.mjcf_text(built.structure, values), values=tuple(values))
    with pytest.raises(ValueError) as from_text:
        mujoco.MjModel.from_xml_string(refused.xml)
    with pytest.raises(ValueError) as through_spec:
        model_compile.compile_built(refused)
    assert str(through_spec.value) == str(from_text.value)
    # the spec that failed is not kept: the next design of the structure compiles as its text does
    again = build_model(catapult(*CORNERS[1]))
    assert model_bytes(model_compile.compile_built(again)) == model_bytes(mujoco.MjModel.from_xml_string(again.xml))


@pytest.mark.parametrize("name", sorted(p.stem for p in patterns_dir().glob("*.yaml")))
def test_every_example_mechanism_built_again_is_its_fresh_build(name):
    """The example mechanisms (actuators, Dynamixel motors, merged key points, free objects), the
    second build of each from what the first left, and meshed finer (refinement vertices as bodies)."""
    pattern = load_pattern(patterns_dir() / f"{name}.yaml")
    for refinement in (None, Refinement(max_area_m2=2e-4)):
        builds = []
        for _ in range(2):
            built = build_model(pattern, refinement=refinement)
            sim = Simulation(built, settle=False)
            builds.append((built.xml, model_bytes(sim.model)))
        with without_reuse():
            built = build_model(pattern, refinement=refinement)
            fresh = (built.xml, model_bytes(Simulation(built, settle=False).model))
        assert builds[0] == fresh and builds[1] == fresh


def test_a_text_edited_after_the_build_is_compiled_as_edited():
    built = build_model(catapult(*CORNERS[0]))
    model_compile.compile_built(built)  # this thread now keeps the spec of its structure
    edited = replace(built, xml=built.xml.replace('mass="0.001"', 'mass="0.002"'))
    assert edited.xml != built.xml
    assert model_bytes(model_compile.compile_built(edited)) == model_bytes(mujoco.MjModel.from_xml_string(edited.xml))
