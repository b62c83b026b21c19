"""Every section of a pattern edited in the page (headless Chromium), and the catapult built from scratch.

The from-scratch test builds patterns/catapult.yaml by clicks and typing only (key points, lines,
panels, both motors, the profile preset, the sphere, material, creases and the task), saves it, and
checks that the saved file throws the sphere as far as the shipped one: within 1 %, both at the
cheapest accuracy preset.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from gui_browser import browser_editor, click_at, fill, idle, shot, tool
from origami_ros.gui.session import check_document
from origami_ros.pattern import load_pattern
from origami_ros.resources import patterns_dir

pytestmark = pytest.mark.timeout(300)
# The cheapest accuracy preset (model.presets): both sides of the throw comparison use it.
CHEAPEST = "fast"


@pytest.fixture(scope="module")
def editor(tmp_path_factory):
    with browser_editor(tmp_path_factory.getbasetemp(), viewport=(1900, 1000)) as handles:
        page = handles[0]
        page.click("#start-blank")
        yield handles


def tab(page, section: str) -> None:
    page.click(f"#mech-tabs button[data-section='{section}']")


def shown_problems(page) -> list[str]:
    return page.eval_on_selector_all("#problems li.problem", "items => items.map(li => li.textContent)")


def build_problems(session) -> list[str]:
    """What `origami build` says about the document, one line each (the editor's check runs the same code)."""
    return [p["text"] for p in check_document(session.doc).problems]


def test_every_section_is_edited_in_the_page_with_the_build_problems(editor):
    page, session, _, _ = editor
    page.select_option("#example", "two_panel_fold")
    idle(page)
    assert session.doc["name"] == "two_panel_fold"

    tab(page, "actuators")
    fill(page, "#sec-actuators-0-kp", "35")
    assert session.doc["actuators"][0]["kp"] == 35.0

    tab(page, "motors")
    page.click("#sec-motors-add")
    idle(page)
    assert shown_problems(page) == build_problems(session)
    assert any("motor 'motor1'" in p and "at least one key point" in p for p in shown_problems(page))
    # a key point fixed to the horn by picking the motor in its inspector
    tool(page, "select")
    click_at(page, 0.2, 0.0)
    page.select_option("[data-field='kp-carrier']", "motor1")
    idle(page)
    assert session.doc["motors"][0]["carries"] == ["e"] and session.doc["key_points"][4]["axes"] == []
    assert [a["name"] for a in session.doc["actuators"]] == ["lift_f"]  # e's actuator went with its axes
    page.click("#btn-undo")
    idle(page)
    assert session.doc["motors"][0]["carries"] == [] and len(session.doc["actuators"]) == 2
    fill(page, "#sec-motors-0-carries", "f, nowhere")
    assert "motor 'motor1': carries unknown key point 'nowhere'" in shown_problems(page)
    page.select_option("#sec-motors-0-model", "ideal")
    idle(page)
    assert session.doc["motors"][0]["model"] == "ideal"
    page.click("#sec-motors-0-delete")
    idle(page)
    assert "motors" not in session.doc

    tab(page, "merge")
    page.click("#sec-merge-add")
    idle(page)
    fill(page, "#sec-merge-0", "e, f")
    assert session.doc["merge"] == [["e", "f"]]
    assert shown_problems(page) == build_problems(session)
    fill(page, "#sec-merge-0", "")
    assert "merge" not in session.doc

    tab(page, "material")
    page.select_option("#sec-material-preset", "petg_prototype")
    idle(page)
    assert session.doc["material"]["young"] == 2.0e9
    fill(page, "#sec-material-young", "soft")
    assert shown_problems(page) == build_problems(session)
    assert any(p.startswith("material.young: expected a number, got 'soft'") for p in shown_problems(page))
    fill(page, "#sec-material-young", "3e9")
    assert session.doc["material"]["young"] == 3.0e9 and "preset" not in session.doc["material"]

    tab(page, "creases")
    fill(page, "#sec-creases-stiffness", "0.25")
    assert session.doc["creases"]["stiffness"] == 0.25

    # crease mechanics per line: the valley b-c
    tool(page, "select")
    click_at(page, 0.1, 0.05)
    fill(page, "[data-field='line-target_angle_deg']", "90")
    fill(page, "[data-field='line-damping']", "0.001")
    assert session.doc["lines"][1]["target_angle_deg"] == 90.0 and session.doc["lines"][1]["damping"] == 0.001
    fill(page, "[data-field='line-target_angle_deg']", "200")
    assert "target_angle_deg: fold angles lie in [-180, 180] deg" in page.inner_text("#status")

    # a mechanical stop on key point e's z slide
    click_at(page, 0.2, 0.0)
    fill(page, "[data-field='kp-limit-z']", "0, 0.05")
    assert session.doc["key_points"][4]["limits"] == {"z": [0.0, 0.05]}

    tab(page, "simulation")
    page.select_option("#sec-simulation-preset", "accurate")
    idle(page)
    fill(page, "#sec-simulation-timestep", "-1")
    assert session.doc["simulation"] == {"preset": "accurate", "timestep": -1}
    assert any(p.startswith("simulation.timestep") for p in shown_problems(page))
    assert shown_problems(page) == build_problems(session)
    fill(page, "#sec-simulation-timestep", "")
    assert session.doc["simulation"] == {"preset": "accurate"}

    tab(page, "objects")
    fill(page, "#sec-objects-0-mass", "0.002")
    assert session.doc["objects"][0]["mass"] == 0.002

    tab(page, "task")
    page.select_option("#sec-task-kind", "lift")
    idle(page)
    fill(page, "#sec-task-seconds", "1.5")
    assert session.doc["task"] == {"kind": "lift", "object": "ball", "seconds": 1.5}

    tab(page, "effects")
    page.uncheck("#sec-effects-gravity")
    idle(page)
    page.check("#sec-effects-contacts input[data-pair='object-ground']")
    idle(page)
    assert session.doc["effects"] == {"gravity": False, "contacts": ["object-ground"]}

    tab(page, "profile")
    page.click("#sec-profile-add")
    idle(page)
    assert len(session.doc["profile"]) == 4
    fill(page, "#sec-profile-3-lift_e", "0.05")
    assert session.doc["profile"][3]["targets"]["lift_e"] == 0.05
    fill(page, "#sec-profile-3-t", "1.0")  # before the keyframe at 1.3 s: the build says so
    assert any(p.startswith("profile[3].t: keyframe times must increase") for p in shown_problems(page))
    assert shown_problems(page) == build_problems(session)
    shot(page, "mechanism_profile")
    page.click("button#btn-undo")
    idle(page)
    assert session.doc["profile"][3]["t"] == 1.8


# ----------------------------------------------------------------------- the catapult from scratch
def _catapult() -> dict:
    return yaml.safe_load((patterns_dir() / "catapult.yaml").read_text())


def _throw(pattern) -> float:
    from origami_ros.sim import Simulation, run_episode

    report = run_episode(Simulation.from_preset(pattern, CHEAPEST), until_decided=True)
    assert report.stable and report.metrics.launched, report.summary()
    return report.metrics.distance_m


def _numbers(values) -> str:
    return ", ".join(repr(float(v)) for v in values)


def test_the_catapult_built_from_scratch_throws_like_the_shipped_one(editor, tmp_path):
    page, session, _, _ = editor
    ref = _catapult()
    page.click("#btn-new")
    idle(page)
    fill(page, "#pattern-name", "catapult")

    # key points: a click each on a free spot, then the exact values typed into the inspector
    tool(page, "keypoint")
    for i, kp in enumerate(ref["key_points"]):
        click_at(page, -0.04 + 0.02 * i, 0.24)
        fill(page, "[data-field='kp-name']", kp["name"])
        fill(page, "[data-field='kp-x']", repr(kp["x"]))
        fill(page, "[data-field='kp-y']", repr(kp["y"]))
        if "position" in kp:
            fill(page, "[data-field='kp-position']", _numbers(kp["position"]))
        elif "z" in kp:
            fill(page, "[data-field='kp-z']", repr(kp["z"]))
        for axis in "xyz":
            if axis not in kp["axes"]:
                page.uncheck(f"#inspector input[data-axis='{axis}']")
                idle(page)
    assert [k["name"] for k in session.doc["key_points"]] == [k["name"] for k in ref["key_points"]]
    page.click("#btn-fit")
    flat = {k["name"]: (k["x"], k["y"]) for k in ref["key_points"]}

    # lines, each by two clicks with its kind picked first
    tool(page, "line")
    for ln in ref["lines"]:
        style = ln.get("assignment", "boundary")
        page.check(f"input[name='line-style'][value='{style}']")
        click_at(page, *flat[ln["from"]])
        click_at(page, *flat[ln["to"]])
        page.keyboard.press("Escape")
    assert len(session.doc["lines"]) == len(ref["lines"])

    # panels: a click inside each region, snapping off (the wings are narrow); then their names
    page.select_option("#snap", "0")
    for panel in ref["panels"]:
        corners = np.array([flat[k] for k in panel["key_points"]])
        tool(page, "panel")
        click_at(page, *corners.mean(axis=0))
        fill(page, "[data-field='panel-name']", panel["name"])
    assert [p["name"] for p in session.doc["panels"]] == [p["name"] for p in ref["panels"]]

    # the sphere
    tool(page, "sphere")
    click_at(page, 0.03, -0.05)  # anywhere on screen: its exact start is typed next
    fill(page, "[data-field='obj-name']", "ball")
    for i, v in enumerate(ref["objects"][0]["position"]):
        fill(page, f"[data-field='obj-pos-{i}']", repr(v))

    # both motors, in the Mechanism panel (their model, gains and speeds start at the catapult's)
    tab(page, "motors")
    for i, motor in enumerate(ref["motors"]):
        page.click("#sec-motors-add")
        idle(page)
        for key in ("name", "pivot", "axis", "carries", "range_deg"):
            value = motor[key]
            typed = ", ".join(value) if key == "carries" else _numbers(value) if isinstance(value, list) else value
            fill(page, f"#sec-motors-{i}-{key}", typed)
        page.select_option(f"#sec-motors-{i}-model", motor["model"])
        idle(page)
    tab(page, "profile")
    page.click("#profile-preset-catapult_throw")
    idle(page)
    tab(page, "material")
    for key, value in ref["material"].items():
        fill(page, f"#sec-material-{key}", repr(value))
    tab(page, "creases")
    for key, value in ref["creases"].items():
        fill(page, f"#sec-creases-{key}", repr(value))
    tab(page, "task")
    page.select_option("#sec-task-kind", ref["task"]["kind"])
    idle(page)
    fill(page, "#sec-task-object", ref["task"]["object"])
    fill(page, "#sec-task-seconds", repr(ref["task"]["seconds"]))
    page.check("#sec-task-settled_start")
    idle(page)
    assert shown_problems(page) == [], shown_problems(page)
    shot(page, "catapult_from_scratch")

    saved = tmp_path / "my_catapult.yaml"
    page.fill("#file-path", str(saved))
    page.click("#btn-save")
    idle(page)
    assert "saved" in page.inner_text("#status")
    mine, shipped = load_pattern(saved), load_pattern(patterns_dir() / "catapult.yaml")
    assert mine.profile == shipped.profile and mine.motors == shipped.motors and mine.task == shipped.task
    distance, reference = _throw(mine), _throw(shipped)
    print(f"the catapult built in the page throws {distance:.5f} m, the shipped file {reference:.5f} m")
    assert math.isclose(distance, reference, rel_tol=0.01), f"{distance} m against the shipped {reference} m"
