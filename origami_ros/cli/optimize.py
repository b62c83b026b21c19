"""`origami evaluate`, `sweep`, `optimize`, `report` and `study`: the catapult study (``origami_ros.optimize``)."""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

from . import values

DEFAULT_OUT = "results/study"
# a ROS namespace: name tokens (a letter or _ first) separated by /
_NAMESPACE = re.compile(r"/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*/?")


def _check_via_ros(args: argparse.Namespace) -> str | None:
    """What is wrong with the --via-ros options (one line), or None."""
    from ..pattern.materials import DEFAULT_FOLD_SET

    if not args.via_ros:
        return "error: --sim-nodes and --namespaces go with --via-ros" \
            if args.namespaces or args.sim_nodes is not None else None
    if args.fold_set != DEFAULT_FOLD_SET:
        return (f"error: --fold-set {args.fold_set}: with --via-ros the sim nodes' own catapult sets the folds "
                f"({DEFAULT_FOLD_SET}); run without --via-ros")
    for text in args.namespaces:
        if not _NAMESPACE.fullmatch(text):
            return (f"error: --namespaces: '{values.shorten(text)}' is not a ROS namespace (name tokens of letters, "
                    f"digits and _, not starting with a digit, separated by /)")
    from ..nodes.optimize_via_ros import all_namespaces

    try:
        all_namespaces(_sim_nodes(args), args.namespaces)
    except ValueError as error:
        return f"error: {error}"
    return None


def _sim_nodes(args: argparse.Namespace) -> int:
    """--sim-nodes, by default 2 without --namespaces and 0 with them."""
    return args.sim_nodes if args.sim_nodes is not None else (0 if args.namespaces else 2)


def _grid(text: str):
    from ..optimize.sweep import Grid

    try:
        grid = Grid.parse(text)
    except ValueError as error:  # its message quotes the word: cut a long one short
        raise argparse.ArgumentTypeError(str(error).replace(text, values.shorten(text))) from None
    if max(grid.n_theta, grid.n_length) > values.GRID_VALUES_MAX or grid.size > values.GRID_SIZE_MAX:
        raise argparse.ArgumentTypeError(f"a grid has at most {values.GRID_VALUES_MAX} values per parameter and "
                                         f"{values.GRID_SIZE_MAX} designs, got '{values.shorten(text)}'")
    return grid


def _preset(text: str) -> str:
    from ..model.presets import PRESET_NAMES

    if text not in PRESET_NAMES:
        raise argparse.ArgumentTypeError(f"unknown preset '{text}'; known: {', '.join(PRESET_NAMES)}")
    return text


def _bins(text: str) -> tuple[int, int]:
    g = _grid(text)
    return g.n_theta, g.n_length


class _Design(argparse.Action):
    """``--design NAME=VALUE ...``: every parameter of the catapult family once, each in its range
    (names, units and ranges from the design registry); anything else is argparse's one-line error."""

    def __call__(self, parser, namespace, words, option_string=None) -> None:
        from ..designs.registry import design_family

        family = design_family("catapult")
        design: dict[str, float] = {}
        for word in words:
            name, equals, text = word.partition("=")
            if not equals or not name:
                parser.error(f"argument --design: expected NAME=VALUE, got '{values.shorten(word)}'")
            try:
                value: object = float(text)
            except ValueError:  # the registry's check names what it got
                value = values.shorten(text)
            # an unknown name or a value outside its range: the registry's reason, naming the parameter
            reason = family.problem(values.shorten(name), value)
            if reason:
                parser.error(f"argument --design: {reason}")
            if name in design:
                parser.error(f"argument --design: {name} is given twice")
            design[name] = float(value)
        missing = [n for n in family.names if n not in design]
        if missing:
            parser.error(f"argument --design: missing {', '.join(missing)} (give each of {', '.join(family.names)})")
        setattr(namespace, self.dest, design)


def _jsonable(value):
    """A non-finite float as JSON null (what the sim node's ``evaluate`` writes), else the value."""
    return None if isinstance(value, float) and not math.isfinite(value) else value


