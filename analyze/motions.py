"""The motions' mechanisms, measured: what each commanded motion actually does (pure, polars).

The paper's strategy relies on its Fig. 6: Motion 1 (c_r = 0, c_l = -v) pivots the robot
about P3 and moves the sphere contact P2 toward the right edge (-y); Motion 2 (c_r = v,
c_l = 0) moves P2 rearward (-x) into D1 ∩ D2; Motion 3 (both forward) drives over, P2
going rearward (-x). Per trial and motion k (0 = S undefined, 1, 2, 3), from /command,
/stability, /robot/state and /contacts (`trial_motion_columns`, prefix ``m{k}_``):

- ``n_steps``: control steps at which motion k was commanded;
- ``n_pairs``, ``dx_mm_s``, ``dy_mm_s``: the mean rate of P2 in the robot frame over
  consecutive control steps that both have P2, motion k commanded at the earlier one;
  pairs faster than `MAX_P2_SPEED_M_S` (a contact jumping to another place, not motion)
  are skipped;
- ``yaw_rate_rad_s``: mean turn rate about the robot's z axis during motion k;
- ``icr_n``, ``icr_x_m``, ``icr_y_m``: the instantaneous centre of rotation in the robot
  frame, (-v_y / r, v_x / r) with v the centre-of-mass velocity in the robot frame and r
  the yaw rate (the centre of mass is at robot-frame (0, 0)); median over the steps with
  |r| >= `MIN_YAW_RATE_RAD_S` (icr_n of them), so a near-straight motion does not put
  it at infinity;
- ``icr_near_p2_share``: share of those steps whose centre of rotation is nearer to P2
  (the sphere contact) than to P3 (where Fig. 6 puts the pivot), both as recorded;
- ``sphere_load_share``: mean share of the robot's weight (robot.mass_kg x 9.81 N)
  carried by the sphere (sum of robot-sphere normal forces) during motion k;
- ``p2_x_m``, ``p2_y_m``: median P2 (robot frame) during motion k.

``s_undefined_share``: of the control steps with a sphere contact (P2 recorded; there are
``n_sphere_contact_steps`` of them), the share whose S is undefined.

`motions_table` pools these over the trials of a strategy (`motions.csv`); intervals are
95 % cluster-bootstrap intervals with the trial as the unit (`analyze.stats`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import polars as pl

from analyze.classify import normalised, rotate_inverse
from analyze.stats import pooled_mean_interval

MOTIONS = (0, 1, 2, 3)
MAX_P2_SPEED_M_S = 1.0
MIN_YAW_RATE_RAD_S = 0.05
GRAVITY_M_S2 = 9.81

#: What Fig. 6 says each motion does to P2 (robot frame), and the test of it.
FIG6 = {
    0: ("(not in Fig. 7: S undefined, both tracks forward)", None),
    1: ("P2 toward the right edge (-y), pivoting about P3", ("dy", -1)),
    2: ("P2 rearward (-x), into D1 ∩ D2", ("dx", -1)),
    3: ("drive over: P2 rearward (-x)", ("dx", -1)),
}

_STATS = ("n_steps", "n_pairs", "dx_mm_s", "dy_mm_s", "yaw_rate_rad_s", "icr_n", "icr_x_m",
          "icr_y_m", "icr_near_p2_share", "sphere_load_share", "p2_x_m", "p2_y_m")
_INT_STATS = {"n_steps", "n_pairs", "icr_n"}

#: Per-trial columns (name -> dtype) this module adds to trials.parquet.
COLUMNS: dict[str, pl.DataType] = {"s_undefined_share": pl.Float64, "n_sphere_contact_steps": pl.Int64}
for _k in MOTIONS:
    for _s in _STATS:
        COLUMNS[f"m{_k}_{_s}"] = pl.Int64 if _s in _INT_STATS else pl.Float64


def s_undefined(stab: pl.DataFrame) -> tuple[float | None, int]:
    """(share of the /stability rows with P2 whose S is undefined, number of rows with P2);
    the share is None without any P2."""
    with_p2 = stab.filter(pl.col("p2_x_m").is_not_null() & pl.col("p2_x_m").is_not_nan())
    if not with_p2.height:
        return None, 0
    return float(with_p2.get_column("s_rad").is_null().sum() / with_p2.height), with_p2.height


def s_undefined_table(trials: pl.DataFrame, by: tuple[str, ...] = ("strategy",)) -> pl.DataFrame:
    """Per group: trials, control steps with a sphere contact, and the pooled share of them
    whose S is undefined (with the smallest and largest per-trial share)."""
    if "s_undefined_share" not in trials.columns:
        return pl.DataFrame()
    sub = trials.filter(pl.col("n_sphere_contact_steps").fill_null(0) > 0)
    return (sub.group_by(list(by))
            .agg(pl.len().alias("n_trials"),
                 pl.col("n_sphere_contact_steps").sum().alias("sphere_contact_steps"),
                 (pl.col("s_undefined_share") * pl.col("n_sphere_contact_steps")).sum().alias("_u"),
                 pl.col("s_undefined_share").min().alias("min_trial_share"),
                 pl.col("s_undefined_share").max().alias("max_trial_share"))
            .with_columns((pl.col("_u") / pl.col("sphere_contact_steps")).alias("s_undefined_share"))
            .drop("_u").sort(list(by)))


def steps_frame(cmd: pl.DataFrame, stab: pl.DataFrame, vel: pl.DataFrame | None = None,
                load: pl.DataFrame | None = None) -> pl.DataFrame:
    """One row per control step (the /command times): motion, P2/P3 (robot frame), and,
    when given, the robot's velocities (world) and orientation, the sphere load."""
    p = stab.select("t_ns", "p2_x_m", "p2_y_m", "p3_x_m", "p3_y_m")
    out = cmd.select("t_ns", "t_s", "motion").join(p, on="t_ns", how="left")
    if vel is not None:
        out = out.join(vel.drop("t_s"), on="t_ns", how="left")
    if load is not None:
        out = out.join(load.select("t_ns", "sphere_load_n"), on="t_ns", how="left")
    return out.sort("t_ns")


