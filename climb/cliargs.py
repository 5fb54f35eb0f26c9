"""What every subcommand's parser shares: the help layout (examples kept as written), the
``--set``/``--config`` options (spelled the same in every command) and their parsing.

Exit status, the same for every command (docs/development.md, "Exit status"):
0 = done; 1 = the command ran but some of its inputs or trials failed (each listed on
stderr); 2 = nothing was done: a usage error or bad input (one line
``climb COMMAND: error: ...``); 130 = interrupted by Ctrl-C, 141 = stdout's reader went
away (``| head``, quietly: climb/cli.py), 143 = stopped by SIGTERM.
"""

from __future__ import annotations

import argparse
import tomllib
from pathlib import Path
from typing import Any

from climb.errors import ConfigError

SET_HELP = ("override one config field (repeatable), e.g. --set robot.lateral_friction_ratio=0.7 "
            "or --set physics.engine=mujoco; values are TOML (a bare word is a string); "
            "`climb config` lists every field with its default and unit")
CONFIG_HELP = ("TOML config file (sections robot, sphere, ground, physics, control, start, ...; "
               "e.g. data/scenarios/slope-10.toml); --set is applied after it")


class HelpFormatter(argparse.HelpFormatter):
    """Wraps descriptions as usual, but keeps indented lines (examples) as written."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        out = []
        for para in text.split("\n\n"):
            if "\n  " in para or para.startswith("  "):
                out.append("\n".join(indent + line for line in para.splitlines()))
            else:
                out.append(super()._fill_text(para, width, indent))
        return "\n\n".join(out)


def examples(*lines: str) -> str:
    """An ``epilog`` listing example command lines (``command  # comment``)."""
    return "examples:\n" + "\n".join(f"  {line}" for line in lines)


def add_set_option(p: argparse.ArgumentParser) -> None:
    """``--set FIELD=VALUE`` (repeatable), stored in ``args.set``."""
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", dest="set",
                   help=SET_HELP)


def add_config_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, metavar="FILE.toml", help=CONFIG_HELP)


def parse_set(items: list[str] | None) -> dict[str, Any]:
    """``["start.y0_m=-0.1", "control.strategy=fa"]`` -> dotted overrides. The value is
    read as TOML (numbers, true/false, "strings"); a bare word is a string."""
    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(f"--set {item!r}: expected FIELD=VALUE, e.g. --set start.y0_m=-0.1")
        try:
            value = tomllib.loads(f"v = {raw.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = raw.strip()  # a bare word: a string
        except RecursionError:
            raise ConfigError(f"--set {key}=...: the value nests arrays too deeply") from None
        out[key] = value
    return out


def opens_with(rrd: Path) -> str:
    """How to open a saved rerun file: ``open it with: rerun X.rrd`` (the viewer that
    rerun-sdk installs; its full path when it is not on PATH, e.g. a venv not activated)."""
    import shlex
    import shutil
    import sys

    exe = "rerun"
    if shutil.which("rerun") is None:
        beside = Path(sys.executable).parent / "rerun"
        if beside.exists():
            exe = str(beside)
    return f"open it with: {shlex.quote(exe)} {shlex.quote(str(rrd))}"
