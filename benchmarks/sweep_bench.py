"""A sweep against its physics: trials per second of a 2-worker sweep, and of the same
trials' physics alone; 2 workers against 1; `climb paper` end to end beside its physics.

    python benchmarks/sweep_bench.py                         # 8 paper trials, pybullet
    python benchmarks/sweep_bench.py --trials 27 --engine pybullet mujoco ode
    python benchmarks/sweep_bench.py --workers 1 2           # also the 2-vs-1 speed-up
    python benchmarks/sweep_bench.py --paper                 # also `climb paper` (54 trials)
    python benchmarks/sweep_bench.py --trials 0 --paper      # only `climb paper`

Sweep: the first N trials of the paper's grid (interleaved across strategies and offsets,
full 20 s trials stopped early by the recorder), run by `climb.sweep.runner.run_sweep` on
a local pool (spawn, imports and the resume scan included, as `climb sweep` pays them;
2 workers on 2 cores write inline). Physics alone: the same trials on the same kind of
pool (spawn, 2 workers), each building its world, settling it and replaying its recorded
commands open-loop (the engines are deterministic: the same trajectory), nothing read,
sensed or written. Both are repeated, interleaved; the ratio of each repeat is
``physics-alone wall / sweep wall`` (= sweep trials/s over physics-alone trials/s; target
>= 0.8), reported per repeat and as the median. The load average (`uptime`'s first
figure) is printed before and after: other processes distort every wall time.

``--paper``: `climb paper --out TMP` as a subprocess (54 trials, analysis, report; target
<= 15 s), then the physics alone of its 54 trials on 2 workers, and the analysis alone
(`climb analyze`-equivalent step of `climb paper` on the same files).
"""

from __future__ import annotations

import argparse
import io
import json
import os
import statistics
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


def physics_job(cfg_json: str, commands: list[tuple[float, float]]) -> float:
    """One trial's physics alone (world, settling, the commands open-loop); its wall s."""
    t0 = time.perf_counter()
    from climb.config import TrialConfig
    from climb.record.engines import make_world
    from climb.record.runner import control_substeps
    from climb.record.scene import draw_perturbation, settle

    cfg = TrialConfig.from_dict(json.loads(cfg_json), source="bench")
    n_sub = control_substeps(cfg)
    with make_world(cfg) as w:
        settle(w, cfg, draw_perturbation(cfg))
        for cl, cr in commands[:-1]:
            w.set_tracks(cl, cr)
            for _ in range(n_sub):
                w.step()
    return time.perf_counter() - t0


def _single_thread() -> None:
    from climb.sweep.backends import SINGLE_THREAD_ENV

    for k, v in SINGLE_THREAD_ENV.items():
        os.environ.setdefault(k, v)


