"""The editor's 3D view, fold slider, strain colours, design exploration and start page, in headless Chromium.

One server and one browser for the module (test/gui_browser.py). Screenshots go to
results/gui_screenshots/ (git-ignored); docs/editor.md shows copies.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from gui_browser import CORPUS, browser_editor, fill, idle, shot, until, wait_run
from origami_ros.designs.catapult import CATAPULT

pytestmark = pytest.mark.timeout(300)
SIMPLE_VERTEX = "library0:origamisimulator/simpleVertex.svg"


@pytest.fixture(scope="module")
def editor(tmp_path_factory):
    library = (CORPUS,) if CORPUS.is_dir() else ()
    with browser_editor(tmp_path_factory.getbasetemp(), library) as handles:
        yield handles


def open_entry(page, entry_id: str) -> None:
    """One click on the start page's card."""
    if page.is_hidden("#start-page"):
        page.click("#btn-start-page")
    page.click(f".start-card[data-entry='{entry_id}']")
    idle(page)
    page.wait_for_selector("#start-page", state="hidden")


def pixels(page) -> str:
    return page.evaluate("window.view3d.pixels()")


def test_start_page_lists_examples_and_corpus_with_thumbnails(editor):
    page, session, _, _ = editor
    assert page.is_visible("#start-page")  # an empty editor opens on it
    cards = page.eval_on_selector_all(".start-card", "cs => cs.map(c => c.dataset.entry)")
    assert "example:catapult" in cards and "example:walker" in cards
    if CORPUS.is_dir():
        assert "library0:origamisimulator/BoxPleatPyramid.fold" in cards
        # a folded form is no crease pattern: its card says so before anyone clicks it
        page.wait_for_selector(".start-card[data-entry='library0:fold/simple.fold'] .start-problem")
        assert "folded form" in page.inner_text(".start-card[data-entry='library0:fold/simple.fold'] .start-problem")
    page.wait_for_function("document.querySelector(\".start-card[data-entry='example:catapult'] svg\").dataset.lines > 0")
    shot(page, "start_page")
    open_entry(page, "example:catapult")
    assert session.doc["name"] == "catapult" and len(session.doc["key_points"]) == 9


def test_3d_view_plays_pauses_steps_and_orbits(editor):
    page, session, _, _ = editor
    open_entry(page, "example:catapult")
    assert page.get_attribute("body", "data-view3d") == "webgl"
    page.fill("#run-seconds", "2")
    page.select_option("#run-preset", "fast")
    page.click("#run-start")
    wait_run(page)
    assert "stable" in page.inner_text("#run-verdict")
    frames = page.evaluate("window.view3d.frames.length")
    assert frames >= 100  # 2 s at 60 frames per simulated second
    # replay from the start: the picture changes while it plays ...
    page.evaluate("window.view3d.step(-100000); window.view3d.play(true)")
    seen = {pixels(page)}
    for _ in range(4):
        page.wait_for_timeout(150)
        seen.add(pixels(page))
    assert len(seen) >= 2, "the 3D view did not change while the run played"
    # ... and stops changing on pause (played again from the start, in case a slow machine saw it end)
    page.evaluate("window.view3d.step(-100000); window.view3d.play(true)")
    page.click("#run-play")
    assert page.get_attribute("body", "data-playing") == "0"
    page.wait_for_function("!window.view3d.dirty")  # the frame shown at the pause has been drawn
    # the page may still lay itself out once after the pause (a button's text changes); the view must
    # then stay as it is
    paused, paused_at = pixels(page), page.evaluate("window.view3d.index")
    assert paused_at < page.evaluate("window.view3d.frames.length") - 1, "the replay ended before the pause"
    for _ in range(10):
        page.wait_for_timeout(200)
        again = pixels(page)
        if again == paused:
            break
        paused = again
    page.wait_for_timeout(400)
    assert pixels(page) == paused, "the 3D view kept changing after the pause"
    assert page.evaluate("window.view3d.index") == paused_at, "the run went on playing after the pause"
    # scrubbing shows the frame asked for, and a step the next one
    def scrub(index: int) -> None:
        page.eval_on_selector("#run-scrub", f"(s) => {{ s.value = {index}; s.dispatchEvent(new Event('input')); }}")
        assert page.evaluate("window.view3d.index") == index

    scrub(10)
    page.wait_for_function("!window.view3d.dirty")
    early = pixels(page), page.evaluate("window.view3d.currentVertices()")
    page.click("#run-step")
    assert page.evaluate("window.view3d.index") == 11
    assert page.evaluate("window.view3d.currentVertices()") != early[1]
    scrub(40)
    page.wait_for_function("!window.view3d.dirty")
    later = pixels(page)
    assert later != early[0]
    # dragging orbits the camera
    box = page.locator("#view3d").bounding_box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(cx, cy)
    page.mouse.down()
    page.mouse.move(cx + 120, cy + 40, steps=8)
    page.mouse.up()
    page.wait_for_function("!window.view3d.dirty")
    assert pixels(page) != later, "dragging the 3D view did not change it"
    assert page.evaluate("window.view3d.index") == 40
    shot(page, "view3d_catapult", "#view3d-wrap")


