"""Robot frame and the paper's regions D1 and D2 (paper Fig. 5), on plain floats.

Robot frame: origin O = foot of the perpendicular from the centre of mass onto the
robot's bottom plane (the plane of the grouser tips, which touches flat ground); x
forward, y to the left, z up out of the bottom. The right crawler is y < 0.

- P: where the gravity line through the centre of mass meets the bottom plane.
- D2: the band along the right edge, -L/2 <= x <= L/2, -W/2 <= y <= -W/2 + b.
- D1: triangle P1 P4 P3, with P4 where the line P1 -> P meets the right edge y = -W/2.
  With P2 in D1 the segment P1P2 passes P (S <= 0).

Used by record/ (sensing, every control step) and by analyze/ and replay/ (from the
recorded points), so it is pure and cheap.
"""

from __future__ import annotations

import math

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]  # x, y, z, w


def quat_rotate(q: Quat, v: Vec3) -> Vec3:
    """Rotate v by unit quaternion q = (x, y, z, w)."""
    qx, qy, qz, qw = q
    vx, vy, vz = v
    # t = 2 q_vec x v ; v' = v + w t + q_vec x t
    tx = 2.0 * (qy * vz - qz * vy)
    ty = 2.0 * (qz * vx - qx * vz)
    tz = 2.0 * (qx * vy - qy * vx)
    return (vx + qw * tx + (qy * tz - qz * ty),
            vy + qw * ty + (qz * tx - qx * tz),
            vz + qw * tz + (qx * ty - qy * tx))


def quat_conj(q: Quat) -> Quat:
    return (-q[0], -q[1], -q[2], q[3])


def quat_to_rpy(q: Quat) -> Vec3:
    """Roll, pitch, yaw (rad), ZYX convention as pybullet's getEulerFromQuaternion."""
    x, y, z, w = q
    sinr = 2.0 * (w * x + y * z)
    cosr = 1.0 - 2.0 * (x * x + y * y)
    roll = math.atan2(sinr, cosr)
    sinp = 2.0 * (w * y - z * x)
    sinp = 1.0 if sinp > 1.0 else (-1.0 if sinp < -1.0 else sinp)
    pitch = math.asin(sinp)
    siny = 2.0 * (w * z + x * y)
    cosy = 1.0 - 2.0 * (y * y + z * z)
    yaw = math.atan2(siny, cosy)
    return roll, pitch, yaw


def quat_mul(a: Quat, b: Quat) -> Quat:
    """Hamilton product a * b (rotate by b, then by a), quaternions (x, y, z, w)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def yaw_quat(yaw_rad: float) -> Quat:
    return (0.0, 0.0, math.sin(yaw_rad / 2), math.cos(yaw_rad / 2))


def ground_quat(slope_deg: float) -> Quat:
    """Orientation of an inclined ground plane rising along world +x by `slope_deg`
    (a rotation about world y by -slope): the ground frame's x is uphill, z its normal."""
    a = math.radians(slope_deg)
    return (0.0, -math.sin(a / 2), 0.0, math.cos(a / 2))


def ground_normal(slope_deg: float) -> Vec3:
    """Unit normal of the ground (`ground_quat`) in the world."""
    a = math.radians(slope_deg)
    return (-math.sin(a), 0.0, math.cos(a))


def tilt_from_rad(q: Quat, normal: Vec3) -> float:
    """Angle between the robot's z axis and `normal` (the ground's: tilt relative to it)."""
    zx, zy, zz = quat_rotate(q, (0.0, 0.0, 1.0))
    c = zx * normal[0] + zy * normal[1] + zz * normal[2]
    c = 1.0 if c > 1.0 else (-1.0 if c < -1.0 else c)
    return math.acos(c)


def tilt_rad(q: Quat) -> float:
    """Angle between the robot's z axis and the world's z axis."""
    zx, zy, zz = quat_rotate(q, (0.0, 0.0, 1.0))
    zz = 1.0 if zz > 1.0 else (-1.0 if zz < -1.0 else zz)
    return math.acos(zz)


