"""The scene of a trial: how the world starts (`settle`) and when the trial ends
(`EndConditions`, one `EndRule` each), for every world the same way.

The episode (record/episode.py) owns the loop; the scene never steps the physics except
while settling before t = 0, as dm_control's Task sits apart from its Environment. Every
world is ``cfg.obstacle_list`` on a ground that may be inclined; the paper's is one
sphere on level ground.

Start (settling): the start perturbations (x0 offset dx, heading dyaw) are drawn from the
seeded generator. Every obstacle is placed at robot-frame (x0 + dx + x_m, y0 + y_m) in
the ground's frame, the robot heading dyaw + ``ground.yaw_deg``, and held; the level
robot, tracks braked, is dropped from just above the highest obstacle under its
footprint and settles for ``start.settle_s`` (rear on the ground, front on the sphere:
the paper's Fig. 1 (1)); the obstacles are released and the world settles for
``start.release_s`` more. Then t = 0.

End conditions, checked every control step (docs/scenarios.md):
- ``tipped_over``: the robot's z axis more than `TIP_ANGLE_DEG` from the ground's normal;
- ``climbed_over``: for `CLIMBED_HOLD_S`: no robot–obstacle contact, every obstacle in the
  path (`in_path`, judged at t = 0) wholly behind the rear idler (`behind`), both
  crawlers on the ground and the robot within `LEVEL_DEG` of the ground's normal;
- ``riding_steady`` (``stop_rules``, on by default; one sphere on level ground): the robot
  has ridden the sphere in a steady state for `RIDING_STEADY_S` (`RidingSteady`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, cast

import numpy as np

from climb.config import ObstacleConfig, RobotConfig, TrialConfig
from climb.geometry import RobotFrame, ground_normal, quat_conj, quat_mul, quat_rotate, tilt_from_rad
from climb.record.sensor import ObstacleState

if TYPE_CHECKING:
    from climb.record.engines import Engine

TIP_ANGLE_DEG = 60.0
LEVEL_DEG = 10.0
CLIMBED_HOLD_S = 0.5
DROP_CLEARANCE_M = 0.002
#: `RidingSteady`: how long the robot must ride the sphere in a steady state, how little
#: the sphere may move under it meanwhile (robot frame, each of x and y), and the load that
#: makes it ride (analyze's ``ClassifyConfig.riding_load_n``: the classifier's own
#: "carrying weight", tests/record/test_scene.py keeps them equal).
RIDING_STEADY_S = 3.0
RIDING_STEADY_TOL_M = 0.02
RIDING_LOAD_N = 20.0


@dataclass(frozen=True)
class StartPerturbation:
    dx_m: float
    dyaw_rad: float


def draw_perturbation(cfg: TrialConfig) -> StartPerturbation:
    """The seeded start perturbations: x0 offset and heading (uniform within the jitters)."""
    rng = np.random.default_rng(cfg.seed)
    st = cfg.start
    dx = float(rng.uniform(-st.x0_jitter_m, st.x0_jitter_m))
    dyaw = math.radians(float(rng.uniform(-st.yaw_jitter_deg, st.yaw_jitter_deg)))
    return StartPerturbation(dx, dyaw)


def settle(world: "Engine", cfg: TrialConfig, pert: StartPerturbation) -> None:
    """Place and hold every obstacle, drop the robot onto them, settle, release, settle
    (module docstring). Coordinates are the ground's (the world's on level ground)."""
    st, rc = cfg.start, cfg.robot
    yaw = pert.dyaw_rad + math.radians(cfg.ground.yaw_deg)
    c, s = math.cos(yaw), math.sin(yaw)
    holds, drop_z = [], 0.0
    for i, ob in enumerate(cfg.obstacle_list):
        x = st.x0_m + pert.dx_m + ob.x_m
        y = st.y0_m + ob.y_m
        world.place_obstacle(i, x * c - y * s, x * s + y * c, yaw + math.radians(ob.yaw_deg))
        holds.append(world.hold_obstacle(i))
        ext = ob.footprint_radius_m
        if abs(x) <= rc.length_m / 2 + ext and abs(y) <= rc.width_m / 2 + ext:
            drop_z = max(drop_z, ob.top_m)
    world.place_robot(0.0, 0.0, yaw, drop_z + DROP_CLEARANCE_M)
    world.set_tracks(0.0, 0.0)
    dt = cfg.physics.timestep_s
    for _ in range(round(st.settle_s / dt)):
        world.step()
    for hold in holds:
        world.release(hold)
    for _ in range(round(st.release_s / dt)):
        world.step()


def in_path(frame: RobotFrame, state: ObstacleState, ob: ObstacleConfig, rc: RobotConfig) -> bool:
    """The obstacle overlaps the band the robot sweeps driving straight
    (|y| <= W/2 + its footprint radius, robot frame)."""
    return abs(frame.to_robot(state[3])[1]) <= rc.width_m / 2 + ob.footprint_radius_m


def behind(frame: RobotFrame, state: ObstacleState, ob: ObstacleConfig, rc: RobotConfig) -> bool:
    """The obstacle (all of it) is behind the rear idler: centre x + its half-extent along
    the robot's x < -L/2 - r (for a sphere: centre < -L/2 - r - R)."""
    x = frame.to_robot(state[3])[0]
    return x + half_extent_x(frame.q, state[4], ob) < -rc.length_m / 2 - rc.sprocket_radius_m


