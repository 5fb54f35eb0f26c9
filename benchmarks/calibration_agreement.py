"""Across engines: do calibrated engines agree better with another engine on held-out worlds?

    python benchmarks/calibration_agreement.py --reference mujoco --engine pybullet \\
        --calibrated data/calibrate/pybullet-to-mujoco/calibrated.toml \\
        --default-runs data/paper-engines/runs --out data/calibrate/agreement-pybullet [--workers 2]

The held-out worlds are the paper's grid at seeds 1 and 2 (both strategies, nine offsets:
36 worlds; the calibrations fit seed 0's trials). The reference engine's and the engine's
default-model trials of them are read from --default-runs (``climb sweep
data/experiments/paper-engines.toml --out data/paper-engines``); the calibrated model's are
recorded into OUT/runs (resumable). Prints, for the default and the calibrated model, the
paired outcome agreement with the reference (same outcome on the same world; Wilson
interval) and the difference of climb rates (Newcombe's paired interval), as analyze's
engine tables compute them (`climb.analyze.engine_tables.pair_engines`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import polars as pl  # noqa: E402

from climb.analyze.batch import analyze_paths  # noqa: E402
from climb.analyze.engine_tables import pair_engines  # noqa: E402
from climb.config import PAPER_Y0_M, load_config  # noqa: E402
from climb.sweep.backends import LocalBackend  # noqa: E402
from climb.sweep.experiment import experiment_from_grid  # noqa: E402
from climb.sweep.runner import run_sweep  # noqa: E402

HELD_OUT = {"control.strategy": ["baseline", "fa"], "start.y0_m": list(PAPER_Y0_M), "seed": [1, 2]}
ON = ["control.strategy", "start.y0_m", "seed"]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--reference", required=True)
    ap.add_argument("--engine", required=True)
    ap.add_argument("--calibrated", type=Path, required=True)
    ap.add_argument("--default-runs", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    base = load_config(args.calibrated)
    if base.physics.engine != args.engine:
        sys.exit(f"{args.calibrated}: a {base.physics.engine} model, not {args.engine}")
    exp = experiment_from_grid("held-out", HELD_OUT, base=base)
    outcome = run_sweep(exp, args.out / "runs", LocalBackend(args.workers))
    cal = analyze_paths(outcome.paths, workers=1).with_columns(pl.lit("calibrated").alias("model"))
    default = analyze_paths([args.default_runs], workers=1)
    seeds = pl.col("seed").is_in([1, 2])
    ref = default.filter((pl.col("physics.engine") == args.reference) & seeds).with_columns(
        pl.lit("reference").alias("model"))
    dflt = default.filter((pl.col("physics.engine") == args.engine) & seeds).with_columns(
        pl.lit("default").alias("model"))
    cols = ["model", "outcome", "status", *ON]
    rows = pl.concat([d.select([c for c in cols if c in d.columns]) for d in (ref, dflt, cal)], how="diagonal")
    print(f"held-out worlds: {len(exp)} per model; reference {args.reference}, engine {args.engine}, "
          f"calibrated model {args.calibrated}")
    print("\n| model | worlds paired | same outcome as the reference | climb rate minus the reference's (Newcombe 95 %) |"
          "\n|---|---|---|---|")
    for model in ("default", "calibrated"):
        p = pair_engines(rows, model, "reference", ON, engine_field="model")
        c = p.counts
        lo, hi = c.agreement()
        d, dlo, dhi = c.difference()
        print(f"| {args.engine} {model} | {c.n} | {c.same}/{c.n} ({100 * c.same / c.n:.0f} %, CI {100 * lo:.0f}–"
              f"{100 * hi:.0f} %) | {100 * d:+.0f} [{100 * dlo:+.0f}, {100 * dhi:+.0f}] points |")
    for model, frame in (("reference", ref), ("default", dflt), ("calibrated", cal)):
        k = frame.filter(pl.col("outcome") == "climbed").height
        print(f"{model}: climbed {k}/{frame.height}")


if __name__ == "__main__":
    main()
