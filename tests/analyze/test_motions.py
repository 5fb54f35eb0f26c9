"""climb.analyze.motions: P2 rates per commanded motion, the pivot, the load on the sphere."""

import math

import numpy as np
import polars as pl
import pytest

from climb.analyze import motions
from climb.analyze.batch import rows_to_frame
from climb.analyze.metrics import empty_row
from climb.analyze.stats import pooled_mean_interval

DT = 1 / 60


def _steps(motion, p2x, p2y, *, p3=(-0.2, -0.15), yaw=0.0, v_world=(0.0, 0.0), w_z=0.0, load_n=None):
    n = len(motion)
    t_ns = [round(i * DT * 1e9) for i in range(n)]
    cmd = pl.DataFrame({"t_ns": t_ns, "t_s": [t / 1e9 for t in t_ns], "motion": motion})
    stab = pl.DataFrame({"t_ns": t_ns, "p2_x_m": p2x, "p2_y_m": p2y, "p3_x_m": [p3[0]] * n,
                         "p3_y_m": [p3[1]] * n, "s_rad": [0.1] * n},
                        schema_overrides={"p2_x_m": pl.Float64, "p2_y_m": pl.Float64})
    qz, qw = math.sin(yaw / 2), math.cos(yaw / 2)
    vel = pl.DataFrame({"t_ns": t_ns, "t_s": [t / 1e9 for t in t_ns], "qx": [0.0] * n, "qy": [0.0] * n,
                        "qz": [qz] * n, "qw": [qw] * n, "vx_m_s": [v_world[0]] * n, "vy_m_s": [v_world[1]] * n,
                        "vz_m_s": [0.0] * n, "wx_rad_s": [0.0] * n, "wy_rad_s": [0.0] * n, "wz_rad_s": [w_z] * n})
    load = None if load_n is None else pl.DataFrame({"t_ns": t_ns, "sphere_load_n": [load_n] * n,
                                                     "sphere_friction_h_n": [0.1 * load_n] * n})
    return motions.steps_frame(cmd, stab, vel, load)


def test_p2_rate_is_attributed_to_the_earlier_steps_motion_and_jumps_are_skipped():
    n = 61
    y = [-0.02 * i * DT for i in range(n)]       # -20 mm/s toward the right edge
    x = [0.15] * n
    m = [1] * 30 + [2] * 31
    x = x[:30] + [0.15 - 0.09 * (i - 29) * DT for i in range(30, n)]  # Motion 2: -90 mm/s
    x[45] = 0.40                                   # one contact jump (> 1 m/s): skipped
    y[10] = None                                   # no P2 at one step: both its pairs skipped
    x[10] = None
    cols = motions.trial_motion_columns(_steps(m, x, y), mass_kg=19.53)
    assert cols["m1_n_steps"] == 30 and cols["m2_n_steps"] == 31 and cols["m3_n_steps"] == 0
    assert cols["m1_n_pairs"] == 28  # 30 pairs with motion 1 at the earlier step, 2 lack P2
    assert cols["m1_dy_mm_s"] == pytest.approx(-20.0, abs=1e-6)
    # pair 29 -> 30 is Motion 1's (earlier step) and moves x at Motion 2's rate
    assert cols["m2_n_pairs"] == 28  # 30 pairs, the jump's two skipped
    assert cols["m2_dx_mm_s"] == pytest.approx(-90.0, abs=1e-6)
    assert cols["m3_dx_mm_s"] is None


