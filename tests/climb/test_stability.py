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


# ---------------------------------------------------------------- orientation (issue 9)
def _reverse(p1, p2, p3):
    """The same triangle, counter-clockwise: P1 <-> P3."""
    return p3, p2, p1


def test_counter_clockwise_triangle_gives_the_same_s():
    com = (0.0, 0.0, 0.1)
    s_cw, (t1, t2, t3) = force_angle(P1, P2, P3, com)
    s_ccw, (u1, u2, u3) = force_angle(*_reverse(P1, P2, P3), com)
    assert s_cw > 0 and s_ccw == pytest.approx(s_cw)
    # axis P3->P2 of the reversed triangle is axis P2->P3 of the clockwise one, etc.
    assert (u1, u2, u3) == pytest.approx((t2, t1, t3))


def test_counter_clockwise_sphere_behind_the_ground_contacts():
    # The case: P2 behind P1/P3 (x_P2 = -0.17), points left -> back -> right run
    # counter-clockwise seen from above. COM inside: S > 0; COM behind axis P1P2: S < 0.
    p1, p2, p3 = (0.1, 0.15, 0.0), (-0.17, 0.0, 0.0), (0.1, -0.15, 0.0)
    cross = (p2[0] - p1[0]) * (p3[1] - p1[1]) - (p2[1] - p1[1]) * (p3[0] - p1[0])
    assert cross > 0  # counter-clockwise
    s_in, _ = force_angle(p1, p2, p3, (0.0, 0.0, 0.1))
    assert s_in > 0
    s_out, (t1, t2, _) = force_angle(p1, p2, p3, (-0.1, 0.12, 0.1))
    assert t1 < 0 < t2 and s_out == t1


def test_tilted_triangle_hand_computed():
    # Triangle P2 (0.1, 0, 0), P3 (-0.1, 0, 0), P1 (0, 0.2, 0) in a plane rolled by phi
    # about the x axis (axis a2 = P2P3 stays on the x axis); the centre of mass sits
    # 0.05 m inside axis a2 and 0.1 m above the plane. Vertical gravity: the angle
    # between the force line and the perpendicular to a2 is atan(0.05 / 0.1) - phi.
    for phi_deg in (0.0, 10.0, 20.0, 30.0, -15.0):
        phi = math.radians(phi_deg)
        c, s = math.cos(phi), math.sin(phi)

        def rot(p):
            return (p[0], p[1] * c - p[2] * s, p[1] * s + p[2] * c)

        p1, p2, p3, com = rot((0, 0.2, 0)), rot((0.1, 0, 0)), rot((-0.1, 0, 0)), rot((0, 0.05, 0.1))
        expected = math.atan2(0.05, 0.1) - phi
        for order in ((p1, p2, p3), _reverse(p1, p2, p3)):
            _, thetas = force_angle(*order, com)
            t_a2 = thetas[1] if order[0] == p1 else thetas[0]
            assert t_a2 == pytest.approx(expected, abs=1e-9), phi_deg
    assert math.degrees(math.atan2(0.05, 0.1) - math.radians(30)) == pytest.approx(-3.43, abs=0.01)


def test_com_on_either_axis_gives_zero_in_both_orientations():
    for com_xy in (((P1[0] + P2[0]) / 2, (P1[1] + P2[1]) / 2), ((P2[0] + P3[0]) / 2, (P2[1] + P3[1]) / 2)):
        for order in ((P1, P2, P3), _reverse(P1, P2, P3)):
            s, _ = force_angle(*order, (com_xy[0], com_xy[1], 0.1))
            assert s == pytest.approx(0.0, abs=1e-9)


def test_degenerate_triangle_seen_from_above_is_undefined():
    s, _ = force_angle((0, 0, 0), (0.1, 0, 0.05), (0.2, 0, 0), (0.1, 0.05, 0.1))
    assert math.isnan(s)


# ------------------------------------------------------------------- property test
from hypothesis import assume, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

coord = st.floats(-0.3, 0.3, allow_nan=False)
height = st.floats(-0.1, 0.1, allow_nan=False)
point = st.tuples(coord, coord, height)


def _cross2(o, a, b):
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _dist_to_line(q, a, b):
    return abs(_cross2(a, b, q)) / math.hypot(b[0] - a[0], b[1] - a[1])


@settings(max_examples=400, deadline=None)
@given(point, point, point, st.tuples(coord, coord, st.floats(0.05, 0.4)))
def test_sign_matches_the_vertical_projection(p1, p2, p3, com):
    """theta_i > 0 iff the COM's vertical projection is on the third point's side of a_i;
    hence min(theta) > 0 iff it is strictly inside triangle P1P2P3 (any orientation, any
    heights), and S = min(theta_1, theta_2) > 0 whenever it is."""
    area2 = abs(_cross2(p1, p2, p3))
    edges = min(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in ((p1, p2), (p2, p3), (p3, p1)))
    assume(area2 > 1e-3 and edges > 0.02)  # non-degenerate seen from above
    margin = min(_dist_to_line(com, a, b) for a, b in ((p1, p2), (p2, p3), (p3, p1)))
    assume(margin > 1e-6)  # not on an axis
    s, thetas = force_angle(p1, p2, p3, com)
    sides = [_cross2(a, b, com) * _cross2(a, b, t) > 0 for a, b, t in ((p1, p2, p3), (p2, p3, p1), (p3, p1, p2))]
    for th, same_side in zip(thetas, sides):
        assert (th > 0) == same_side
    inside = all(sides)
    assert (min(thetas) > 0) == inside
    assert (s > 0) == (sides[0] and sides[1])
    if inside:
        assert s > 0


def test_line_support_is_never_positive():
    from climb.stability import force_angle_line
    # Robot on two points (one ground contact and the sphere): tipping about the line.
    pa, pb = (-0.2, 0.15, 0.0), (0.2, -0.1, 0.0)
    s, (t_ab, t_ba) = force_angle_line(pa, pb, (0.0, 0.0, 0.1))
    d = abs(0.4 * (0 - 0.15) - (-0.25) * (0 + 0.2)) / math.hypot(0.4, -0.25)  # COM to line
    assert s == pytest.approx(-math.atan2(d, 0.1)) and t_ab == -t_ba and max(t_ab, t_ba) == -s
    s_rev, _ = force_angle_line(pb, pa, (0.0, 0.0, 0.1))
    assert s_rev == pytest.approx(s)
    on, _ = force_angle_line(pa, pb, (0.0, 0.025, 0.1))  # straight above the line
    assert on == pytest.approx(0.0, abs=1e-6)
    assert math.isnan(force_angle_line(pa, pa, (0, 0, 0.1))[0])