def test_fold_slider_changes_the_shape_and_strain_shows_in_colour(editor):
    page, session, _, _ = editor
    if not CORPUS.is_dir():
        pytest.skip(f"the shared corpus is not at {CORPUS}")
    open_entry(page, SIMPLE_VERTEX)
    shapes = {}
    for percent in (0, 80):
        page.eval_on_selector("#fold-slider", f"(s) => {{ s.value = {percent}; s.dispatchEvent(new Event('change')); }}")
        wait_run(page)
        page.evaluate("window.view3d.step(100000)")  # the run's end: the folded shape
        shapes[percent] = page.evaluate("window.view3d.currentVertices()")
    z_range = {p: max(v[2::3]) - min(v[2::3]) for p, v in shapes.items()}
    assert z_range[0] < 0.01 < z_range[80], f"the fold slider did not fold the sheet: z ranges {z_range} m"
    # strain colours: a legend in percent, and the most strained triangle differs in colour from the least
    page.select_option("#colour-mode", "strain")
    assert page.is_visible("#strain-legend")
    legend = page.inner_text("#strain-legend")
    assert legend.count("%") == 6 and legend.startswith("0 %")
    strained, relaxed = page.evaluate("""() => {
        const v = window.view3d, s = v.frames[v.index].strain;
        const hi = s.indexOf(Math.max(...s)), lo = s.indexOf(Math.min(...s));
        const c = v.triangleColour; return [c(hi), c(lo)]; }""")
    assert strained != relaxed
    page.select_option("#colour-mode", "panels")
    assert page.is_hidden("#strain-legend")
    page.select_option("#colour-mode", "strain")
    shot(page, "fold_80_strain", "#view3d-wrap")


def test_design_slider_then_evaluate_equals_origami_evaluate(editor):
    page, session, _, _ = editor
    open_entry(page, "example:catapult")
    fill(page, "#design-fold_angle_deg-value", "130")
    assert session.doc["metadata"]["design"]["fold_angle_deg"] == 130.0
    page.select_option("#design-preset", "fast")
    page.click("#design-evaluate")
    page.wait_for_function("document.getElementById('design-result').dataset.distance !== undefined", timeout=120_000)
    shown = float(page.get_attribute("#design-result", "data-distance"))
    design = {**CATAPULT.defaults(), "fold_angle_deg": 130.0}
    cli = subprocess.run([sys.executable, "-m", "origami_ros.cli", "evaluate", "--json", "--preset", "fast",
                          "--design", *(f"{k}={v}" for k, v in design.items())],
                         capture_output=True, text=True, timeout=120, check=True)
    assert shown == json.loads(cli.stdout)["distance_m"]
    assert f"{shown:.4f}" in page.inner_text("#design-result")


def test_sweep_shows_progress_and_a_heatmap_whose_cells_load_their_design(editor):
    page, session, server, _ = editor
    open_entry(page, "example:catapult")  # the sliders follow the opened file's design
    assert page.input_value("#design-fold_angle_deg-value") == "160"
    fill(page, "#sweep-side", "2")
    page.click("#sweep-start")
    page.wait_for_selector("body[data-sweep-done]", state="attached", timeout=120_000)
    assert page.get_attribute("#sweep-progress", "value") == "4"
    cells = page.locator("#heatmap rect.cell")
    assert cells.count() == 4
    shot(page, "sweep_heatmap", "#heatmap")
    page.click("#heatmap rect.cell[data-i='1'][data-j='0']")
    idle(page)
    (theta_lo, theta_hi), (length_lo, _) = CATAPULT.bounds
    until(lambda: session.doc.get("metadata", {}).get("design") == {"fold_angle_deg": theta_hi, "arm_length_m": length_lo},
          "the clicked cell's design to load")
    assert float(page.input_value("#design-fold_angle_deg-value")) == theta_hi