class RobotFrame:
    """World <-> robot frame for one instant: origin O (world) and orientation q."""

    __slots__ = ("origin", "q", "q_inv")

    def __init__(self, origin: Vec3, q: Quat) -> None:
        self.origin = origin
        self.q = q
        self.q_inv = quat_conj(q)

    def __eq__(self, other: object) -> bool:
        """Frames compare by value (so do the `Observation`s that hold them)."""
        if not isinstance(other, RobotFrame):
            return NotImplemented
        return self.origin == other.origin and self.q == other.q

    def __hash__(self) -> int:
        return hash((self.origin, self.q))

    def __repr__(self) -> str:
        return f"RobotFrame(origin={self.origin!r}, q={self.q!r})"

    def to_robot(self, p: Vec3) -> Vec3:
        o = self.origin
        return quat_rotate(self.q_inv, (p[0] - o[0], p[1] - o[1], p[2] - o[2]))

    def to_world(self, p: Vec3) -> Vec3:
        r = quat_rotate(self.q, p)
        o = self.origin
        return (r[0] + o[0], r[1] + o[1], r[2] + o[2])

    def gravity_foot(self, com_world: Vec3) -> Vec2 | None:
        """P: where the vertical line through the centre of mass meets the bottom plane."""
        c = self.to_robot(com_world)
        g = quat_rotate(self.q_inv, (0.0, 0.0, -1.0))
        if abs(g[2]) < 1e-9:
            return None
        t = -c[2] / g[2]
        return (c[0] + t * g[0], c[1] + t * g[1])


def in_d2(x: float, y: float, length_m: float, width_m: float, b_m: float) -> bool:
    """P2 = (x, y) (robot frame) in D2, the band of width b along the right edge."""
    return (-length_m / 2 <= x <= length_m / 2) and (-width_m / 2 <= y <= -width_m / 2 + b_m)


def d1_triangle(p1: Vec2, p: Vec2, p3: Vec2, width_m: float) -> tuple[Vec2, Vec2, Vec2] | None:
    """D1 = triangle (P1, P4, P3); P4 = line P1 -> P meets y = -W/2. None if undefined."""
    dy = p[1] - p1[1]
    if abs(dy) < 1e-12:
        return None
    t = (-width_m / 2 - p1[1]) / dy
    if t <= 0:
        return None
    p4 = (p1[0] + t * (p[0] - p1[0]), -width_m / 2)
    return (p1, p4, p3)


def _cross(o: Vec2, a: Vec2, b: Vec2) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def in_triangle(q: Vec2, tri: tuple[Vec2, Vec2, Vec2], eps: float = 1e-12) -> bool:
    a, b, c = tri
    d1, d2, d3 = _cross(a, b, q), _cross(b, c, q), _cross(c, a, q)
    has_neg = d1 < -eps or d2 < -eps or d3 < -eps
    has_pos = d1 > eps or d2 > eps or d3 > eps
    return not (has_neg and has_pos)


def in_d1(p2: Vec2, p1: Vec2, p: Vec2, p3: Vec2, width_m: float) -> bool:
    tri = d1_triangle(p1, p, p3, width_m)
    return tri is not None and in_triangle(p2, tri)


# ------------------------------------------------------------------ support polygon
def convex_hull_cw(points: list[Vec2], eps: float = 0.0) -> list[int]:
    """Indices of the convex hull's vertices of `points`, clockwise seen from above (x, y
    right-handed, z up), starting at the lowest-x point. Points on an edge and repeated
    points are not vertices (the first of a repeated point is kept). Fewer than three
    non-collinear points give the extreme points only (0, 1 or 2 indices).

    Andrew's monotone chain with the turn test of `_cross` written out (sensing runs it
    every control step over every ground contact of the control period): the same float
    operations in the same order as `_cross`, so the same hull."""
    order = sorted([(p[0], p[1], i) for i, p in enumerate(points)])
    ux: list[float] = []
    uy: list[float] = []
    ui: list[int] = []
    for x, y, i in order:
        if ui and abs(x - ux[-1]) <= eps and abs(y - uy[-1]) <= eps:
            continue
        ux.append(x)
        uy.append(y)
        ui.append(i)
    n = len(ui)
    if n < 3:
        return ui

    def chain(seq) -> list[int]:
        out: list[int] = []  # positions in ux/uy
        for j in seq:
            bx, by = ux[j], uy[j]
            # keep only right turns (clockwise): pop while o->a->j turns left or is straight
            while len(out) >= 2:
                o, a = out[-2], out[-1]
                ox, oy = ux[o], uy[o]
                if (ux[a] - ox) * (by - oy) - (uy[a] - oy) * (bx - ox) >= -eps:
                    out.pop()
                else:
                    break
            out.append(j)
        return out

    upper = chain(range(n))            # left -> right over the top: clockwise
    lower = chain(range(n - 1, -1, -1))  # right -> left along the bottom
    hull = upper[:-1] + lower[:-1]
    if len(hull) < 3:  # all collinear
        return [ui[0], ui[-1]]
    return [ui[j] for j in hull]


