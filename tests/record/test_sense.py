"""P1/P2/P3 from contact sets, and the observation built from them."""

import math

import pytest

from climb.stability import force_angle, force_angle_line

from climb.record.sense import CRAWLER_MEAN, SUPPORT_HULL, RawContact, contact_points, observe, robot_frame

Z = (0.0, 0.0, 1.0)


def contact(a, b, pos, force, link="left_belt"):
    return RawContact(a, link, b, "base", pos, Z, 0.0, force, 0.0, (1, 0, 0), 0.0, (0, 1, 0))


def test_force_weighted_means_split_by_side():
    f = robot_frame((0, 0, 0.0475), (0, 0, 0, 1), 0.0475)
    cs = [contact("robot", "ground", (-0.2, 0.1, 0), 30.0), contact("robot", "ground", (0.0, 0.1, 0), 10.0),
          contact("robot", "ground", (-0.2, -0.1, 0), 5.0), contact("robot", "sphere", (0.2, -0.1, 0.1), 8.0),
          contact("robot", "sphere", (0.1, -0.1, 0.1), 8.0), contact("sphere", "ground", (0.15, -0.1, 0), 20.0),
          contact("robot", "ground", (0.1, -0.1, 0), 0.0)]  # speculative: carries nothing
    p1, p2, p3 = contact_points(cs, f, ground_points=CRAWLER_MEAN)
    assert p1 == pytest.approx((-0.15, 0.1, 0.0))
    assert p2 == pytest.approx((0.15, -0.1, 0.1))
    assert p3 == pytest.approx((-0.2, -0.1, 0.0))


def test_missing_crawler_contact_leaves_point_and_s_undefined():
    cs = [contact("robot", "ground", (-0.2, 0.1, 0), 30.0), contact("robot", "sphere", (0.2, -0.14, 0.1), 8.0)]
    o = observe(0.0, cs, (0, 0, 0.0475), (0, 0, 0, 1), (0.2, -0.14, 0.05), com_height_m=0.0475,
                length_m=0.47, width_m=0.33, region_b_m=0.0825, ground_points=CRAWLER_MEAN)
    assert o.p3 is None and o.s_rad is None and o.missing() == ["P3"]
    assert o.left_on_ground and not o.right_on_ground
    assert o.in_d2 and not o.in_d1
    assert o.sphere_robot == pytest.approx((0.2, -0.14, 0.05))


@pytest.mark.parametrize("mode", [CRAWLER_MEAN, SUPPORT_HULL])
def test_observation_regions_and_s_sign(mode):
    # Level robot, P2 deep in D1 ∩ D2 -> S < 0; P2 ahead in the middle -> S > 0, not in D2.
    # With one ground contact per side both choices give the same P1, P3.
    base = [contact("robot", "ground", (-0.2, 0.15, 0), 30.0), contact("robot", "ground", (-0.2, -0.15, 0), 30.0)]
    kw = dict(com_height_m=0.0475, length_m=0.47, width_m=0.33, region_b_m=0.0825, ground_points=mode)
    inside = observe(0.0, base + [contact("robot", "sphere", (-0.05, -0.15, 0.0), 10.0)], (0, 0, 0.0475),
                     (0, 0, 0, 1), (0, 0, 0), **kw)
    assert inside.in_d2 and inside.in_d1 and inside.in_d1_d2 and inside.s_rad < 0
    ahead = observe(0.0, base + [contact("robot", "sphere", (0.2, 0.0, 0.0), 10.0)], (0, 0, 0.0475),
                    (0, 0, 0, 1), (0, 0, 0), **kw)
    assert not ahead.in_d2 and not ahead.in_d1 and ahead.s_rad > 0
    assert len(ahead.theta_rad) == 3 and math.isclose(ahead.s_rad, min(ahead.theta_rad[:2]))


