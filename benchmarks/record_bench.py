"""Recording overhead: physics-only steps/s vs full recording steps/s, same world and trial.

    python benchmarks/record_bench.py [--strategy fa] [--y0 -0.1425] [--duration 20] [--repeat 3]

1. Full: `record.runner._loop` (readers, sensing, controller, every message encoded and
   written to MCAP) from the settled start, timed.
2. Physics only: the same world from the same settled start, replaying the recorded
   commands open-loop (set_tracks + stepSimulation, nothing read or written). pybullet is
   deterministic, so this is exactly the same trajectory.
Prints JSON: steps/s of both, their ratio (overhead), and the real-time factors.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from climb.config import TrialConfig  # noqa: E402
from climb.trialfile import TrialWriter, read_trial  # noqa: E402
from record.runner import _loop, control_substeps, draw_perturbation, settle  # noqa: E402
from record.world import World  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--strategy", default="fa")
    ap.add_argument("--y0", type=float, default=-0.1425)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rate", type=float, default=None, help="control (= log) rate, Hz (default: config)")
    args = ap.parse_args()
    cfg = TrialConfig().with_overrides({"control.strategy": args.strategy, "start.y0_m": args.y0,
                                        "duration_s": args.duration, "stop_early": False,
                                        **({"control.rate_hz": args.rate} if args.rate else {})})
    n_sub = control_substeps(cfg)
    period = n_sub * cfg.physics.timestep_s
    pert = draw_perturbation(cfg)
    full, bare = [], []
    commands = None
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            path = Path(tmp) / f"bench{i}.mcap"
            with World(cfg) as w:
                settle(w, cfg, pert)
                writer = TrialWriter(path)
                t0 = time.perf_counter()
                _loop(w, cfg, writer, n_sub, period, pert, None)
                writer.close()
                full.append(time.perf_counter() - t0)
            if commands is None:
                commands = [(c["c_left_rad_s"], c["c_right_rad_s"]) for c in read_trial(path).topic("/command").decoded()]
            with World(cfg) as w:
                settle(w, cfg, pert)
                t0 = time.perf_counter()
                for cl, cr in commands[:-1]:
                    w.set_tracks(cl, cr)
                    for _ in range(n_sub):
                        w.step()
                bare.append(time.perf_counter() - t0)
    steps = (len(commands) - 1) * n_sub
    f, b = statistics.median(full), statistics.median(bare)
    print(json.dumps({
        "trial": {"strategy": args.strategy, "control_rate_hz": cfg.control.rate_hz, "y0_m": args.y0, "sim_s": steps * cfg.physics.timestep_s,
                  "physics_steps": steps, "control_steps": len(commands)},
        "physics_only_steps_per_s": round(steps / b),
        "recording_steps_per_s": round(steps / f),
        "recording_over_physics": round(f / b, 3),
        "overhead_percent": round(100 * (f / b - 1), 1),
        "real_time_factor_physics": round(steps * cfg.physics.timestep_s / b, 1),
        "real_time_factor_recording": round(steps * cfg.physics.timestep_s / f, 1),
        "repeats": args.repeat,
    }, indent=2))


if __name__ == "__main__":
    main()
