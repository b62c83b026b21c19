"""The experiment loop on the motors: `origami record`, `trial`, `track`, `compare`, `calibrate`
(``origami_ros.experiments``; docs/experiments.md is the walk-through)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..model.presets import PRESET_NAMES
from . import values
from ..pattern.materials import DEFAULT_FOLD_SET, FOLD_SETS


DURATION_S = values.real(0.0, 86_400.0, low_open=True)     # a day of recording at most
THROWS = values.integer(1, 1000)
PIXELS_PER_M = values.real(0.0, 1e7, low_open=True)
PIXEL_OR_METRES = values.real(-1e6, 1e6)                     # image coordinates (px) or a distance (m)
PIXEL_ROW = values.real(0.0, 1e6, low_open=True)             # row 0 is the image's top edge, never the ground
RADIUS_CM = values.real(0.0, 100.0, low_open=True)
FPS = values.real(0.0, 100_000.0, low_open=True)
NOISE_CM = values.real(0.0, 1000.0, low_open=True)


def _error(message: str) -> int:
    print(f"error: {message}", file=sys.stderr)
    return 2


def _design(entries: list[str] | None) -> dict[str, float]:
    """NAME=VALUE entries -> {name: value}; ValueError naming a malformed one."""
    out = {}
    for entry in entries or []:
        name, sep, value = entry.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise ValueError(f"--design {entry!r}: expected NAME=VALUE with a number") from None
        if not sep:
            raise ValueError(f"--design {entry!r}: expected NAME=VALUE")
    return out


def cmd_record(args: argparse.Namespace) -> int:
    if Path(args.out).exists():
        return _error(f"{args.out}: already exists (a bag needs a new folder)")
    from ..nodes import recorder

    ros = ["--ros-args", "-p", f"out:={Path(args.out).resolve()}", "-p", f"duration_s:={float(args.duration or 0.0)!r}"]
    if args.topics:
        ros += ["-p", "topics:=[" + ",".join(f"'{t}'" for t in args.topics) + "]"]
    if args.namespace:
        ros += ["-r", f"__ns:=/{args.namespace.strip('/')}"]
    return recorder.main(ros)


def _prompt_distance(index: int) -> tuple[float, str]:
    """Ask for throw ``index``'s distance until it is a distance (cm) or a tracking result."""
    from ..experiments.trial import distance_from_source

    while True:
        try:
            text = input(f"throw {index}: distance in cm (or a track.json): ")
        except EOFError:
            raise ValueError(f"throw {index}: no distance given (end of input)") from None
        try:
            return distance_from_source(text)
        except ValueError as error:
            print(f"  refused: {error}", file=sys.stderr)


def cmd_trial(args: argparse.Namespace) -> int:
    from ..experiments.session import TrialError, run_trial
    from ..experiments.trial import Trial, distance_from_source

    if args.mode == "sim" and (args.port or args.emulate):
        return _error("--port and --emulate belong to --mode hardware")
    if args.mode == "hardware" and not (args.port or args.emulate):
        return _error("--mode hardware needs --port DEVICE, or --emulate to rehearse without motors")
    try:
        design = _design(args.design)
        given = [distance_from_source(text) for text in args.distances] if args.distances is not None else None
        if given is not None and len(given) != args.throws:
            return _error(f"--distances gives {len(given)} distance(s) for --throws {args.throws}")
        trial = Trial(args.out, args.mode, args.emulate, design)
    except (ValueError, KeyError) as error:
        return _error(str(error).strip("'\""))

    def distance_for(index: int) -> tuple[float, str]:
        if given is not None:
            return given[len(trial.record.throws) - first]
        return _prompt_distance(index)

    first = len(trial.record.throws)
    print(f"trial in {args.out}: {args.mode}{' (emulated)' if args.emulate else ''}, design {dict(trial.record.design)}, "
          f"{first} throws kept, {args.throws} to go", flush=True)
    try:
        run_trial(trial, args.throws, distance_for, port=args.port, preset=args.preset, namespace=args.namespace)
    except TrialError as error:
        print(f"error: {error} ({len(trial.record.throws)} throws kept in {args.out})", file=sys.stderr)
        return 1
    except ValueError as error:
        return _error(f"{error} ({len(trial.record.throws)} throws kept in {args.out})")
    except KeyboardInterrupt:
        print(f"interrupted: {len(trial.record.throws)} throws kept in {args.out}", file=sys.stderr)
        return 130
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from ..experiments.calibrate import load_physics
    from ..experiments.compare import compare_trials, write_comparison

    try:
        physics = load_physics(args.physics) if args.physics else None
        comparison, traces = compare_trials(args.trials, args.preset, args.fold_set, physics)
    except ValueError as error:
        return _error(str(error))
    report = write_comparison(comparison, traces, args.out)
    print(report.read_text().split("\n![")[0].rstrip())
    print(f"\nwrote {report}, {report.with_name('comparison.json')}, horn_angles.png, distances.png")
    return 0