@pytest.mark.parametrize("yaw", [0.0, 1.2, -2.5])
def test_instantaneous_centre_of_rotation_in_the_robot_frame(yaw):
    # Turning at r = 0.5 rad/s about robot-frame point (-0.2, -0.15) (the right rear:
    # P3): the centre of mass (robot-frame origin) moves at r z x (0.2, 0.15).
    r, icr = 0.5, (-0.2, -0.15)
    v_r = (-r * (0 - icr[1]), r * (0 - icr[0]))
    c, s = math.cos(yaw), math.sin(yaw)
    v_w = (c * v_r[0] - s * v_r[1], s * v_r[0] + c * v_r[1])
    st = _steps([1] * 20, [0.15] * 20, [-0.05] * 20, yaw=yaw, v_world=v_w, w_z=r, load_n=0.6 * 19.53 * 9.81)
    cols = motions.trial_motion_columns(st, mass_kg=19.53)
    assert (cols["m1_icr_x_m"], cols["m1_icr_y_m"]) == pytest.approx(icr, abs=1e-9)
    assert cols["m1_yaw_rate_rad_s"] == pytest.approx(r) and cols["m1_icr_n"] == 20
    assert cols["m1_icr_near_p2_share"] == 0.0  # nearer P3 than the sphere contact
    assert (cols["m1_vx_m_s"], cols["m1_vy_m_s"]) == pytest.approx(v_r)
    assert cols["m1_sphere_load_share"] == pytest.approx(0.6)
    assert cols["m1_sphere_friction_share"] == pytest.approx(0.06)


def test_near_straight_motion_has_no_centre_of_rotation():
    st = _steps([3] * 10, [0.1] * 10, [0.0] * 10, v_world=(0.1, 0.0), w_z=0.01)
    cols = motions.trial_motion_columns(st, mass_kg=19.53)
    assert cols["m3_icr_n"] == 0 and cols["m3_icr_x_m"] is None


def test_s_undefined_share_counts_only_steps_with_a_sphere_contact():
    stab = pl.DataFrame({"p2_x_m": [0.1, 0.1, None, 0.1], "s_rad": [0.2, None, None, -0.1]},
                        schema_overrides={"p2_x_m": pl.Float64, "s_rad": pl.Float64})
    assert motions.s_undefined(stab) == (pytest.approx(1 / 3), 3)
    assert motions.s_undefined(stab.filter(pl.col("p2_x_m").is_null())) == (None, 0)


def test_support_shapes_line_and_counter_clockwise():
    stab = pl.DataFrame({"s_rad": [0.1, -0.2, 0.3, None],
                         "p1_x_m": [-0.2, -0.2, 0.2, 0.0], "p1_y_m": [0.15, 0.15, 0.15, 0.0],
                         "p2_x_m": [0.2, 0.2, -0.3, 0.0], "p2_y_m": [0.0, 0.0, 0.0, 0.0],
                         "p3_x_m": [-0.2, -0.2, 0.2, 0.0], "p3_y_m": [-0.15, 0.15, -0.15, 0.0]})
    line, ccw = motions.support_shapes(stab)
    # row 2: P1 = P3; row 3: left -> rear -> right (crawler_mean labels, sphere behind): ccw
    assert line == pytest.approx(1 / 3) and ccw == pytest.approx(1 / 3)


def _trial(strategy, **cols):
    row = empty_row(f"{strategy}.mcap")
    row.update(status="ok", strategy=strategy, **cols)
    return row


def test_table_pools_trials_and_judges_fig6_direction():
    rows = [_trial("fa", m1_n_steps=100, m1_n_pairs=90, m1_dx_mm_s=30.0, m1_dy_mm_s=-2.0 + d,
                   m2_n_steps=50, m2_n_pairs=40, m2_dx_mm_s=-90.0 + d, m2_dy_mm_s=0.0,
                   m1_icr_n=80, m1_icr_x_m=-0.2, m1_icr_y_m=-0.15, m1_sphere_load_share=0.6,
                   s_undefined_share=0.02, n_sphere_contact_steps=150)
            for d in (-3.0, 1.0, 4.0)]
    table = motions.motions_table(rows_to_frame(rows))
    m1 = table.filter(pl.col("motion") == 1).row(0, named=True)
    m2 = table.filter(pl.col("motion") == 2).row(0, named=True)
    assert m1["n_steps"] == 300 and m1["share"] == pytest.approx(2 / 3) and m1["n_trials"] == 3
    assert m1["dy_mm_s"] == pytest.approx(-2.0 + 2 / 3)
    assert m1["dy_ci_low"] < 0 < m1["dy_ci_high"]
    assert m1["agrees_with_fig6"].startswith("no: not measurably")
    assert m2["agrees_with_fig6"] == "yes" and m2["dx_ci_high"] < 0
    assert m1["icr_x_m"] == pytest.approx(-0.2) and m1["sphere_load_share"] == pytest.approx(0.6)
    und = motions.s_undefined_table(rows_to_frame(rows)).row(0, named=True)
    assert und["s_undefined_share"] == pytest.approx(0.02) and und["sphere_contact_steps"] == 450
    summary = {r["motion"]: r for r in motions.summary_rows(table)}
    assert summary[2]["agrees"] == "yes"
    assert summary[1]["pivot (ICR x, y m): instantaneous / net"] == "(-0.200, -0.150)"


