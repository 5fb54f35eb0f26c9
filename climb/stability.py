"""Force-Angle stability measure (Papadopoulos & Rey, 1996), in plain scalar maths.

Points P1, P2, P3 are ordered clockwise seen from above (z up): P1 the left-crawler ground
contact, P2 the sphere contact (ahead), P3 the right-crawler ground contact. For each axis
a_i = P_{i+1} - P_i (a1 = P1->P2, a2 = P2->P3, a3 = P3->P1):

    P_i = I - â_i â_iᵀ,   l_i = P_i (P_{i+1} - c),   f_i = P_i f,
    theta_i = sigma_i * arccos(f̂_i · l̂_i),   sigma_i = +1 if (l̂_i x f̂_i) · â_i < 0 else -1

with c the centre of mass and f the net force (gravity, as in the paper). The paper takes
S = min(theta_1, theta_2) and does not consider tipping about a3 (turning upside down);
`force_angle` returns all three angles and S over the axes the paper uses.

This runs every control step, so it avoids numpy on 3-vectors (which costs ~10x more).
Cross-checked against tu-darmstadt-ros-pkg/hector_stability_metrics and by hand in
tests/climb/test_stability.py.
"""

from __future__ import annotations

import math

Vec3 = tuple[float, float, float]
GRAVITY: Vec3 = (0.0, 0.0, -1.0)


def _theta(pa: Vec3, pb: Vec3, c: Vec3, f: Vec3) -> float:
    ax, ay, az = pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]
    n = math.sqrt(ax * ax + ay * ay + az * az)
    if n < 1e-12:
        return math.nan
    ax, ay, az = ax / n, ay / n, az / n
    # l = (I - a a^T) (pb - c)
    dx, dy, dz = pb[0] - c[0], pb[1] - c[1], pb[2] - c[2]
    d = dx * ax + dy * ay + dz * az
    lx, ly, lz = dx - d * ax, dy - d * ay, dz - d * az
    # f_i = (I - a a^T) f
    e = f[0] * ax + f[1] * ay + f[2] * az
    fx, fy, fz = f[0] - e * ax, f[1] - e * ay, f[2] - e * az
    ln = math.sqrt(lx * lx + ly * ly + lz * lz)
    fn = math.sqrt(fx * fx + fy * fy + fz * fz)
    if ln < 1e-12 or fn < 1e-12:
        return 0.0
    lx, ly, lz = lx / ln, ly / ln, lz / ln
    fx, fy, fz = fx / fn, fy / fn, fz / fn
    cosv = lx * fx + ly * fy + lz * fz
    cosv = 1.0 if cosv > 1.0 else (-1.0 if cosv < -1.0 else cosv)
    # sigma: +1 when (l x f) . a < 0
    cx = ly * fz - lz * fy
    cy = lz * fx - lx * fz
    cz = lx * fy - ly * fx
    sigma = 1.0 if (cx * ax + cy * ay + cz * az) < 0 else -1.0
    return sigma * math.acos(cosv)


def force_angle(p1: Vec3, p2: Vec3, p3: Vec3, com: Vec3, force: Vec3 = GRAVITY) -> tuple[float, tuple[float, float, float]]:
    """Return (S, (theta_1, theta_2, theta_3)) in radians; S = min(theta_1, theta_2).

    theta_3 (axis P3->P1, tipping upside down) is returned for the record but, as in
    the paper, not part of S.
    """
    t1 = _theta(p1, p2, com, force)
    t2 = _theta(p2, p3, com, force)
    t3 = _theta(p3, p1, com, force)
    s = t1 if t1 < t2 else t2
    if math.isnan(t1) or math.isnan(t2):
        s = math.nan
    return s, (t1, t2, t3)
