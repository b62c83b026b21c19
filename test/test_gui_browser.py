"""The editor end to end in headless Chromium (Playwright): build Fig. 2 by clicks, errors, round trip.

Needs Debian's chromium at /usr/bin/chromium and the Playwright client (requirements.txt). Under CI
(CI=true) a browser that cannot start fails these tests; elsewhere they skip and say why.
Screenshots of each step go to results/gui_screenshots/ (git-ignored).
"""

from __future__ import annotations

import copy
import http.server
import json
import threading
from pathlib import Path

import pytest
import yaml

from gui_browser import WAIT_MS, browser_editor, click_at, fill, idle, shot, tool, until
from origami_ros.pattern.panels import check_lines, detect_panels
from origami_ros.pattern import dump_pattern, load_pattern, pattern_from_dict
from origami_ros.pattern.errors import PatternError
from origami_ros.resources import patterns_dir

pytestmark = pytest.mark.timeout(180)

# Fig. 2 of the paper as a hand-written file: what the clicks below must produce.
FIG2_YAML = """
format: origami_ros/pattern@1
name: two_panel_fold
key_points:
  - {name: a, x: 0.0, y: 0.0, axes: []}
  - {name: b, x: 0.1, y: 0.0, axes: [x, y, z]}
  - {name: c, x: 0.1, y: 0.1, axes: [x, y, z]}
  - {name: d, x: 0.0, y: 0.1, axes: []}
  - {name: e, x: 0.2, y: 0.0, axes: [x, z]}
  - {name: f, x: 0.2, y: 0.1, axes: [x, z]}
lines:
  - {from: a, to: b, kind: boundary}
  - {from: b, to: c, kind: crease, assignment: valley}
  - {from: c, to: d, kind: boundary}
  - {from: d, to: a, kind: boundary}
  - {from: b, to: e, kind: boundary}
  - {from: e, to: f, kind: boundary}
  - {from: f, to: c, kind: boundary}
panels:
  - {name: base, seed: [0.05, 0.05]}
  - {name: top, seed: [0.15, 0.05]}
actuators:
  - {name: lift_e, key_point: e, axis: z, range: [0.0, 0.08], kp: 20.0, kv: 0.2}
  - {name: lift_f, key_point: f, axis: z, range: [0.0, 0.08], kp: 20.0, kv: 0.2}
objects:
  - {name: ball, shape: sphere, size: [0.01], mass: 0.001, position: [0.17, 0.05, 0.011], friction: 0.8}
"""


@pytest.fixture(scope="module")
def editor(tmp_path_factory):
    """(page, session, errors): one server on a free loopback port and one headless Chromium, both stopped after.

    The editor's root is pytest's base temporary folder, so each test's ``tmp_path`` lies inside it.
    The viewport is wide enough that the 2D canvas, beside the 3D view, shows x up to 0.2 m.
    """
    with browser_editor(tmp_path_factory.getbasetemp(), viewport=(1900, 900)) as (page, session, _, errors):
        page.click("#start-blank")  # an empty editor opens on its start page
        yield page, session, errors


# ------------------------------------------------------------------------------------------- helpers
def problems_text(page) -> str:
    return page.inner_text("#problems")


def new_pattern(page) -> None:
    page.click("#btn-new")
    idle(page)


def at_key_points(page, points) -> None:
    tool(page, "keypoint")
    for x, y in points:
        click_at(page, x, y)


SQUARE = [(0.0, 0.0), (0.1, 0.0), (0.1, 0.1), (0.0, 0.1)]
POS = {"a": (0.0, 0.0), "b": (0.1, 0.0), "c": (0.1, 0.1), "d": (0.0, 0.1), "e": (0.2, 0.0), "f": (0.2, 0.1)}


def chain(page, names: str) -> None:
    """Line tool: click key points in turn (each click joins the previous one), then Esc."""
    tool(page, "line")
    for n in names:
        click_at(page, *POS[n])
    page.keyboard.press("Escape")


def select_at(page, x: float, y: float) -> None:
    tool(page, "select")
    click_at(page, x, y)


