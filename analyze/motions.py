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
- ``vx_m_s``, ``vy_m_s``: mean centre-of-mass velocity in the robot frame during motion
  k; with the mean yaw rate they give the *net* centre of rotation of the motion
  (-vy / r, vx / r) in `motions_table` (``net_icr_*``), which differs from the median
  instantaneous one when the robot rocks in yaw about one point while it drifts;
- ``p2_x_m``, ``p2_y_m``: median P2 (robot frame) during motion k;
- ``sphere_friction_share``: mean horizontal friction force between robot and sphere, as a
  share of the robot's weight (how much horizontal force the loose sphere passes on);
- ``left_load_share``, ``right_load_share``: mean share of the weight on the ground
  contacts of each crawler side (robot-frame y >= 0 / < 0);
- ``left_speed_m_s``, ``right_speed_m_s``: mean robot-frame x velocity over the ground of
  the robot at each side's force-weighted ground contact (planar rigid-body velocity from
  the centre-of-mass velocity and the yaw rate), and ``left_slip``, ``right_slip`` =
  1 - that speed / the commanded belt speed c x r (recorded /command, robot.sprocket_radius_m)
  over the steps where that track is commanded: 0 = the track grips, 1 = it spins in place
  (< 0: the ground moves faster than the belt, > 1: the opposite way).

``s_undefined_share``: of the control steps with a sphere contact (P2 recorded; there are
``n_sphere_contact_steps`` of them), the share whose S is undefined. Of the steps with S
defined: ``s_line_support_share`` has P1 = P3 (a line support, sense.ground_points =
support_hull), ``s_ccw_share`` a triangle P1 -> P2 -> P3 running counter-clockwise seen
from above (support_hull: P2 inside the ground contacts' hull; crawler_mean: the sphere
contact behind the ground points; docs/sensing.md).

`motions_table` pools these over the trials of a strategy (`motions.csv`); intervals are
95 % cluster-bootstrap intervals with the trial as the unit (`analyze.stats`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import polars as pl

from climb.analyze.classify import normalised, rotate_inverse
from climb.analyze.stats import pooled_mean_interval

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
          "icr_y_m", "icr_near_p2_share", "sphere_load_share", "p2_x_m", "p2_y_m",
          "left_load_share", "right_load_share", "left_speed_m_s", "right_speed_m_s",
          "left_slip", "right_slip", "vx_m_s", "vy_m_s", "sphere_friction_share")
_INT_STATS = {"n_steps", "n_pairs", "icr_n"}

#: Per-trial columns (name -> dtype) this module adds to trials.parquet.
COLUMNS: dict[str, pl.DataType | type[pl.DataType]] = {
    "s_undefined_share": pl.Float64, "n_sphere_contact_steps": pl.Int64,
    "s_line_support_share": pl.Float64, "s_ccw_share": pl.Float64}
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


def support_shapes(stab: pl.DataFrame) -> tuple[float | None, float | None]:
    """(line-support share, counter-clockwise share) of the /stability rows with S defined
    (robot-frame points; None without such rows)."""
    d = stab.filter(pl.col("s_rad").is_not_null())
    if not d.height:
        return None, None
    x1, y1 = _num(d, "p1_x_m"), _num(d, "p1_y_m")
    x2, y2 = _num(d, "p2_x_m"), _num(d, "p2_y_m")
    x3, y3 = _num(d, "p3_x_m"), _num(d, "p3_y_m")
    line = (x1 == x3) & (y1 == y3)
    cross = (x2 - x1) * (y3 - y1) - (y2 - y1) * (x3 - x1)
    return float(line.mean()), float(((cross > 0) & ~line).mean())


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
                 pl.col("s_undefined_share").max().alias("max_trial_share"),
                 pl.col("s_line_support_share").mean().alias("line_support_share"),
                 pl.col("s_ccw_share").mean().alias("ccw_share"))
            .with_columns((pl.col("_u") / pl.col("sphere_contact_steps")).alias("s_undefined_share"))
            .drop("_u").sort(list(by)))


def steps_frame(cmd: pl.DataFrame, stab: pl.DataFrame, vel: pl.DataFrame | None = None,
                load: pl.DataFrame | None = None, ground: pl.DataFrame | None = None) -> pl.DataFrame:
    """One row per control step (the /command times): motion (and the track commands if
    recorded), P2/P3 (robot frame), and, when given, the robot's velocities (world) and
    orientation (`frames.velocity_frame`), the sphere load (`frames.sphere_load_frame`),
    the ground contacts per side (`frames.ground_contact_frame`)."""
    p = stab.select("t_ns", "p2_x_m", "p2_y_m", "p3_x_m", "p3_y_m")
    keep = [c for c in ("t_ns", "t_s", "motion", "c_left_rad_s", "c_right_rad_s") if c in cmd.columns]
    out = cmd.select(keep).join(p, on="t_ns", how="left")
    if vel is not None:
        out = out.join(vel.drop("t_s"), on="t_ns", how="left")
    if load is not None:
        out = out.join(load.select([c for c in ("t_ns", "sphere_load_n", "sphere_friction_h_n")
                                    if c in load.columns]), on="t_ns", how="left")
    if ground is not None:
        out = out.join(ground, on="t_ns", how="left")
    return out.sort("t_ns")


