"""The `climb` command: a thin layer over the packages' functions.

Each package contributes its subcommands through an ``add_parser(subparsers)`` function
that sets ``func`` on its parser, registered in the entry point group ``climb.commands``
(pyproject.toml: record, analyze, replay, sweep, doctor, ros2), so this ground-floor module
names no package above it; `main` dispatches, turns every `ClimbError` into one line on
stderr (exit 2) and Ctrl-C into exit 130, never a traceback for an expected mistake.
"""

from __future__ import annotations

import argparse
import sys
from importlib.metadata import entry_points
from pathlib import Path

from climb import __version__
from climb.errors import ClimbError

#: The entry point group of the subcommands (name -> ``module:add_parser``).
COMMAND_GROUP = "climb.commands"
#: The order `climb --help` lists them in (others follow, sorted).
COMMAND_ORDER = ("record", "analyze", "replay", "sweep", "doctor", "ros2")


def clean(text: str) -> str:
    """Make file-derived text safe for a terminal: control characters become \\xNN."""
    return "".join(c if c in "\n\t" or (ord(c) >= 0x20 and ord(c) != 0x7F) else f"\\x{ord(c):02x}"
                   for c in text)


def command_entry_points() -> list:
    """The registered subcommand entry points, once per name, in `COMMAND_ORDER`."""
    found: dict[str, object] = {}
    for ep in entry_points(group=COMMAND_GROUP):
        found.setdefault(ep.name, ep)
    rank = {n: i for i, n in enumerate(COMMAND_ORDER)}
    return [found[n] for n in sorted(found, key=lambda n: (rank.get(n, len(rank)), n))]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="climb",
        description="Tracked robots crossing loose obstacles: record trials (pybullet -> MCAP), "
                    "analyse folders of recordings, replay one trial in rerun.")
    parser.add_argument("--version", action="version", version=f"climb {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands = command_entry_points()
    if not commands:
        raise ClimbError(f"no subcommands are registered (entry point group {COMMAND_GROUP}): "
                         "reinstall climb (make install, or pip install -e .)")
    for ep in commands:
        ep.load()(sub)
    return parser


#: Output options per command: attribute -> "folder" (created if missing), "file" or
#: "any" (either; only a path under an existing file is refused).
#: `check_outputs` refuses, before any work, a path that cannot be that kind of output.
OUTPUTS: dict[str, dict[str, str]] = {
    "record": {"out": "folder", "view_save": "file"},
    "paper": {"out": "folder"},
    "sweep": {"out": "folder"},
    "analyze": {"out": "folder"},
    "replay": {"save": "file"},
    "doctor": {"out": "any"},
    "export": {"ros2": "folder"},
}


def check_outputs(args: argparse.Namespace) -> None:
    """One-line `ClimbError` for an output path that is the wrong kind of thing: a folder
    option given an existing file, a file option given an existing folder, or a path under
    an existing file."""
    for attr, kind in OUTPUTS.get(getattr(args, "command", None) or "", {}).items():
        value = getattr(args, attr, None)
        if value is None:
            continue
        path = Path(value)
        flag = "--" + attr.replace("_", "-")
        if kind == "folder" and path.exists() and not path.is_dir():
            raise ClimbError(f"{flag} {path}: exists and is not a folder; give a folder "
                             "(it is created if missing)")
        if kind == "file" and path.is_dir():
            raise ClimbError(f"{flag} {path}: is a folder; give a file name")
        for parent in path.parents:
            if parent.exists():
                if not parent.is_dir():
                    raise ClimbError(f"{flag} {path}: {parent} is a file, not a folder")
                break


def main(argv: list[str] | None = None) -> int:
    try:
        parser = build_parser()
    except ClimbError as exc:
        print(f"climb: error: {exc}", file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        check_outputs(args)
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
