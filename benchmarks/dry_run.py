"""`climb sweep --dry-run` of a large [random] table: how long a world takes to build.

    python benchmarks/dry_run.py                  # 100000 worlds of two uniform fields
    python benchmarks/dry_run.py --samples 20000 --repeat 3

Builds the experiment (every world's config and trial id, `load_experiment`) and the
dry run's trial names, as `climb sweep FILE --dry-run` does, and prints the wall and CPU
time per world and the load average before and after (other processes distort the wall
time; the CPU time is this process's). Issue 34 item 12: 16d7abf took about 3 ms a world
(5 minutes for 100000).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

TOML = """name = "dry-run-bench"
[random]
samples = {samples}
seed = 1
"sphere.radius_m" = {{ uniform = [0.04, 0.07] }}
"robot.lateral_friction_ratio" = {{ uniform = [0.3, 0.7] }}
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    from climb.sweep.experiment import load_experiment

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "big.toml"
        path.write_text(TOML.format(samples=args.samples))
        print(f"load average before: {os.getloadavg()[0]:.2f}")
        for r in range(args.repeat):
            w0, c0 = time.perf_counter(), time.process_time()
            exp = load_experiment(path)
            names = [c.file_stem for c in exp.configs]
            wall, cpu = time.perf_counter() - w0, time.process_time() - c0
            print(f"round {r + 1}: {len(names)} worlds in {wall:.1f} s wall, {cpu:.1f} s CPU "
                  f"({1e3 * cpu / len(names):.3f} ms CPU a world)")
        print(f"load average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
