"""Recording overhead: physics-only steps/s vs full recording steps/s, same world and trial.

    python benchmarks/record_bench.py [--strategy fa] [--y0 -0.1425] [--duration 20] [--repeat 5]
                                      [--engine pybullet|mujoco|ode] [--writer inline] [--no-window]

1. Full: `record.runner._loop` (readers, sensing, controller, every message handed to
   `record.recorder.TrialRecorder`, which encodes and writes the MCAP in its writer
   process) from the settled start, timed until the file is closed and renamed (the
   writer process's start-up and its backlog included).
2. Closed loop, nothing recorded: the same `_loop` with a recorder that drops everything
   (readers, sensing and controller only: what a trial costs before any recording).
3. Physics only: the same world from the same settled start, replaying the recorded
   commands open-loop (set_tracks + step, nothing read or written). Every engine is
   deterministic, so this is exactly the same trajectory.
Each is repeated, interleaved; the figures are given for the best (quietest) and the
median repeat of each. Prints JSON: steps/s; ``overhead_percent`` (full over physics
only, wall time, the headline figure); its split into ``sensing_control_percent`` (2 over
3: readers, sensing and controller, which run without any recording) and
``recording_percent`` (1 over 2: what recording adds); the CPU the recording costs the
simulation process (``recording_cpu_in_simulation_percent``, CPU time of 1 minus 2, over
the CPU time of 3) and the CPU of the writer process (``writer_process_cpu_percent``, same
denominator; it runs beside the simulation, on another core when one is free).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from climb.config import TrialConfig  # noqa: E402
from climb.strategy import load_strategy  # noqa: E402
from climb.trialfile import read_trial  # noqa: E402
from climb.record.recorder import TrialRecorder, prestart  # noqa: E402
from climb.record.runner import _loop, control_substeps  # noqa: E402
from climb.record.scene import draw_perturbation, settle  # noqa: E402


class NullRecorder:
    """Drops every message: the closed loop without recording."""

    message_count = 0

    def step(self, *args) -> None:
        pass

    def window(self, *args) -> None:
        pass

    def write(self, *args) -> None:
        pass

    def add_metadata(self, *args) -> None:
        pass

    def add_attachment(self, *args) -> None:
        pass
from climb.record.engine import make_world  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--strategy", default="fa")
    ap.add_argument("--y0", type=float, default=-0.1425)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--rate", type=float, default=None, help="control (= log) rate, Hz (default: config)")
    ap.add_argument("--writer", choices=("process", "inline"), default="process",
                    help="climb.record.recorder writer mode (default: process, as climb record)")
    ap.add_argument("--engine", choices=("pybullet", "mujoco", "ode"), default="pybullet",
                    help="physics.engine (default: pybullet)")
    ap.add_argument("--no-window", action="store_true",
                    help="drop /contacts/window (as schema 2 recorded): what the window costs")
    args = ap.parse_args()
    if args.no_window:
        TrialRecorder.window = lambda self, *a: None  # type: ignore[method-assign]
    cfg = TrialConfig().with_overrides({"control.strategy": args.strategy, "start.y0_m": args.y0,
                                        "physics.engine": args.engine,
                                        "duration_s": args.duration, "stop_early": False,
                                        **({"control.rate_hz": args.rate} if args.rate else {})})
    n_sub = control_substeps(cfg)
    period = n_sub * cfg.physics.timestep_s
    pert = draw_perturbation(cfg)
    loaded = load_strategy(cfg.control.strategy)
    wall: dict[str, list[float]] = {"full": [], "closed_loop": [], "physics_only": []}
    cpu: dict[str, list[float]] = {"full": [], "closed_loop": [], "physics_only": [], "writer": []}
    commands = None
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            path = Path(tmp) / f"bench{i}.mcap"
            if args.writer == "process":
                prestart()  # as run_trial: the writer process starts while the world settles
            with make_world(cfg) as w:
                settle(w, cfg, pert)
                c0, t0 = time.process_time(), time.perf_counter()
                writer = TrialRecorder(path, writer=args.writer)
                pid = writer._child.proc.pid if args.writer == "process" else None
                w0 = _cpu_s(pid) if pid else 0.0
                _loop(w, cfg, writer, n_sub, period, pert, None, loaded, loaded.build(cfg))
                writer.close()
                wall["full"].append(time.perf_counter() - t0)
                cpu["full"].append(time.process_time() - c0)
                cpu["writer"].append(_cpu_s(pid) - w0 if pid else 0.0)
            if commands is None:
                commands = [(c["c_left_rad_s"], c["c_right_rad_s"]) for c in read_trial(path).topic("/command").decoded()]
            with make_world(cfg) as w:
                settle(w, cfg, pert)
                c0, t0 = time.process_time(), time.perf_counter()
                _loop(w, cfg, NullRecorder(), n_sub, period, pert, None, loaded, loaded.build(cfg))
                wall["closed_loop"].append(time.perf_counter() - t0)
                cpu["closed_loop"].append(time.process_time() - c0)
            with make_world(cfg) as w:
                settle(w, cfg, pert)
                c0, t0 = time.process_time(), time.perf_counter()
                for cl, cr in commands[:-1]:
                    w.set_tracks(cl, cr)
                    for _ in range(n_sub):
                        w.step()
                wall["physics_only"].append(time.perf_counter() - t0)
                cpu["physics_only"].append(time.process_time() - c0)
    steps = (len(commands) - 1) * n_sub

    def figures(pick) -> dict[str, float]:
        f, c, b = pick(wall["full"]), pick(wall["closed_loop"]), pick(wall["physics_only"])
        cf, cc, cb = pick(cpu["full"]), pick(cpu["closed_loop"]), pick(cpu["physics_only"])
        return {"physics_only_steps_per_s": round(steps / b), "recording_steps_per_s": round(steps / f),
                "overhead_percent": round(100 * (f / b - 1), 1),
                "sensing_control_percent": round(100 * (c / b - 1), 1),
                "recording_percent": round(100 * (f / c - 1), 1),
                "recording_cpu_in_simulation_percent": round(100 * (cf - cc) / cb, 1),
                "writer_process_cpu_percent": round(100 * pick(cpu["writer"]) / cb, 1)}

    print(json.dumps({
        "engine": args.engine,
        "writer": args.writer, "contacts_window": not args.no_window,
        "trial": {"strategy": args.strategy, "control_rate_hz": cfg.control.rate_hz, "y0_m": args.y0,
                  "sim_s": steps * cfg.physics.timestep_s, "physics_steps": steps, "control_steps": len(commands)},
        "best": figures(min),
        "median": figures(statistics.median),
        "wall_s": {k: [round(x, 3) for x in v] for k, v in wall.items()},
        "cpu_s": {k: [round(x, 3) for x in v] for k, v in cpu.items()},
        "load_average_1min_after": round(os.getloadavg()[0], 2),
        "repeats": args.repeat,
    }, indent=2))


def _cpu_s(pid: int) -> float:
    """CPU seconds (user + system) a process has used so far (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


if __name__ == "__main__":
    main()
