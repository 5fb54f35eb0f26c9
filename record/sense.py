"""Sensing, pure: contact set + poses -> P1, P2, P3, Force-Angle S, regions D1/D2, as the
strategies' `climb.strategy.Observation`.

Contact points (documented choices, ``sense.*``; docs/sensing.md):
- P2 = the normal-force-weighted mean of all robot–sphere contact points (both choices).
  With several obstacles (docs/scenarios.md) P2 comes from the *most-loaded* obstacle:
  the one whose robot contacts carry the largest total normal force at this step; its
  name is `Observation.p2_body`. With the paper's single sphere that is the sphere.
- ``ground_points = "support_hull"`` (default): P1 and P3 are P2's neighbours on the
  support polygon, the convex hull of {robot–ground contact points} ∪ {P2} seen along
  gravity (Papadopoulos & Rey's tipover axes are the edges of that polygon): P1 the
  vertex before P2 in clockwise order seen from above, P3 the one after it, so P1P2 and
  P2P3 are the polygon's two edges at P2 (the paper's axes a1, a2). Edge cases
  (`climb.geometry.support_hull_neighbours`, the observation's `support_case`):
  P2 inside the hull of the ground contacts alone -> P1 -> P3 is that hull's edge nearest
  to P2 (S < 0 whenever the centre of mass is inside the ground hull but outside that
  small triangle: the ground, not the sphere, carries the robot); one ground contact
  (or all on one line with P2) -> a line support, S = -|theta| about the line
  (`climb.stability.force_angle_line`); no ground contact or no sphere contact -> P1, P3
  missing.
- ``ground_points = "crawler_mean"``: P1 / P3 = the normal-force-
  weighted mean of the robot–ground contact points whose robot-frame y is >= 0 (left
  crawler side) / < 0 (right crawler side). A crawler without ground contact leaves its
  point missing.
- Ground contacts: those carrying force (normal force > `MIN_FORCE_N`; Bullet also
  reports speculative contacts within its margin that carry nothing). With
  ``contact_window = "control_period"`` (default) a ground contact that carried force at
  any physics step of the control period counts (the caller passes the earlier steps'
  contacts as `recent_contacts`, or as their (point, force) pairs, `recent_ground`, which
  is what `record.runner` does); with ``"last_step"`` only the last physics step's.
- A missing point leaves S and D1 undefined (None / False) and the controller falls back
  to its motion 0 (see climb/strategies/builtin.py). `Observation.left_on_ground` /
  `right_on_ground` say whether each crawler side has a force-carrying ground contact
  (same window), whatever the choice.

The robot frame (origin O under the centre of mass on the bottom plane) and the regions
come from `climb.geometry`; Force-Angle from `climb.stability`. No pybullet here.
"""

from __future__ import annotations

from typing import NamedTuple

from climb.geometry import (LINE_SUPPORT, RobotFrame, Vec2, Vec3, in_d1, in_d2, quat_rotate,
                            support_hull_neighbours, tilt_rad)
from climb.stability import force_angle, force_angle_line
from climb.config.sections import CRAWLER_MEAN, GROUND_POINTS, SUPPORT_HULL
from climb.strategies.contract import Observation

__all__ = ["CRAWLER_MEAN", "GROUND_POINTS", "MIN_FORCE_N", "NO_SPHERE_CONTACT", "SUPPORT_HULL",
           "Observation", "RawContact", "contact_points", "ground_pairs", "hull_points", "most_loaded",
           "observe", "robot_frame"]

MIN_FORCE_N = 1e-6
#: The support case when no obstacle touches the robot (besides `climb.geometry`'s).
NO_SPHERE_CONTACT = "no_sphere_contact"


class RawContact(NamedTuple):
    """One contact point between body A and body B, with names instead of ids (a named
    tuple: the worlds build one per contact point and physics step, so it must be cheap)."""

    body_a: str
    link_a: str
    body_b: str
    link_b: str
    position_on_b: Vec3
    normal_on_b: Vec3
    distance_m: float
    normal_force_n: float
    friction_1_n: float
    friction_1_dir: Vec3
    friction_2_n: float
    friction_2_dir: Vec3


def robot_frame(com: Vec3, q: tuple[float, float, float, float], com_height_m: float) -> RobotFrame:
    """Robot frame from the centre of mass (world) and orientation: O = com - R (0, 0, h)."""
    dz = quat_rotate(q, (0.0, 0.0, com_height_m))
    return RobotFrame((com[0] - dz[0], com[1] - dz[1], com[2] - dz[2]), q)