def point_segment_distance(q: Vec2, a: Vec2, b: Vec2) -> float:
    """Distance from q to segment ab (plane)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    n2 = dx * dx + dy * dy
    t = 0.0 if n2 <= 0.0 else max(0.0, min(1.0, ((q[0] - a[0]) * dx + (q[1] - a[1]) * dy) / n2))
    return math.hypot(q[0] - a[0] - t * dx, q[1] - a[1] - t * dy)


#: `support_hull_neighbours` cases (the `support_case` of an observation).
HULL_VERTEX = "hull_vertex"
INSIDE_GROUND_HULL = "inside_ground_hull"
LINE_SUPPORT = "line_support"
NO_GROUND_CONTACT = "no_ground_contact"


def support_hull_neighbours(ground: list[Vec2], p2: Vec2) -> tuple[int | None, int | None, str]:
    """P1 and P3 as indices into `ground`: P2's neighbours on the support polygon.

    The support polygon is the convex hull of {ground contacts} ∪ {P2} seen along gravity
    (points given as their (x, y) with gravity along -z). Returns (i1, i3, case):
    - ``hull_vertex``: P2 is a vertex of a proper polygon; P1 is the vertex before P2 and
      P3 the vertex after it in clockwise order, so P1P2 and P2P3 are the polygon's two
      edges at P2.
    - ``inside_ground_hull``: P2 lies inside (or on an edge of) the hull of the ground
      contacts alone, so it is no polygon vertex. P1 -> P3 is the ground hull's edge
      nearest to P2 (clockwise order): the edge P2 crossed to get inside, so P1 and P3
      continue the hull-vertex case when P2 moves across it.
    - ``line_support``: the polygon degenerates into a segment (one distinct ground
      contact, or all ground contacts on one line with P2). If P2 is an end of the
      segment, i1 = i3 = the other end (P2's only neighbour); if P2 lies between the
      ends, i1, i3 = the two ends.
    - ``no_ground_contact``: no ground contact, (None, None).
    """
    if not ground:
        return None, None, NO_GROUND_CONTACT
    pts = list(ground) + [p2]
    k = len(ground)
    hull = convex_hull_cw(pts)
    if len(hull) == 1:  # every ground contact at P2 (seen along gravity)
        return None, None, NO_GROUND_CONTACT
    if len(hull) == 2:
        a, b = hull
        if a == k or b == k:
            other = b if a == k else a
            return other, other, LINE_SUPPORT
        if math.hypot(pts[a][0] - p2[0], pts[a][1] - p2[1]) == 0.0:
            return b, b, LINE_SUPPORT
        if math.hypot(pts[b][0] - p2[0], pts[b][1] - p2[1]) == 0.0:
            return a, a, LINE_SUPPORT
        return a, b, LINE_SUPPORT
    if k in hull:
        j = hull.index(k)
        return hull[j - 1], hull[(j + 1) % len(hull)], HULL_VERTEX
    best = None
    for j in range(len(hull)):
        a, b = hull[j], hull[(j + 1) % len(hull)]
        d = point_segment_distance(p2, pts[a], pts[b])
        if best is None or d < best[0]:
            best = (d, a, b)
    assert best is not None
    return best[1], best[2], INSIDE_GROUND_HULL