def test_hold_replaces_a_missing_crawler_point_with_the_last_one_seen():
    kw = dict(com_height_m=0.0475, length_m=0.47, width_m=0.33, region_b_m=0.0825, ground_points=CRAWLER_MEAN)
    both = [contact("robot", "ground", (-0.2, 0.15, 0), 30.0), contact("robot", "ground", (-0.2, -0.15, 0), 30.0),
            contact("robot", "sphere", (0.2, 0.0, 0.0), 10.0)]
    held: dict = {}
    observe(0.0, both, (0, 0, 0.0475), (0, 0, 0, 1), (0.2, 0, 0.05), held=held, **kw)
    # The robot moved 0.1 m forward and the right crawler lost contact: P3 carried along.
    one = [both[0], both[2]]
    o = observe(0.1, one, (0.1, 0, 0.0475), (0, 0, 0, 1), (0.2, 0, 0.05), held=held, **kw)
    assert o.p3 == pytest.approx((-0.1, -0.15, 0.0)) and o.s_rad is not None
    assert observe(0.1, one, (0.1, 0, 0.0475), (0, 0, 0, 1), (0.2, 0, 0.05), **kw).s_rad is None


# ------------------------------------------------------------ support_hull (issue 9)
KW = dict(com_height_m=0.0475, length_m=0.47, width_m=0.33, region_b_m=0.0825, ground_points=SUPPORT_HULL)
LEVEL = ((0, 0, 0.0475), (0, 0, 0, 1))


def ground(*xys, force=10.0):
    return [contact("robot", "ground", (x, y, 0.0), force) for x, y in xys]


def sphere_at(x, y):
    return [contact("robot", "sphere", (x, y, 0.02), 8.0)]


def test_hull_points_are_p2s_neighbours_on_the_support_polygon():
    cs = ground((-0.2, 0.15), (0.0, 0.15), (-0.2, -0.15), (0.1, -0.15), (-0.1, 0.0)) + sphere_at(0.22, -0.05)
    o = observe(0.0, cs, *LEVEL, (0.22, -0.05, 0.05), **KW)
    assert o.support_case == "hull_vertex"
    assert o.p1 == pytest.approx((0.0, 0.15, 0.0)) and o.p3 == pytest.approx((0.1, -0.15, 0.0))
    s, _ = force_angle(o.p1, o.p2, o.p3, o.com)
    assert o.s_rad == pytest.approx(s) and o.s_rad > 0
    crawler = observe(0.0, cs, *LEVEL, (0.22, -0.05, 0.05), **{**KW, "ground_points": CRAWLER_MEAN})
    assert crawler.p1 == pytest.approx((-0.1, 0.1, 0.0))  # the mean (y = 0 counts left), not a vertex


def test_a_lifted_crawler_leaves_s_defined_on_the_hull():
    # Right crawler in the air: crawler_mean has no P3; the hull's P3 is a left contact,
    # and the centre of mass (0, 0) is outside triangle P1P2P3 beyond axis P2P3: S < 0.
    cs = ground((-0.2, 0.15), (0.1, 0.15)) + sphere_at(0.2, -0.14)
    o = observe(0.0, cs, *LEVEL, (0.2, -0.14, 0.05), **KW)
    assert o.support_case == "hull_vertex" and o.missing() == []
    assert o.p1 == pytest.approx((0.1, 0.15, 0.0)) and o.p3 == pytest.approx((-0.2, 0.15, 0.0))
    assert o.theta_rad[0] > 0 > o.theta_rad[1] and o.s_rad == o.theta_rad[1]
    assert o.left_on_ground and not o.right_on_ground
    assert observe(0.0, cs, *LEVEL, (0.2, -0.14, 0.05), **{**KW, "ground_points": CRAWLER_MEAN}).s_rad is None


def test_sphere_behind_the_ground_contacts_counter_clockwise_case():
    cs = ground((0.2, 0.15), (0.2, -0.15)) + sphere_at(-0.3, 0.0)
    o = observe(0.0, cs, *LEVEL, (-0.3, 0.0, 0.05), **KW)
    # clockwise seen from above: front-left -> front-right -> P2 (rear): P1 front-right
    assert o.p1 == pytest.approx((0.2, -0.15, 0.0)) and o.p3 == pytest.approx((0.2, 0.15, 0.0))
    assert o.s_rad > 0
    behind = observe(0.0, cs, (-0.2, 0.1, 0.0475), (0, 0, 0, 1), (-0.3, 0.0, 0.05), **KW)
    assert behind.s_rad < 0  # COM beyond the left edge P2 -> P3