# ------------------------------------------------------------------------------------------- tests
def test_build_fig2_by_clicks_and_save(editor, tmp_path):
    page, session, _ = editor
    new_pattern(page)
    fill(page, "#pattern-name", "two_panel_fold")
    at_key_points(page, [POS[k] for k in "abcdef"])
    assert [k["name"] for k in session.doc["key_points"]] == list("abcdef")
    shot(page, "fig2_01_key_points")

    chain(page, "abcda")
    chain(page, "befc")
    assert [(ln["from"], ln["to"]) for ln in session.doc["lines"]] == \
        [("a", "b"), ("b", "c"), ("c", "d"), ("d", "a"), ("b", "e"), ("e", "f"), ("f", "c")]
    select_at(page, 0.1, 0.05)  # the middle line
    page.click("#inspector button[data-style='valley']")
    idle(page)
    assert session.doc["lines"][1] == {"from": "b", "to": "c", "kind": "crease", "assignment": "valley"}
    shot(page, "fig2_02_lines_and_crease")

    for name, drop in [("a", "xyz"), ("d", "xyz"), ("e", "y"), ("f", "y")]:
        select_at(page, *POS[name])
        for axis in drop:
            page.click(f"#inspector input[data-axis='{axis}']")
            idle(page)
    for name in "ef":
        select_at(page, *POS[name])
        page.click("#inspector button[data-action='actuate-z']")
        idle(page)
        fill(page, "#inspector [data-field='act-name']", f"lift_{name}")
        for field, value in [("act-hi", "0.08"), ("act-kp", "20"), ("act-kv", "0.2")]:
            fill(page, f"#inspector [data-actuator='lift_{name}'] [data-field='{field}']", value)
    assert page.locator("#canvas circle.kp.actuated").count() == 2  # drawn yellow
    shot(page, "fig2_03_axes_and_actuators")

    tool(page, "panel")
    for (x, y), name in [((0.05, 0.05), "base"), ((0.15, 0.05), "top")]:
        click_at(page, x, y)
        fill(page, "#inspector [data-field='panel-name']", name)
    assert page.locator("#canvas polygon.panel").count() == 2
    tool(page, "sphere")
    click_at(page, 0.17, 0.05)
    fill(page, "#inspector [data-field='obj-name']", "ball")
    assert "No problems" in problems_text(page)
    shot(page, "fig2_04_panels_and_sphere")

    # undo and redo the last edit (the sphere's name)
    page.click("#btn-undo")
    idle(page)
    assert session.doc["objects"][0]["name"] == "sphere1"
    page.click("#btn-redo")
    idle(page)
    assert session.doc["objects"][0]["name"] == "ball"

    saved = tmp_path / "fig2.yaml"
    page.fill("#file-path", str(saved))
    page.click("#btn-save")
    idle(page)
    assert "saved" in page.inner_text("#status")
    expected = pattern_from_dict(yaml.safe_load(FIG2_YAML))
    assert load_pattern(saved) == expected
    assert saved.read_text() == dump_pattern(expected)

    page.fill("#mjcf-path", str(tmp_path / "fig2.xml"))
    page.click("#btn-mjcf")
    idle(page)
    assert "<mujoco" in (tmp_path / "fig2.xml").read_text()

    page.fill("#run-seconds", "1.5")
    page.click("#run-start")
    page.wait_for_function("window.view3d.done && window.view3d.run !== null", timeout=60_000)
    assert page.evaluate("window.view3d.frames.length") >= 60
    assert "stable" in page.inner_text("#run-verdict")
    page.wait_for_timeout(600)  # let it play on
    shot(page, "fig2_05_preview")


