"""The `climb` command: a thin layer over the packages' functions.

Each package contributes its subcommands through an ``add_parser(subparsers)`` function
that sets ``func`` on its parser, registered in the entry point group ``climb.commands``
(pyproject.toml: record, analyze, replay, sweep, tune, doctor, ros2), so this ground-floor module
names no package above it; `main` dispatches, turns every `ClimbError` into one line on
stderr, ``climb COMMAND: error: ...`` (exit 2), Ctrl-C into exit 130 and SIGTERM (handled
as Ctrl-C is) into exit 143, never a traceback for an expected mistake (the exit-status
rule: climb/cliargs.py).
"""

from __future__ import annotations

import argparse
import sys
from importlib.metadata import entry_points
from pathlib import Path

from climb import __version__
from climb.errors import ClimbError
from climb.terminal import printable

#: The entry point group of the subcommands (name -> ``module:add_parser``).
COMMAND_GROUP = "climb.commands"
#: The order `climb --help` lists them in (others follow, sorted).
COMMAND_ORDER = ("record", "analyze", "replay", "sweep", "tune", "doctor", "ros2", "config")


def command_entry_points() -> list:
    """The registered subcommand entry points, once per name, in `COMMAND_ORDER`."""
    found: dict[str, object] = {}
    for ep in entry_points(group=COMMAND_GROUP):
        found.setdefault(ep.name, ep)
    rank = {n: i for i, n in enumerate(COMMAND_ORDER)}
    return [found[n] for n in sorted(found, key=lambda n: (rank.get(n, len(rank)), n))]


def build_parser() -> argparse.ArgumentParser:
    from climb.cliargs import HelpFormatter, examples

    parser = argparse.ArgumentParser(
        prog="climb", formatter_class=HelpFormatter,
        description="Tracked robots crossing loose obstacles: record trials in one of three "
                    "physics engines, pybullet (the default), MuJoCo or ODE (--set "
                    "physics.engine=mujoco or ode), one MCAP file each; analyse folders of "
                    "recordings; replay one trial in rerun. `climb COMMAND --help` shows each "
                    "command's options, defaults and examples.",
        epilog=examples(
            "climb record --strategy fa --y0 -0.1425 --seed 1 --out data/runs",
            "climb analyze data/samples --out data/report",
            "climb paper                       # the paper's 54 trials and their report",
            "climb config robot                # the robot's config fields, defaults, units")
        + "\n\nexit status: 0 done; 1 some inputs or trials failed (listed on stderr); "
          "2 usage error or bad input, nothing done; 130 Ctrl-C; 141 stdout closed (| head); "
          "143 SIGTERM")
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
    "tune": {"out": "folder"},
    "analyze": {"out": "folder"},
    "replay": {"save": "file"},
    "doctor": {"out": "any"},
    "export": {"ros2": "folder"},
}


def _paths_in(args: argparse.Namespace):
    """(option label, path) of every path argument (a Path, or a list of them; strings
    too for the attributes that name paths)."""
    for attr, value in vars(args).items():
        values = value if isinstance(value, list) else [value]
        for v in values:
            if isinstance(v, Path) or (isinstance(v, str) and attr in _PATH_ATTRS):
                yield ("--" + attr.replace("_", "-") if attr in _OPTION_ATTRS else attr), Path(v)


#: Path arguments given as options (the rest are positional), and those held as strings.
_OPTION_ATTRS = {"out", "view_save", "save", "config"}
_PATH_ATTRS = {"paths", "out", "mcap", "experiment", "tuning"}


def check_paths(args: argparse.Namespace) -> None:
    """One-line `ClimbError` for a path with a name longer than the file system allows."""
    from climb.outfiles import NAME_MAX, long_component

    for label, path in _paths_in(args):
        part = long_component(path)
        if part is not None:
            raise ClimbError(f"{label} {printable(str(path))[:80]}...: the name "
                             f"{printable(part)[:40]}... is {len(part)} characters long; file "
                             f"names can be at most {NAME_MAX}: choose a shorter one")


def check_outputs(args: argparse.Namespace) -> None:
    """One-line `ClimbError` for an output path that is the wrong kind of thing: a folder
    option given an existing file, a file option given an existing folder, a path under
    an existing file, or a folder option ending in a separator given a file name."""
    check_paths(args)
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


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C would be: the command stops the same way (a sweep
    stops its workers, a recording is finished as ``interrupted``), then exits 143."""


def _on_sigterm(signum, frame) -> None:
    raise Terminated()


#: Exit status when the reader of stdout went away (``climb config | head``): 128 + SIGPIPE,
#: as for a command stopped by that signal (130 Ctrl-C, 143 SIGTERM).
EXIT_BROKEN_PIPE = 141


def _quiet_broken_pipe() -> int:
    """stdout's reader is gone: say nothing (not even at exit, when Python flushes stdout
    again), stop with `EXIT_BROKEN_PIPE`."""
    import os

    devnull = os.open(os.devnull, os.O_WRONLY)
    for stream in (sys.stdout, sys.stderr):
        try:
            os.dup2(devnull, stream.fileno())
        except (OSError, ValueError):
            pass
    os.close(devnull)
    return EXIT_BROKEN_PIPE


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand; its exit status (the rule in climb/cliargs.py). A closed pipe
    on stdout (``climb config | head``) ends any command quietly (`EXIT_BROKEN_PIPE`)."""
    try:
        code = _main(argv)
        sys.stdout.flush()  # here, not at exit: a closed pipe is then caught below
        return code
    except BrokenPipeError:
        return _quiet_broken_pipe()


def _main(argv: list[str] | None) -> int:
    import signal

    if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
        signal.signal(signal.SIGTERM, _on_sigterm)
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
        print(f"climb {args.command}: error: {printable(str(exc))}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        raise  # main: quietly
    except OSError as exc:  # a full disk, a read-only folder, ... met where nothing expected it
        from climb.outfiles import describe_os_error

        where = f"{exc.filename}: " if exc.filename else ""
        print(f"climb {args.command}: error: {printable(str(where))}"
              f"{printable(describe_os_error(exc))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print(f"climb {args.command}: interrupted", file=sys.stderr)
        return 143 if isinstance(exc, Terminated) else 130
    return int(code or 0)


if __name__ == "__main__":
    sys.exit(main())