def test_p2_inside_the_ground_hull_uses_the_nearest_edge_and_continues_the_vertex_case():
    rect = ground((-0.2, 0.15), (0.2, 0.15), (0.2, -0.15), (-0.2, -0.15))
    inside = observe(0.0, rect + sphere_at(0.0, -0.14), *LEVEL, (0.0, -0.14, 0.05), **KW)
    assert inside.support_case == "inside_ground_hull"
    # nearest edge: the right edge, front -> rear in clockwise order
    assert inside.p1 == pytest.approx((0.2, -0.15, 0.0)) and inside.p3 == pytest.approx((-0.2, -0.15, 0.0))
    assert inside.s_rad is not None and inside.s_rad < 0  # the ground carries the robot
    outside = observe(0.0, rect + sphere_at(0.0, -0.16), *LEVEL, (0.0, -0.16, 0.05), **KW)
    assert outside.support_case == "hull_vertex"
    assert (outside.p1, outside.p3) == (inside.p1, inside.p3)  # same edge across the crossing
    assert outside.s_rad > 0


@pytest.mark.parametrize("cs", [
    ground((-0.2, 0.15)) + sphere_at(0.2, -0.1),                     # one ground contact
    ground((-0.2, 0.15), (-0.2, 0.15)) + sphere_at(0.2, -0.1),       # two, at one point
    ground((-0.3, 0.4), (-0.1, 0.2)) + sphere_at(0.2, -0.1),         # both in line with P2
], ids=["one", "repeated", "collinear"])
def test_one_ground_contact_is_a_line_support_with_s_at_most_zero(cs):
    # The robot rests on the sphere and one ground point: the support polygon is the
    # segment, P1 = P3 = the ground point, S = -|theta| about the line (tipping about it).
    o = observe(0.0, cs, *LEVEL, (0.2, -0.1, 0.05), **KW)
    assert o.support_case == "line_support" and o.missing() == []
    assert o.p1 == o.p3
    s, (t_ab, t_ba) = force_angle_line(o.p3, o.p2, o.com)
    assert o.s_rad == pytest.approx(s) and o.s_rad < 0 and t_ab == -t_ba
    # the centre of mass straight above the line: the stability limit, S = 0
    (gx, gy, _), (px, py, _) = o.p3, o.p2
    mid = ((gx + px) / 2, (gy + py) / 2, 0.0475)
    on_line = observe(0.0, cs, mid, (0, 0, 0, 1), (0.2, -0.1, 0.05), **KW)
    assert on_line.s_rad == pytest.approx(0.0, abs=1e-6)


def test_p2_between_two_ground_contacts_on_one_line():
    cs = ground((-0.2, 0.0), (0.3, 0.0)) + sphere_at(0.1, 0.0)
    o = observe(0.0, cs, (0.0, -0.02, 0.0475), (0, 0, 0, 1), (0.1, 0.0, 0.05), **KW)
    assert o.support_case == "line_support" and o.p1 != o.p3 and o.s_rad < 0


@pytest.mark.parametrize("cs", [sphere_at(0.2, 0.0), ground((0.2, 0.0)) + sphere_at(0.2, 0.0)],
                         ids=["none", "at_p2"])
def test_no_ground_contact_leaves_p1_p3_and_s_undefined(cs):
    o = observe(0.0, cs, *LEVEL, (0.2, 0.0, 0.05), **KW)
    assert o.support_case == "no_ground_contact"
    assert o.p1 is None and o.p3 is None and o.s_rad is None and o.missing() == ["P1", "P3"]