def test_pooled_mean_interval():
    mean, lo, hi = pooled_mean_interval([10.0, 20.0, 30.0], [1, 1, 1])
    assert mean == pytest.approx(20.0) and 10.0 <= lo <= mean <= hi <= 30.0
    assert pooled_mean_interval([], []) == (None, None, None)
    assert pooled_mean_interval([5.0, 99.0], [1, 0]) == (5.0, 5.0, 5.0)
    assert pooled_mean_interval([1.0, 3.0], [1, 1]) == pooled_mean_interval([1.0, 3.0], [1, 1])  # seeded
    assert np.isfinite(pooled_mean_interval([1.0, 3.0], [1, 1])[1])


def test_real_recording_rows_carry_the_undefined_share_and_the_mechanisms(tmp_path):
    from pathlib import Path

    from climb.analyze.metrics import analyze_file
    sample = sorted((Path(__file__).resolve().parents[2] / "data" / "samples").glob("fa_*.mcap"))[0]
    row = analyze_file(sample)
    assert row["status"] == "ok"
    assert row["n_sphere_contact_steps"] > 0 and 0.0 <= row["s_undefined_share"] <= 1.0
    assert sum(row[f"m{k}_n_steps"] for k in motions.MOTIONS) > 0
    assert row["m2_sphere_load_share"] is not None and row["m2_yaw_rate_rad_s"] is not None
    assert 0.0 <= row["m2_sphere_friction_share"] < row["m2_sphere_load_share"]  # friction < normal here


def test_slip_and_net_centre_of_rotation_from_a_pure_pivot():
    # Motion 1 as Fig. 6 means it: right track still, left belt backward at v r =
    # 0.1125 m/s, pivot about the right crawler's contact line (y = -0.0825): no slip.
    r_s, belt = 0.0375, -3.0 * 0.0375
    yaw = -belt / (0.0825 + 0.0825)          # left contact at y = +0.0825 moves at belt speed
    v_r = (yaw * -0.0825 * -1.0, 0.0)        # COM (y = 0) at 0.0825 m from the pivot line
    st = _steps([1] * 20, [0.15] * 20, [-0.05] * 20, v_world=(-v_r[0], 0.0), w_z=yaw)
    st = st.with_columns(pl.lit(-3.0).alias("c_left_rad_s"), pl.lit(0.0).alias("c_right_rad_s"),
                         pl.lit(50.0).alias("left_load_n"), pl.lit(-0.2).alias("left_x_m"),
                         pl.lit(0.0825).alias("left_y_m"), pl.lit(50.0).alias("right_load_n"),
                         pl.lit(-0.2).alias("right_x_m"), pl.lit(-0.0825).alias("right_y_m"))
    cols = motions.trial_motion_columns(st, mass_kg=19.53, sprocket_radius_m=r_s)
    assert cols["m1_left_speed_m_s"] == pytest.approx(belt) and cols["m1_left_slip"] == pytest.approx(0.0, abs=1e-9)
    assert cols["m1_right_speed_m_s"] == pytest.approx(0.0, abs=1e-9) and cols["m1_right_slip"] is None
    assert cols["m1_left_load_share"] == pytest.approx(50.0 / (19.53 * 9.81))
    row = _trial("fa", **cols)
    t = motions.motions_table(rows_to_frame([row])).filter(pl.col("motion") == 1).row(0, named=True)
    assert t["net_icr_y_m"] == pytest.approx(-0.0825) and t["left_slip"] == pytest.approx(0.0, abs=1e-9)