def _weighted_mean(points: list[tuple[Vec3, float]]) -> Vec3 | None:
    total = 0.0
    sx = sy = sz = 0.0
    for (x, y, z), f in points:
        total += f
        sx += f * x
        sy += f * y
        sz += f * z
    if total <= 0.0:
        return None
    return (sx / total, sy / total, sz / total)


def _split_obstacles(contacts: list[RawContact], robot: str, ground: str
                     ) -> tuple[list[tuple[Vec3, float]], dict[str, list[tuple[Vec3, float]]]]:
    """(force-carrying robot–ground contacts, {obstacle: its robot contacts}) as (point,
    force); every body other than the robot and the ground is an obstacle."""
    on_ground: list[tuple[Vec3, float]] = []
    on_obstacle: dict[str, list[tuple[Vec3, float]]] = {}
    for c in contacts:
        if c.normal_force_n <= MIN_FORCE_N:
            continue
        if c.body_a == robot:
            other = c.body_b
        elif c.body_b == robot:
            other = c.body_a
        else:
            continue
        if other == ground:
            on_ground.append((c.position_on_b, c.normal_force_n))
        else:
            on_obstacle.setdefault(other, []).append((c.position_on_b, c.normal_force_n))
    return on_ground, on_obstacle


def most_loaded(on_obstacle: dict[str, list[tuple[Vec3, float]]]) -> str | None:
    """The obstacle whose robot contacts carry the largest total normal force (ties: the
    first seen)."""
    best, best_f = None, -1.0
    for name, pts in on_obstacle.items():
        f = sum(p[1] for p in pts)
        if f > best_f:
            best, best_f = name, f
    return best


def _sides(on_ground: list[tuple[Vec3, float]], frame: RobotFrame
           ) -> tuple[list[tuple[Vec3, float]], list[tuple[Vec3, float]]]:
    left: list[tuple[Vec3, float]] = []
    right: list[tuple[Vec3, float]] = []
    for pf in on_ground:
        (left if frame.to_robot(pf[0])[1] >= 0.0 else right).append(pf)
    return left, right


def _side_flags(on_ground: list[tuple[Vec3, float]], frame: RobotFrame) -> tuple[bool, bool]:
    """(any point on the left, any on the right): `_sides` without the lists, stopping once
    both are seen. The robot-frame y is `RobotFrame.to_robot`'s, the same float operations."""
    if not on_ground:
        return False, False
    ox, oy, oz = frame.origin
    qx, qy, qz, qw = frame.q_inv
    left = right = False
    for (px, py, pz), _ in on_ground:
        vx, vy, vz = px - ox, py - oy, pz - oz
        tx = 2.0 * (qy * vz - qz * vy)
        ty = 2.0 * (qz * vx - qx * vz)
        tz = 2.0 * (qx * vy - qy * vx)
        if vy + qw * ty + (qz * tx - qx * tz) >= 0.0:
            left = True
            if right:
                break
        else:
            right = True
            if left:
                break
    return left, right


def ground_pairs(contacts: list[RawContact], robot: str = "robot", ground: str = "ground"
                 ) -> list[tuple[Vec3, float]]:
    """The force-carrying robot–ground contacts of `contacts` as (point, force), in order:
    all that sensing reads of a control period's earlier physics steps (`observe`'s
    `recent_ground`)."""
    return _split_obstacles(contacts, robot, ground)[0]


def hull_points(on_ground: list[tuple[Vec3, float]], p2: Vec3 | None) -> tuple[Vec3 | None, Vec3 | None, str]:
    """(P1, P3, support case) for ``support_hull`` from the ground contacts and P2 (world);
    cases as `climb.geometry.support_hull_neighbours` plus ``no_sphere_contact``."""
    if p2 is None:
        return None, None, NO_SPHERE_CONTACT
    i1, i3, case = support_hull_neighbours([(p[0], p[1]) for p, _ in on_ground], (p2[0], p2[1]))
    if i1 is None or i3 is None:
        return None, None, case
    return on_ground[i1][0], on_ground[i3][0], case


def contact_points(contacts: list[RawContact], frame: RobotFrame, robot: str = "robot",
                   ground: str = "ground", sphere: str = "sphere", *,
                   ground_points: str = SUPPORT_HULL) -> tuple[Vec3 | None, Vec3 | None, Vec3 | None]:
    """(P1, P2, P3) in the world frame from the contact set (see module docstring)."""
    on_ground, on_obstacle = _split_obstacles(contacts, robot, ground)
    p2 = _weighted_mean(on_obstacle.get(sphere, []))
    if ground_points == SUPPORT_HULL:
        p1, p3, _ = hull_points(on_ground, p2)
        return p1, p2, p3
    left, right = _sides(on_ground, frame)
    return _weighted_mean(left), p2, _weighted_mean(right)


