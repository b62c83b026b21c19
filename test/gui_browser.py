"""Shared set-up of the editor's browser tests: one server and one headless Chromium per test module.

Needs Debian's chromium at /usr/bin/chromium and the Playwright client (requirements.txt). Under CI
(CI=true) a browser that cannot start fails the tests; elsewhere they skip and say why.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
import time
from pathlib import Path

import pytest

from origami_ros.gui.server import serve_in_thread
from origami_ros.gui.session import EditorSession

CHROMIUM = "/usr/bin/chromium"
# SwiftShader gives headless Chromium WebGL 2 without a GPU (Chromium falls back to it by itself
# with --disable-gpu as well; naming it keeps that from depending on the fallback)
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                 "--disable-quic", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]
SHOTS = Path(__file__).resolve().parent.parent / "results" / "gui_screenshots"
CORPUS = Path(__file__).resolve().parents[1].parent / "shared" / "corpus"
WAIT_MS = 15_000


def unavailable(reason: str):
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(f"the GUI browser tests cannot run under CI: {reason}")
    pytest.skip(f"GUI browser tests skipped: {reason}")


@contextlib.contextmanager
def browser_editor(root: Path, library: tuple[Path, ...] = (), viewport=(1600, 950)):
    """(page, session, server, errors): an editor server on a free port and a page on it; both stopped after."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as error:
        unavailable(f"the Playwright client is not installed ({error}); pip install -r requirements.txt")
    if not Path(CHROMIUM).exists():
        unavailable(f"{CHROMIUM} is missing; apt-get install chromium")
    SHOTS.mkdir(parents=True, exist_ok=True)
    session = EditorSession()
    server, thread = serve_in_thread(session, 0, root=root, library=library)
    profile = tempfile.mkdtemp(prefix="origami-gui-chromium-")
    playwright = context = None
    try:
        try:
            playwright = sync_playwright().start()
            context = playwright.chromium.launch_persistent_context(
                profile, executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS,
                viewport={"width": viewport[0], "height": viewport[1]}, timeout=30_000)
        except Exception as error:  # noqa: BLE001 (any launch failure means: no browser here)
            unavailable(f"headless Chromium did not start: {error}")
        context.set_default_timeout(WAIT_MS)
        page = context.new_page()
        errors: list[str] = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(server.url)
        page.wait_for_selector("body[data-ready='1']", state="attached")
        yield page, session, server, errors
        assert not errors, f"the page raised: {errors}"
    finally:
        if context is not None:
            context.close()
        if playwright is not None:
            playwright.stop()
        for job in (server.run_job, server.sweep_job):
            if job is not None:
                job.cancel()
        server.shutdown()
        server.server_close()
        thread.join(timeout=5)
        shutil.rmtree(profile, ignore_errors=True)


def idle(page) -> None:
    page.wait_for_function("window.editor && window.editor.idle()", timeout=WAIT_MS)


def click_at(page, x: float, y: float) -> None:
    """A real mouse click on the canvas at world point (x, y) m."""
    px, py = page.evaluate("([x, y]) => window.editor.worldToPage(x, y)", [x, y])
    page.mouse.click(px, py)
    idle(page)


def tool(page, name: str) -> None:
    page.click(f"button[data-tool='{name}']")


def fill(page, selector: str, value: str) -> None:
    """Type into a field and press Enter (commits it), then wait for the server."""
    page.fill(selector, value)
    page.press(selector, "Enter")
    idle(page)


def shot(page, name: str, selector: str | None = None) -> Path:
    path = SHOTS / f"{name}.png"
    (page.locator(selector) if selector else page).screenshot(path=str(path))
    return path


def wait_run(page, timeout_ms: int = 120_000) -> None:
    """Wait until the 3D view's run has finished streaming."""
    page.wait_for_function("window.view3d && window.view3d.done && window.view3d.run !== null", timeout=timeout_ms)


def until(predicate, what: str, timeout_s: float = WAIT_MS / 1000) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)