def cmd_evaluate(args: argparse.Namespace) -> int:
    from ..optimize.objective import evaluate

    # the very call the sweep makes for each design (optimize.sweep), so the numbers are the same
    result = evaluate(**args.design, preset=args.preset, fold_set=args.fold_set, all_effects=args.all_effects)
    if args.json:
        print(json.dumps({k: _jsonable(v) for k, v in result.to_dict().items()}))
        return 0
    design = " ".join(f"{name}={value:g}" for name, value in args.design.items())
    outcome = f"distance {result.distance_m:.4f} m" + (f" (failed: {result.error})" if result.error else "")
    print(f"catapult {design} at preset {result.preset}, fold set {result.fold_set}: {outcome}; stable {'yes' if result.stable else 'no'}, "
          f"launched {'yes' if result.launched else 'no'}, {result.sim_time_s:.3f} s simulated in "
          f"{result.wall_time_s:.2f} s")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    problem = _check_via_ros(args)
    if problem:
        print(problem, file=sys.stderr)
        return 2
    if args.via_ros:
        # the ROS shell lives in nodes/; imported only when asked, so the other commands need no rclpy
        from ..nodes.optimize_via_ros import sweep_via_ros

        result = sweep_via_ros(args.out, args.grid, preset=args.preset, sim_nodes=_sim_nodes(args),
                               namespaces=args.namespaces, restart=args.restart)
    else:
        from ..optimize.sweep import run_sweep

        result = run_sweep(args.out, args.grid, preset=args.preset, workers=args.workers, restart=args.restart,
                           fold_set=args.fold_set)
    rate = result.evaluated / result.wall_time_s if result.wall_time_s > 0 else float("nan")
    print(f"sweep {result.grid} at preset {result.preset}: {result.evaluated} designs evaluated "
          f"({result.skipped} already done) in {result.wall_time_s:.1f} s ({rate:.1f} designs/s) -> {result.csv_path}")
    return 0


