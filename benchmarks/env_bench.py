"""Steps per second of climb/CrossSphere-v0 (climb.env) against `climb record`'s closed loop.

    python benchmarks/env_bench.py [--engine pybullet mujoco ode] [--duration 10] [--episodes 2]

Every case drives the same trial, both tracks forward at control.omega_rad_s from t = 0
(the `baseline` strategy's command) with ``stop_early = false`` so that every episode runs
its full ``duration_s``, and counts control steps per second of wall time over whole
episodes (world built, settled, stepped; reset included):

- ``record``: `climb.record.runner.run_trial` with strategy ``baseline`` (the recording
  written, as `climb record` does);
- ``env N=1``: one environment, nothing recorded (the outcome is still classified at
  each episode's end);
- ``env N=1 + RecordTrial``: the same, each episode also written as a recording;
- ``env N=2 sync`` / ``env N=2 async``: ``gymnasium.make_vec(..., num_envs=2,
  vectorization_mode=...)``, steps of both environments counted, over as many vector
  steps as ``episodes`` episodes of one take (autoreset starts the next episodes).

Prints one line per case (steps, seconds, steps/s) and the machine's load (`uptime`):
the numbers depend on what else the 2 cores run.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def _config(engine: str, duration_s: float) -> dict:
    return {"physics.engine": engine, "duration_s": duration_s, "stop_early": False}


def bench_record(engine: str, duration_s: float, episodes: int, out: Path) -> tuple[int, float]:
    from climb.config import TrialConfig
    from climb.record.runner import run_trial
    from climb.trialfile import read_trial

    steps, t0 = 0, time.perf_counter()
    for seed in range(episodes):
        cfg = TrialConfig().with_overrides({**_config(engine, duration_s), "control.strategy": "baseline",
                                            "seed": seed})
        res = run_trial(cfg, out / "record")
        steps += len(read_trial(res.path, topics={"/command"}).topic("/command"))
    return steps, time.perf_counter() - t0


def bench_env(engine: str, duration_s: float, episodes: int, out: Path | None) -> tuple[int, float]:
    import gymnasium as gym

    import climb.env as cenv

    env = gym.make(cenv.ENV_ID, config=_config(engine, duration_s))
    if out is not None:
        env = cenv.RecordTrial(env, out / "env", strategy="baseline")
    w = env.action_space.high.copy()
    steps, t0 = 0, time.perf_counter()
    for seed in range(episodes):
        env.reset(seed=100 + seed)
        steps += 1
        while True:
            _, _, term, trunc, _ = env.step(w)
            steps += 1
            if term or trunc:
                break
    dt = time.perf_counter() - t0
    env.close()
    return steps, dt


def bench_vec(engine: str, duration_s: float, episodes: int, mode: str) -> tuple[int, float]:
    import gymnasium as gym
    import numpy as np

    import climb.env as cenv

    vec = gym.make_vec(cenv.ENV_ID, num_envs=2, vectorization_mode=mode,
                       config=_config(engine, duration_s))
    w = np.tile(vec.single_action_space.high, (2, 1))
    rate = 60.0
    per_episode = int(duration_s * rate) + 1
    n = episodes * per_episode
    t0 = time.perf_counter()
    vec.reset(seed=200)
    for _ in range(n):
        vec.step(w)
    dt = time.perf_counter() - t0
    vec.close()
    return 2 * n, dt


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engine", nargs="+", default=["pybullet"])
    ap.add_argument("--duration", type=float, default=10.0, help="duration_s of each episode (s)")
    ap.add_argument("--episodes", type=int, default=2, help="episodes per case (per environment)")
    args = ap.parse_args(argv)
    print(f"env_bench: duration_s = {args.duration:g}, {args.episodes} episode(s) per case; "
          f"load: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f} "
          f"(1, 5, 15 min) on {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory(prefix="env_bench_") as tmp:
        out = Path(tmp)
        for engine in args.engine:
            cases = [("record (climb record, baseline)", lambda: bench_record(engine, args.duration, args.episodes, out)),
                     ("env N=1", lambda: bench_env(engine, args.duration, args.episodes, None)),
                     ("env N=1 + RecordTrial", lambda: bench_env(engine, args.duration, args.episodes, out)),
                     ("env N=2 sync", lambda: bench_vec(engine, args.duration, args.episodes, "sync")),
                     ("env N=2 async", lambda: bench_vec(engine, args.duration, args.episodes, "async"))]
            for name, run in cases:
                steps, dt = run()
                print(f"{engine:9s} {name:34s} {steps:6d} steps {dt:8.2f} s {steps / dt:8.0f} steps/s",
                      flush=True)
    print(f"load after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
