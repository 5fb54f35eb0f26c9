"""What constant track commands do to the sphere, from the benchmark's riding starts.

For the first N tuning worlds (data/experiments/benchmark-tune.toml) whose sphere starts
within |y0| < 0.07 m of the centre line, run each constant command (c_left, c_right, in
units of v) for 1.5 s of simulated time and report the median change of the sphere
centre's robot-frame position over the first second (dx, dy, m/s), with the per-world dy.
Used to design `edge_steer` (docs/strategies.md):

    .venv/bin/python benchmarks/motion_probe.py [--worlds 14]

The strategy is this file's `Const` class (loaded through the public strategy API); the
command comes from the CLIMB_PROBE_CMD environment variable ("c_left,c_right").
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
from pathlib import Path

from climb.strategies.contract import Command

REPO = Path(__file__).resolve().parents[1]
COMMANDS = [(-1, 0), (0, -1), (1, 0), (0, 1), (-1, 1), (1, -1), (1, 1), (-1, -1)]
LOG: list[tuple[float, float, float]] = []


class Const:
    """Constant command from CLIMB_PROBE_CMD; logs the sphere centre (robot frame)."""

    def __init__(self, config):
        self.v = config.control.omega_rad_s
        self.cl, self.cr = (float(x) for x in os.environ["CLIMB_PROBE_CMD"].split(","))
        LOG.clear()

    def step(self, obs):
        LOG.append((obs.t_s, obs.sphere_robot[0], obs.sphere_robot[1]))
        return Command(1, self.cl * self.v, self.cr * self.v, "constant")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=14)
    args = ap.parse_args()
    from climb.record.runner import run_trial
    from climb.sweep.experiment import load_experiment

    exp = load_experiment(REPO / "data" / "experiments" / "benchmark-tune.toml")
    first: dict[int, object] = {}
    for c in exp.configs:
        first.setdefault(exp.worlds[c.trial_id], c)
    worlds = [(w, c) for w, c in sorted(first.items()) if abs(c.start.y0_m) < 0.07][:args.worlds]
    print(f"{len(worlds)} worlds: " + ", ".join(f"{w} (y0 {c.start.y0_m:+.3f})" for w, c in worlds))
    me = f"{Path(__file__).resolve()}:Const"
    import sys

    from climb.strategies.loader import load_strategy

    log = sys.modules[load_strategy(me).cls.__module__].LOG  # the loaded copy's log
    for cl, cr in COMMANDS:
        os.environ["CLIMB_PROBE_CMD"] = f"{cl},{cr}"
        dxs, dys = [], []
        for _, c in worlds:
            cfg = c.with_overrides({"control.strategy": me, "duration_s": 1.5, "stop_early": False})
            with tempfile.TemporaryDirectory() as tmp:
                run_trial(cfg, tmp)
            t0 = log[0]
            t1 = min(log, key=lambda r: abs(r[0] - 1.0))
            dxs.append(t1[1] - t0[1])
            dys.append(t1[2] - t0[2])
        print(f"command (c_l, c_r) = ({cl:+d}, {cr:+d}) v: median dx {statistics.median(dxs):+.3f} m/s, "
              f"dy {statistics.median(dys):+.3f} m/s; dy per world " + " ".join(f"{d:+.2f}" for d in dys))


if __name__ == "__main__":
    main()
