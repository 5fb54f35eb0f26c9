"""Sensing, pure: contact set + poses -> P1, P2, P3, Force-Angle S, regions D1/D2.

Contact points (documented choice):
- P2 = the normal-force-weighted mean of all robot–sphere contact points.
- P1 / P3 = the normal-force-weighted mean of the robot–ground contact points whose
  robot-frame y is >= 0 (left crawler side) / < 0 (right crawler side). Splitting by the
  side of the robot's x axis, not by link, keeps a chassis edge or sprocket that touches
  the ground on the crawler it belongs to.
- Only contacts carrying force (normal force > `MIN_FORCE_N`) count; Bullet also reports
  speculative contacts within its margin that carry nothing.
- A crawler with no force-carrying ground contact, or no sphere contact, leaves that
  point missing (None); then S and D1 are undefined (None / False) and the controller
  falls back to its motion 0 (see record/control.py).

The robot frame (origin O under the centre of mass on the bottom plane) and the regions
come from `climb.geometry`; Force-Angle from `climb.stability`. No pybullet here.
"""

from __future__ import annotations

from dataclasses import dataclass

from climb.geometry import RobotFrame, in_d1, in_d2, quat_rotate, tilt_rad
from climb.stability import force_angle

MIN_FORCE_N = 1e-6

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class RawContact:
    """One contact point between body A and body B, with names instead of ids."""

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


@dataclass(frozen=True, slots=True)
class Observation:
    """What the controller may read at one control step."""

    t_s: float
    frame: RobotFrame
    com: Vec3
    p1: Vec3 | None
    p2: Vec3 | None
    p3: Vec3 | None
    p1_robot: Vec2 | None
    p2_robot: Vec2 | None
    p3_robot: Vec2 | None
    p_robot: Vec2 | None
    s_rad: float | None
    theta_rad: tuple[float, ...]
    in_d2: bool
    in_d1: bool
    tilt_rad: float
    sphere_robot: Vec3
    """Sphere centre in the robot frame."""
    sphere_contact: bool

    @property
    def in_d1_d2(self) -> bool:
        return self.in_d1 and self.in_d2

    def missing(self) -> list[str]:
        return [n for n, v in (("P1", self.p1), ("P2", self.p2), ("P3", self.p3)) if v is None]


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


def contact_points(contacts: list[RawContact], frame: RobotFrame, robot: str = "robot",
                   ground: str = "ground", sphere: str = "sphere") -> tuple[Vec3 | None, Vec3 | None, Vec3 | None]:
    """(P1, P2, P3) in the world frame from the contact set (see module docstring)."""
    left: list[tuple[Vec3, float]] = []
    right: list[tuple[Vec3, float]] = []
    on_sphere: list[tuple[Vec3, float]] = []
    for c in contacts:
        if c.normal_force_n <= MIN_FORCE_N:
            continue
        if c.body_a == robot:
            other = c.body_b
        elif c.body_b == robot:
            other = c.body_a
        else:
            continue
        if other == sphere:
            on_sphere.append((c.position_on_b, c.normal_force_n))
        elif other == ground:
            if frame.to_robot(c.position_on_b)[1] >= 0.0:
                left.append((c.position_on_b, c.normal_force_n))
            else:
                right.append((c.position_on_b, c.normal_force_n))
    return _weighted_mean(left), _weighted_mean(on_sphere), _weighted_mean(right)


def _xy(frame: RobotFrame, p: Vec3 | None) -> Vec2 | None:
    if p is None:
        return None
    r = frame.to_robot(p)
    return (r[0], r[1])


def observe(t_s: float, contacts: list[RawContact], com: Vec3, q: tuple[float, float, float, float],
            sphere_pos: Vec3, *, com_height_m: float, length_m: float, width_m: float,
            region_b_m: float, held: dict[str, Vec3] | None = None) -> Observation:
    """Build the Observation of one control step.

    `held` (``control.missing_point = "hold"``): robot-frame P1/P3 last seen; a missing
    ground point is replaced by its held value (moved with the robot frame), and the dict
    is updated with every point seen now.
    """
    frame = robot_frame(com, q, com_height_m)
    p1, p2, p3 = contact_points(contacts, frame)
    if held is not None:
        for key, pt in (("p1", p1), ("p3", p3)):
            if pt is not None:
                held[key] = frame.to_robot(pt)
        if p1 is None and "p1" in held:
            p1 = frame.to_world(held["p1"])
        if p3 is None and "p3" in held:
            p3 = frame.to_world(held["p3"])
    p1r, p2r, p3r = _xy(frame, p1), _xy(frame, p2), _xy(frame, p3)
    pr = frame.gravity_foot(com)
    s = None
    thetas: tuple[float, ...] = ()
    if p1 is not None and p2 is not None and p3 is not None:
        s_val, thetas = force_angle(p1, p2, p3, com)
        s = None if s_val != s_val else s_val  # NaN (degenerate axis) -> undefined
    d2 = p2r is not None and in_d2(p2r[0], p2r[1], length_m, width_m, region_b_m)
    d1 = (p2r is not None and p1r is not None and p3r is not None and pr is not None
          and in_d1(p2r, p1r, pr, p3r, width_m))
    return Observation(t_s=t_s, frame=frame, com=com, p1=p1, p2=p2, p3=p3, p1_robot=p1r, p2_robot=p2r,
                       p3_robot=p3r, p_robot=pr, s_rad=s, theta_rad=thetas, in_d2=d2, in_d1=d1,
                       tilt_rad=tilt_rad(q), sphere_robot=frame.to_robot(sphere_pos),
                       sphere_contact=p2 is not None)