def physics_alone(jobs: list[tuple[str, list]], workers: int) -> float:
    """Wall s of every job's physics on a spawn pool of `workers` (start-up included)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    t0 = time.perf_counter()
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_single_thread) as pool:
        list(pool.map(physics_job, *zip(*jobs)))
    return time.perf_counter() - t0


def recorded_commands(path: Path) -> list[tuple[float, float]]:
    from climb.trialfile import read_trial

    return [(c["c_left_rad_s"], c["c_right_rad_s"]) for c in read_trial(path, {"/command"}).topic("/command").decoded()]


def sweep_once(configs, workers: int) -> tuple[float, list[tuple[str, list]]]:
    """(wall s of a sweep of `configs` on `workers`, the physics-alone jobs of its trials)."""
    exp = paper_experiment()
    sub = replace(exp, configs=tuple(configs))
    with tempfile.TemporaryDirectory(prefix="climb-bench-") as tmp:
        t0 = time.perf_counter()
        out = run_sweep(sub, Path(tmp), LocalBackend(workers), progress_stream=io.StringIO())
        wall = time.perf_counter() - t0
        if out.failed:
            raise SystemExit(f"{len(out.failed)} trials failed: {out.failed[0].error}")
        jobs = [(json.dumps(c.to_dict()), recorded_commands(Path(tmp) / f"{c.file_stem}.mcap"))
                for c in configs]
    return wall, jobs


def bench_engine(engine: str, n_trials: int, workers_list: list[int], repeat: int) -> dict:
    base = {} if engine == "pybullet" else {"physics.engine": engine}
    exp = paper_experiment(base)
    configs = list(exp.configs[::max(1, len(exp.configs) // n_trials)][:n_trials])
    sweeps: dict[int, list[float]] = {w: [] for w in workers_list}
    phys: list[float] = []
    ratios: list[float] = []
    for i in range(repeat):
        for w in (workers_list if i % 2 == 0 else workers_list[::-1]):
            wall, jobs = sweep_once(configs, w)
            sweeps[w].append(wall)
            if w == max(workers_list):
                p = physics_alone(jobs, w)
                phys.append(p)
                ratios.append(p / wall)
    wmax = max(workers_list)
    out = {"trials": n_trials, "workers": wmax,
           "sweep_wall_s": [round(x, 2) for x in sweeps[wmax]],
           "physics_alone_wall_s": [round(x, 2) for x in phys],
           "sweep_trials_per_s": round(n_trials / statistics.median(sweeps[wmax]), 3),
           "physics_alone_trials_per_s": round(n_trials / statistics.median(phys), 3),
           "ratio_per_repeat": [round(r, 3) for r in ratios],
           "ratio_median": round(statistics.median(ratios), 3)}
    if 1 in sweeps and wmax != 1:
        out["sweep_1_worker_wall_s"] = [round(x, 2) for x in sweeps[1]]
        out[f"speed_up_{wmax}_vs_1"] = round(min(sweeps[1]) / min(sweeps[wmax]), 2)
    return out


def bench_paper() -> dict:
    with tempfile.TemporaryDirectory(prefix="climb-bench-paper-") as tmp:
        t0 = time.perf_counter()
        res = subprocess.run([sys.executable, "-m", "climb.cli", "paper", "--out", tmp],
                             capture_output=True, text=True, cwd=REPO)
        wall = time.perf_counter() - t0
        if res.returncode != 0:
            raise SystemExit(f"climb paper failed: {res.stderr.strip().splitlines()[-1:]}")
        runs = Path(tmp) / "runs"
        exp = paper_experiment()
        jobs = [(json.dumps(c.to_dict()), recorded_commands(runs / f"{c.file_stem}.mcap")) for c in exp.configs]
        phys = physics_alone(jobs, 2)
        t1 = time.perf_counter()
        res2 = subprocess.run([sys.executable, "-m", "climb.cli", "analyze", str(runs), "--out",
                               str(Path(tmp) / "again")], capture_output=True, text=True, cwd=REPO)
        analyze_s = time.perf_counter() - t1
    return {"climb_paper_wall_s": round(wall, 1), "physics_alone_wall_s_2_workers": round(phys, 1),
            "climb_analyze_wall_s": round(analyze_s, 1) if res2.returncode == 0 else None,
            "ratio_physics_over_paper": round(phys / wall, 3)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--workers", type=int, nargs="+", default=[2])
    ap.add_argument("--engine", nargs="+", default=["pybullet"])
    ap.add_argument("--repeat", type=int, default=2, help="interleaved runs of each (default 2)")
    ap.add_argument("--paper", action="store_true", help="also `climb paper` (54 trials) end to end")
    args = ap.parse_args()
    report: dict = {"cpus": os.cpu_count(), "load_average_1min_before": round(os.getloadavg()[0], 2)}
    for engine in args.engine if args.trials > 0 else []:  # --trials 0: only --paper
        report[engine] = bench_engine(engine, args.trials, sorted(set(args.workers)), args.repeat)
        print(f"{engine}: {json.dumps(report[engine])}", file=sys.stderr)
    if args.paper:
        report["paper"] = bench_paper()
    report["load_average_1min_after"] = round(os.getloadavg()[0], 2)
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
