"""`origami bringup --mode sim|hardware`: start the ROS node set (``origami_ros.nodes.bringup``)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..model.presets import PRESET_NAMES
from ..nodes.bringup import node_commands, recorder_command, run
from . import values


def cmd_bringup(args: argparse.Namespace) -> int:
    if args.mode == "sim" and (args.port or args.emulate):
        print("error: --port and --emulate belong to --mode hardware", file=sys.stderr)
        return 2
    if args.mode == "hardware" and not (args.port or args.emulate):
        print("error: --mode hardware needs --port DEVICE, or --emulate to rehearse without motors",
              file=sys.stderr)
        return 2
    if args.mode == "hardware" and args.sim_nodes != 1:
        print("error: --sim-nodes belongs to --mode sim", file=sys.stderr)
        return 2
    if args.record and Path(args.record).exists():
        print(f"error: --record {args.record}: already exists (a bag needs a new folder)", file=sys.stderr)
        return 2
    commands = node_commands(args.mode, args.pattern, args.port, args.namespace, args.emulate, args.preset,
                             args.sim_nodes)
    if args.record:
        commands.append(recorder_command(str(Path(args.record).resolve()), args.namespace))
    for cmd in commands:
        print("starting", " ".join(cmd[2:]), flush=True)
    return run(commands, args.mode, args.namespace)


def register(sub: argparse._SubParsersAction) -> None:
    """Add bringup to the ``origami`` parser."""
    p = sub.add_parser("bringup", help="start the ROS node set (sim or hardware) as separate processes")
    p.add_argument("--mode", choices=("sim", "hardware"), required=True)
    p.add_argument("--pattern", help="sim: the pattern (default: catapult)")
    p.add_argument("--preset", choices=PRESET_NAMES, help="sim: the accuracy preset")
    p.add_argument("--port", help="hardware: the serial device of the U2D2 (e.g. /dev/ttyUSB0)")
    p.add_argument("--emulate", action="store_true", help="hardware: a Protocol 2.0 emulator instead of motors")
    p.add_argument("--namespace", help="a namespace for the whole set")
    p.add_argument("--sim-nodes", type=values.SIM_NODES, default=1, metavar="N",
                   help="sim: N sim nodes, the live one (which alone publishes /clock) and N-1 evaluation-only "
                        "ones in the namespaces eval1 .. eval<N-1> (default: 1)")
    p.add_argument("--record", metavar="DIR",
                   help="record every topic of the set into a rosbag2 bag (MCAP storage) at DIR, a new folder")
    p.set_defaults(func=cmd_bringup)
