"""`climb record`: simulate one trial and write one MCAP; the last stdout line is its path."""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path
from typing import Any

from climb.config import STRATEGIES, load_config
from climb.errors import ConfigError


def parse_set(items: list[str]) -> dict[str, Any]:
    """``section.field=value`` pairs; the value is read as TOML (numbers, true/false, "strings")."""
    import tomllib

    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"--set {item!r}: expected section.field=value")
        try:
            value = tomllib.loads(f"v = {raw}")["v"]
        except tomllib.TOMLDecodeError:
            value = raw  # a bare word: a string
        out[key.strip()] = value
    return out


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("record", help="simulate one trial in pybullet and write one MCAP file",
                       description="Simulate one trial and write one MCAP file into --out; "
                                   "the last line of stdout is its path.")
    p.add_argument("--strategy", metavar="NAME|FILE.py:Class|module:Class",
                   help=f"strategy: {', '.join(STRATEGIES)}, a registered name, or your own class "
                        "(FILE.py:Class relative to the current directory, or package.module:Class); "
                        "default: config, fa")
    p.add_argument("--y0", type=float, help="sphere offset y0 in the robot frame, m (start.y0_m)")
    p.add_argument("--x0", type=float, help="sphere offset x0 in the robot frame, m (start.x0_m)")
    p.add_argument("--seed", type=int, help="seed of the start perturbations")
    p.add_argument("--duration", type=float, help="cap on simulated time, s (default 20)")
    p.add_argument("--config", type=Path, help="TOML config file (sections robot, sphere, ...)")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override any config field, e.g. --set robot.sprocket_radius_m=0.03")
    p.add_argument("--out", type=Path, default=Path("data/runs"), help="output folder (default data/runs)")
    p.set_defaults(func=run)


def _overrides(args: argparse.Namespace) -> dict[str, Any]:
    ov = parse_set(args.set)
    for flag, path in (("strategy", "control.strategy"), ("y0", "start.y0_m"), ("x0", "start.x0_m"),
                       ("seed", "seed"), ("duration", "duration_s")):
        value = getattr(args, flag)
        if value is not None:
            ov[path] = value
    if isinstance(ov.get("control.strategy"), str):
        from climb.strategy import resolve_reference

        ov["control.strategy"] = resolve_reference(ov["control.strategy"])  # against the cwd
    return ov


def run(args: argparse.Namespace) -> int:
    from record.runner import run_trial

    from climb.strategy import load_strategy

    cfg = load_config(args.config, _overrides(args))
    load_strategy(cfg.control.strategy)  # a missing file / class: one line, nothing simulated
    stop = {"flag": False}

    def on_signal(signum, frame):  # finish the file cleanly, reason "interrupted"
        stop["flag"] = True

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        print(f"recording {cfg.control.strategy} y0={cfg.start.y0_m} seed={cfg.seed} "
              f"({cfg.duration_s} s max) ...", file=sys.stderr)
        path = run_trial(cfg, args.out, should_stop=lambda: stop["flag"])
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    from climb.trialfile import read_trial

    reason = read_trial(path, topics=set()).trial_meta.get("termination_reason", "?")
    print(f"termination: {reason}", file=sys.stderr)
    print(path)
    return 130 if stop["flag"] else 0