def cmd_optimize(args: argparse.Namespace) -> int:
    problem = _check_via_ros(args)
    if problem:
        print(problem, file=sys.stderr)
        return 2
    if args.via_ros:
        # the ROS shell lives in nodes/; imported only when asked, so the other commands need no rclpy
        from ..nodes.optimize_via_ros import optimize_via_ros

        if args.restart:
            from ..optimize.resume import exclusive_folder, remove_outputs
            from ..optimize.runs import CHECKPOINT_DIR, OPTIMIZE_JSON

            with exclusive_folder(Path(args.out)):
                remove_outputs(Path(args.out), (OPTIMIZE_JSON, CHECKPOINT_DIR))

        result = optimize_via_ros(args.out, runs=args.runs, generations=args.generations, popsize=args.popsize,
                                  seed=args.seed, preset=args.preset, sim_nodes=_sim_nodes(args),
                                  namespaces=args.namespaces)
    else:
        from ..optimize.runs import run_optimize

        result = run_optimize(args.out, runs=args.runs, generations=args.generations, popsize=args.popsize,
                              seed=args.seed, workers=args.workers, preset=args.preset, restart=args.restart,
                              fold_set=args.fold_set)
    for i, log in enumerate(result.logs):
        b = log.best
        print(f"run {i} (seed {log.seed}): start theta {log.x0[0]:.1f} deg, l {100 * log.x0[1]:.2f} cm -> "
              f"best theta {b.x[0]:.1f} deg, l {100 * b.x[1]:.2f} cm, {100 * b.score:.1f} cm "
              f"({log.evaluations} evaluations)")
    print(f"wrote {result.json_path} in {result.wall_time_s:.1f} s")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from ..optimize.report import make_report

    try:
        outputs = make_report(args.dir, bins=args.bins, render=not args.no_render)
    except FileNotFoundError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    for name, path in outputs.items():
        print(f"{name:<12} {path}")
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    from ..optimize.pipeline import run_study

    result = run_study(args.out, full=args.full, workers=args.workers, preset=args.preset, seed=args.seed,
                       fold_set=args.fold_set)
    print(f"study ({'full' if args.full else 'quick'} budget: sweep {result.budget.grid}, {result.budget.runs} runs x "
          f"{result.budget.generations} generations): sweep {result.sweep_s:.0f} s, optimize {result.optimize_s:.0f} s, "
          f"report {result.report_s:.0f} s")
    print((result.out_dir / "report.md").read_text())
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add evaluate, sweep, optimize, report and study to the ``origami`` parser."""
    from ..optimize.objective import DEFAULT_PRESET
    from ..optimize.sweep import Grid
    from ..pattern.materials import DEFAULT_FOLD_SET, FOLD_SETS

    def fold_set(p: argparse.ArgumentParser) -> None:
        p.add_argument("--fold-set", choices=FOLD_SETS, default=DEFAULT_FOLD_SET,
                       help="how far the printed-flat folds have set in the mounted pose (default: %(default)s)")

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument("--workers", type=values.WORKERS, default=None, help="processes (default: every core)")
        p.add_argument("--preset", type=_preset, default=DEFAULT_PRESET, help="accuracy preset (default: %(default)s)")
        fold_set(p)
        p.add_argument("--out", default=DEFAULT_OUT, help="result folder (default: %(default)s)")

    def via_ros(p: argparse.ArgumentParser) -> None:
        p.add_argument("--via-ros", action="store_true",
                       help="evaluate through sim nodes over ROS: --sim-nodes started here, and the running ones "
                            "in --namespaces (on this machine or others of the ROS domain)")
        p.add_argument("--sim-nodes", type=values.SIM_NODES, default=None,
                       help="with --via-ros: sim nodes to start here, one per namespace sim0, sim1, ... "
                            "(default: 2, or 0 with --namespaces)")
        p.add_argument("--namespaces", nargs="+", default=[], metavar="NS",
                       help="with --via-ros: namespaces of sim nodes already running (evaluation-only ones; "
                            "see the README on several machines)")

    def restartable(p: argparse.ArgumentParser) -> None:
        p.add_argument("--restart", action="store_true",
                       help="discard what --out holds of this command and start afresh (default: resume)")

    p = sub.add_parser("evaluate", help="throw one catapult design and print the numbers the sweep records")
    p.add_argument("--design", nargs="+", action=_Design, required=True, metavar="NAME=VALUE",
                   help="every design parameter once: fold_angle_deg (theta, deg) and arm_length_m (l, m)")
    p.add_argument("--preset", type=_preset, default=DEFAULT_PRESET, help="accuracy preset (default: %(default)s)")
    p.add_argument("--json", action="store_true", help="print the evaluation as one JSON object")
    p.add_argument("--all-effects", action="store_true",
                   help="build every effect and simulate the whole flight instead of its closed form")
    fold_set(p)
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("sweep", help="throw every catapult design of a (theta, l) grid; resumable")
    p.add_argument("--grid", type=_grid, default=Grid(), help="THETAxLENGTH designs (default: 60x48 = 2880)")
    via_ros(p)
    common(p)
    restartable(p)
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("optimize", help="CMA-ES on the catapult's (theta, l); checkpointed, resumable")
    p.add_argument("--runs", type=values.RUNS, default=3, help="independent runs (default: %(default)s)")
    p.add_argument("--generations", type=values.GENERATIONS, default=200, help="generations per run (default: %(default)s)")
    p.add_argument("--popsize", type=values.POPSIZE, default=None,
                   help=f"candidates per generation, at least {values.POPSIZE_MIN} (default: cma's, 6)")
    p.add_argument("--seed", type=values.SEED, default=0,
                   help=f"run i uses seed + i, 0 to {values.SEED_MAX} (default: %(default)s)")
    via_ros(p)
    common(p)
    restartable(p)
    p.set_defaults(func=cmd_optimize)

    p = sub.add_parser("report", help="heatmap, design renders and table from a result folder")
    p.add_argument("dir", help="a folder written by sweep/optimize/study")
    p.add_argument("--bins", type=_bins, default=None, help="heatmap bins THETAxLENGTH (default: 2x2 designs each)")
    p.add_argument("--no-render", action="store_true", help="skip the MuJoCo renders of the designs")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("study", help="sweep + 3 CMA-ES runs + report (a few minutes; --full: the paper's budget)")
    p.add_argument("--full", action="store_true", help="the paper's budget: 2880-design sweep, 3 runs x 200 generations")
    p.add_argument("--seed", type=values.SEED, default=0,
                   help=f"first CMA-ES seed, 0 to {values.SEED_MAX} (default: %(default)s)")
    common(p)
    p.set_defaults(func=cmd_study)
