"""``climb replay FILE.mcap [--save OUT.rrd] [--serve [--bind ADDR]]``.

- no option: open the native rerun viewer on the trial (needs a display);
- ``--save OUT.rrd``: write the recording file and exit, no viewer (last stdout line =
  the .rrd path);
- ``--serve``: serve the web viewer and its gRPC data server on 127.0.0.1 (``--bind`` to
  change), print the URL, run until Ctrl-C or SIGTERM. With ``--save`` the .rrd is also
  written.

A partial (truncated) recording replays as far as it goes; a line on stderr says so.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import tempfile
import time
from pathlib import Path

from climb.errors import ReplayError
from climb.formats import format_of, selected_by


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "replay", help="replay one recorded trial (MCAP) in the rerun viewer",
        description="Convert one trial file (.mcap) to a rerun recording and show it: "
                    "native viewer (default), a .rrd file (--save), or a web viewer (--serve).")
    p.add_argument("mcap", type=Path, help="the trial file (.mcap) written by `climb record`")
    p.add_argument("--save", type=Path, metavar="OUT.rrd",
                   help="write the rerun recording to OUT.rrd (no viewer unless --serve)")
    p.add_argument("--serve", action="store_true",
                   help="serve a web viewer (for a remote box) instead of opening a window")
    p.add_argument("--bind", default="127.0.0.1",
                   help="address the web viewer and gRPC server listen on (default 127.0.0.1)")
    p.add_argument("--web-port", type=int, default=9090, help="web viewer HTTP port (default 9090)")
    p.add_argument("--grpc-port", type=int, default=9876, help="gRPC data port (default 9876)")
    p.add_argument("--no-analysis", action="store_true",
                   help="do not run the analysis (outcome, entry times) for the log")
    p.add_argument("--ros2-map", type=Path, metavar="MAP.toml",
                   help="the file is a ROS 2 bag (rosbag2 folder or .mcap bag): read it through "
                        "this map file (docs/ros2.md)")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    from climb.replay.load import load_replay
    from climb.replay.rerun_io import write_rrd

    for name in ("web_port", "grpc_port"):
        port = getattr(args, name)
        if not 0 < port < 65536:
            raise ReplayError(f"--{name.replace('_', '-')} {port}: must be a TCP port 1-65535")
    if args.save is not None and args.save.suffix != ".rrd":
        raise ReplayError(f"--save {args.save}: the file name must end in .rrd")

    if args.save is None and not args.serve and not _has_display():
        raise ReplayError("no display (DISPLAY / WAYLAND_DISPLAY unset) for the native viewer: "
                          "use --serve (web viewer on 127.0.0.1) or --save OUT.rrd")
    t0 = time.perf_counter()
    foreign = selected_by(args) or format_of(args.mcap)
    if foreign is not None:  # e.g. a ROS 2 bag: its package (climb.ros2) reads it
        data = foreign.replay_data(args.mcap, getattr(args, foreign.map_option, None),
                                   with_analysis=not args.no_analysis)
    else:
        data = load_replay(args.mcap, with_analysis=not args.no_analysis)
    for note in data.notes:
        print(f"climb replay: {args.mcap}: {note}", file=sys.stderr)

    n = len(data.stability.t_ns)
    summary = f"{n} steps, {data.end_t_ns / 1e9:.2f} s of simulation"
    if args.save is not None:
        write_rrd(data, args.save)
        print(f"climb replay: {summary}, written in {time.perf_counter() - t0:.2f} s",
              file=sys.stderr)
        if not args.serve:
            print(args.save)
            return 0
    if args.serve:
        return _serve(data, args)
    with tempfile.TemporaryDirectory(prefix="climb-replay-") as tmp:
        rrd = write_rrd(data, Path(tmp) / f"{args.mcap.stem}.rrd")
        from climb.replay.serve import open_viewer

        code = open_viewer(rrd)
        if code != 0:
            raise ReplayError(f"the rerun viewer exited with code {code}; on a machine without a "
                              "display use --serve (web viewer) or --save OUT.rrd")
        return 0


def _has_display() -> bool:
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
                or os.environ.get("WAYLAND_SOCKET"))


def _raise_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def _serve(data, args: argparse.Namespace) -> int:
    from climb.replay.serve import Server

    # SIGTERM (kill, a supervisor) stops the server as cleanly as Ctrl-C does.
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        with Server(bind=args.bind, web_port=args.web_port, grpc_port=args.grpc_port) as server:
            server.send(data)
            print(f"climb replay: serving on {args.bind} (Ctrl-C to stop); open", file=sys.stderr)
            print(server.url, flush=True)
            try:
                code = server.wait()
            except KeyboardInterrupt:
                return 0
    finally:
        signal.signal(signal.SIGTERM, previous)
    if code != 0:
        raise ReplayError(f"the rerun web server exited with code {code}; is port "
                          f"{args.web_port} or {args.grpc_port} held by another server? "
                          "(choose others with --web-port, --grpc-port)")
    return 0
