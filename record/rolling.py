"""Rolling resistance of a loose obstacle on the ground: one law, the same in every engine.

``sphere.rolling_friction`` / ``obstacles.rolling_friction`` (rho, m) is the lever arm of
the ground's normal force: an obstacle rolling on the ground feels a couple of magnitude
rho N against its rolling (the component of its angular velocity in the ground's plane),
N the normal force of its contacts with the ground. Spinning about the ground's normal is
free, and so are its contacts with the robot and with other obstacles (the resistance of a
rock on soil or rubble is the ground's deformation ahead of it). A body of radius R and
inertia k m R^2 rolling on level ground decelerates at g rho / (R (1 + k)): 5/7 g rho / R
for a solid sphere; the dimensionless rolling-resistance coefficient is C_rr = rho / R.

How each engine applies it (docs/engine-models.md, "Rolling resistance"; measured by
`tests.record.validation.free_roll`, benchmarks/rolling_validation.py):

- ODE: natively, ``dContactRolling`` on the obstacle–ground contacts (rho about both
  tangent axes, limits proportional to the normal force: ``dContactApprox1_N``), a
  constraint of the solver like its friction.
- pybullet and MuJoCo: as the couple of `couple`, applied to the obstacle before each
  physics step from the normal force of the previous step. Their native rolling friction
  cannot say the same thing: pybullet combines it per contact as r_a mu_b + r_b mu_a, so
  an obstacle's rolling friction also acts at every robot contact (0.85 rho at the belts)
  and cannot be confined to the ground without putting it on the robot–ground contacts
  (negative values, which would cancel it, are not settable); MuJoCo's condim-6 rolling
  constraint with its default soft pyramid (impratio 1) creeps: a free sphere decelerated
  at 31 %, 60 % and 92 % of the rate above for rho = 0.0005, 0.002 and 0.005 m (exact only
  with elliptic cones and impratio 10, global settings that would change the robot's
  friction as well).

The couple is explicit, so it is capped at the couple that stops the rolling within one
step (I_c w / dt, I_c the inertia about the ground contact line): it never reverses the
rotation, and a rolling body comes to rest and stays there. Unlike ODE's constraint it
acts a step late, so a body driven by a steady outside torque below rho N creeps instead of
holding: the paper's sphere with rho = 0.005 m released on a 3 deg incline (it holds up to
5.7 deg) crept at 1.5 mm/s in pybullet and 2.1 mm/s in MuJoCo, 0 in ODE (rolling at 8 deg:
0.285, 0.284 and 0.281 m/s^2 against 0.281 predicted).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import cast

from climb.config import ObstacleConfig, TrialConfig
from climb.geometry import ground_normal
from climb.record.bodies import obstacle_inertia

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class RollingBody:
    """One obstacle with rolling resistance, as a world applies `couple` to it."""

    index: int
    """The obstacle's index in ``cfg.obstacle_list``."""
    rho_m: float
    """Its rolling-resistance lever arm (m)."""
    inertia_kg_m2: float
    """Its moment of inertia about the line where it touches the ground (its smallest
    principal moment plus m h^2, h its centre's height at rest): what a couple must turn
    while it rolls without slipping (the one-step cap of `couple`)."""


def rolling_bodies(cfg: TrialConfig) -> tuple[RollingBody, ...]:
    """The obstacles of `cfg` with rolling resistance (empty at the default 0: the worlds
    then do nothing at all, so every default recording stays as it was)."""
    out = []
    for i, ob in enumerate(cfg.obstacle_list):
        if ob.rolling_friction > 0:
            inertia = min(obstacle_inertia(ob)) + ob.mass_kg * ob.rest_height_m ** 2
            out.append(RollingBody(i, float(ob.rolling_friction), inertia))
    return tuple(out)


def ground_normal_of(cfg: TrialConfig) -> Vec3:
    """The ground's unit normal in the world (level: (0, 0, 1))."""
    return ground_normal(cfg.ground.slope_deg)


def couple(rho_m: float, normal_force_n: float, omega_rad_s: Vec3, normal: Vec3,
           inertia_kg_m2: float, dt_s: float) -> Vec3:
    """The rolling-resistance couple (N m, world frame) on a body turning at `omega_rad_s`
    (world) while the ground (unit `normal`) pushes it with `normal_force_n`: magnitude
    min(rho N, I |w_t| / dt) against w_t, the angular velocity's part in the ground's
    plane (module docstring); zero without ground contact or rolling."""
    wx, wy, wz = omega_rad_s
    nx, ny, nz = normal
    dot = wx * nx + wy * ny + wz * nz
    tx, ty, tz = wx - dot * nx, wy - dot * ny, wz - dot * nz
    w = math.sqrt(tx * tx + ty * ty + tz * tz)
    if w == 0.0 or normal_force_n <= 0.0:
        return (0.0, 0.0, 0.0)
    s = -min(rho_m * normal_force_n, inertia_kg_m2 * w / dt_s) / w
    return (s * tx, s * ty, s * tz)


def rolling_inertia_factor(ob: ObstacleConfig) -> float:
    """1 + k, k = I / (m R^2) about the axis `ob` rolls on (a solid sphere's 2/5, a lying
    cylinder's 1/2). Only for the shapes that roll."""
    if ob.shape == "sphere":
        return 1.4
    if ob.shape == "cylinder":
        return 1.5
    raise ValueError(f"a {ob.shape} does not roll")


def rolling_deceleration_m_s2(ob: ObstacleConfig, gravity_m_s2: float = 9.81) -> float:
    """The deceleration (m/s^2) of `ob` rolling freely on level ground with its rolling
    resistance: g rho / (R (1 + k)) (`rolling_inertia_factor`)."""
    radius_m = cast(float, ob.radius_m)  # set for the shapes that roll (rolling_inertia_factor)
    return gravity_m_s2 * ob.rolling_friction / (radius_m * rolling_inertia_factor(ob))
