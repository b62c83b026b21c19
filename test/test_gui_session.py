"""The editor's server-side logic without a browser: edits, invariants, problems, files, runs."""

from __future__ import annotations

import copy
import dataclasses
import json
import urllib.request

import pytest
import yaml

from origami_ros.gui.session import EditError, EditorSession
from origami_ros.pattern.panels import check_lines
from origami_ros.pattern import dump_pattern, load_pattern, pattern_from_dict
from origami_ros.pattern.errors import PatternError
from origami_ros.pattern.types import Task
from origami_ros.resources import patterns_dir

FIG2 = [(0.0, 0.0), (0.1, 0.0), (0.1, 0.1), (0.0, 0.1), (0.2, 0.0), (0.2, 0.1)]


def square(session: EditorSession, styles=("boundary",) * 4) -> None:
    for x, y in FIG2[:4]:
        session.apply("add_key_point", {"x": x, "y": y})
    for (a, b), style in zip(["ab", "bc", "cd", "da"], styles):
        session.apply("add_line", {"start": a, "end": b, "style": style})


def build_fig2(session: EditorSession) -> None:
    """The two-panel fold of the paper's Fig. 2, edit by edit, as the page sends them."""
    s = session.apply
    s("set_name", {"name": "two_panel_fold"})
    for x, y in FIG2:
        s("add_key_point", {"x": x, "y": y})
    for a, b in ["ab", "bc", "cd", "da", "be", "ef", "fc"]:
        s("add_line", {"start": a, "end": b})
    s("set_line", {"index": 1, "style": "valley"})
    for name, axes in [("a", []), ("d", []), ("e", ["x", "z"]), ("f", ["x", "z"])]:
        s("set_axes", {"name": name, "axes": axes})
    s("add_panel", {"x": 0.05, "y": 0.05})
    s("rename_panel", {"name": "panel1", "new_name": "base"})
    s("add_panel", {"x": 0.15, "y": 0.05, "name": "top"})
    for k in "ef":
        s("add_actuator", {"key_point": k, "axis": "z"})
        s("update_actuator", {"name": f"act_{k}", "new_name": f"lift_{k}", "range": [0.0, 0.08], "kp": 20.0,
                              "kv": 0.2})
    s("add_object", {"shape": "sphere", "x": 0.17, "y": 0.05})
    s("update_object", {"name": "sphere1", "new_name": "ball"})


def fig2_reference():
    """The hand-written example less what the editor does not draw (profile, task, metadata)."""
    ref = load_pattern(patterns_dir() / "two_panel_fold.yaml")
    return dataclasses.replace(ref, profile=(), task=Task(), metadata={})


def test_fig2_built_by_edits_is_the_handwritten_pattern(tmp_path):
    session = EditorSession(root=tmp_path)
    build_fig2(session)
    view = session.view()
    assert view["valid"] and view["problems"] == []
    assert view["regions"]["base"]["key_points"] == ["a", "b", "c", "d"]
    assert view["regions"]["top"]["key_points"] == ["b", "e", "f", "c"]
    assert session.pattern(check=True) == fig2_reference()
    out = tmp_path / "fig2.yaml"
    session.save(out)
    assert out.read_text() == dump_pattern(fig2_reference())
    assert load_pattern(out) == fig2_reference()


def test_undo_redo_walk_the_history():
    session = EditorSession()
    session.apply("add_key_point", {"x": 0, "y": 0})
    session.apply("add_key_point", {"x": 0.1, "y": 0})
    session.apply("add_line", {"start": "a", "end": "b"})
    session.apply("undo", {})
    assert session.doc["lines"] == []
    session.apply("undo", {})
    assert [k["name"] for k in session.doc["key_points"]] == ["a"]
    session.apply("redo", {})
    session.apply("redo", {})
    assert len(session.doc["lines"]) == 1
    with pytest.raises(EditError, match="nothing to redo"):
        session.apply("redo", {})
    # a refused edit records nothing
    before = len(session.undo_stack)
    with pytest.raises(EditError):
        session.apply("add_line", {"start": "a", "end": "b"})
    assert len(session.undo_stack) == before


