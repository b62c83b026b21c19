"""The ``origami`` parser and the one place that turns a user's mistake into ``error: ...`` and exit 2."""

from __future__ import annotations

import argparse
import sys

from . import bringup, experiments, gui, mechanism, optimize

GROUPS = (mechanism, optimize, gui, bringup, experiments)


class _Parser(argparse.ArgumentParser):
    """argparse with its refusal on one line, as every other refusal of the command: the usage it
    would print first is one ``-h`` away. Subcommands' parsers are of this class too."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (see {self.prog} -h)\n")


def parser() -> argparse.ArgumentParser:
    """The ``origami`` argument parser with every subcommand."""
    top = _Parser(prog="origami", description="Origami crease patterns as MuJoCo mechanisms.")
    sub = top.add_subparsers(dest="command", required=True)
    for group in GROUPS:
        group.register(sub)
    return top


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand; bad input (PatternError, a study folder that cannot be resumed, a file that
    cannot be read or written) exits 2 with
    one line, and anything else is a bug that surfaces with its traceback."""
    args = parser().parse_args(argv)
    from ..optimize.resume import ResumeError
    from ..pattern.errors import PatternError

    try:
        return args.func(args)
    except (PatternError, ResumeError, OSError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
