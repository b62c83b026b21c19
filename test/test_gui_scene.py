"""The editor's 3D stream, background runs, section edits and the new routes, without a browser."""

from __future__ import annotations

import json
import time
import urllib.error
import urllib.request

import mujoco
import numpy as np
import pytest
import yaml

from origami_ros.designs.catapult import CATAPULT, catapult
from origami_ros.gui.jobs import RunJob, fold_work, simulate_work
from origami_ros.gui.scene import sheet_mesh, triangle_strain
from origami_ros.gui.server import serve_in_thread
from origami_ros.gui.session import EditError, EditorSession
from origami_ros.pattern import load_pattern, pattern_from_dict
from origami_ros.pattern.yaml_io import pattern_to_dict
from origami_ros.resources import patterns_dir
from origami_ros.sim import Simulation

pytestmark = pytest.mark.timeout(120)


def test_strain_colours_only_the_triangles_whose_edges_stretch():
    sim = Simulation.from_pattern(load_pattern(patterns_dir() / "two_panel_fold.yaml"))
    mesh = sheet_mesh(sim.model)
    assert mesh.triangles.shape == (sim.model.nflexelem, 3) and (mesh.triangle_edges >= 0).all()
    assert np.allclose(triangle_strain(sim.model, sim.data, mesh), 0.0, atol=1e-9)
    # pull key point e 1 cm along x: the top panel's triangles at e stretch, the base's do not
    joint = sim.model.joint("kp_e_x")  # model.names: key point e's x slide
    sim.data.qpos[sim.model.jnt_qposadr[joint.id]] += 0.01
    mujoco.mj_forward(sim.model, sim.data)
    strain = triangle_strain(sim.model, sim.data, mesh)
    panels = np.array(mesh.panels)
    assert strain[panels == "top"].max() > 0.01 and np.allclose(strain[panels == "base"], 0.0, atol=1e-9)


def test_a_run_streams_frames_as_it_goes_and_can_be_stopped():
    pattern = load_pattern(patterns_dir() / "catapult.yaml")
    job = RunJob("simulate", simulate_work(pattern, 0.5, "fast"))
    job.thread.join(timeout=60)
    first = job.since(0)
    assert first["done"] and first["stable"] and first["verdict"] == "stable" and not first["error"]
    topology, frames = first["topology"], first["frames"]
    assert len(frames) >= 30 and [f["t"] for f in frames] == sorted(f["t"] for f in frames)
    assert all(len(f["vertices"]) == 3 * topology["vertex_count"] for f in frames)
    assert all(len(f["strain"]) == len(topology["triangles"]) // 3 for f in frames)
    assert [m["name"] for m in topology["motors"]] == ["left_motor", "right_motor"]
    assert frames[0]["vertices"] != frames[-1]["vertices"] and frames[0]["horns"] != frames[-1]["horns"]
    later = job.since(10)
    assert later["topology"] is None and later["frames"] == frames[10:]
    stopped = RunJob("simulate", simulate_work(pattern, 10.0, "fast"))
    stopped.cancel()
    stopped.thread.join(timeout=30)
    assert stopped.since(0)["verdict"] == "stopped" and stopped.since(0)["frame_count"] < 100


def test_fold_at_zero_is_the_flat_start():
    pattern = load_pattern(patterns_dir() / "two_panel_fold.yaml")
    job = RunJob("fold", fold_work(pattern, 0.0))
    job.thread.join(timeout=30)
    state = job.since(0)
    assert state["frame_count"] == 1 and np.ptp(np.array(state["frames"][0]["vertices"])[2::3]) < 1e-9


def test_sections_are_set_whole_and_refused_in_the_wrong_shape():
    session = EditorSession.from_file(patterns_dir() / "catapult.yaml")
    motors = session.doc["motors"]
    with pytest.raises(EditError, match="expected a list of entries"):
        session.apply("set_section", {"section": "motors", "value": {"name": "m"}})
    with pytest.raises(EditError, match="two entries share a name"):
        session.apply("set_section", {"section": "motors", "value": [motors[0], motors[0]]})
    with pytest.raises(EditError, match="sets the sections"):
        session.apply("set_section", {"section": "key_points", "value": []})
    with pytest.raises(EditError, match="groups of key point names"):
        session.apply("set_section", {"section": "merge", "value": [["v1", 3]]})
    session.apply("set_section", {"section": "task", "value": {"kind": "throw", "object": "ball", "seconds": 1.0}})
    assert session.pattern(check=True).task.seconds == 1.0
    session.apply("set_section", {"section": "profile", "value": None})
    assert "profile" not in session.doc
    session.apply("profile_preset", {"preset": "catapult_throw"})
    assert session.pattern().profile == catapult().profile  # the generator's own throw
    with pytest.raises(EditError, match="a boundary: only creases fold"):
        session.apply("set_line_mechanics", {"index": 6, "stiffness": 1.0})
    with pytest.raises(EditError, match=r"\[-180, 180\]"):
        session.apply("set_line_mechanics", {"index": 0, "target_angle_deg": 270})
    session.apply("set_line_mechanics", {"index": 0, "target_angle_deg": -90, "stiffness": 0.5})
    line = session.pattern().lines[0]
    assert line.target_angle == pytest.approx(-np.pi / 2) and line.stiffness == 0.5
    session.apply("set_key_point_limits", {"name": "v1", "axis": "z", "limits": [-0.01, 0.02]})
    assert session.pattern(check=True).key_point("v1").limit("z") == (-0.01, 0.02)
    with pytest.raises(EditError, match="does not move along"):
        session.apply("set_key_point_limits", {"name": "v2", "axis": "z", "limits": [0.0, 0.01]})
    session.apply("set_key_point_limits", {"name": "v1", "axis": "z", "limits": None})
    assert "limits" not in session.doc["key_points"][0]
    with pytest.raises(EditError, match="there is no motor 'nobody'"):
        session.apply("set_carrier", {"name": "v5", "motor": "nobody"})
    session.apply("set_carrier", {"name": "v2", "motor": "left_motor"})  # moved from the right motor's horn
    assert [m.carries for m in session.pattern().motors] == [("v6", "v7", "v8", "v2"), ("v3", "v4")]
    session.apply("set_key_point_position", {"name": "v1", "position": [0.0, 0.01, 0.12]})
    assert session.pattern().key_point("v1").position == (0.0, 0.01, 0.12)


def test_a_design_loads_as_its_generator_builds_it():
    session = EditorSession()
    session.apply("load_design", {"family": "catapult", "values": {"fold_angle_deg": 130.0}})
    assert session.doc == pattern_to_dict(CATAPULT.build(**CATAPULT.design({"fold_angle_deg": 130.0})))
    with pytest.raises(EditError, match="outside"):
        session.apply("load_design", {"family": "catapult", "values": {"arm_length_m": 2.0}})
    session.apply("undo", {})
    assert session.doc["key_points"] == []


@pytest.fixture
def served(tmp_path):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "mine.yaml").write_text((patterns_dir() / "two_panel_fold.yaml").read_text())
    session = EditorSession.from_file(patterns_dir() / "catapult.yaml")
    server, thread = serve_in_thread(session, 0, root=tmp_path, library=(tmp_path / "lib",))
    yield server, session
    server.shutdown()
    server.server_close()
    thread.join(timeout=5)


