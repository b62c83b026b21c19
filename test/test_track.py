"""`origami track` on videos rendered from our own simulation from a side camera, with a known scale
and known truth: landing distance within 1 cm and launch speed within 5 % at 60 and 240 frames per
second, and the robustness cases (motion blur at 60 fps, a cluttered background with look-alikes,
a sphere that leaves the frame) each with a clear result or refusal."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from origami_ros.experiments.synthetic_video import SPHERE_RGB_255, VideoSpec, render_throw_videos
from origami_ros.experiments.track import track_video, write_track
from origami_ros.experiments.trial import distance_from_source
from ros_harness import REPO

DESIGN = {"fold_angle_deg": 160.0, "arm_length_m": 0.18}
CASES = {"60": dict(fps=60), "240": dict(fps=240), "blur60": dict(fps=60, blur=True),
         "clutter60": dict(fps=60, clutter=True), "leaving120": dict(fps=120, lookat_shift_m=-0.08)}


@pytest.fixture(scope="module")
def videos(tmp_path_factory):
    folder = tmp_path_factory.mktemp("videos")
    specs = [VideoSpec(folder / f"{name}.avi", **kw) for name, kw in CASES.items()]
    return dict(zip(CASES, render_throw_videos(DESIGN, specs, preset="fast")))


def tracked(video, **options):
    options.setdefault("ground_y_px", video.ground_y_px)
    options.setdefault("origin_px", video.start_px)
    return track_video(video.path, video.pixels_per_m, color_rgb=SPHERE_RGB_255, **options)


@pytest.mark.parametrize("name", ["60", "240", "blur60", "clutter60"])
def test_landing_within_1_cm_and_launch_speed_within_5_percent(videos, name):
    video = videos[name]
    truth = video.truth
    result = tracked(video)
    assert not result.refusals, result.refusals
    assert result.landing_distance_m == pytest.approx(truth.distance_m, abs=0.01)
    assert result.launch_speed_m_s == pytest.approx(truth.launch_speed_m_s, rel=0.05)
    assert result.launch_angle_deg == pytest.approx(truth.launch_angle_deg, abs=5.0)
    # the release is placed within two frames of the simulation's last contact with the sheet
    assert abs(result.release_s + video.video_start_s - truth.release_s) <= 2.0 / video.fps


def test_the_ground_is_found_where_the_sphere_rolls_when_not_given(videos):
    video = videos["240"]
    result = tracked(video, ground_y_px=None)
    assert any("ground from the sphere rolling" in note for note in result.notes)
    assert result.landing_distance_m == pytest.approx(video.truth.distance_m, abs=0.01)


def test_a_sphere_leaving_the_frame_keeps_its_launch_and_refuses_its_landing(videos):
    video = videos["leaving120"]
    result = tracked(video)
    assert result.landing_distance_m is None
    assert "left the frame before it landed" in result.refusal
    assert result.launch_speed_m_s == pytest.approx(video.truth.launch_speed_m_s, rel=0.1)


def test_a_colour_that_is_not_there_is_refused(videos):
    video = videos["60"]
    result = track_video(video.path, video.pixels_per_m, color_rgb=(230, 20, 200))
    assert result.landing_distance_m is None and "no moving sphere" in result.refusal


def test_the_command_writes_what_a_trial_takes_as_a_distance(videos, tmp_path):
    video = videos["240"]
    u, v = video.start_px
    # two points 10 cm apart in the throw's plane give the scale, as two tape marks would
    two = [str(u), str(v), str(u + 0.1 * video.pixels_per_m), str(v), "0.1"]
    done = subprocess.run([sys.executable, "-m", "origami_ros.cli", "track", str(video.path), "--two-points", *two,
                           "--ground-y", str(video.ground_y_px), "--origin-px", str(u), str(v), "--out",
                           str(tmp_path / "track")], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    data = json.loads((tmp_path / "track" / "track.json").read_text())
    assert data["landing_distance_m"] == pytest.approx(video.truth.distance_m, abs=0.01)
    assert (tmp_path / "track" / "overlay.png").stat().st_size > 1000
    distance, source = distance_from_source(str(tmp_path / "track"))
    assert distance == pytest.approx(data["landing_distance_m"]) and source.startswith("track:")
    write_track(tracked(videos["leaving120"]), tmp_path / "left")
    with pytest.raises(ValueError, match="left the frame"):
        distance_from_source(str(tmp_path / "left" / "track.json"))
