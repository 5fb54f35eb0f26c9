"""What every engine's world shares: the bodies' names in recordings, the obstacles'
inertia and shape frames, and the belts' wrap-around (record/engines.py's contract).

No engine is imported here; each world (record/pybullet_world.py, mujoco_world.py,
ode_world.py) builds its bodies from these so that recordings name and weigh them alike.
"""

from __future__ import annotations

import math
from typing import cast

from climb.config import ObstacleConfig

#: Body names in every recording's contacts and poses.
GROUND = "ground"
ROBOT = "robot"
SPHERE = "sphere"
#: The cylinder shape's rotation in its body frame: the engines' cylinders have their axis
#: along the shape's local z; ours lies along the body's y (rotation about x by -90 deg
#: maps z onto y).
CYLINDER_Q = (-0.7071067811865476, 0.0, 0.0, 0.7071067811865476)


def obstacle_name(i: int) -> str:
    """Body name of obstacle i in every recording: "sphere" for the first (the paper's
    name, so every reader sees the first obstacle as the sphere), then "obstacle_1", ..."""
    return SPHERE if i == 0 else f"obstacle_{i}"


def obstacle_rank(body: str) -> int:
    """Obstacle index from its body name ("sphere" = 0, "obstacle_k" = k)."""
    return 0 if body == SPHERE else int(body.rsplit("_", 1)[-1])


def obstacle_inertia(ob: ObstacleConfig) -> list[float]:
    """Principal moments (kg m^2) in the collision shape's frame (cylinder axis = z)."""
    m = ob.mass_kg
    if ob.shape == "sphere":
        return [0.4 * m * cast(float, ob.radius_m) ** 2] * 3
    if ob.shape == "cylinder":
        r, h = cast(float, ob.radius_m), cast(float, ob.length_m)
        t = m * (3 * r * r + h * h) / 12.0
        return [t, t, 0.5 * m * r * r]
    a, b, c = cast(tuple[float, float, float], (ob.length_m, ob.width_m, ob.height_m))
    return [m * (b * b + c * c) / 12.0, m * (a * a + c * c) / 12.0, m * (a * a + b * b) / 12.0]


def belt_wrap_m(travel_m: float, pitch_m: float) -> float:
    """The shift (m) that puts a belt's travel back within half a lug pitch of rest: one
    pitch towards zero once it has passed half a pitch, else 0. Shifting by exactly one
    pitch maps the lug pattern onto itself, so the belt never runs away (the moving-belt
    model of Gazebo's continuous-track plugin, record/urdf.py)."""
    if travel_m > pitch_m / 2 or travel_m < -pitch_m / 2:
        return math.copysign(pitch_m, travel_m)
    return 0.0
