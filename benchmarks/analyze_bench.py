"""Speed of `climb analyze` on a folder of >= 200 trials against the floor any analysis
pays: mcap's own reader iterating every message of the same files, no decoding.

    .venv/bin/python benchmarks/analyze_bench.py                 # synthetic folder (default)
    .venv/bin/python benchmarks/analyze_bench.py --dir data/runs # an existing folder

The default folder is synthetic (climb/testing/scenarios.py) at realistic size: 20 s at 60 Hz,
every topic, /contacts with 20 points per step (~1 MB per file): 12 distinct trials of
all outcomes, copied to --n files (content repeats do not help either side: every file is
read and decoded in full). It is cached in /tmp/climb_analyze_bench. Prints the times,
the per-file cost and the ratios; target: analysis <= 1.5 x bare iteration.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def make_folder(folder: Path, n: int) -> str:
    from climb.config import TrialConfig
    from climb.testing import SCENARIOS, scenario, write_trial

    folder.mkdir(parents=True, exist_ok=True)
    have = sorted(folder.glob("*.mcap"))
    if len(have) >= n:
        return f"synthetic (cached in {folder})"
    protos = []
    for i in range(12):
        kind = SCENARIOS[i % len(SCENARIOS)]
        strategy = "fa" if i % 2 == 0 else "baseline"
        cfg = TrialConfig().with_overrides({"control.strategy": strategy, "seed": i})
        p = folder / f"proto_{i:02d}_{kind}.mcap"
        write_trial(p, scenario(kind, duration_s=20.0, config=cfg), ground_points_per_side=9)
        protos.append(p)
    for j in range(len(protos), n):
        shutil.copyfile(protos[j % len(protos)], folder / f"copy_{j:04d}.mcap")
    return f"synthetic, generated now in {folder}"


def bare_iteration(files: list[Path]) -> int:
    from mcap.reader import make_reader

    count = 0
    for f in files:
        with open(f, "rb") as fh:
            for _ in make_reader(fh).iter_messages():
                count += 1
    return count


def best_of(k: int, fn):
    best = None
    out = None
    for _ in range(k):
        t0 = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t0
        best = dt if best is None else min(best, dt)
    return best, out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dir", type=Path, help="folder of recordings (default: synthetic)")
    ap.add_argument("--n", type=int, default=200, help="synthetic files (default 200)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--repeat", type=int, default=3, help="interleaved rounds (median reported)")
    args = ap.parse_args()

    from climb.analyze.batch import analyze_paths, find_trials

    if args.dir:
        folder, source = args.dir, f"recorded trials in {args.dir}"
    else:
        folder = Path("/tmp/climb_analyze_bench")
        source = make_folder(folder, args.n)
    files = find_trials([folder]).files
    size_mb = sum(f.stat().st_size for f in files) / 1e6
    print(f"folder: {len(files)} files, {size_mb:.0f} MB ({source}); {os.cpu_count()} cores")

    # Interleaved rounds (bare, 1 process, pool): the machine is shared, so each round's
    # ratio compares runs made under about the same load; the median round is reported.
    rounds = []
    for r in range(args.repeat):
        t_bare, n_msgs = best_of(1, lambda: bare_iteration(files))
        t_one, df = best_of(1, lambda: analyze_paths(files, workers=1))
        t_pool, df = best_of(1, lambda: analyze_paths(files, workers=args.workers))
        rounds.append((t_one / t_bare, t_bare, t_one, t_pool))
        print(f"round {r + 1}: bare {t_bare:.2f} s, analysis workers=1 {t_one:.2f} s "
              f"({t_one / t_bare:.2f} x), workers={args.workers} {t_pool:.2f} s "
              f"({t_pool / t_bare:.2f} x)")
    rounds.sort()
    _, t_bare, t_one, t_pool = rounds[len(rounds) // 2]
    n = len(files)
    print(f"median round: bare iteration (mcap make_reader().iter_messages(), 1 process, no "
          f"decoding): {t_bare:.2f} s ({n_msgs / t_bare / 1e3:.0f} k msg/s, "
          f"{t_bare / n * 1e3:.1f} ms/file)")
    print(f"median round: analyze_paths workers=1: {t_one:.2f} s ({t_one / n * 1e3:.1f} ms/file), "
          f"ratio {t_one / t_bare:.2f} x bare")
    print(f"median round: analyze_paths workers={args.workers}: {t_pool:.2f} s "
          f"({t_pool / n * 1e3:.1f} ms/file), ratio {t_pool / t_bare:.2f} x bare (1-process bare)")
    ok = df.filter(df.get_column("status") == "ok").height
    print(f"rows: {df.height}, status ok: {ok}; target <= 1.5 x: "
          f"{'met' if t_one / t_bare <= 1.5 else 'NOT met'} single-process, "
          f"{'met' if t_pool / t_bare <= 1.5 else 'NOT met'} with the pool")
    return 0


if __name__ == "__main__":
    sys.exit(main())