def half_extent_x(q_robot, q_obstacle, ob: ObstacleConfig) -> float:
    """Half of the obstacle's extent along the robot's x axis (its oriented box projected)."""
    if ob.shape == "sphere":
        return cast(float, ob.radius_m)
    rel = quat_mul(quat_conj(q_robot), q_obstacle)
    if ob.shape == "cylinder":  # axis a (body z): |a_x| L/2 + R sqrt(1 - a_x^2)
        ax = quat_rotate(rel, (0.0, 0.0, 1.0))[0]
        r, length = cast(float, ob.radius_m), cast(float, ob.length_m)
        return abs(ax) * length / 2 + r * math.sqrt(max(0.0, 1.0 - ax * ax))
    half = [v / 2 for v in ob.size_m]
    return sum(abs(quat_rotate(rel, axis)[0]) * half[k]
               for k, axis in enumerate(((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))))


class EndRule(Protocol):
    """One end condition: `check` is called once per control step, in order from t = 0
    (a rule may keep state between steps); it returns True when the trial ends."""

    name: str
    """The termination reason it records (``tipped_over``)."""

    def check(self, obs: Any, q, states: list[ObstacleState]) -> bool: ...


class TippedOver:
    """The robot's z axis more than `TIP_ANGLE_DEG` from the ground's normal."""

    name = "tipped_over"

    def __init__(self, cfg: TrialConfig) -> None:
        self._normal = ground_normal(cfg.ground.slope_deg)
        self._tip_rad = math.radians(TIP_ANGLE_DEG)

    def check(self, obs: Any, q, states: list[ObstacleState]) -> bool:
        return tilt_from_rad(q, self._normal) > self._tip_rad


class ClimbedOver:
    """For `CLIMBED_HOLD_S`: no robot–obstacle contact, every obstacle in the path (judged
    at the first step) behind the rear idler, both crawlers on the ground and the robot
    within `LEVEL_DEG` of the ground's normal."""

    name = "climbed_over"

    def __init__(self, cfg: TrialConfig, period_s: float) -> None:
        self._robot, self._obstacles = cfg.robot, cfg.obstacle_list  # built once, not per step
        self._normal = ground_normal(cfg.ground.slope_deg)
        self._level_rad = math.radians(LEVEL_DEG)
        self._hold_steps = max(1, round(CLIMBED_HOLD_S / period_s))
        self._in_path: list[bool] | None = None  # set at the first check (t = 0)
        self._climbed_for = 0

    def check(self, obs: Any, q, states: list[ObstacleState]) -> bool:
        rc, obstacles = self._robot, self._obstacles
        if self._in_path is None:
            self._in_path = [in_path(obs.frame, st, ob, rc) for st, ob in zip(states, obstacles)]
        all_behind = all(behind(obs.frame, st, ob, rc)
                         for st, ob, on in zip(states, obstacles, self._in_path) if on)
        if (not obs.sphere_contact and all_behind and obs.left_on_ground
                and obs.right_on_ground and tilt_from_rad(q, self._normal) < self._level_rad):
            self._climbed_for += 1
            return self._climbed_for >= self._hold_steps
        self._climbed_for = 0
        return False


class RidingSteady:
    """A heuristic rule, measured before it was adopted (docs/benchmarks.md, "Trials that
    end when their outcome is decided": 1500 trials of the tuning worlds in three engines
    and five strategies, outcome and failure mode unchanged in 99.9 %): the robot has
    ridden the sphere for `RIDING_STEADY_S` (at every step the sphere's centre under the
    footprint, |x| <= L/2 and |y| <= W/2 in the robot frame, carrying at least
    `RIDING_LOAD_N`: the classifier's ``riding_sphere``) and meanwhile the sphere has moved
    under it by at most `RIDING_STEADY_TOL_M` along each of x and y. Such a robot is stuck
    high-centred; its trial would end ``riding_sphere`` at the time limit. The worlds it
    was measured on are one sphere on level ground: it applies to those only."""

    name = "riding_steady"

    def __init__(self, cfg: TrialConfig, period_s: float) -> None:
        from collections import deque

        self._applies = len(cfg.obstacle_list) == 1 and cfg.ground.slope_deg == 0.0
        self._n = round(RIDING_STEADY_S / period_s) + 1  # samples in the window, both ends
        self._half_l, self._half_w = cfg.robot.length_m / 2, cfg.robot.width_m / 2
        self._xs: deque[float] = deque(maxlen=self._n)
        self._ys: deque[float] = deque(maxlen=self._n)

    def check(self, obs: Any, q, states: list[ObstacleState]) -> bool:
        if not self._applies:
            return False
        x, y, _ = obs.sphere_robot
        load = 0.0
        for body, f in obs.obstacle_loads_n:
            if body == states[0][0]:
                load = f
        if not (abs(x) <= self._half_l and abs(y) <= self._half_w and load >= RIDING_LOAD_N):
            self._xs.clear()
            self._ys.clear()
            return False
        xs, ys = self._xs, self._ys
        xs.append(x)
        ys.append(y)
        return (len(xs) == self._n and max(xs) - min(xs) <= RIDING_STEADY_TOL_M
                and max(ys) - min(ys) <= RIDING_STEADY_TOL_M)


#: The heuristic rules by name (``stop_rules``), besides the two every trial has.
HEURISTIC_RULES = {"riding_steady": RidingSteady}


class EndConditions:
    """The recorder's end conditions (module docstring), in order: the first rule that
    fires ends the trial; `check` once per control step from t = 0."""

    def __init__(self, cfg: TrialConfig, period_s: float) -> None:
        self.rules: list[EndRule] = [TippedOver(cfg), ClimbedOver(cfg, period_s)]
        self.rules += [HEURISTIC_RULES[name](cfg, period_s) for name in cfg.stop_rule_names]

    def check(self, obs: Any, q, states: list[ObstacleState]) -> str | None:
        """The termination reason of the first rule that fires at this step, or None (go on),
        from the step's `Observation`, the robot's orientation q and every obstacle's state."""
        for rule in self.rules:
            if rule.check(obs, q, states):
                return rule.name
        return None
