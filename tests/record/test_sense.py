"""P1/P2/P3 from contact sets, and the observation built from them."""

import math

import pytest

from record.sense import RawContact, contact_points, observe, robot_frame

Z = (0.0, 0.0, 1.0)


def contact(a, b, pos, force, link="left_belt"):
    return RawContact(a, link, b, "base", pos, Z, 0.0, force, 0.0, (1, 0, 0), 0.0, (0, 1, 0))


def test_force_weighted_means_split_by_side():
    f = robot_frame((0, 0, 0.0475), (0, 0, 0, 1), 0.0475)
    cs = [contact("robot", "ground", (-0.2, 0.1, 0), 30.0), contact("robot", "ground", (0.0, 0.1, 0), 10.0),
          contact("robot", "ground", (-0.2, -0.1, 0), 5.0), contact("robot", "sphere", (0.2, -0.1, 0.1), 8.0),
          contact("robot", "sphere", (0.1, -0.1, 0.1), 8.0), contact("sphere", "ground", (0.15, -0.1, 0), 20.0),
          contact("robot", "ground", (0.1, -0.1, 0), 0.0)]  # speculative: carries nothing
    p1, p2, p3 = contact_points(cs, f)
    assert p1 == pytest.approx((-0.15, 0.1, 0.0))
    assert p2 == pytest.approx((0.15, -0.1, 0.1))
    assert p3 == pytest.approx((-0.2, -0.1, 0.0))


def test_missing_crawler_contact_leaves_point_and_s_undefined():
    cs = [contact("robot", "ground", (-0.2, 0.1, 0), 30.0), contact("robot", "sphere", (0.2, -0.14, 0.1), 8.0)]
    o = observe(0.0, cs, (0, 0, 0.0475), (0, 0, 0, 1), (0.2, -0.14, 0.05), com_height_m=0.0475,
                length_m=0.47, width_m=0.33, region_b_m=0.0825)
    assert o.p3 is None and o.s_rad is None and o.missing() == ["P3"]
    assert o.in_d2 and not o.in_d1
    assert o.sphere_robot == pytest.approx((0.2, -0.14, 0.05))


def test_observation_regions_and_s_sign():
    # Level robot, P2 deep in D1 ∩ D2 -> S < 0; P2 ahead in the middle -> S > 0, not in D2.
    base = [contact("robot", "ground", (-0.2, 0.15, 0), 30.0), contact("robot", "ground", (-0.2, -0.15, 0), 30.0)]
    kw = dict(com_height_m=0.0475, length_m=0.47, width_m=0.33, region_b_m=0.0825)
    inside = observe(0.0, base + [contact("robot", "sphere", (-0.05, -0.15, 0.0), 10.0)], (0, 0, 0.0475),
                     (0, 0, 0, 1), (0, 0, 0), **kw)
    assert inside.in_d2 and inside.in_d1 and inside.in_d1_d2 and inside.s_rad < 0
    ahead = observe(0.0, base + [contact("robot", "sphere", (0.2, 0.0, 0.0), 10.0)], (0, 0, 0.0475),
                    (0, 0, 0, 1), (0, 0, 0), **kw)
    assert not ahead.in_d2 and not ahead.in_d1 and ahead.s_rad > 0
    assert len(ahead.theta_rad) == 3 and math.isclose(ahead.s_rad, min(ahead.theta_rad[:2]))


def test_hold_replaces_a_missing_crawler_point_with_the_last_one_seen():
    kw = dict(com_height_m=0.0475, length_m=0.47, width_m=0.33, region_b_m=0.0825)
    both = [contact("robot", "ground", (-0.2, 0.15, 0), 30.0), contact("robot", "ground", (-0.2, -0.15, 0), 30.0),
            contact("robot", "sphere", (0.2, 0.0, 0.0), 10.0)]
    held: dict = {}
    observe(0.0, both, (0, 0, 0.0475), (0, 0, 0, 1), (0.2, 0, 0.05), held=held, **kw)
    # The robot moved 0.1 m forward and the right crawler lost contact: P3 carried along.
    one = [both[0], both[2]]
    o = observe(0.1, one, (0.1, 0, 0.0475), (0, 0, 0, 1), (0.2, 0, 0.05), held=held, **kw)
    assert o.p3 == pytest.approx((-0.1, -0.15, 0.0)) and o.s_rad is not None
    assert observe(0.1, one, (0.1, 0, 0.0475), (0, 0, 0, 1), (0.2, 0, 0.05), **kw).s_rad is None
