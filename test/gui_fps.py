"""Frames per second of the editor's 3D view in headless Chromium, and the screenshots of docs/editor.md.

    .venv/bin/python test/gui_fps.py --out docs/img/editor

For the catapult and for Origami Simulator's BoxPleatPyramid (from the shared corpus) it streams a
short run into the page, then lets the view draw the run's frames in a loop, one per animation
frame (each a full update of the sheet's vertices and colours plus a render), for a few seconds,
and prints the rate. The browser draws with SwiftShader (WebGL on the CPU), so the numbers are
a floor for a machine with a GPU. Not a test: nothing is asserted; the numbers go into docs/editor.md.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from gui_browser import CORPUS, browser_editor, fill, idle  # noqa: E402

BOX_PLEAT = "library0:origamisimulator/BoxPleatPyramid.fold"
BENCH_MS = 4000
# the benchmark is repeated on the same frames, as the load from other work on the machine varies
REPEATS = 3


def open_entry(page, entry_id: str, timeout_ms: int = 600_000) -> None:
    if page.is_hidden("#start-page"):
        page.click("#btn-start-page")
    page.click(f".start-card[data-entry='{entry_id}']")
    page.wait_for_selector("#start-page", state="hidden", timeout=timeout_ms)
    page.wait_for_function("window.editor.idle()", timeout=timeout_ms)


def run(page, seconds: float, preset: str, timeout_ms: int) -> dict:
    page.fill("#run-seconds", str(seconds))
    page.select_option("#run-preset", preset)
    page.click("#run-start")
    page.wait_for_function("window.view3d.done && window.view3d.run !== null", timeout=timeout_ms)
    results = [page.evaluate(f"window.view3d.benchmark({BENCH_MS})") for _ in range(REPEATS)]
    fps = sorted(r["fps"] for r in results)
    size = page.evaluate("[document.getElementById('view3d').width, document.getElementById('view3d').height]")
    return {"fps": fps, "triangles": results[0]["triangles"], "load": os.getloadavg()[0], "canvas": size}


def say(name: str, result: dict, extra: str = "") -> None:
    rates = ", ".join(f"{f:.1f}" for f in result["fps"])
    print(f"{name}: {rates} fps (median {result['fps'][len(result['fps']) // 2]:.1f}) over {BENCH_MS / 1000:g} s each, "
          f"{result['triangles']} triangles, canvas {result['canvas'][0]} x {result['canvas'][1]} px, "
          f"load average {result['load']:.1f}{extra}", flush=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/editor_fps"), help="folder for the PNGs")
    parser.add_argument("--skip-box-pleat", action="store_true", help="only the catapult (the large pattern "
                                                                      "takes minutes to load and build)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    root = Path.cwd()
    with browser_editor(root, (CORPUS,) if CORPUS.is_dir() else (), viewport=(1700, 950)) as (page, _, _, _):
        page.wait_for_function("[...document.querySelectorAll('.start-card svg')].every(s => s.dataset.lines !== undefined)",
                               timeout=600_000)
        page.screenshot(path=str(args.out / "start_page.png"))
        open_entry(page, "example:catapult")
        catapult = run(page, 2.0, "fast", 120_000)
        say("catapult", catapult)
        page.evaluate("window.view3d.step(-100000); window.view3d.step(40)")
        page.locator("#view3d-wrap").screenshot(path=str(args.out / "view3d_catapult.png"))
        page.screenshot(path=str(args.out / "editor_catapult.png"))
        page.click("#mech-tabs button[data-section='motors']")
        page.locator("aside").screenshot(path=str(args.out / "mechanism_motors.png"))
        page.click("#sec-motors-add")  # a motor carrying nothing yet: the build's problem, one line
        idle(page)
        page.eval_on_selector("aside", "(a) => { a.scrollTop = 0; }")
        page.locator("aside").screenshot(path=str(args.out / "mechanism_problem.png"))
        page.click("#btn-undo")
        idle(page)
        page.click("#mech-tabs button[data-section='profile']")
        page.locator("#mech-body").screenshot(path=str(args.out / "mechanism_profile.png"))
        page.select_option("#design-preset", "fast")
        fill(page, "#sweep-side", "4")
        page.click("#sweep-start")
        page.wait_for_selector("body[data-sweep-done]", state="attached", timeout=600_000)
        page.click("#heatmap rect.cell[data-i='1'][data-j='2']")
        idle(page)
        page.click("#design-evaluate")
        page.wait_for_function("document.getElementById('design-result').dataset.distance !== undefined",
                               timeout=120_000)
        page.locator("aside").screenshot(path=str(args.out / "explore_sweep.png"))
        if CORPUS.is_dir():
            open_entry(page, "library0:origamisimulator/simpleVertex.svg")
            page.eval_on_selector("#fold-slider", "(s) => { s.value = 80; s.dispatchEvent(new Event('change')); }")
            page.wait_for_function("window.view3d.done && window.view3d.run !== null", timeout=120_000)
            page.evaluate("window.view3d.step(100000)")
            page.locator("#view3d-wrap").screenshot(path=str(args.out / "fold_strain.png"))
        if CORPUS.is_dir() and not args.skip_box_pleat:
            start = time.perf_counter()
            open_entry(page, BOX_PLEAT)
            box = run(page, 0.05, "fast", 1_800_000)
            say("BoxPleatPyramid", box, f"; opening it, building it and 0.05 s of simulation took "
                                        f"{time.perf_counter() - start:.0f} s")
            page.locator("#view3d-wrap").screenshot(path=str(args.out / "view3d_box_pleat.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
