"""Recording formats other than climb's own trial files, handed over by the commands.

A package above the ground floor that reads another format (`climb.ros2`: ROS 2 bags)
registers a `ForeignFormat` when its command module is imported (the `climb` command
imports every subcommand's module before it runs one). ``climb analyze``, ``climb
replay`` and ``climb doctor`` then pass it the paths it claims, so that neither the
ground floor nor analyze/ and replay/ name the package that reads the format.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class ForeignFormat:
    """How the commands hand a recording of another format over to its package."""

    name: str
    label: str
    """What a path of it is, in messages: "a ROS 2 bag"."""
    doc: str
    """Where it is documented: "docs/ros2.md"."""
    map_option: str
    """The attribute of the command-line option that selects it (``ros2_map``)."""
    claims: Callable[[str | Path], bool]
    """Is `path` (a file or folder) a recording of this format?"""
    find_in: Callable[[str | Path], list[str]]
    """The recordings of this format inside folder `path` (folders and files)."""
    analyze: Callable[[argparse.Namespace], int]
    """``climb analyze PATH... --MAP-OPTION MAP``."""
    replay_data: Callable[..., Any]
    """(path, map_path, *, with_analysis) -> `climb.replay.columns.ReplayData`."""
    doctor: Callable[..., int]
    """(paths, map_path, *, recover=False, out=None) -> exit code of ``climb doctor``
    (`recover`: write a recovered copy of each damaged one, beside it or into `out`)."""

    @property
    def flag(self) -> str:
        return "--" + self.map_option.replace("_", "-")


_FORMATS: dict[str, ForeignFormat] = {}


def register_format(fmt: ForeignFormat) -> None:
    """Register (or replace) a format under its name."""
    _FORMATS[fmt.name] = fmt


def formats() -> list[ForeignFormat]:
    return list(_FORMATS.values())


def selected_by(args: argparse.Namespace) -> ForeignFormat | None:
    """The format whose map option the command line gives, if any."""
    return next((f for f in _FORMATS.values() if getattr(args, f.map_option, None) is not None),
                None)


def format_of(path: str | Path) -> ForeignFormat | None:
    """The registered format that claims `path`, if any."""
    return next((f for f in _FORMATS.values() if f.claims(path)), None)