def test_invariants_no_bad_state():
    session = EditorSession()
    square(session, ("boundary", "valley", "boundary", "boundary"))
    with pytest.raises(EditError, match="already joins"):
        session.apply("add_line", {"start": "b", "end": "a"})
    with pytest.raises(EditError, match="two different key points"):
        session.apply("add_line", {"start": "a", "end": "a"})
    with pytest.raises(EditError, match="no key point 'zz'"):
        session.apply("add_line", {"start": "a", "end": "zz"})
    with pytest.raises(EditError, match="already at"):
        session.apply("add_key_point", {"x": 0.1, "y": 0.0})
    with pytest.raises(EditError, match="already at"):
        session.apply("move_key_point", {"name": "a", "x": 0.1, "y": 0.1})
    with pytest.raises(EditError, match="number"):
        session.apply("add_key_point", {"x": "left", "y": 0.0})
    session.apply("add_panel", {"x": 0.05, "y": 0.05})
    with pytest.raises(EditError, match="already covers"):
        session.apply("add_panel", {"x": 0.02, "y": 0.03})
    session.apply("add_actuator", {"key_point": "b", "axis": "z"})
    # deleting a key point deletes its lines and what drives it
    session.apply("delete_key_point", {"name": "b"})
    doc = session.doc
    assert all("b" not in (ln["from"], ln["to"]) for ln in doc["lines"]) and len(doc["lines"]) == 2
    assert "actuators" not in doc
    # renaming carries through every reference
    session.apply("undo", {})
    session.apply("rename_key_point", {"name": "b", "new_name": "hinge"})
    assert {ln["from"] for ln in session.doc["lines"]} | {ln["to"] for ln in session.doc["lines"]} >= {"hinge"}
    assert session.doc["actuators"][0]["key_point"] == "hinge"
    # dropping an axis drops the actuator on it
    notice = session.apply("set_axes", {"name": "hinge", "axes": ["x", "y"]})
    assert "removed actuator" in notice and "actuators" not in session.doc
    # snapped coordinates are stored as the decimals the user sees
    session.apply("add_key_point", {"x": 57 * 0.01, "y": 0.3})
    assert session.doc["key_points"][-1]["x"] == 0.57


def test_problems_are_the_command_lines_and_name_their_items():
    session = EditorSession()
    square(session)
    session.apply("add_line", {"start": "a", "end": "c"})
    session.apply("add_line", {"start": "b", "end": "d"})
    problems = session.view()["problems"]
    expected = [str(p) for p in check_lines(pattern_from_dict(session.doc, check=False))]
    crossing = [p for p in problems if "crosses" in p["what"]]
    assert [p["text"] for p in crossing] == expected
    assert crossing[0]["lines"] == [4, 5] and crossing[0]["at"] == pytest.approx([0.05, 0.05])
    # the pattern has no panels either: reported as the CLI does, alongside the crossing
    assert any(p["text"] == "panels: the pattern defines no panels" for p in problems)


def test_panel_errors_no_region_and_no_crease():
    session = EditorSession()
    for x, y in FIG2[:3]:
        session.apply("add_key_point", {"x": x, "y": y})
    session.apply("add_line", {"start": "a", "end": "b"})
    session.apply("add_line", {"start": "b", "end": "c"})
    with pytest.raises(EditError, match=r"seed point \(0.08, 0.02\) is inside no closed region"):
        session.apply("add_panel", {"x": 0.08, "y": 0.02})
    session = EditorSession()
    square(session)
    session.apply("add_panel", {"x": 0.05, "y": 0.05, "name": "p"})
    view = session.view()
    (problem,) = [p for p in view["problems"] if p["panels"] == ["p"]]
    assert problem["text"] == ("panel 'p': region a, b, c, d has no crease on its boundary; a panel must border "
                               "at least one crease")
    with pytest.raises(PatternError) as error:  # the very message `origami build` prints
        pattern_from_dict(session.doc)
    assert problem["text"] in [str(p) for p in error.value.problems]
    # its region is still found, so the page can show it
    assert view["regions"]["p"]["key_points"] == ["a", "b", "c", "d"]
    session.apply("set_line", {"index": 0, "style": "mountain"})
    assert session.view()["valid"]


def test_moving_a_corner_keeps_the_seed_in_its_region():
    session = EditorSession()
    square(session, ("valley", "boundary", "boundary", "boundary"))
    session.apply("add_panel", {"x": 0.09, "y": 0.09, "name": "p"})
    session.apply("move_key_point", {"name": "c", "x": 0.05, "y": 0.05})
    assert session.view()["valid"], session.view()["problems"]


@pytest.mark.parametrize("name", ["two_panel_fold", "catapult", "accordion", "walker"])
def test_examples_round_trip_unchanged(name, tmp_path):
    original = load_pattern(patterns_dir() / f"{name}.yaml")
    session = EditorSession.from_file(patterns_dir() / f"{name}.yaml", root=tmp_path)
    assert session.view()["valid"]
    out = tmp_path / f"{name}.yaml"
    session.save(out)
    assert load_pattern(out) == original
    assert out.read_text() == dump_pattern(original)


def test_open_reports_import_problems(tmp_path):
    fold = tmp_path / "x.fold"
    fold.write_text("{ this is not FOLD")
    session = EditorSession(root=tmp_path)
    with pytest.raises(EditError, match="cannot import x.fold"):
        session.open(fold)
    broken = tmp_path / "broken.yaml"
    broken.write_text(yaml.safe_dump({"key_points": [{"name": "a", "x": 0, "y": 0}], "lines": [], "panels": []}))
    notice = session.open(broken)  # parses but does not build: opened, to be fixed
    assert "problem" in notice and session.view()["problems"]


