"""Engines compared on the same trial: real-time factor and recording overhead of MuJoCo
and ODE against pybullet, measured in one run.

    python benchmarks/engine_bench.py [--strategy fa] [--y0 -0.1425] [--duration 20] [--repeat 3]
                                      [--engine ode ...]

For each engine (physics.engine = pybullet, mujoco, ode; ODE only with Debian's libode8,
else it is reported as skipped), on the same config and seed:
1. Full: `record.runner.record_episode` (readers, sensing, controller, every message encoded and
   written to MCAP) from the settled start, timed.
2. Physics only: the same world from the same settled start, replaying the recorded
   commands open-loop (set_tracks + step, nothing read or written). Both engines are
   deterministic, so this is the same trajectory.
Also the time to build the world and settle it (model generation and compilation for
MuJoCo, URDF loading for pybullet, geom set-up for ODE). Prints JSON: per engine steps/s,
real-time factors, overhead, and MuJoCo / pybullet and ODE / pybullet ratios. Medians
over --repeat runs. (ODE's physics step is 5 ODE steps of 0.833 ms, Gazebo's 1 ms at most.)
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
from climb.strategies.loader import load_strategy  # noqa: E402
from climb.trialfile import read_trial  # noqa: E402
from climb.record.recorder import TrialRecorder  # noqa: E402
from climb.record.engines import make_world  # noqa: E402
from climb.record.episode import Episode, control_substeps  # noqa: E402
from climb.record.runner import record_episode  # noqa: E402
from climb.record.scene import draw_perturbation, settle  # noqa: E402


def bench(cfg: TrialConfig, repeat: int) -> dict:
    n_sub = control_substeps(cfg)
    pert = draw_perturbation(cfg)
    loaded = load_strategy(cfg.control.strategy)
    full, bare, setup = [], [], []
    commands = None
    version = ""
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeat):
            path = Path(tmp) / f"bench{i}.mcap"
            t0 = time.perf_counter()
            with make_world(cfg) as w:
                version = w.engine_version
                settle(w, cfg, pert)
                setup.append(time.perf_counter() - t0)
                writer = TrialRecorder(path)
                t0 = time.perf_counter()
                record_episode(Episode(w, cfg), writer, loaded, loaded.build(cfg), pert)
                writer.close()
                full.append(time.perf_counter() - t0)
            if commands is None:
                commands = [(c["c_left_rad_s"], c["c_right_rad_s"])
                            for c in read_trial(path).topic("/command").decoded()]
            with make_world(cfg) as w:
                settle(w, cfg, pert)
                t0 = time.perf_counter()
                for cl, cr in commands[:-1]:
                    w.set_tracks(cl, cr)
                    for _ in range(n_sub):
                        w.step()
                bare.append(time.perf_counter() - t0)
    steps = (len(commands) - 1) * n_sub
    sim_s = steps * cfg.physics.timestep_s
    f, b, s = statistics.median(full), statistics.median(bare), statistics.median(setup)
    return {"version": version, "physics_steps": steps, "sim_s": round(sim_s, 3),
            "build_and_settle_s": round(s, 3),
            "physics_only_steps_per_s": round(steps / b), "recording_steps_per_s": round(steps / f),
            "real_time_factor_physics": round(sim_s / b, 1), "real_time_factor_recording": round(sim_s / f, 1),
            "recording_over_physics": round(f / b, 3), "overhead_percent": round(100 * (f / b - 1), 1)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--strategy", default="fa")
    ap.add_argument("--y0", type=float, default=-0.1425)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--engine", action="append", choices=("pybullet", "mujoco", "ode"),
                    help="only this engine (repeatable; default: all three; the ratios need pybullet)")
    args = ap.parse_args()
    base = {"control.strategy": args.strategy, "start.y0_m": args.y0, "duration_s": args.duration,
            "stop_early": False}
    out = {"trial": {"strategy": args.strategy, "y0_m": args.y0, "duration_s": args.duration,
                     "stop_early": False, "repeats": args.repeat}}
    from climb.record.ode_binding import MISSING, available

    wanted = args.engine or ["pybullet", "mujoco", "ode"]
    engines = [e for e in ("pybullet", "mujoco", "ode") if e in wanted and (e != "ode" or available())]
    if "ode" in wanted and "ode" not in engines:
        out["ode"] = {"skipped": MISSING}
    for engine in engines:
        out[engine] = bench(TrialConfig().with_overrides({**base, "physics.engine": engine}), args.repeat)
    pb = out.get("pybullet")
    for engine in engines[1:] if pb else []:
        e = out[engine]
        out[f"{engine}_over_pybullet"] = {
            "physics_only_speed": round(e["physics_only_steps_per_s"] / pb["physics_only_steps_per_s"], 2),
            "recording_speed": round(e["recording_steps_per_s"] / pb["recording_steps_per_s"], 2),
            "build_and_settle_time": round(e["build_and_settle_s"] / pb["build_and_settle_s"], 2)}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
