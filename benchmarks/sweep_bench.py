"""Sweep scaling: the same trials on 1 and on 2 local workers; prints both and the ratio.

    .venv/bin/python benchmarks/sweep_bench.py              # 8 paper trials (real recorder)
    .venv/bin/python benchmarks/sweep_bench.py --trials 12 --workers 1 2
    .venv/bin/python benchmarks/sweep_bench.py --paper      # also time `climb paper` end to end

Target (a 2-core machine): 2 workers at least 1.8x faster than 1. Wall times include
the process pool's start-up (spawn, imports) and the resume scan, as `climb sweep` pays
them. The trials are the first N of the paper's grid, interleaved across strategies and
offsets (full 20 s trials, stopped early by the recorder once climbed over or tipped).
"""

from __future__ import annotations

import argparse
import io
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from climb.sweep.backends import LocalBackend  # noqa: E402
from climb.sweep.experiment import paper_experiment  # noqa: E402
from climb.sweep.runner import run_sweep  # noqa: E402


def machine_busy_s() -> float:
    """CPU-seconds all processes of the machine have used since boot (/proc/stat)."""
    try:
        fields = open("/proc/stat").readline().split()[1:]
    except OSError:
        return float("nan")
    ticks = [int(v) for v in fields]
    idle = ticks[3] + (ticks[4] if len(ticks) > 4 else 0)
    return (sum(ticks[:8]) - idle) / os.sysconf("SC_CLK_TCK")


def own_cpu_s() -> float:
    """CPU-seconds of this process and its reaped children (the pool's workers)."""
    import resource
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def bench(n_trials: int, workers: int) -> tuple[float, float, float]:
    """(wall s, summed per-trial wall s, CPU-s used by *other* processes meanwhile) of
    n_trials on `workers` processes."""
    exp = paper_experiment()
    configs = exp.configs[::max(1, len(exp.configs) // n_trials)][:n_trials]
    sub = replace(exp, configs=tuple(configs))
    with tempfile.TemporaryDirectory(prefix="climb-bench-") as tmp:
        busy0, own0, t0 = machine_busy_s(), own_cpu_s(), time.perf_counter()
        out = run_sweep(sub, Path(tmp), LocalBackend(workers), progress_stream=io.StringIO())
        wall = time.perf_counter() - t0
        others = (machine_busy_s() - busy0) - (own_cpu_s() - own0)
    if out.failed:
        raise SystemExit(f"{len(out.failed)} trials failed: {out.failed[0].error}")
    return wall, sum(r.wall_s for r in out.results), max(0.0, others)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=2,
                    help="runs per worker count, alternating; the fastest is kept (the "
                         "machine may be shared)")
    ap.add_argument("--paper", action="store_true", help="also time `climb paper` (54 trials)")
    args = ap.parse_args()
    print(f"sweep_bench: {args.trials} trials, {os.cpu_count()} CPUs, "
          f"load average before {os.getloadavg()[0]:.2f}")
    runs: dict[int, list[tuple[float, float, float]]] = {w: [] for w in args.workers}
    for i in range(args.repeat):
        for w in (args.workers if i % 2 == 0 else args.workers[::-1]):
            runs[w].append(bench(args.trials, w))
    walls = {}
    for w in args.workers:
        wall, busy, others = min(runs[w])
        walls[w] = wall
        print(f"  {w} worker(s): {wall:6.1f} s wall (best of {args.repeat}: "
              f"{', '.join(f'{r[0]:.1f}' for r in runs[w])}), {args.trials / wall:.2f} trials/s, "
              f"{busy / args.trials:.2f} s per trial (in-worker wall), other processes used "
              f"{others:.1f} CPU-s = {others / wall:.2f} cores meanwhile")
    print(f"  load average after {os.getloadavg()[0]:.2f} (other processes distort the ratio)")
    if 1 in walls:
        for w in args.workers:
            if w != 1:
                print(f"  speed-up {w} workers vs 1: {walls[1] / walls[w]:.2f}x "
                      f"(target >= {0.9 * w:.1f}x)")
    if args.paper:
        with tempfile.TemporaryDirectory(prefix="climb-bench-paper-") as tmp:
            t0 = time.perf_counter()
            res = subprocess.run([sys.executable, "-m", "climb.cli", "paper", "--out", tmp],
                                 capture_output=True, text=True, cwd=REPO)
            wall = time.perf_counter() - t0
        if res.returncode != 0:
            raise SystemExit(f"climb paper failed: {res.stderr.strip().splitlines()[-1:]}")
        print(f"  climb paper (54 trials + analysis + report): {wall:.1f} s wall (target <= 60 s)")


if __name__ == "__main__":
    main()