def _finite(a: np.ndarray) -> np.ndarray:
    return np.isfinite(a)


def trial_motion_columns(steps: pl.DataFrame, mass_kg: float) -> dict[str, Any]:
    """The ``m{k}_*`` columns of one trial from its `steps_frame` (module docstring)."""
    out: dict[str, Any] = {name: None for name in COLUMNS if name.startswith("m")}
    n = steps.height
    motion = steps.get_column("motion").to_numpy()
    t = steps.get_column("t_s").to_numpy().astype(float)
    px = steps.get_column("p2_x_m").cast(pl.Float64).fill_null(np.nan).to_numpy()
    py = steps.get_column("p2_y_m").cast(pl.Float64).fill_null(np.nan).to_numpy()
    p3x = steps.get_column("p3_x_m").cast(pl.Float64).fill_null(np.nan).to_numpy()
    p3y = steps.get_column("p3_y_m").cast(pl.Float64).fill_null(np.nan).to_numpy()
    # P2 rates over consecutive step pairs (motion of the earlier step)
    if n >= 2:
        dt = np.diff(t)
        ok = (dt > 0) & _finite(px[:-1]) & _finite(px[1:]) & _finite(py[:-1]) & _finite(py[1:])
        with np.errstate(invalid="ignore", divide="ignore"):
            rx = np.where(ok, np.diff(px) / np.where(dt > 0, dt, 1.0), np.nan)
            ry = np.where(ok, np.diff(py) / np.where(dt > 0, dt, 1.0), np.nan)
        ok &= np.hypot(rx, ry) <= MAX_P2_SPEED_M_S
        m_pair = motion[:-1]
    else:
        ok = np.zeros(0, bool)
        rx = ry = np.zeros(0)
        m_pair = np.zeros(0, motion.dtype)
    # yaw rate and ICR (robot frame)
    yaw = icr_x = icr_y = None
    if "wz_rad_s" in steps.columns:
        q = steps.select("qx", "qy", "qz", "qw").cast(pl.Float64).fill_null(np.nan).to_numpy()
        v = steps.select("vx_m_s", "vy_m_s", "vz_m_s").cast(pl.Float64).fill_null(np.nan).to_numpy()
        w = steps.select("wx_rad_s", "wy_rad_s", "wz_rad_s").cast(pl.Float64).fill_null(np.nan).to_numpy()
        good = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(v), axis=1) & np.all(np.isfinite(w), axis=1)
        yaw = np.full(n, np.nan)
        icr_x = np.full(n, np.nan)
        icr_y = np.full(n, np.nan)
        if good.any():
            qn = normalised(q[good])
            vr = rotate_inverse(qn, v[good])
            wr = rotate_inverse(qn, w[good])
            r = wr[:, 2]
            yaw[good] = r
            turning = np.abs(r) >= MIN_YAW_RATE_RAD_S
            with np.errstate(invalid="ignore", divide="ignore"):
                ix = np.where(turning, -vr[:, 1] / r, np.nan)
                iy = np.where(turning, vr[:, 0] / r, np.nan)
            icr_x[good], icr_y[good] = ix, iy
    load = None
    if "sphere_load_n" in steps.columns and mass_kg > 0:
        load = steps.get_column("sphere_load_n").cast(pl.Float64).fill_null(np.nan).to_numpy()
        load = load / (mass_kg * GRAVITY_M_S2)
    for k in MOTIONS:
        pre = f"m{k}_"
        sel = motion == k
        out[pre + "n_steps"] = int(sel.sum())
        pairs = ok & (m_pair == k)
        out[pre + "n_pairs"] = int(pairs.sum())
        if pairs.any():
            out[pre + "dx_mm_s"] = float(rx[pairs].mean() * 1000.0)
            out[pre + "dy_mm_s"] = float(ry[pairs].mean() * 1000.0)
        if sel.any():
            p2ok = sel & _finite(px) & _finite(py)
            if p2ok.any():
                out[pre + "p2_x_m"] = float(np.median(px[p2ok]))
                out[pre + "p2_y_m"] = float(np.median(py[p2ok]))
            if yaw is not None:
                ys = yaw[sel & _finite(yaw)]
                out[pre + "yaw_rate_rad_s"] = float(ys.mean()) if len(ys) else None
                isel = sel & _finite(icr_x) & _finite(icr_y)
                out[pre + "icr_n"] = int(isel.sum())
                if isel.any():
                    out[pre + "icr_x_m"] = float(np.median(icr_x[isel]))
                    out[pre + "icr_y_m"] = float(np.median(icr_y[isel]))
                    both = isel & _finite(px) & _finite(p3x) & _finite(p3y)
                    if both.any():
                        d2 = np.hypot(icr_x[both] - px[both], icr_y[both] - py[both])
                        d3 = np.hypot(icr_x[both] - p3x[both], icr_y[both] - p3y[both])
                        out[pre + "icr_near_p2_share"] = float((d2 < d3).mean())
            else:
                out[pre + "icr_n"] = 0
            if load is not None:
                ls = load[sel & _finite(load)]
                out[pre + "sphere_load_share"] = float(ls.mean()) if len(ls) else None
    return out


