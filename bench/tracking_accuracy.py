"""Accuracy of `origami track` on side-camera videos rendered from our simulation, against its truth.

    MUJOCO_GL=egl .venv/bin/python bench/tracking_accuracy.py [--preset default] [--out DIR]

Three designs inside the band that throws (docs/catapult_study.md), each filmed at 60 and 240 fps, and
the robustness cases on the first: motion blur at 60 fps, a cluttered background with look-alike
spheres at 60 fps, the camera aimed so that the sphere leaves the frame (120 fps). The scale, the
ground row and the sphere's start are the camera's (known exactly for the throw's plane). Prints a
Markdown table of errors against the goals (landing within 1 cm, launch speed within 5 %) and
writes the videos' overlays to --out.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from origami_ros.experiments.synthetic_video import SPHERE_RGB_255, VideoSpec, render_throw_videos
from origami_ros.experiments.track import track_video, write_track

DESIGNS = [(160.0, 0.18), (157.0, 0.15), (158.5, 0.13)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--preset", default="default")
    parser.add_argument("--out", default="results/tracking_accuracy")
    args = parser.parse_args()
    out = Path(args.out)
    rows = []
    start = time.perf_counter()
    for n, (theta, length) in enumerate(DESIGNS):
        design = {"fold_angle_deg": theta, "arm_length_m": length}
        cases = {"60 fps": dict(fps=60), "240 fps": dict(fps=240)}
        if n == 0:
            cases.update({"60 fps, motion blur": dict(fps=60, blur=True),
                          "60 fps, clutter": dict(fps=60, clutter=True),
                          "120 fps, leaves the frame": dict(fps=120, lookat_shift_m=-0.08)})
        tag = f"theta{theta:g}_l{100 * length:g}"
        specs = [VideoSpec(out / f"{tag}_{name.replace(' ', '').replace(',', '_')}.avi", **kw)
                 for name, kw in cases.items()]
        for name, video in zip(cases, render_throw_videos(design, specs, preset=args.preset)):
            result = track_video(video.path, video.pixels_per_m, color_rgb=SPHERE_RGB_255,
                                 ground_y_px=video.ground_y_px, origin_px=video.start_px)
            write_track(result, video.path.with_suffix(""))
            truth = video.truth
            landing = ("refused" if result.landing_distance_m is None
                       else f"{100 * (result.landing_distance_m - truth.distance_m):+.2f}")
            speed = ("refused" if result.launch_speed_m_s is None
                     else f"{100 * (result.launch_speed_m_s / truth.launch_speed_m_s - 1):+.1f}")
            rows.append(f"| theta {theta:g} deg, l {100 * length:g} cm | {name} | {100 * truth.distance_m:.2f} | "
                        f"{landing} | {truth.launch_speed_m_s:.3f} | {speed} | {result.flight_frames} | "
                        f"{result.refusal or '-'} |")
    print(f"rendered and tracked in {time.perf_counter() - start:.0f} s (preset {args.preset})\n")
    print("| design | video | true distance (cm) | landing error (cm) | true launch speed (m/s) | "
          "speed error (%) | flight frames | refusal |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
