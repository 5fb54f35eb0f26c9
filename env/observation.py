"""The observation vector of `climb/CrossSphere-v0`: a fixed-size float32 array built from a
strategy's `climb.strategy.Observation` (and the one of the control step before), pure.

The same function serves the environment and a strategy that runs a learned policy in
`climb record` / `climb sweep` (`climb.env.policy.VectorStrategy`), so a policy trained
in the environment sees the same numbers in either. Everything is read from what a
strategy may read; velocities are finite differences over the last control period (a
strategy sees no velocity), zero at t = 0. Positions and orientation are given in the
ground's frame (x uphill, z its normal; the world's on level ground, where the robot
starts at the origin heading along x, turned by the start's heading jitter). A value that
is undefined at a step (P1, P2, P3, the gravity foot P, S) is 0 with its mask 0.

The fields, in order (`FIELDS`: name, unit, low, high):
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from climb.geometry import ground_quat, quat_conj, quat_mul, quat_rotate

if TYPE_CHECKING:
    from climb.strategies.contract import Observation

_INF = math.inf
_PI = math.pi

#: (name, unit, low, high) of every component of the vector, in order.
FIELDS: tuple[tuple[str, str, float, float], ...] = (
    ("t_s", "s", 0.0, _INF),                    # time since t = 0 (the end of settling)
    ("x_m", "m", -_INF, _INF),                  # the robot frame's origin O (bottom centre), ground frame
    ("y_m", "m", -_INF, _INF),
    ("z_m", "m", -_INF, _INF),
    ("roll_rad", "rad", -_PI, _PI),             # the robot frame vs the ground's (z-y-x Euler angles)
    ("pitch_rad", "rad", -_PI / 2, _PI / 2),
    ("yaw_rad", "rad", -_PI, _PI),
    ("vx_m_s", "m/s", -_INF, _INF),             # O's velocity, ground frame (finite difference)
    ("vy_m_s", "m/s", -_INF, _INF),
    ("vz_m_s", "m/s", -_INF, _INF),
    ("roll_rate_rad_s", "rad/s", -_INF, _INF),  # rates of roll, pitch, yaw (finite differences)
    ("pitch_rate_rad_s", "rad/s", -_INF, _INF),
    ("yaw_rate_rad_s", "rad/s", -_INF, _INF),
    ("tilt_rad", "rad", 0.0, _PI),              # robot z vs the world's z (Observation.tilt_rad)
    ("sphere_x_m", "m", -_INF, _INF),           # the sphere's centre in the robot frame
    ("sphere_y_m", "m", -_INF, _INF),
    ("sphere_z_m", "m", -_INF, _INF),
    ("sphere_contact", "1", 0.0, 1.0),          # the robot touches an obstacle (P2 defined)
    ("p1_x_m", "m", -_INF, _INF),               # P1, P2, P3 and P (gravity foot), robot frame
    ("p1_y_m", "m", -_INF, _INF),
    ("p2_x_m", "m", -_INF, _INF),
    ("p2_y_m", "m", -_INF, _INF),
    ("p3_x_m", "m", -_INF, _INF),
    ("p3_y_m", "m", -_INF, _INF),
    ("p_x_m", "m", -_INF, _INF),
    ("p_y_m", "m", -_INF, _INF),
    ("has_p1", "1", 0.0, 1.0),                  # masks: the point is defined at this step
    ("has_p2", "1", 0.0, 1.0),
    ("has_p3", "1", 0.0, 1.0),
    ("has_p", "1", 0.0, 1.0),
    ("s_rad", "rad", -_PI, _PI),                # Force-Angle stability S (0 when undefined)
    ("has_s", "1", 0.0, 1.0),
    ("in_d2", "1", 0.0, 1.0),                   # region flags of the paper (P2 in D2, in D1)
    ("in_d1", "1", 0.0, 1.0),
    ("left_on_ground", "1", 0.0, 1.0),          # a force-carrying ground contact on that side
    ("right_on_ground", "1", 0.0, 1.0),
    ("obstacle_load_n", "N", 0.0, _INF),        # total robot-obstacle normal force
)
NAMES: tuple[str, ...] = tuple(f[0] for f in FIELDS)
SIZE = len(FIELDS)
LOW = np.array([f[2] for f in FIELDS], dtype=np.float32)
HIGH = np.array([f[3] for f in FIELDS], dtype=np.float32)

__doc__ = (__doc__ or "") + "\n" + "\n".join(f"    {i:2d} {n} ({u})" for i, (n, u, _, _) in enumerate(FIELDS))


def _rpy(q) -> tuple[float, float, float]:
    """z-y-x Euler angles (roll, pitch, yaw) of unit quaternion (x, y, z, w)."""
    x, y, z, w = q
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = 2.0 * (w * y - z * x)
    pitch = math.asin(1.0 if s > 1.0 else (-1.0 if s < -1.0 else s))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def _wrap(a: float) -> float:
    return (a + _PI) % (2.0 * _PI) - _PI


class ObservationVector:
    """Builds the vector for one trial (`slope_deg`: ``ground.slope_deg``), step by step:
    call it once per control step, from t = 0, with that step's `Observation`."""

    def __init__(self, slope_deg: float = 0.0) -> None:
        self._g_inv = quat_conj(ground_quat(slope_deg)) if slope_deg else None
        self._prev: tuple[float, tuple[float, float, float], tuple[float, float, float]] | None = None

    def __call__(self, obs: "Observation") -> np.ndarray:
        origin, q = obs.frame.origin, obs.frame.q
        if self._g_inv is not None:
            origin, q = quat_rotate(self._g_inv, origin), quat_mul(self._g_inv, q)
        rpy = _rpy(q)
        prev, self._prev = self._prev, (obs.t_s, origin, rpy)
        if prev is None or not obs.t_s > prev[0]:
            vel: tuple[float, ...] = (0.0, 0.0, 0.0)
            rates: tuple[float, ...] = (0.0, 0.0, 0.0)
        else:
            dt = obs.t_s - prev[0]
            vel = tuple((a - b) / dt for a, b in zip(origin, prev[1]))
            rates = tuple(_wrap(a - b) / dt for a, b in zip(rpy, prev[2]))
        out = [obs.t_s, *origin, *rpy, *vel, *rates, obs.tilt_rad, *obs.sphere_robot, float(obs.sphere_contact)]
        points = (obs.p1_robot, obs.p2_robot, obs.p3_robot, obs.p_robot)
        for p in points:
            out += (p[0], p[1]) if p is not None else (0.0, 0.0)
        out += [float(p is not None) for p in points]
        out += [obs.s_rad if obs.s_rad is not None else 0.0, float(obs.s_rad is not None),
                float(obs.in_d2), float(obs.in_d1), float(obs.left_on_ground), float(obs.right_on_ground),
                sum(f for _, f in obs.obstacle_loads_n)]
        return np.array(out, dtype=np.float32)
