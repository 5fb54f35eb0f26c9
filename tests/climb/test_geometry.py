import math

import pytest

from climb.geometry import RobotFrame, d1_triangle, in_d1, in_d2, quat_to_rpy, tilt_rad

L, W, B = 0.47, 0.33, 0.0825


@pytest.mark.parametrize("x, y, inside", [
    (0.0, -0.16, True), (0.0, -0.0826, True), (0.0, -0.0824, False), (0.236, -0.1, False),
    (-0.235, -0.165, True), (0.0, 0.1, False), (0.0, -0.166, False)])
def test_d2_band_along_the_right_edge(x, y, inside):
    assert in_d2(x, y, L, W, B) is inside


def test_d1_triangle_and_membership():
    p1, p, p3 = (-0.2, 0.15), (0.0, 0.0), (-0.2, -0.15)
    tri = d1_triangle(p1, p, p3, W)
    # P4 on the right edge, on the line P1 -> P: y = -W/2 at t = (0.165+0.15)/0.15 = 2.1 -> x = 0.22
    assert tri[1] == pytest.approx((0.22, -0.165))
    assert in_d1((0.0, -0.1), p1, p, p3, W)          # behind the line P1P4, right of P
    assert not in_d1((0.1, -0.05), p1, p, p3, W)     # ahead of the line: S > 0 region
    assert not in_d1((0.0, 0.1), p1, p, p3, W)


def test_robot_frame_round_trip_and_yaw():
    q = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))  # yaw 90 deg
    f = RobotFrame((1.0, 2.0, 0.0), q)
    assert f.to_robot((1.0, 3.0, 0.0)) == pytest.approx((1.0, 0.0, 0.0))  # world +y = robot forward
    assert f.to_world(f.to_robot((0.3, -0.2, 0.1))) == pytest.approx((0.3, -0.2, 0.1))
    assert quat_to_rpy(q)[2] == pytest.approx(math.pi / 2)


def test_gravity_foot_on_tilted_robot():
    # Robot rolled +30 deg (left side up): the vertical through a point 0.1 m above O meets
    # the bottom plane on the low (right, y < 0) side, 0.1 tan(30 deg) from O.
    a = math.radians(30)
    q = (math.sin(a / 2), 0.0, 0.0, math.cos(a / 2))
    f = RobotFrame((0.0, 0.0, 0.0), q)
    com = f.to_world((0.0, 0.0, 0.1))
    foot = f.gravity_foot(com)
    assert foot[0] == pytest.approx(0.0, abs=1e-12)
    assert foot[1] == pytest.approx(-0.1 * math.tan(a))
    assert tilt_rad(q) == pytest.approx(a)
