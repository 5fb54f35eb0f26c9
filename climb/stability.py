"""Force-Angle stability measure (Papadopoulos & Rey, 1996), in plain scalar maths.

P1, P2, P3 are the paper's contact points: P1 and P3 robot–ground, P2 robot–sphere.
For each axis a_i = P_{i+1} - P_i (a1 = P1->P2, a2 = P2->P3, a3 = P3->P1):

    P_i = I - â_i â_iᵀ,   l_i = P_i (P_{i+1} - c),   f_i = P_i f,
    |theta_i| = arccos(f̂_i · l̂_i)

with c the centre of mass and f the net force (gravity, as in the paper).

The sign follows the geometry, not the labels. Papadopoulos & Rey write
sigma_i = +1 if (l̂_i x f̂_i) · â_i < 0, which is right only when the points run clockwise
seen along f; counter-clockwise it flips every sign. Here theta_i > 0 exactly when the
centre of mass and the third point (the triangle's vertex off axis a_i) lie on the same
side of the plane that contains axis a_i and the force direction f: the force line
through c passes on the triangle's side of the axis (stable about a_i). theta_i = 0 on
that plane (the stability limit), < 0 beyond it (tipping about a_i has begun). For a
level triangle and vertical gravity that is: S > 0 exactly when the centre of mass, seen
from above, lies strictly inside triangle P1P2P3 — whichever way the points run.

theta_i is NaN when it is undefined: a zero-length axis, an axis parallel to f, or a
third point on the axis's plane (a triangle that is degenerate seen along f). The paper
takes S = min(theta_1, theta_2) and does not consider tipping about a3 (turning upside
down); `force_angle` returns all three angles and S over the axes the paper uses (NaN if
either is NaN).

This runs every control step, so it uses scalar maths, not numpy on 3-vectors (slower
per call at this size, docs/benchmarks.md). Checked by hand, in both orientations, and by a property test in
tests/climb/test_stability.py.
"""

from __future__ import annotations

import math

Vec3 = tuple[float, float, float]
GRAVITY: Vec3 = (0.0, 0.0, -1.0)

_EPS = 1e-12


def _theta(pa: Vec3, pb: Vec3, third: Vec3, c: Vec3, f: Vec3) -> float:
    ax, ay, az = pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]
    n = math.sqrt(ax * ax + ay * ay + az * az)
    if n < _EPS:
        return math.nan
    ax, ay, az = ax / n, ay / n, az / n
    # Normal of the plane through the axis that contains the force direction: m = a x f.
    mx = ay * f[2] - az * f[1]
    my = az * f[0] - ax * f[2]
    mz = ax * f[1] - ay * f[0]
    mn = math.sqrt(mx * mx + my * my + mz * mz)
    if mn < _EPS:
        return math.nan  # axis parallel to the force: no tipping about it
    mx, my, mz = mx / mn, my / mn, mz / mn
    side_third = (third[0] - pa[0]) * mx + (third[1] - pa[1]) * my + (third[2] - pa[2]) * mz
    if abs(side_third) < _EPS:
        return math.nan  # the triangle is degenerate seen along f
    side_com = (c[0] - pa[0]) * mx + (c[1] - pa[1]) * my + (c[2] - pa[2]) * mz
    # l = (I - a a^T) (pb - c): from the centre of mass to the axis, normal to it
    dx, dy, dz = pb[0] - c[0], pb[1] - c[1], pb[2] - c[2]
    d = dx * ax + dy * ay + dz * az
    lx, ly, lz = dx - d * ax, dy - d * ay, dz - d * az
    # f_i = (I - a a^T) f
    e = f[0] * ax + f[1] * ay + f[2] * az
    fx, fy, fz = f[0] - e * ax, f[1] - e * ay, f[2] - e * az
    ln = math.sqrt(lx * lx + ly * ly + lz * lz)
    fn = math.sqrt(fx * fx + fy * fy + fz * fz)
    if ln < _EPS or fn < _EPS:
        return 0.0  # centre of mass on the axis: the stability limit
    cosv = (lx * fx + ly * fy + lz * fz) / (ln * fn)
    cosv = 1.0 if cosv > 1.0 else (-1.0 if cosv < -1.0 else cosv)
    angle = math.acos(cosv)
    if abs(side_com) < _EPS * max(1.0, ln):
        # On the plane: the force line meets the axis (0) or points away from it (pi,
        # the centre of mass below the axis: unstable).
        return 0.0 if cosv > 0 else -angle
    return angle if (side_com > 0) == (side_third > 0) else -angle


def force_angle(p1: Vec3, p2: Vec3, p3: Vec3, com: Vec3, force: Vec3 = GRAVITY) -> tuple[float, tuple[float, float, float]]:
    """Return (S, (theta_1, theta_2, theta_3)) in radians; S = min(theta_1, theta_2).

    Any order of the points gives the same angles per axis (the sign is geometric, see
    the module docstring). theta_3 (axis P3->P1, tipping upside down) is returned for the
    record but, as in the paper, not part of S.
    """
    t1 = _theta(p1, p2, p3, com, force)
    t2 = _theta(p2, p3, p1, com, force)
    t3 = _theta(p3, p1, p2, com, force)
    if math.isnan(t1) or math.isnan(t2):
        return math.nan, (t1, t2, t3)
    return (t1 if t1 < t2 else t2), (t1, t2, t3)


def force_angle_line(pa: Vec3, pb: Vec3, com: Vec3, force: Vec3 = GRAVITY) -> tuple[float, tuple[float, float]]:
    """Force-Angle on a line support (the robot rests on two points, or on collinear ones).

    The support polygon degenerates into segment pa-pb, traversed both ways: its two
    edges are the same axis in opposite directions, so with Papadopoulos & Rey's sign
    (sigma = +1 if (l x f) . a < 0) their angles are +theta and -theta, and
    S = min = -|theta| <= 0: on the stability limit when the force line meets the axis,
    tipping about it otherwise. Returns (S, (theta_ab, theta_ba)); NaN if undefined
    (zero-length axis or one parallel to the force).
    """
    ax, ay, az = pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]
    n = math.sqrt(ax * ax + ay * ay + az * az)
    if n < _EPS:
        return math.nan, (math.nan, math.nan)
    ax, ay, az = ax / n, ay / n, az / n
    e = force[0] * ax + force[1] * ay + force[2] * az
    fx, fy, fz = force[0] - e * ax, force[1] - e * ay, force[2] - e * az
    fn = math.sqrt(fx * fx + fy * fy + fz * fz)
    if fn < _EPS:
        return math.nan, (math.nan, math.nan)  # axis parallel to the force
    dx, dy, dz = pb[0] - com[0], pb[1] - com[1], pb[2] - com[2]
    d = dx * ax + dy * ay + dz * az
    lx, ly, lz = dx - d * ax, dy - d * ay, dz - d * az
    ln = math.sqrt(lx * lx + ly * ly + lz * lz)
    if ln < _EPS:
        return 0.0, (0.0, 0.0)
    cosv = (lx * fx + ly * fy + lz * fz) / (ln * fn)
    cosv = 1.0 if cosv > 1.0 else (-1.0 if cosv < -1.0 else cosv)
    angle = math.acos(cosv)
    if angle == 0.0:
        return 0.0, (0.0, 0.0)
    cx, cy, cz = ly * fz - lz * fy, lz * fx - lx * fz, lx * fy - ly * fx
    t_ab = angle if (cx * ax + cy * ay + cz * az) < 0 else -angle
    return -angle, (t_ab, -t_ab)