def get(server, path: str):
    with urllib.request.urlopen(server.url.rstrip("/") + path, timeout=30) as reply:
        body = reply.read()
        return json.loads(body) if reply.headers.get_content_type() == "application/json" else body


def post(server, path: str, body: dict) -> dict:
    request = urllib.request.Request(server.url.rstrip("/") + path, json.dumps(body).encode(),
                                     {"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=60) as reply:
        return json.loads(reply.read())


def test_the_page_gets_three_js_with_its_licence(served):
    server, _ = served
    try:
        licence = get(server, "/static/three/LICENSE")
    except urllib.error.HTTPError as error:
        assert error.code == 404 and "make gui-js" in json.loads(error.read())["error"]
        pytest.skip("three.js is not installed here (make gui-js)")
    assert b"MIT" in licence and b"three.js authors" in licence.lower()
    assert b"OrbitControls" in get(server, "/static/three/OrbitControls.js")


def test_routes_list_the_library_run_fold_and_evaluate(served):
    server, session = served
    entries = get(server, "/api/library")["entries"]
    assert {"id": "library0:mine.yaml", "name": "mine.yaml", "source": "lib"} in entries
    catapult_card = get(server, "/api/thumbnail?id=example:catapult")
    assert len(catapult_card["lines"]) == 14 and catapult_card["problem"] == ""
    with pytest.raises(urllib.error.HTTPError) as refused:
        get(server, "/api/thumbnail?id=../../etc/passwd")
    assert refused.value.code == 404
    assert post(server, "/api/open_library", {"id": "library0:mine.yaml"})["ok"]
    assert session.doc["name"] == "two_panel_fold"
    assert "ideal" in get(server, "/api/choices")["motor_models"]

    refused_fold = post(server, "/api/fold", {"percent": 50})
    assert not refused_fold["ok"] and "no crease has a target angle" in refused_fold["error"]
    run = post(server, "/api/run", {"seconds": 0.3, "preset": "fast"})
    frames, deadline = [], time.monotonic() + 60
    while time.monotonic() < deadline:
        state = get(server, f"/api/run?run={run['run']}&since={len(frames)}")
        frames += state["frames"]
        if state["done"]:
            break
        time.sleep(0.05)
    assert state["done"] and state["stable"] and len(frames) == state["frame_count"] >= 18

    from origami_ros.optimize.objective import evaluate

    shown = post(server, "/api/evaluate", {"family": "catapult", "values": {"arm_length_m": 0.15}, "preset": "fast"})
    expected = evaluate(**CATAPULT.design({"arm_length_m": 0.15}), preset="fast")
    assert shown["evaluation"]["distance_m"] == expected.distance_m
    assert not post(server, "/api/evaluate", {"family": "catapult", "values": {"arm_length_m": 9.0}})["ok"]