def _num(steps: pl.DataFrame, name: str) -> np.ndarray:
    if name not in steps.columns:
        return np.full(steps.height, np.nan)
    return _f64(steps.get_column(name))


def _f64(col: pl.Series) -> np.ndarray:
    """A numeric column as float64 with NaN for null (what ``cast(Float64).fill_null(nan)``
    gives, without the three expression evaluations: it runs for every column of every trial)."""
    if col.dtype == pl.Float64:
        out = col.to_numpy()
    else:
        out = col.cast(pl.Float64).to_numpy()
    return np.asarray(out, dtype=float)


def _finite(a: np.ndarray) -> np.ndarray:
    return np.isfinite(a)


def trial_motion_columns(steps: pl.DataFrame, mass_kg: float,
                         sprocket_radius_m: float | None = None) -> dict[str, Any]:
    """The ``m{k}_*`` columns of one trial from its `steps_frame` (module docstring)."""
    out: dict[str, Any] = {name: None for name in COLUMNS if name.startswith("m")}
    n = steps.height
    motion = steps.get_column("motion").to_numpy()
    t = steps.get_column("t_s").to_numpy().astype(float)
    px, py = _f64(steps.get_column("p2_x_m")), _f64(steps.get_column("p2_y_m"))
    p3x, p3y = _f64(steps.get_column("p3_x_m")), _f64(steps.get_column("p3_y_m"))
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
    yaw: np.ndarray | None = None  # v_rx, v_ry, icr_x, icr_y are set with it and read only when it is
    if "wz_rad_s" in steps.columns:
        q = np.column_stack([_f64(steps.get_column(c)) for c in ("qx", "qy", "qz", "qw")])
        v = np.column_stack([_f64(steps.get_column(c)) for c in ("vx_m_s", "vy_m_s", "vz_m_s")])
        w = np.column_stack([_f64(steps.get_column(c)) for c in ("wx_rad_s", "wy_rad_s", "wz_rad_s")])
        good = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(v), axis=1) & np.all(np.isfinite(w), axis=1)
        yaw = np.full(n, np.nan)
        v_rx = np.full(n, np.nan)
        v_ry = np.full(n, np.nan)
        icr_x = np.full(n, np.nan)
        icr_y = np.full(n, np.nan)
        if good.any():
            qn = normalised(q[good])
            vr = rotate_inverse(qn, v[good])
            wr = rotate_inverse(qn, w[good])
            r = wr[:, 2]
            yaw[good] = r
            v_rx[good], v_ry[good] = vr[:, 0], vr[:, 1]
            turning = np.abs(r) >= MIN_YAW_RATE_RAD_S
            with np.errstate(invalid="ignore", divide="ignore"):
                ix = np.where(turning, -vr[:, 1] / r, np.nan)
                iy = np.where(turning, vr[:, 0] / r, np.nan)
            icr_x[good], icr_y[good] = ix, iy
    # ground speed of the robot at each side's ground contact (robot frame x), planar
    side_speed: dict[str, np.ndarray] = {}
    weight = mass_kg * GRAVITY_M_S2 if mass_kg > 0 else float("nan")
    side_load = {side: _num(steps, f"{side}_load_n") / weight for side in ("left", "right")}
    belt = {side: _num(steps, f"c_{side}_rad_s") * (sprocket_radius_m or float("nan"))
            for side in ("left", "right")}
    if yaw is not None:
        for side in ("left", "right"):
            cy = _num(steps, f"{side}_y_m")
            spd = np.full(n, np.nan)
            if good.any():
                spd[good] = vr[:, 0] - wr[:, 2] * cy[good]
            side_speed[side] = spd
    fric = _num(steps, "sphere_friction_h_n") / weight
    load = None
    if "sphere_load_n" in steps.columns and mass_kg > 0:
        load = _f64(steps.get_column("sphere_load_n"))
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
                vs = sel & _finite(v_rx)
                if vs.any():
                    out[pre + "vx_m_s"] = float(v_rx[vs].mean())
                    out[pre + "vy_m_s"] = float(v_ry[vs].mean())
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
            fr = fric[sel & _finite(fric)]
            out[pre + "sphere_friction_share"] = float(fr.mean()) if len(fr) else None
            for side in ("left", "right"):
                ld = side_load[side][sel & _finite(side_load[side])]
                out[f"{pre}{side}_load_share"] = float(ld.mean()) if len(ld) else None
                if side in side_speed:
                    spd, bt = side_speed[side], belt[side]
                    on = sel & _finite(spd)
                    if on.any():
                        out[f"{pre}{side}_speed_m_s"] = float(spd[on].mean())
                    drive = on & _finite(bt) & (np.abs(bt) > 1e-9)
                    if drive.any():
                        out[f"{pre}{side}_slip"] = float(1.0 - spd[drive].mean() / bt[drive].mean())
    return out