def _xy(frame: RobotFrame, p: Vec3 | None) -> Vec2 | None:
    if p is None:
        return None
    r = frame.to_robot(p)
    return (r[0], r[1])


def observe(t_s: float, contacts: list[RawContact], com: Vec3, q: tuple[float, float, float, float],
            sphere_pos: Vec3, *, com_height_m: float, length_m: float, width_m: float,
            region_b_m: float, held: dict[str, Vec3] | None = None,
            ground_points: str = SUPPORT_HULL, recent_contacts: list[RawContact] | None = None,
            recent_ground: list[tuple[Vec3, float]] | None = None) -> Observation:
    """Build the Observation of one control step.

    `ground_points` (``sense.ground_points``): how P1 and P3 are chosen, ``support_hull``
    (default) or ``crawler_mean`` (module docstring).
    `recent_contacts` (``sense.contact_window = "control_period"``): the contacts of the
    control period's earlier physics steps; their force-carrying robot–ground points
    count as ground contacts too (P2 comes from `contacts` alone). `recent_ground`: the
    same already reduced to (point, force) pairs (`ground_pairs`, or a world's
    ``ground_points``), which is what the loop passes; both may be given (pairs first).
    `held` (``control.missing_point = "hold"``): robot-frame P1/P3 last seen; a missing
    ground point is replaced by its held value (moved with the robot frame), and the dict
    is updated with every point seen now.
    """
    if ground_points not in GROUND_POINTS:
        raise ValueError(f"ground_points = {ground_points!r}: must be {SUPPORT_HULL!r} or {CRAWLER_MEAN!r}")
    frame = robot_frame(com, q, com_height_m)
    on_ground, on_obstacle = _split_obstacles(contacts, "robot", "ground")
    if recent_contacts:
        on_ground = _split_obstacles(recent_contacts, "robot", "ground")[0] + on_ground
    if recent_ground:
        on_ground = recent_ground + on_ground
    p2_body = most_loaded(on_obstacle)
    p2 = _weighted_mean(on_obstacle[p2_body]) if p2_body is not None else None
    if p2 is None:
        p2_body = None
    case: str | None = None
    if ground_points == SUPPORT_HULL:
        left_on, right_on = _side_flags(on_ground, frame)
        p1, p3, case = hull_points(on_ground, p2)
    else:
        left, right = _sides(on_ground, frame)
        left_on, right_on = bool(left), bool(right)
        p1, p3 = _weighted_mean(left), _weighted_mean(right)
    if held is not None:
        for key, pt in (("p1", p1), ("p3", p3)):
            if pt is not None:
                held[key] = frame.to_robot(pt)
        if p1 is None and "p1" in held and (p2 is not None or ground_points == CRAWLER_MEAN):
            p1 = frame.to_world(held["p1"])
        if p3 is None and "p3" in held and (p2 is not None or ground_points == CRAWLER_MEAN):
            p3 = frame.to_world(held["p3"])
    p1r, p2r, p3r = _xy(frame, p1), _xy(frame, p2), _xy(frame, p3)
    pr = frame.gravity_foot(com)
    s = None
    thetas: tuple[float, ...] = ()
    if p1 is not None and p2 is not None and p3 is not None:
        if case == LINE_SUPPORT:  # P2 and ground contacts on one line: S = -|theta| about it
            s_val, thetas = force_angle_line(p2 if p1 == p3 else p1, p3, com)
        else:
            s_val, thetas = force_angle(p1, p2, p3, com)
        s = None if s_val != s_val else s_val  # NaN (degenerate axis) -> undefined
        if any(t != t for t in thetas):
            thetas = ()  # a degenerate triangle: no NaN goes into a message
    d2 = p2r is not None and in_d2(p2r[0], p2r[1], length_m, width_m, region_b_m)
    d1 = (p2r is not None and p1r is not None and p3r is not None and pr is not None
          and in_d1(p2r, p1r, pr, p3r, width_m))
    return Observation(t_s=t_s, frame=frame, com=com, p1=p1, p2=p2, p3=p3, p1_robot=p1r, p2_robot=p2r,
                       p3_robot=p3r, p_robot=pr, s_rad=s, theta_rad=thetas, in_d2=d2, in_d1=d1,
                       tilt_rad=tilt_rad(q), sphere_robot=frame.to_robot(sphere_pos),
                       sphere_contact=p2 is not None, ground_points=ground_points, support_case=case,
                       p2_body=p2_body,
                       obstacle_loads_n=tuple((k, sum(f for _, f in v)) for k, v in on_obstacle.items()),
                       left_on_ground=left_on, right_on_ground=right_on)
