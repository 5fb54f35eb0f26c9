"""The `climb` command: a thin layer over the packages' functions.

Each package contributes its subcommands through an ``add_parser(subparsers)`` function
(record/cli.py, analyze/cli.py, replay/cli.py, sweep/cli.py, climb/doctor.py) that sets
``func`` on its parser; `main` dispatches, turns every `ClimbError` into one line on
stderr (exit 2) and Ctrl-C into exit 130, never a traceback for an expected mistake.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from climb import __version__
from climb.errors import ClimbError

#: Modules that provide subcommands, in the order `climb --help` lists them.
SUBCOMMAND_MODULES = ("record.cli", "analyze.cli", "replay.cli", "sweep.cli", "climb.doctor")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="climb",
        description="Tracked robots crossing loose obstacles: record trials (pybullet -> MCAP), "
                    "analyse folders of recordings, replay one trial in rerun.")
    parser.add_argument("--version", action="version", version=f"climb {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:  # that package has no CLI yet
                continue
            raise
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        code = args.func(args)
    except ClimbError as exc:
        print(f"climb {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"climb {args.command}: interrupted", file=sys.stderr)
        return 130
    return int(code or 0)


if __name__ == "__main__":
    sys.exit(main())
