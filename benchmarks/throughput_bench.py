"""Throughput against a baseline commit: the same mixed workload, sweep plus analysis, with
the code of this checkout and with the code of commit 16d7abf (issue 28's "before"), in
one run on one machine.

    python benchmarks/throughput_bench.py                    # 12 worlds, both versions
    python benchmarks/throughput_bench.py --worlds 20 --repeat 2
    python benchmarks/throughput_bench.py --baseline 16d7abf --keep /tmp/tb

The workload (written by this script): `--worlds` randomized worlds (the evaluation
benchmark's distributions, data/experiments/benchmark.toml, its own seed) x {baseline, fa,
robust} x {pybullet, mujoco, ode}, 20 s trials, one `climb sweep` with 2 workers, its
analysis and report included (the command a user runs). The baseline is built from git
into its own folder and virtual environment (``git archive``, ``pip install -e``; kept in
`--cache`, reused while the commit is the same). The two versions run alternately,
`--repeat` times each; a run's wall time is the command's and its CPU time the command's
and all its processes' (``getrusage(RUSAGE_CHILDREN)``). Printed: wall and CPU per
version, their ratios (target: the baseline >= 3 x this checkout's wall time), trials per
CPU-second per engine (from per-engine sweeps without analysis, `--per-engine`), the load
average before and after, and how many trials have the same outcome and failure mode in
both (target >= 97 %; trial ids are the same in both versions).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
WORKLOAD = """name = "throughput"
description = "issue 28's mixed workload: randomized worlds x 3 strategies x 3 engines"
[base]
duration_s = 20.0
start.x0_jitter_m = 0.0
start.yaw_jitter_deg = 10.0
[random]
samples = {worlds}
seed = 20261228
"sphere.radius_m" = {{ uniform = [0.04, 0.07] }}
"sphere.density_kg_m3" = {{ uniform = [1500.0, 3000.0] }}
"sphere.friction" = {{ uniform = [0.5, 1.0] }}
"ground.friction" = {{ uniform = [0.5, 1.0] }}
"robot.lateral_friction_ratio" = {{ uniform = [0.3, 1.0] }}
"start.x0_m" = {{ uniform = [0.05, 0.21] }}
"start.y0_m" = {{ uniform = [-0.165, 0.165] }}
[grid]
"control.strategy" = ["baseline", "fa", "robust"]
"physics.engine" = {engines}
"""


def build_baseline(commit: str, cache: Path) -> Path:
    """The `climb` executable of `commit`, built once into `cache`/`commit`."""
    home = cache / commit
    exe = home / ".venv" / "bin" / "climb"
    if exe.exists():
        return exe
    shutil.rmtree(home, ignore_errors=True)
    home.mkdir(parents=True)
    archive = subprocess.run(["git", "-C", str(REPO), "archive", commit], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(home)], input=archive, check=True)
    subprocess.run([sys.executable, "-m", "venv", str(home / ".venv")], check=True)
    subprocess.run([str(home / ".venv" / "bin" / "pip"), "install", "-q", "-e", str(home)], check=True)
    return exe


def _become_subreaper() -> None:
    """Orphaned descendants (a pool's forkserver outlives the command that started it) are
    re-parented to this process instead of init, so that their CPU time is counted when
    they are reaped (Linux prctl PR_SET_CHILD_SUBREAPER)."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(36, 1, 0, 0, 0) != 0:
        print("throughput_bench: cannot become a child subreaper: CPU times miss orphaned "
              "processes", file=sys.stderr)


def _reap_all() -> None:
    """Wait for every remaining descendant (see `_become_subreaper`)."""
    while True:
        try:
            os.waitpid(-1, 0)
        except ChildProcessError:
            return


def run(exe: Path, workload: Path, out: Path, extra: list[str]) -> tuple[float, float]:
    """(wall s, CPU s of the command and all its processes) of one ``climb sweep``."""
    shutil.rmtree(out, ignore_errors=True)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([str(exe), "sweep", str(workload), "--out", str(out), *extra],
                          capture_output=True, text=True, cwd=str(exe.parents[2]))
    wall = time.perf_counter() - t0
    _reap_all()
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"{exe}: climb sweep failed ({proc.returncode}): {proc.stderr.strip()[-500:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def outcomes(folder: Path) -> dict[str, tuple]:
    import polars as pl

    df = pl.read_parquet(folder / "trials.parquet")
    return {r["trial_id"]: (r["outcome"], r["failure_mode"], r["physics.engine"])
            for r in df.select("trial_id", "outcome", "failure_mode", "physics.engine").iter_rows(named=True)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--worlds", type=int, default=12, help="randomized worlds (x 3 strategies x 3 engines)")
    ap.add_argument("--repeat", type=int, default=1, help="runs per version, alternating")
    ap.add_argument("--baseline", default="16d7abf", help="the commit to compare with")
    ap.add_argument("--cache", type=Path, default=Path(tempfile.gettempdir()) / "climb-throughput",
                    help="where the baseline's tree and venv are kept")
    ap.add_argument("--keep", type=Path, default=None, help="keep the runs' folders here")
    ap.add_argument("--per-engine", action="store_true",
                    help="also trials per CPU-second per engine (one sweep per engine and version)")
    args = ap.parse_args()
    _become_subreaper()
    new = REPO / ".venv" / "bin" / "climb"
    old = build_baseline(args.baseline, args.cache)
    work = args.keep or Path(tempfile.mkdtemp(prefix="climb-throughput-"))
    work.mkdir(parents=True, exist_ok=True)
    engines = ["pybullet", "mujoco", "ode"]
    mixed = work / "mixed.toml"
    mixed.write_text(WORKLOAD.format(worlds=args.worlds, engines=json.dumps(engines)))
    n_trials = args.worlds * 3 * len(engines)
    load0 = os.getloadavg()[0]
    runs: dict[str, list[tuple[float, float]]] = {"baseline": [], "this": []}
    for i in range(args.repeat):
        order = [("baseline", old), ("this", new)] if i % 2 == 0 else [("this", new), ("baseline", old)]
        for name, exe in order:
            runs[name].append(run(exe, mixed, work / f"{name}-{i}", ["--workers", "2"]))
            print(f"{name} run {i}: wall {runs[name][-1][0]:.1f} s, CPU {runs[name][-1][1]:.1f} s", flush=True)
    a, b = outcomes(work / "baseline-0"), outcomes(work / "this-0")
    same = sum(1 for k in a if k in b and a[k][:2] == b[k][:2])
    differ = [(k, a[k], b.get(k)) for k in a if b.get(k) is None or a[k][:2] != b[k][:2]]
    result = {
        "trials": n_trials, "worlds": args.worlds, "baseline_commit": args.baseline,
        "load_average_1min_before": load0,
        "baseline_wall_s": [round(w, 1) for w, _ in runs["baseline"]],
        "this_wall_s": [round(w, 1) for w, _ in runs["this"]],
        "baseline_cpu_s": [round(c, 1) for _, c in runs["baseline"]],
        "this_cpu_s": [round(c, 1) for _, c in runs["this"]],
        "wall_speedup": round(statistics.median(w for w, _ in runs["baseline"])
                              / statistics.median(w for w, _ in runs["this"]), 2),
        "cpu_speedup": round(statistics.median(c for _, c in runs["baseline"])
                             / statistics.median(c for _, c in runs["this"]), 2),
        "same_outcome_and_failure_mode": f"{same}/{len(a)} ({100 * same / max(1, len(a)):.1f} %)",
        "differences": differ[:20],
    }
    if args.per_engine:
        per: dict[str, dict[str, float]] = {}
        for engine in engines:
            one = work / f"{engine}.toml"
            one.write_text(WORKLOAD.format(worlds=args.worlds, engines=json.dumps([engine])))
            for name, exe in (("baseline", old), ("this", new)):
                _, cpu = run(exe, one, work / f"{name}-{engine}", ["--workers", "2", "--no-analyze"])
                per.setdefault(engine, {})[f"{name}_trials_per_cpu_s"] = round(args.worlds * 3 / cpu, 3)
            per[engine]["speedup"] = round(per[engine]["this_trials_per_cpu_s"]
                                           / per[engine]["baseline_trials_per_cpu_s"], 2)
            print(f"{engine}: {per[engine]}", flush=True)
        result["per_engine"] = per
    result["load_average_1min_after"] = os.getloadavg()[0]
    print(json.dumps(result, indent=2))
    if args.keep is None:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