# ------------------------------------------------------------------- pooled table
TABLE_COLUMNS = ("strategy", "motion", "n_trials", "n_steps", "share", "n_pairs",
                 "dx_mm_s", "dx_ci_low", "dx_ci_high", "dy_mm_s", "dy_ci_low", "dy_ci_high",
                 "fig6_expects", "agrees_with_fig6",
                 "yaw_rate_rad_s", "yaw_ci_low", "yaw_ci_high",
                 "icr_x_m", "icr_y_m", "icr_near_p2_share",
                 "sphere_load_share", "load_ci_low", "load_ci_high", "p2_x_m", "p2_y_m")


def _col(df: pl.DataFrame, name: str) -> np.ndarray:
    if name not in df.columns:
        return np.full(df.height, np.nan)
    return df.get_column(name).cast(pl.Float64).fill_null(np.nan).to_numpy()


def _verdict(k: int, row: dict[str, Any]) -> str:
    test = FIG6[k][1]
    if test is None:
        return ""
    axis, sign = test
    lo, hi = row.get(f"{axis}_ci_low"), row.get(f"{axis}_ci_high")
    if lo is None or hi is None:
        return "no data"
    if (sign < 0 and hi < 0) or (sign > 0 and lo > 0):
        return "yes"
    if (sign < 0 and lo > 0) or (sign > 0 and hi < 0):
        return "no: opposite direction"
    return "no: not measurably (interval spans 0)"


