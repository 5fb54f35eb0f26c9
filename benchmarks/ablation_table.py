"""The ablation table of docs/engines.md (issue 16): each remaining pybullet/MuJoCo
difference switched on its own, what it changes in the mechanism and in the climb rates.

    python benchmarks/ablation_table.py data/ablation [--experiment data/experiments/ablation.toml]

Reads the sweep's ``trials.parquet`` (analyze/ columns with analyze.motions' per-trial
``m{k}_*`` columns). For every one-at-a-time setting of the experiment
(`analyze.engine_tables.parameter_slices`: one field changed, the others at the base config) and
every engine that ran it, one row:

- climb rate per strategy, climbed / trials, and the change against the same engine's base
  config in points (percentage points of the climb rate);
- the mechanism, pooled as analyze's motions.csv (`analyze.motions.motions_table`):
  baseline (motion 0, both tracks forward): the share of the robot's weight on the sphere
  and P2's rate along x (mm/s; negative = the sphere moves rearward under the robot, i.e.
  the belts work it out); fa: Motion 1's yaw rate (deg/s) and P2's rate across (dy, mm/s;
  Fig. 6 wants it negative), Motion 2's P2 rate along (dx, mm/s; Fig. 6 wants it
  negative), and the weight on the sphere over Motions 1-3.

With ``--turning``, two flat-ground columns per row from tests/record/validation.py (the robot
alone, heading 0 and 30 deg): the pivot (c_r, c_l) = (0, -v) and the spin (v, -v) yaw
rates (deg/s) and the pivot's turning centre y (m), in the row's config.

Then the base config in both engines: climb rate per strategy and engine, the difference
(pybullet - MuJoCo, points) and the share of worlds (offset, seed) with the same outcome.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import polars as pl

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from climb.analyze.motions import motions_table  # noqa: E402
from tests.record.validation import flat_drive  # noqa: E402
from climb.analyze.engine_tables import ENGINE, parameter_slices  # noqa: E402
from climb.sweep.experiment import load_experiment  # noqa: E402
from climb.analyze.render import markdown_table  # noqa: E402
from climb.analyze.tables import with_success  # noqa: E402

STRATEGIES = ("baseline", "fa")


def _f(v, digits: int = 1) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    return f"{v:.{digits}f}"


def _rate(rows: pl.DataFrame, strategy: str) -> tuple[int, int]:
    r = with_success(rows.filter(pl.col("control.strategy") == strategy))
    return int(r["success"].sum()), r.height


def _motion(table: pl.DataFrame, strategy: str, motion: int, col: str):
    if table.is_empty():
        return None
    r = table.filter((pl.col("strategy") == strategy) & (pl.col("motion") == motion))
    return r[col][0] if r.height else None


def _weighted_load(table: pl.DataFrame, strategy: str, motions: tuple[int, ...]):
    if table.is_empty():
        return None
    r = table.filter((pl.col("strategy") == strategy) & pl.col("motion").is_in(list(motions)))
    r = r.filter(pl.col("sphere_load_share").is_not_null())
    if not r.height:
        return None
    w = r["n_steps"].to_numpy().astype(float)
    return float(np.sum(r["sphere_load_share"].to_numpy() * w) / w.sum())


def mechanism(rows: pl.DataFrame) -> dict[str, object]:
    t = motions_table(rows.rename({"control.strategy": "strategy"}) if "strategy" not in rows.columns else rows,
                      by=("strategy",))
    yaw = _motion(t, "fa", 1, "yaw_rate_rad_s")
    return {"b_load": _weighted_load(t, "baseline", (0,)), "b_dx": _motion(t, "baseline", 0, "dx_mm_s"),
            "m1_yaw": None if yaw is None else math.degrees(yaw), "m1_dy": _motion(t, "fa", 1, "dy_mm_s"),
            "m2_dx": _motion(t, "fa", 2, "dx_mm_s"), "fa_load": _weighted_load(t, "fa", (1, 2, 3))}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("sweep_dir", type=Path)
    ap.add_argument("--experiment", type=Path, default=Path("data/experiments/ablation.toml"))
    ap.add_argument("--turning", action="store_true", help="add the flat-ground turning columns")
    args = ap.parse_args()
    trials = pl.read_parquet(args.sweep_dir / "trials.parquet")
    if "status" in trials.columns:
        trials = trials.filter(pl.col("status") == "ok")
    exp = load_experiment(args.experiment)
    slices = parameter_slices(trials, exp)
    base = slices[0][2]
    base_rate = {}
    for eng in ("pybullet", "mujoco"):
        rows = base.filter(pl.col(ENGINE) == eng)
        for s in STRATEGIES:
            k, n = _rate(rows, s)
            base_rate[eng, s] = k / n if n else float("nan")
    header = ["setting", "engine", "baseline climbed", "Δ baseline (points)", "fa climbed", "Δ fa (points)",
              "baseline: weight on sphere", "baseline: P2 dx (mm/s)", "fa Motion 1: yaw (deg/s)",
              "fa Motion 1: P2 dy (mm/s)", "fa Motion 2: P2 dx (mm/s)", "fa: weight on sphere (M1-3)"]
    if args.turning:
        header += ["flat pivot (0, -v) at 0 / 30 deg (deg/s)", "pivot centre y (m)", "flat spin (v, -v) (deg/s)"]
    out = []
    for field, value, rows in slices:
        label = "base config" if field == "base config" else f"{field} = {value:g}" if isinstance(value, float) \
            else f"{field} = {value}"
        for eng in ("pybullet", "mujoco"):
            er = rows.filter(pl.col(ENGINE) == eng)
            if not er.height:
                continue
            cells = [label, eng]
            for s in STRATEGIES:
                k, n = _rate(er, s)
                cells.append(f"{k}/{n} ({100 * k / n:.0f} %)" if n else "–")
                cells.append("" if field == "base config" or not n else f"{100 * (k / n - base_rate[eng, s]):+.0f}")
            m = mechanism(er)
            cells += [_f(m["b_load"], 2), _f(m["b_dx"]), _f(m["m1_yaw"]), _f(m["m1_dy"]), _f(m["m2_dx"]),
                      _f(m["fa_load"], 2)]
            if args.turning:
                over = {ENGINE: eng} if field == "base config" else {ENGINE: eng, field: value}
                cfg = exp.base.with_overrides(over)
                v = cfg.control.omega_rad_s
                p0, p30 = (flat_drive(cfg, -v, 0.0, h) for h in (0.0, 30.0))
                spin = flat_drive(cfg, -v, v, 0.0)
                cells += [f"{math.degrees(p0.yaw_rate_rad_s):.1f} / {math.degrees(p30.yaw_rate_rad_s):.1f}",
                          f"{p0.icr_y_m:+.3f}", f"{math.degrees(spin.yaw_rate_rad_s):.1f}"]
            out.append(cells)
    print(markdown_table(header, out))
    # The base config: engines paired by world (offset, seed).
    print()
    rows = []
    for s in STRATEGIES:
        b = with_success(base.filter(pl.col("control.strategy") == s))
        pb = b.filter(pl.col(ENGINE) == "pybullet").select("start.y0_m", "seed", pl.col("success").alias("pb"))
        mj = b.filter(pl.col(ENGINE) == "mujoco").select("start.y0_m", "seed", pl.col("success").alias("mj"))
        pair = pb.join(mj, on=["start.y0_m", "seed"])
        n = pair.height
        if not n:
            continue
        kp, km = int(pair["pb"].sum()), int(pair["mj"].sum())
        same = int((pair["pb"] == pair["mj"]).sum())
        rows.append([s, f"{kp}/{n} ({100 * kp / n:.0f} %)", f"{km}/{n} ({100 * km / n:.0f} %)",
                     f"{100 * (kp - km) / n:+.0f}", f"{same}/{n} ({100 * same / n:.0f} %)",
                     "yes" if abs(kp - km) / n <= 0.10 else "no"])
    print(markdown_table(["strategy", "pybullet climbed", "MuJoCo climbed", "pybullet - MuJoCo (points)",
                          "same outcome (worlds)", "within 10 points"], rows))


if __name__ == "__main__":
    main()