def test_recent_contacts_of_the_control_period_join_the_ground_points():
    # The last physics step lost the right crawler's contact; an earlier step of the same
    # control period had it: it counts (contact_window = "control_period").
    now = ground((-0.2, 0.15)) + sphere_at(0.2, 0.0) + [contact("sphere", "ground", (0.2, 0.0, 0.0), 20.0)]
    earlier = ground((-0.2, -0.15)) + ground((-0.1, 0.15), force=0.0) + sphere_at(0.1, 0.1)
    o = observe(0.0, now, *LEVEL, (0.2, 0.0, 0.05), recent_contacts=earlier, **KW)
    assert o.support_case == "hull_vertex" and o.p2 == pytest.approx((0.2, 0.0, 0.02))  # P2: now only
    assert o.p1 == pytest.approx((-0.2, 0.15, 0.0)) and o.p3 == pytest.approx((-0.2, -0.15, 0.0))
    assert o.left_on_ground and o.right_on_ground and o.s_rad > 0
    alone = observe(0.0, now, *LEVEL, (0.2, 0.0, 0.05), **KW)
    assert alone.support_case == "line_support" and not alone.right_on_ground


def test_no_sphere_contact_leaves_p1_p3_missing_but_reports_the_crawlers():
    o = observe(0.0, ground((-0.2, 0.15), (-0.2, -0.15)), *LEVEL, (0.5, 0.0, 0.05), **KW)
    assert o.support_case == "no_sphere_contact" and o.missing() == ["P1", "P2", "P3"]
    assert o.left_on_ground and o.right_on_ground and not o.sphere_contact


def test_hold_with_support_hull_fills_in_when_no_ground_contact_is_left():
    held: dict = {}
    both = ground((-0.2, 0.15), (-0.2, -0.15)) + sphere_at(0.2, 0.0)
    observe(0.0, both, *LEVEL, (0.2, 0, 0.05), held=held, **KW)
    o = observe(0.1, sphere_at(0.2, 0.0), *LEVEL, (0.2, 0, 0.05), held=held, **KW)
    assert o.p1 == pytest.approx((-0.2, 0.15, 0.0)) and o.p3 == pytest.approx((-0.2, -0.15, 0.0))
    assert o.s_rad is not None
    assert observe(0.1, sphere_at(0.2, 0.0), *LEVEL, (0.2, 0, 0.05), **KW).s_rad is None


def test_unknown_ground_points_is_an_error():
    with pytest.raises(ValueError, match="ground_points"):
        observe(0.0, [], *LEVEL, (0, 0, 0), **{**KW, "ground_points": "hull"})


def test_side_flags_are_the_sides_lists_being_non_empty():
    """`_side_flags` (support_hull's left/right on ground) = bool of `_sides`' lists, in
    any robot pose (its robot-frame y is `RobotFrame.to_robot`'s)."""
    import random

    from climb.record.sense import _side_flags, _sides

    rng = random.Random(3)
    for _ in range(300):
        q = [rng.uniform(-1, 1) for _ in range(4)]
        n = sum(v * v for v in q) ** 0.5
        frame = robot_frame((rng.uniform(-1, 1), rng.uniform(-1, 1), 0.05), tuple(v / n for v in q), 0.0475)
        pts = [((rng.uniform(-0.4, 0.4), rng.uniform(-0.3, 0.3), rng.uniform(-0.01, 0.01)), 1.0)
               for _ in range(rng.randint(0, 12))]
        left, right = _sides(pts, frame)
        assert _side_flags(pts, frame) == (bool(left), bool(right))


def test_recent_ground_pairs_equal_recent_contacts():
    """The loop passes the window as (point, force) pairs: the same observation as the
    contacts themselves."""
    from climb.record.sense import ground_pairs

    now = [contact("robot", "sphere", (0.2, 0.0, 0.05), 5.0), contact("robot", "ground", (0.1, 0.1, 0.0), 3.0)]
    earlier = [contact("robot", "ground", (-0.2, 0.15, 0.0), 4.0), contact("robot", "ground", (-0.2, -0.15, 0.0), 0.0),
               contact("robot", "ground", (0.2, -0.15, 0.0), 2.0)]
    a = observe(0.0, now, *LEVEL, (0.2, 0.0, 0.05), recent_contacts=earlier, **KW)
    b = observe(0.0, now, *LEVEL, (0.2, 0.0, 0.05), recent_ground=ground_pairs(earlier), **KW)
    assert (a.p1, a.p2, a.p3, a.s_rad, a.left_on_ground, a.right_on_ground) == \
        (b.p1, b.p2, b.p3, b.s_rad, b.left_on_ground, b.right_on_ground)
    assert a.p1 is not None and a.s_rad is not None