def motions_table(trials: pl.DataFrame, by: tuple[str, ...] = ("strategy",)) -> pl.DataFrame:
    """One row per (`by`..., motion) pooled over the trials (status ok): the columns of
    `TABLE_COLUMNS` (plus any extra `by` columns). Rates: pooled mean over step pairs,
    95 % cluster-bootstrap interval over trials; share: of that group's control steps."""
    if "m1_n_steps" not in trials.columns:
        return pl.DataFrame()
    ok = trials.filter(pl.col("status") == "ok") if "status" in trials.columns else trials
    rows: list[dict[str, Any]] = []
    for key, grp in sorted(ok.group_by(list(by), maintain_order=True),
                           key=lambda kv: tuple("" if v is None else str(v) for v in kv[0])):
        total = sum(float(np.nansum(_col(grp, f"m{k}_n_steps"))) for k in MOTIONS)
        for k in MOTIONS:
            pre = f"m{k}_"
            n_steps = _col(grp, pre + "n_steps")
            n_steps = np.where(np.isfinite(n_steps), n_steps, 0.0)
            if n_steps.sum() == 0:
                continue
            row: dict[str, Any] = dict(zip(by, key))
            row["motion"] = k
            row["n_trials"] = int((n_steps > 0).sum())
            row["n_steps"] = int(n_steps.sum())
            row["share"] = float(n_steps.sum() / total) if total else None
            n_pairs = np.nan_to_num(_col(grp, pre + "n_pairs"))
            row["n_pairs"] = int(n_pairs.sum())
            for axis in ("dx", "dy"):
                m = _col(grp, f"{pre}{axis}_mm_s")
                w = np.where(np.isfinite(m), n_pairs, 0.0)
                mean, lo, hi = pooled_mean_interval(np.nan_to_num(m) * w, w)
                row[f"{axis}_mm_s"], row[f"{axis}_ci_low"], row[f"{axis}_ci_high"] = mean, lo, hi
            row["fig6_expects"] = FIG6[k][0]
            row["agrees_with_fig6"] = _verdict(k, row)
            yaw = _col(grp, pre + "yaw_rate_rad_s")
            w = np.where(np.isfinite(yaw), n_steps, 0.0)
            row["yaw_rate_rad_s"], row["yaw_ci_low"], row["yaw_ci_high"] = \
                pooled_mean_interval(np.nan_to_num(yaw) * w, w)
            icr_n = np.nan_to_num(_col(grp, pre + "icr_n"))
            for c in ("icr_x_m", "icr_y_m", "icr_near_p2_share"):
                v = _col(grp, pre + c)
                w = np.where(np.isfinite(v), icr_n, 0.0)
                row[c] = float((np.nan_to_num(v) * w).sum() / w.sum()) if w.sum() else None
            ld = _col(grp, pre + "sphere_load_share")
            w = np.where(np.isfinite(ld), n_steps, 0.0)
            row["sphere_load_share"], row["load_ci_low"], row["load_ci_high"] = \
                pooled_mean_interval(np.nan_to_num(ld) * w, w)
            for c in ("p2_x_m", "p2_y_m"):
                v = _col(grp, pre + c)
                w = np.where(np.isfinite(v), n_steps, 0.0)
                row[c] = float((np.nan_to_num(v) * w).sum() / w.sum()) if w.sum() else None
            rows.append(row)
    cols = list(by) + [c for c in TABLE_COLUMNS if c not in by]
    if not rows:
        return pl.DataFrame()
    return pl.DataFrame([{c: r.get(c) for c in cols} for r in rows], infer_schema_length=None)


#: The compact view for summary.md / report.html.
SUMMARY_COLUMNS = ("strategy", "motion", "n_steps", "share", "dx (mm/s, 95 % CI)",
                   "dy (mm/s, 95 % CI)", "Fig. 6 expects", "agrees", "yaw rate (rad/s)",
                   "pivot (ICR x, y m)", "ICR nearer P2 than P3", "weight on sphere")


def summary_rows(table: pl.DataFrame) -> list[dict[str, Any]]:
    """`motions_table` rows formatted for the report."""
    def ci(m, lo, hi, f="{:.1f}"):
        if m is None:
            return ""
        return f"{f.format(m)} ({f.format(lo)} to {f.format(hi)})"

    out = []
    for r in table.to_dicts():
        icr = "" if r.get("icr_x_m") is None else f"({r['icr_x_m']:.3f}, {r['icr_y_m']:.3f})"
        out.append({
            "strategy": r.get("strategy"), "motion": r["motion"], "n_steps": r["n_steps"],
            "share": None if r["share"] is None else f"{r['share']:.1%}",
            "dx (mm/s, 95 % CI)": ci(r["dx_mm_s"], r["dx_ci_low"], r["dx_ci_high"]),
            "dy (mm/s, 95 % CI)": ci(r["dy_mm_s"], r["dy_ci_low"], r["dy_ci_high"]),
            "Fig. 6 expects": r["fig6_expects"], "agrees": r["agrees_with_fig6"],
            "yaw rate (rad/s)": ci(r["yaw_rate_rad_s"], r["yaw_ci_low"], r["yaw_ci_high"], "{:.3f}"),
            "pivot (ICR x, y m)": icr,
            "ICR nearer P2 than P3": "" if r.get("icr_near_p2_share") is None else f"{r['icr_near_p2_share']:.0%}",
            "weight on sphere": ci(r["sphere_load_share"], r["load_ci_low"], r["load_ci_high"], "{:.2f}"),
        })
    return out