def cmd_calibrate(args: argparse.Namespace) -> int:
    from ..experiments.calibrate import calibrate, observations_from_trials, write_calibration

    names = [n.strip() for n in args.params.split(",") if n.strip()]
    try:
        observations = observations_from_trials(args.trials)
        noise = args.noise_cm / 100.0 if args.noise_cm is not None else None
        result = calibrate(observations, names, preset=args.preset, fold_set=args.fold_set,
                           generations=args.generations, popsize=args.popsize, noise_m=noise,
                           callback=lambda g: print(f"generation {g.generation}: chi-square "
                                                    f"{-g.best.score:.3f}", flush=True))
    except ValueError as error:
        return _error(str(error))
    report = write_calibration(result, args.out)
    print(report.read_text().rstrip())
    print(f"\nwrote {report}, {report.with_name('calibration.json')}, {report.with_name('calibrated.yaml')}")
    return 0


def _rgb(text: str) -> tuple[int, int, int]:
    parts = text.split(",")
    try:
        rgb = tuple(int(v) for v in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected R,G,B (0..255 each), got {values.shorten(text)!r}") from None
    if len(rgb) != 3 or not all(0 <= v <= 255 for v in rgb):
        raise argparse.ArgumentTypeError(f"expected R,G,B (0..255 each), got {values.shorten(text)!r}")
    return rgb  # type: ignore[return-value]


def cmd_track(args: argparse.Namespace) -> int:
    from ..experiments.track import scale_from_two_points, track_video, write_track

    try:
        scale = args.scale if args.scale is not None else scale_from_two_points(*args.two_points)
        result = track_video(args.video, scale, color_rgb=args.color, sphere_radius_m=args.radius_cm / 100.0,
                             fps=args.fps, ground_y_px=args.ground_y,
                             origin_px=tuple(args.origin_px) if args.origin_px else None)
    except ValueError as error:
        return _error(str(error))
    path = write_track(result, args.out)

    def show(value, unit: str, factor: float = 1.0, digits: int = 3) -> str:
        return "not measured" if value is None else f"{factor * value:.{digits}g} {unit}"

    print(f"{result.video}: {result.frames} frames at {result.fps:g} fps, sphere tracked in {len(result.times_s)}, "
          f"{result.flight_frames} in free flight")
    print(f"launch speed     {show(result.launch_speed_m_s, 'm/s')}")
    print(f"launch angle     {show(result.launch_angle_deg, 'deg')} above horizontal")
    print(f"landing distance {show(result.landing_distance_m, 'cm', 100.0, 4)}")
    for line in result.refusals:
        print(f"refused: {line}")
    for line in result.notes:
        print(f"note: {line}")
    print(f"wrote {path} and {path.with_name('overlay.png')}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add the experiment commands to the ``origami`` parser."""
    p = sub.add_parser("record", help="record topics into a rosbag2 bag (MCAP storage), as a node")
    p.add_argument("out", help="the bag folder (must not exist yet)")
    p.add_argument("--topics", nargs="+", metavar="TOPIC", help="the topics to record (default: every topic)")
    p.add_argument("--duration", type=DURATION_S, metavar="S", help="stop after S s (default: at Ctrl-C)")
    p.add_argument("--namespace", help="the namespace relative topic names resolve in")
    p.set_defaults(func=cmd_record)

    p = sub.add_parser("trial", help="throw one design N times on the motors (or the sim), recording each throw")
    p.add_argument("--mode", choices=("sim", "hardware"), required=True)
    p.add_argument("--emulate", action="store_true", help="hardware: a Protocol 2.0 emulator instead of motors")
    p.add_argument("--port", help="hardware: the serial device of the U2D2 (e.g. /dev/ttyUSB0)")
    p.add_argument("--design", nargs="+", metavar="NAME=VALUE",
                   help="the catapult's parameters (fold_angle_deg=115.5 arm_length_m=0.102); default: the registry's")
    p.add_argument("--throws", type=THROWS, default=3, metavar="N", help="throws in this run (default: 3)")
    p.add_argument("--distances", nargs="+", metavar="CM|TRACK.JSON",
                   help="each throw's distance in cm, or `origami track`'s output (default: asked after each throw)")
    p.add_argument("--out", required=True, help="the trial's folder (an existing trial of the same setup goes on)")
    p.add_argument("--preset", choices=PRESET_NAMES, help="sim: the accuracy preset")
    p.add_argument("--namespace", help="a namespace for the node set")
    p.set_defaults(func=cmd_trial)

    p = sub.add_parser("compare", help="the simulated-against-real table of trials, with rank agreement and plots")
    p.add_argument("trials", nargs="+", metavar="TRIAL_DIR", help="trial folders (one design each)")
    p.add_argument("--out", required=True, help="folder for report.md, comparison.json and the PNGs")
    p.add_argument("--preset", choices=PRESET_NAMES, default="default", help="the simulation's accuracy preset")
    p.add_argument("--fold-set", choices=FOLD_SETS, default=DEFAULT_FOLD_SET,
                   help="how far the folds have set in the mounted pose (default: %(default)s)")
    p.add_argument("--physics", metavar="CALIBRATED.YAML", help="simulate with the values of `origami calibrate`")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("track", help="measure a throw from a side video: trajectory, launch, landing distance")
    p.add_argument("video")
    scale = p.add_mutually_exclusive_group(required=True)
    scale.add_argument("--scale", type=PIXELS_PER_M, metavar="PIXELS_PER_M", help="the throw plane's scale")
    scale.add_argument("--two-points", type=PIXEL_OR_METRES, nargs=5, metavar=("U1", "V1", "U2", "V2", "METRES"),
                       help="two image points (pixels) a known distance apart in the throw's plane")
    p.add_argument("--color", type=_rgb, default=(26, 204, 51), metavar="R,G,B",
                   help="the sphere's colour in the video (default: the green of the rendered test videos)")
    p.add_argument("--radius-cm", type=RADIUS_CM, default=1.0, help="the sphere's radius (default: the paper's 1 cm)")
    p.add_argument("--fps", type=FPS, help="frames per second (default: what the video says)")
    p.add_argument("--ground-y", type=PIXEL_ROW, metavar="ROW", help="the image row of the ground in the throw's plane")
    p.add_argument("--origin-px", type=PIXEL_OR_METRES, nargs=2, metavar=("U", "V"),
                   help="where distances count from, e.g. the sphere's start or the tape's zero")
    p.add_argument("--out", default="track", help="folder for track.json and overlay.png (default: ./track)")
    p.set_defaults(func=cmd_track)

    from ..experiments.physics import PARAMETERS

    p = sub.add_parser("calibrate", help="fit physical parameters to trials' throws with CMA-ES, within their bounds")
    p.add_argument("trials", nargs="+", metavar="TRIAL_DIR", help="trial folders (one design each)")
    p.add_argument("--params", required=True, metavar="NAME[,NAME...]",
                   help=f"the parameters to fit: {', '.join(PARAMETERS)}")
    p.add_argument("--out", required=True, help="folder for report.md, calibration.json and calibrated.yaml")
    p.add_argument("--preset", choices=PRESET_NAMES, default="default", help="the simulation's accuracy preset")
    p.add_argument("--fold-set", choices=FOLD_SETS, default=DEFAULT_FOLD_SET,
                   help="how far the folds have set in the mounted pose (default: %(default)s)")
    p.add_argument("--generations", type=values.GENERATIONS, default=10, help="CMA-ES generations after the start (default: 10)")
    p.add_argument("--popsize", type=values.POPSIZE, help="candidates per generation (default: cma's)")
    p.add_argument("--noise-cm", type=NOISE_CM, metavar="CM",
                   help="per-throw noise (default: the throws' pooled standard deviation, or 2 cm with single throws)")
    p.set_defaults(func=cmd_calibrate)
