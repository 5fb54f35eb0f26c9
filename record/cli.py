"""`climb record`: simulate one trial and write one MCAP; the last stdout line is its path."""

from __future__ import annotations

import argparse
import signal
import sys
from typing import Any
from pathlib import Path

from climb.cliargs import (
    HelpFormatter,
    add_config_option,
    add_set_option,
    examples,
    opens_with,
    parse_set,
)
from climb.config import STRATEGIES, StartConfig, TrialConfig, load_config
from climb.errors import ClimbError, ConfigError, RecordError, StrategyError

__all__ = ["add_parser", "parse_set", "run"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    d, st = TrialConfig(), StartConfig()
    p = sub.add_parser(
        "record", help="simulate one trial (pybullet, MuJoCo or ODE) and write one MCAP file",
        formatter_class=HelpFormatter,
        description="Simulate one trial and write one MCAP file into --out; the last line of "
                    "stdout is its path. Defaults are the paper's (Table 1); the engine is "
                    f"{d.physics.engine} unless --set physics.engine=mujoco (or ode).",
        epilog=examples(
            "climb record --strategy fa --y0 -0.1425 --seed 1 --out data/runs",
            "climb record --strategy baseline --set physics.engine=mujoco --out data/runs",
            "climb record --strategy examples/my_strategies.py:SideBias --view-save data/side.rrd",
            "climb config start          # the fields --set can change, with defaults and units"))
    p.add_argument("--strategy", metavar="NAME|FILE.py:Class|module:Class",
                   help=f"strategy: {', '.join(STRATEGIES)}, a registered name, or your own class "
                        "(FILE.py:Class relative to the current directory, or package.module:Class) "
                        f"(default: {d.control.strategy})")
    p.add_argument("--y0", type=float, metavar="M",
                   help=f"sphere offset y0 in the robot frame, m = --set start.y0_m (default: {st.y0_m})")
    p.add_argument("--x0", type=float, metavar="M",
                   help=f"sphere offset x0 in the robot frame, m = --set start.x0_m (default: {st.x0_m})")
    p.add_argument("--seed", type=int, metavar="N",
                   help=f"seed of the start perturbations = --set seed (default: {d.seed})")
    p.add_argument("--duration", type=float, metavar="S",
                   help=f"cap on simulated time, s = --set duration_s (default: {d.duration_s:g})")
    add_config_option(p)
    add_set_option(p)
    p.add_argument("--out", type=Path, default=Path("data/runs"),
                   help="output folder, created if missing (default: data/runs)")
    v = p.add_argument_group("live view (rerun), while the trial is simulated; the MCAP is the same")
    v.add_argument("--view", action="store_true",
                   help="stream to a rerun viewer: the native one with a display, else a web "
                        "viewer served on 127.0.0.1 (URL on stderr; kept until Ctrl-C)")
    v.add_argument("--view-save", type=Path, metavar="OUT.rrd",
                   help="stream the live view into a rerun file (headless)")
    v.add_argument("--view-url", metavar="URL",
                   help="stream to a running viewer / rerun --serve-web, e.g. "
                        "rerun+http://127.0.0.1:9876/proxy")
    v.add_argument("--web-port", type=int, default=9090, help="--view without a display: web port (default: 9090)")
    v.add_argument("--grpc-port", type=int, default=9876, help="--view without a display: gRPC port (default: 9876)")
    p.set_defaults(func=run)


#: The shorthand flags of `climb record`: flag -> config field.
FLAG_FIELDS = (("strategy", "control.strategy"), ("y0", "start.y0_m"), ("x0", "start.x0_m"),
               ("seed", "seed"), ("duration", "duration_s"))


def resolve_config(args: argparse.Namespace) -> TrialConfig:
    """Defaults, --config, --set, then the shorthand flags; an error names what the user
    typed (``--strategy 'edgesteer': ...``, ``--set: unknown config field ...``)."""
    from climb.strategies.registry import resolve_reference

    ov = parse_set(args.set)
    if isinstance(ov.get("control.strategy"), str):
        ov["control.strategy"] = resolve_reference(ov["control.strategy"])  # against the cwd
    cfg = load_config(args.config)
    if ov:
        cfg = cfg.with_overrides(ov, source="--set")
    for flag, path in FLAG_FIELDS:
        value = getattr(args, flag)
        if value is None:
            continue
        if flag == "strategy":
            value = resolve_reference(value)
        try:
            cfg = cfg.with_overrides({path: value}, source=f"--{flag}")
        except ConfigError as exc:
            # "--y0: start.y0_m = 0.5: outside ..." -> "--y0 0.5 (start.y0_m): outside ..."
            msg = str(exc).removeprefix(f"--{flag}: ")
            if msg.startswith(f"{path} = "):
                head, _, tail = msg.partition(": ")
                msg = f"{head.removeprefix(f'{path} = ')} ({path}): {tail}"
            raise ConfigError(f"--{flag} {msg}") from None
    return cfg


def _view_target(args: argparse.Namespace):
    """(target dict for the recorder or None, the web server to keep serving or None)."""
    chosen = [n for n in ("view", "view_save", "view_url") if getattr(args, n)]
    if len(chosen) > 1:
        raise ConfigError(f"choose one of --view, --view-save, --view-url (got "
                          f"{', '.join('--' + n.replace('_', '-') for n in chosen)})")
    if args.view_save is not None:
        if args.view_save.suffix != ".rrd":
            raise ConfigError(f"--view-save {args.view_save}: the file name must end in .rrd")
        if args.view_save.is_dir():
            raise ConfigError(f"--view-save {args.view_save}: is a folder; give a file name ending in .rrd")
        return {"save": str(args.view_save)}, None
    if args.view_url:
        if not args.view_url.startswith(("rerun+http://", "rerun+https://")):
            raise ConfigError(f"--view-url {args.view_url}: expected rerun+http://HOST:PORT/proxy")
        return {"url": args.view_url}, None
    if not args.view:
        return None, None
    from climb.replay import rerun_io
    from climb.replay.cli import _has_display
    from climb.replay.serve import LOOPBACK, Server, viewer_process

    if _has_display():
        return {"url": viewer_process()}, None
    server = Server(bind=LOOPBACK, web_port=args.web_port, grpc_port=args.grpc_port).start()
    print(f"climb record: live view on {server.url}", file=sys.stderr, flush=True)
    return {"url": rerun_io.grpc_url(host=LOOPBACK, grpc_port=args.grpc_port)}, server


def run(args: argparse.Namespace) -> int:
    cfg = resolve_config(args)
    view, server = _view_target(args)
    try:
        return _record(args, cfg, view, server)
    finally:
        if server is not None:
            server.stop()


def _record(args: argparse.Namespace, cfg, view, server) -> int:
    from climb.terminal import printable
    from climb.record.limits import TrialStop, WallLimit, request_stop
    from climb.record.runner import run_trial

    from climb.strategies.loader import load_strategy

    loaded = load_strategy(cfg.control.strategy)  # a missing file / class: one line, nothing simulated
    legacy = Path(args.out) / f"{cfg.legacy_file_stem}.mcap"
    if legacy.exists():  # this trial, named as before the engine entered file names
        raise RecordError(f"{legacy}: a recording of this trial (same trial id) is already "
                          "there; it is kept: delete it to record the trial again, or choose "
                          "another --out")
    stop: dict[str, Any] = {"flag": False, "signal": None}

    def on_signal(signum, frame):  # finish the file cleanly, reason "interrupted"
        stop["flag"] = True
        stop["signal"] = stop["signal"] or signum
        # at once if a strategy is running; asked twice, or ignored by the strategy for
        # limits.GRACE_S, the watchdog ends the trial without it (record/limits.py)
        request_stop("interrupted", exit_code=_signal_code(signum))

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    WallLimit.print_path = True  # the last stdout line is the recording's path, always
    try:
        print(f"recording {cfg.control.strategy} y0={cfg.start.y0_m} seed={cfg.seed} "
              f"({cfg.duration_s} s max) ...", file=sys.stderr)
        try:
            result = run_trial(cfg, args.out, should_stop=lambda: stop["flag"], view=view, loaded=loaded)
        except TrialStop:
            print("climb record: interrupted before t = 0; nothing recorded", file=sys.stderr)
            return _signal_code(stop["signal"])
        except StrategyError as exc:
            part = _failed_part(cfg, args.out)
            if part is None:  # before t = 0 (loading, the constructor): nothing was done
                raise
            # the trial ran and failed: exit 1 (a trial failed), not 2 (nothing done)
            print(f"climb record: error: {printable(str(exc))}; the recording up to the "
                  f"error is kept as {part} (termination: error)", file=sys.stderr)
            return 1
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    path, meta, reason = result.path, result.metadata, result.reason
    print(f"termination: {reason}", file=sys.stderr)
    if reason == "timeout":  # the file is finished, but the trial did not run its course
        print(f"climb record: the trial reached its time limit ({meta.get('wall_limit_s', '?')} s "
              "of CPU time, wall_limit_s) before it ended; its recording says so "
              "(termination_reason = timeout)", file=sys.stderr)
    if args.view_save is not None:
        print(f"climb record: live view saved to {args.view_save}; {opens_with(args.view_save)}",
              file=sys.stderr)
    print(path, flush=True)
    if server is not None and not stop["flag"]:
        print(f"climb record: the trial stays on {server.url} until Ctrl-C", file=sys.stderr,
              flush=True)
        try:
            server.wait()
        except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM (climb/cli.py): run() stops the server
            return _signal_code(signal.SIGTERM if type(exc).__name__ == "Terminated" else signal.SIGINT)
    if stop["flag"]:
        return _signal_code(stop["signal"])
    return 1 if reason == "timeout" else 0


def _failed_part(cfg: TrialConfig, out: Path) -> Path | None:
    """The ``.part`` file of a trial its strategy stopped mid-run (the runner keeps it, its
    ``trial`` metadata saying ``termination_reason = error``), or None."""
    from climb.trialfile import PART_SUFFIX, read_trial

    part = Path(out) / f"{cfg.file_stem}.mcap{PART_SUFFIX}"
    if not part.is_file():
        return None
    try:
        meta = read_trial(part, topics=set()).metadata.get("trial") or {}
    except ClimbError:
        return None
    return part if meta.get("termination_reason") == "error" else None


def _signal_code(signum) -> int:
    """Exit code of a command stopped by a signal: 128 + its number (130 Ctrl-C, 143 SIGTERM)."""
    return 128 + int(signum or signal.SIGINT)
