"""Entry times are recomputed from the recorded points, and checked against the flags."""

import numpy as np
import pytest

from climb.analyze.metrics import analyze_file
from climb.config import TrialConfig
from climb.geometry import in_d1, in_d2
from climb.testing import scenario, write_trial

STEP = 1 / 60


def test_fig11_timings_of_the_synthetic_fa_trial(tmp_path):
    row = analyze_file(write_trial(tmp_path / "c.mcap", scenario("climbed")))
    # the scenario's P2 drops below -W/2 + b at 4.5 s and S < 0 from 5.2 s
    assert row["t_enter_d2_s"] == pytest.approx(4.5, abs=STEP)
    assert row["t_d2_before_s_negative_s"] == pytest.approx(4.5, abs=STEP)
    assert row["t_s_negative_s"] == pytest.approx(5.2, abs=STEP)
    assert row["t_enter_d2_s"] <= row["t_enter_d1_d2_s"] <= row["t_s_negative_s"] + STEP
    assert row["flag_disagreements"] == 0
    assert row["min_s_rad"] < 0


def test_entry_times_ignore_the_recorder_flags(tmp_path):
    tr = scenario("climbed")
    tr.flags = np.zeros((tr.n, 2), dtype=bool)  # a recorder that never saw D2
    row = analyze_file(write_trial(tmp_path / "f.mcap", tr))
    assert row["t_enter_d2_s"] == pytest.approx(4.5, abs=STEP)
    # every sample our geometry puts in D2 or D1 ∩ D2 is a disagreement
    L, W, b = 0.47, 0.33, 0.0825
    expected = sum(1 for x, y in tr.p2_robot if np.isfinite(x) and in_d2(x, y, L, W, b))
    assert row["flag_disagreements"] == expected > 0


def test_d1_d2_uses_climb_geometry(tmp_path):
    tr = scenario("climbed")
    row = analyze_file(write_trial(tmp_path / "g.mcap", tr))
    W = TrialConfig().robot.width_m
    first = None
    for i in range(tr.n):
        p2 = tuple(tr.p2_robot[i])
        if (in_d2(*p2, 0.47, W, 0.0825) and in_d1(p2, tuple(tr.p1_robot[i]),
                                                  tuple(tr.p_robot[i]), tuple(tr.p3_robot[i]), W)):
            first = tr.t_s[i]
            break
    assert first is not None
    assert row["t_enter_d1_d2_s"] == pytest.approx(first, abs=1e-6)


def test_never_in_d2_gives_null_times(tmp_path):
    tr = scenario("riding_sphere")
    tr.p2_robot[:, 1] = 0.05  # left crawler: never in D2
    tr.s_rad[:] = 0.2
    row = analyze_file(write_trial(tmp_path / "n.mcap", tr))
    assert row["t_enter_d2_s"] is None and row["t_enter_d1_d2_s"] is None
    assert row["t_s_negative_s"] is None and row["t_d2_before_s_negative_s"] is None


def test_motion_metrics(tmp_path):
    row = analyze_file(write_trial(tmp_path / "m.mcap", scenario("climbed")))
    assert row["motion_switches"] == 2  # 1 -> 2 -> 3
    shares = [row[f"share_motion_{k}"] for k in range(4)]
    assert sum(shares) == pytest.approx(1.0)
    assert shares[1] == pytest.approx(4.5 / 8.0, abs=0.01)