def test_errors_show_the_command_line_messages(editor):
    page, session, _ = editor
    # a panel whose region borders no crease
    new_pattern(page)
    at_key_points(page, SQUARE)
    chain(page, "abcda")
    tool(page, "panel")
    click_at(page, 0.05, 0.05)
    with pytest.raises(PatternError) as error:
        pattern_from_dict(session.doc)
    (no_crease,) = [str(p) for p in error.value.problems if "no crease" in p.what]
    assert no_crease in problems_text(page)
    assert page.locator("polygon.err-fill").count() == 1  # the region itself is marked
    shot(page, "errors_01_panel_without_crease")

    # crossing lines
    chain(page, "ac")
    chain(page, "bd")
    (crossing,) = [str(p) for p in check_lines(pattern_from_dict(session.doc, check=False))]
    assert "crosses" in crossing and crossing in problems_text(page)
    assert page.locator("#canvas line.err-halo").count() >= 2 and page.locator("path.err-mark").count() >= 1
    shot(page, "errors_02_crossing_lines")

    # a seed in no region: the lines around it do not close
    new_pattern(page)
    at_key_points(page, SQUARE[:3])
    chain(page, "abc")
    tool(page, "panel")
    click_at(page, 0.08, 0.02)
    pattern = pattern_from_dict({**session.doc, "panels": [{"name": "p", "seed": [0.08, 0.02]}]}, check=False)
    with pytest.raises(PatternError) as error:
        detect_panels(pattern)
    what = error.value.problems[0].what
    assert "inside no closed region" in what
    assert what in page.inner_text("#status")
    assert page.locator("#click-error-mark").count() == 1
    assert "panels" not in session.doc or not session.doc["panels"]  # refused, nothing added
    shot(page, "errors_03_region_does_not_close")


def test_example_round_trips_unchanged(editor, tmp_path):
    page, session, _ = editor
    page.select_option("#example", "catapult")
    idle(page)
    assert session.doc["name"] == load_pattern(patterns_dir() / "catapult.yaml").name
    assert "No problems" in problems_text(page)
    shot(page, "example_catapult")
    # zoomed away with the wheel, the Fit view button brings the pattern back as opening framed it
    framed = page.evaluate("[window.editor.scale, window.editor.ox, window.editor.oy]")
    box = page.locator("#canvas").bounding_box()
    page.mouse.move(box["x"] + 0.2 * box["width"], box["y"] + 0.2 * box["height"])
    for _ in range(5):
        page.mouse.wheel(0, -120)
    page.wait_for_function(f"window.editor.scale > {framed[0]} * 1.5", timeout=WAIT_MS)
    page.click("#btn-fit")
    page.wait_for_function(f"Math.abs(window.editor.scale - {framed[0]}) < 1e-6 * {framed[0]}", timeout=WAIT_MS)
    assert page.evaluate("[window.editor.scale, window.editor.ox, window.editor.oy]") == pytest.approx(framed)
    saved = tmp_path / "catapult.yaml"
    page.fill("#file-path", str(saved))
    page.click("#btn-save")
    idle(page)
    original = load_pattern(patterns_dir() / "catapult.yaml")
    assert load_pattern(saved) == original
    assert saved.read_text() == dump_pattern(original)

    # upload (the page reads the file and the server picks the format by its suffix)
    page.set_input_files("#upload", str(patterns_dir() / "two_panel_fold.yaml"))
    until(lambda: session.doc.get("name") == "two_panel_fold", "the uploaded pattern to reach the server")
    idle(page)
    assert session.pattern() == load_pattern(patterns_dir() / "two_panel_fold.yaml")
    bad = tmp_path / "sheet.fold"
    bad.write_text("{ this is not FOLD")
    page.set_input_files("#upload", str(bad))
    page.wait_for_function("document.querySelector('#status').innerText.includes('cannot import sheet.fold')",
                           timeout=WAIT_MS)
    idle(page)
    assert "cannot import sheet.fold" in page.inner_text("#status")
    assert session.doc["name"] == "two_panel_fold"  # a failed import leaves the pattern as it was
    shot(page, "import_error")


