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


# ------------------------------------------------------------- convex hull (issue 9)
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from climb.geometry import convex_hull_cw, support_hull_neighbours  # noqa: E402


def test_hull_is_clockwise_and_drops_interior_and_edge_points():
    pts = [(0, 0), (1, 0), (1, 1), (0, 1), (0.5, 0.5), (0.5, 0), (1, 1)]
    assert convex_hull_cw(pts) == [0, 3, 2, 1]  # up the left side first: clockwise from above


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(-1000, 1000), st.integers(-1000, 1000)).map(
    lambda p: (p[0] / 1000, p[1] / 1000)), min_size=3, max_size=12))  # mm grid: contact-like
def test_hull_contains_every_point_and_turns_right(pts):
    hull = convex_hull_cw(pts)
    if len(hull) < 3:
        return
    n = len(hull)
    for j in range(n):
        a, b = pts[hull[j]], pts[hull[(j + 1) % n]]
        c = pts[hull[(j + 2) % n]]
        assert (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) < 0  # right turn
        for q in pts:  # every point on the inner (right) side of every edge, or on it
            assert (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]) <= 1e-9


def test_neighbours_of_p2_are_the_hull_vertices_around_it():
    ground = [(-0.2, 0.15), (0.0, 0.15), (-0.2, -0.15), (0.1, -0.15)]
    assert support_hull_neighbours(ground, (0.3, 0.0)) == (1, 3, "hull_vertex")
    assert support_hull_neighbours(ground, (0.0, 0.0))[2] == "inside_ground_hull"
    assert support_hull_neighbours(ground[:1], (0.3, 0.0)) == (0, 0, "line_support")
    assert support_hull_neighbours([], (0.3, 0.0)) == (None, None, "no_ground_contact")


def _hull_reference(points, eps=0.0):
    """Andrew's monotone chain as `convex_hull_cw` was written before issue 18 (a `_cross`
    call per turn test): the written-out version must give the same indices."""
    from climb.geometry import _cross

    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1], i))
    uniq: list[int] = []
    for i in order:
        if uniq and abs(points[i][0] - points[uniq[-1]][0]) <= eps and abs(points[i][1] - points[uniq[-1]][1]) <= eps:
            continue
        uniq.append(i)
    if len(uniq) < 3:
        return uniq

    def chain(seq):
        out: list[int] = []
        for i in seq:
            while len(out) >= 2 and _cross(points[out[-2]], points[out[-1]], points[i]) >= -eps:
                out.pop()
            out.append(i)
        return out

    hull = chain(uniq)[:-1] + chain(uniq[::-1])[:-1]
    return [uniq[0], uniq[-1]] if len(hull) < 3 else hull


def test_convex_hull_matches_the_reference_on_degenerate_and_random_points():
    import math
    import random

    from climb.geometry import convex_hull_cw

    rng = random.Random(7)
    for _ in range(3000):
        k, mode, a = rng.randint(0, 40), rng.random(), rng.uniform(0, 6.3)
        pts = []
        for _ in range(k):
            if mode < 0.3:  # a coarse grid: repeats and collinear runs
                x, y = rng.randint(-3, 3) * 0.05, rng.randint(-3, 3) * 0.05
            elif mode < 0.6:  # points on three rotated lines (a belt's contact rows)
                u, v = rng.randint(-10, 10) * 0.0123, rng.choice([-0.13, 0.13, 0.0])
                x, y = u * math.cos(a) - v * math.sin(a), u * math.sin(a) + v * math.cos(a)
            else:
                x, y = rng.uniform(-1, 1), rng.uniform(-1, 1)
            pts.append((x, y))
        for eps in (0.0, 1e-9):
            assert convex_hull_cw(pts, eps) == _hull_reference(pts, eps), pts