def test_mjcf_export_and_a_run_moves(tmp_path):
    from origami_ros.gui.jobs import RunJob, simulate_work

    session = EditorSession(root=tmp_path)
    build_fig2(session)
    notice = session.export_mjcf(tmp_path / "fig2.xml")
    assert "exported" in notice and "<mujoco" in (tmp_path / "fig2.xml").read_text()
    pattern, note = session.runnable_pattern()
    assert "ramps" in note and pattern.profile and not session.doc.get("profile")
    job = RunJob("simulate", simulate_work(pattern, 1.5, None))
    job.thread.join(timeout=60)
    run = job.since(0)
    assert run["stable"] and run["frame_count"] >= 60 and run["frames"][0]["vertices"] != run["frames"][-1]["vertices"]
    assert run["objects"]["ball"][0] < 0.15  # the ball rolled off the lifted top panel toward the crease
    empty = EditorSession()
    with pytest.raises(PatternError):
        empty.runnable_pattern()


def test_http_shell_answers_json():
    from origami_ros.gui.server import serve_in_thread

    session = EditorSession()
    server, thread = serve_in_thread(session, 0)
    try:
        def post(path, body):
            request = urllib.request.Request(server.url + path.lstrip("/"), json.dumps(body).encode(),
                                             {"Content-Type": "application/json"})
            with urllib.request.urlopen(request, timeout=10) as response:
                return json.loads(response.read())

        assert server.server_address[0] == "127.0.0.1"
        out = post("/api/command", {"op": "add_key_point", "args": {"x": 0.01, "y": 0.02}})
        assert out["ok"] and out["view"]["doc"]["key_points"][0]["name"] == "a"
        out = post("/api/command", {"op": "add_line", "args": {"start": "a", "end": "a"}})
        assert not out["ok"] and "two different key points" in out["error"]
        with urllib.request.urlopen(server.url, timeout=10) as response:
            assert b"origami_ros editor" in response.read()
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=5)


def test_a_crease_made_boundary_drops_its_crease_mechanics():
    session = EditorSession()
    square(session, ("valley", "boundary", "boundary", "boundary"))
    session.doc["lines"][0]["stiffness"] = 0.01  # as a file with crease mechanics would have it
    session.apply("set_line", {"index": 0, "style": "boundary"})
    assert session.doc["lines"][0] == {"from": "a", "to": "b", "kind": "boundary"}


def test_files_stay_inside_the_root_and_errors_quote_none_of_them(tmp_path):
    from origami_ros.gui.session import PathRefused

    root, outside = tmp_path / "root", tmp_path / "outside"
    root.mkdir()
    outside.mkdir()
    (root / "link").symlink_to(outside, target_is_directory=True)
    (outside / "p.yaml").write_text((patterns_dir() / "catapult.yaml").read_text())
    session = EditorSession(root=root)
    session.open("catapult")  # a built-in example by name
    for escape in ["../outside/p.yaml", str(outside / "p.yaml"), "link/p.yaml"]:
        for act in (session.open, session.save, lambda p: session.export_mjcf(p.replace(".yaml", ".xml"))):
            with pytest.raises(PathRefused, match="outside the editor's folder"):
                act(escape)
    (root / "ros.yaml").write_text("node:\n  ros__parameters: {token: s3cret}\n")
    with pytest.raises(PathRefused, match="not an origami_ros pattern; refusing to overwrite"):
        session.save("ros.yaml")
    with pytest.raises(EditError) as error:
        session.open("ros.yaml")
    assert "ros.yaml" in str(error.value) and "s3cret" not in str(error.value) and "node" not in str(error.value)
    assert session.save("mine.yaml") == "saved mine.yaml" and session.save("mine.yaml") == "saved mine.yaml"
    assert list(outside.iterdir()) == [outside / "p.yaml"]


def test_the_page_highlights_the_refs_of_a_problem_not_the_names_in_its_words():
    from origami_ros.gui.session import describe_problem
    from origami_ros.pattern.errors import Problem

    words_name_other_items = Problem("panel 'decoy'", "lines[9] crosses at (1, 2) near key point zz",
                                     (("panel", "real"), ("line", 3), ("key_point", "k"), ("motor", "m")), (0.5, 0.25))
    shown = describe_problem(words_name_other_items)
    assert shown["text"] == "panel 'decoy': lines[9] crosses at (1, 2) near key point zz"
    assert (shown["panels"], shown["lines"], shown["key_points"]) == (["real"], [3], ["k"])
    assert shown["objects"] == [] and shown["actuators"] == [] and shown["at"] == [0.5, 0.25]


def test_an_edit_that_fails_midway_leaves_the_document_as_it_was(monkeypatch):
    import origami_ros.gui.session as session_module

    session = EditorSession()
    session.apply("add_key_point", {"x": 0.0, "y": 0.0, "name": "a"})
    before = copy.deepcopy(session.doc)
    with pytest.raises(EditError, match="x: expected a number in metres, got an integer of 401 digits"):
        session.apply("add_key_point", {"x": 10 ** 400, "y": 0.0})
    assert session.doc == before

    def half_then_crash(self, **args):
        self._section("key_points").append({"name": "half", "x": 1.0, "y": 1.0, "axes": ["z"]})
        raise RuntimeError("a bug in an edit")

    monkeypatch.setitem(session_module._COMMANDS, "add_key_point", half_then_crash)
    with pytest.raises(RuntimeError):
        session.apply("add_key_point", {})
    assert session.doc == before and len(session.undo_stack) == 1