# A page from another origin that tries every request a page may send without the editor's consent:
# "simple" CORS requests (text/plain, form encodings, no-cors), a JSON fetch (needs a preflight), a
# classic JSON-in-a-text/plain-form post, and a read of the state.
FOREIGN_PAGE = """<!doctype html>
<html><body><iframe name="sink"></iframe>
<script>
const editor = EDITOR;
const upload = JSON.stringify({filename: "evil.yaml", text: UPLOAD_TEXT});
const post = (route, init) => fetch(editor + route, {method: "POST", ...init});
const attempts = {
  "text/plain open_text": () => post("/api/open_text", {body: upload, headers: {"Content-Type": "text/plain"}}),
  "no-cors open_text": () => post("/api/open_text", {mode: "no-cors", body: upload}),
  "no-cors text/plain save": () => post("/api/save", {mode: "no-cors", body: JSON.stringify({path: "pwned.yaml"}),
                                                     headers: {"Content-Type": "text/plain"}}),
  "no-cors form-data save": () => { const f = new FormData(); f.append("path", "pwned.yaml");
                                    return post("/api/save", {mode: "no-cors", body: f}); },
  "no-cors urlencoded export": () => post("/api/export_mjcf", {mode: "no-cors",
                                                               body: new URLSearchParams({path: "pwned.xml"})}),
  "no-cors command new": () => post("/api/command", {mode: "no-cors",
                                                     body: JSON.stringify({op: "new", args: {}})}),
  "json open_text": () => post("/api/open_text", {body: upload, headers: {"Content-Type": "application/json"}}),
  "json save": () => post("/api/save", {body: JSON.stringify({path: "pwned.yaml"}),
                                        headers: {"Content-Type": "application/json"}}),
  "read state": () => fetch(editor + "/api/state").then((r) => r.json()),
};
window.results = {};
(async () => {
  for (const [name, attempt] of Object.entries(attempts)) {
    try { const r = await attempt(); results[name] = r.type ? `${r.type} ${r.status}` : "read"; }
    catch (err) { results[name] = "failed: " + err; }
  }
  // a form post whose text/plain body is JSON: name + "=" + value
  const form = document.createElement("form");
  Object.assign(form, {method: "POST", enctype: "text/plain", target: "sink", action: editor + "/api/open_text"});
  const field = document.createElement("input");
  field.name = upload.slice(0, -1) + ', "pad": "';
  field.value = '"}';
  form.appendChild(field);
  document.body.appendChild(form);
  document.querySelector("iframe").onload = () => { document.body.dataset.done = "1"; };
  form.submit();
})();
</script></body></html>
"""


def test_a_page_from_another_origin_cannot_drive_the_editor(editor):
    page, session, _ = editor
    page.select_option("#example", "two_panel_fold")  # a known document to compare against
    idle(page)
    root = Path(session.root)
    before = copy.deepcopy(session.doc), session.path, len(session.undo_stack), len(session.redo_stack)
    files_before = set(root.rglob("*"))
    hostile_text = (patterns_dir() / "catapult.yaml").read_text().replace("name: catapult", "name: pwned", 1)
    html = FOREIGN_PAGE.replace("EDITOR", json.dumps(page.url.rstrip("/"))).replace(
        "UPLOAD_TEXT", json.dumps(hostile_text)).encode()

    class ForeignPage(http.server.BaseHTTPRequestHandler):
        def do_GET(self) -> None:  # noqa: N802
            self.send_response(200)
            self.send_header("Content-Type", "text/html; charset=utf-8")
            self.send_header("Content-Length", str(len(html)))
            self.end_headers()
            self.wfile.write(html)

        def log_message(self, *args) -> None:
            pass

    foreign = http.server.ThreadingHTTPServer(("127.0.0.1", 0), ForeignPage)
    thread = threading.Thread(target=foreign.serve_forever, daemon=True)
    thread.start()
    attacker = page.context.new_page()
    try:
        attacker.goto(f"http://127.0.0.1:{foreign.server_address[1]}/")
        attacker.wait_for_selector("body[data-done='1']", state="attached")
        results = attacker.evaluate("window.results")
    finally:
        attacker.close()
        foreign.shutdown()
        foreign.server_close()
        thread.join(timeout=5)
    # the browser did send the no-cors posts (opaque answers), and let the page read nothing
    assert all(results[name] == "opaque 0" for name in results if name.startswith("no-cors")), results
    assert all(results[name].startswith("failed") for name in results if not name.startswith("no-cors")), results
    after = copy.deepcopy(session.doc), session.path, len(session.undo_stack), len(session.redo_stack)
    assert after == before, "a page from another origin changed the editor's document"
    assert set(root.rglob("*")) == files_before, "a page from another origin wrote a file"
    assert not list(root.rglob("pwned*"))
    # and the editor's own page still edits
    page.click("#btn-undo")
    idle(page)
    assert len(session.undo_stack) == before[2] - 1
