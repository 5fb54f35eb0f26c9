import math

import pytest

from climb.stability import force_angle

# Hand check (cross-checked against hector_stability_metrics): triangle P1 (-0.1, 0.15),
# P2 (0.2, 0), P3 (-0.1, -0.15), clockwise from above; centre of mass 0.1 m above O.
P1, P2, P3 = (-0.1, 0.15, 0.0), (0.2, 0.0, 0.0), (-0.1, -0.15, 0.0)


def test_hand_checked_angles():
    s, (t1, t2, t3) = force_angle(P1, P2, P3, (0.0, 0.0, 0.1))
    # a1 = P1->P2: distance from O to the line is 0.3*0.15/hypot(0.3,0.15)... angle atan(d/h).
    d12 = abs(0.3 * (0 - 0.15) - (-0.15) * (0 + 0.1)) / math.hypot(0.3, -0.15)
    assert t1 == pytest.approx(math.atan2(d12, 0.1), abs=1e-9)
    assert math.degrees(t1) == pytest.approx(41.81, abs=0.01)
    assert math.degrees(t2) == pytest.approx(41.81, abs=0.01)
    assert math.degrees(t3) == pytest.approx(45.0, abs=1e-9)  # rear axis, 0.1 m away, 0.1 m up
    assert s == pytest.approx(min(t1, t2))


def test_com_outside_rear_axis_gives_negative_angle():
    _, (_, _, t3) = force_angle(P1, P2, P3, (-0.2, 0.0, 0.1))
    assert math.degrees(t3) == pytest.approx(-45.0, abs=1e-9)


def test_s_is_zero_on_the_axis_and_negative_beyond():
    # Centre of mass straight above the axis P1P2 -> theta_1 = 0; beyond it -> negative.
    mid = ((P1[0] + P2[0]) / 2, (P1[1] + P2[1]) / 2)
    s_on, _ = force_angle(P1, P2, P3, (mid[0], mid[1], 0.1))
    assert s_on == pytest.approx(0.0, abs=1e-9)
    s_out, (t1, _, _) = force_angle(P1, P2, P3, (mid[0] + 0.05, mid[1] + 0.1, 0.1))
    assert t1 < 0 and s_out == t1


def test_s_ignores_the_third_axis_as_the_paper_does():
    s, (t1, t2, t3) = force_angle(P1, P2, P3, (-0.2, 0.0, 0.1))
    assert t3 < 0 < s == min(t1, t2)


def test_degenerate_axis_gives_nan_s():
    s, _ = force_angle(P1, P1, P3, (0, 0, 0.1))
    assert math.isnan(s)