# ------------------------------------------------------------------- pooled table
TABLE_COLUMNS = ("strategy", "motion", "n_trials", "n_steps", "share", "n_pairs",
                 "dx_mm_s", "dx_ci_low", "dx_ci_high", "dy_mm_s", "dy_ci_low", "dy_ci_high",
                 "fig6_expects", "agrees_with_fig6",
                 "yaw_rate_rad_s", "yaw_ci_low", "yaw_ci_high",
                 "icr_x_m", "icr_y_m", "icr_near_p2_share", "vx_m_s", "vy_m_s",
                 "net_icr_x_m", "net_icr_y_m",
                 "sphere_load_share", "load_ci_low", "load_ci_high", "p2_x_m", "p2_y_m",
                 "sphere_friction_share", "left_load_share", "right_load_share",
                 "left_speed_m_s", "right_speed_m_s", "left_slip", "left_slip_ci_low", "left_slip_ci_high",
                 "right_slip", "right_slip_ci_low", "right_slip_ci_high")


def _col(df: pl.DataFrame, name: str) -> np.ndarray:
    if name not in df.columns:
        return np.full(df.height, np.nan)
    return _f64(df.get_column(name))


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
            for side in ("left", "right"):
                v = _col(grp, f"{pre}{side}_slip")
                w = np.where(np.isfinite(v), n_steps, 0.0)
                row[f"{side}_slip"], row[f"{side}_slip_ci_low"], row[f"{side}_slip_ci_high"] = \
                    pooled_mean_interval(np.nan_to_num(v) * w, w)
            for c in ("p2_x_m", "p2_y_m", "sphere_friction_share", "left_load_share", "right_load_share",
                      "left_speed_m_s", "right_speed_m_s", "vx_m_s", "vy_m_s"):
                v = _col(grp, pre + c)
                w = np.where(np.isfinite(v), n_steps, 0.0)
                row[c] = float((np.nan_to_num(v) * w).sum() / w.sum()) if w.sum() else None
            r = row.get("yaw_rate_rad_s")
            if r is not None and abs(r) >= 1e-6 and row["vx_m_s"] is not None:
                row["net_icr_x_m"], row["net_icr_y_m"] = -row["vy_m_s"] / r, row["vx_m_s"] / r
            rows.append(row)
    cols = list(by) + [c for c in TABLE_COLUMNS if c not in by]
    if not rows:
        return pl.DataFrame()
    return pl.DataFrame([{c: r.get(c) for c in cols} for r in rows], infer_schema_length=None)


#: The compact view for summary.md / report.html.
SUMMARY_COLUMNS = ("strategy", "motion", "n_steps", "share", "dx (mm/s, 95 % CI)",
                   "dy (mm/s, 95 % CI)", "Fig. 6 expects", "agrees", "yaw rate (rad/s)",
                   "velocity x, y (m/s)", "pivot (ICR x, y m): instantaneous / net",
                   "ICR nearer P2 than P3", "weight on sphere",
                   "weight on left / right crawler", "track slip left / right")


def _f2(v: Any) -> str:
    return "–" if v is None else f"{v:.2f}"


def summary_rows(table: pl.DataFrame) -> list[dict[str, Any]]:
    """`motions_table` rows formatted for the report."""
    def ci(m, lo, hi, f="{:.1f}"):
        if m is None:
            return ""
        return f"{f.format(m)} ({f.format(lo)} to {f.format(hi)})"

    out = []
    for r in table.to_dicts():
        icr = "" if r.get("icr_x_m") is None else f"({r['icr_x_m']:.3f}, {r['icr_y_m']:.3f})"
        if r.get("net_icr_x_m") is not None:
            icr += f" / ({r['net_icr_x_m']:.2f}, {r['net_icr_y_m']:.2f})"
        vel = "" if r.get("vx_m_s") is None else f"({r['vx_m_s']:.3f}, {r['vy_m_s']:.3f})"
        out.append({
            "strategy": r.get("strategy"), "motion": r["motion"], "n_steps": r["n_steps"],
            "share": None if r["share"] is None else f"{r['share']:.1%}",
            "dx (mm/s, 95 % CI)": ci(r["dx_mm_s"], r["dx_ci_low"], r["dx_ci_high"]),
            "dy (mm/s, 95 % CI)": ci(r["dy_mm_s"], r["dy_ci_low"], r["dy_ci_high"]),
            "Fig. 6 expects": r["fig6_expects"], "agrees": r["agrees_with_fig6"],
            "yaw rate (rad/s)": ci(r["yaw_rate_rad_s"], r["yaw_ci_low"], r["yaw_ci_high"], "{:.3f}"),
            "velocity x, y (m/s)": vel, "pivot (ICR x, y m): instantaneous / net": icr,
            "ICR nearer P2 than P3": "" if r.get("icr_near_p2_share") is None else f"{r['icr_near_p2_share']:.0%}",
            "weight on sphere": ci(r["sphere_load_share"], r["load_ci_low"], r["load_ci_high"], "{:.2f}"),
            "weight on left / right crawler": f"{_f2(r.get('left_load_share'))} / {_f2(r.get('right_load_share'))}",
            "track slip left / right": f"{_f2(r.get('left_slip'))} / {_f2(r.get('right_slip'))}",
        })
    return out
