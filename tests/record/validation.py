"""Track-model validation experiments (used by tests/record/test_tracks.py and
test_scenarios.py, and by benchmarks/track_validation.py, scenario_validation.py and
ablation_table.py, which print the tables docs/model.md and docs/engines.md quote). Test
set-ups, not part of the installed package: ``from tests.record.validation import ...``
with the repository's root on sys.path (pytest and the benchmarks put it there).

1. `flat_drive`: the robot alone on flat ground, sprocket commands (c_left, c_right),
   started at a given heading; measures forward speed, yaw rate and the turning centre
   (instantaneous centre of rotation, lateral offset in the robot frame).
2. `belt_roll`: the robot held level (it may only move vertically) resting its weight on
   a sphere on the ground under the smooth inner half of one crawler; the belt runs and
   the sphere must roll between belt and ground: no-slip rolling predicts a centre speed
   of v*r/2 and a spin of v*r/(2R).
Both run in the engine of ``cfg.physics.engine`` (record/engines.py).
   With a scenario's obstacle list the first obstacle takes the sphere's place (a lying
   cylinder rolls at the same no-slip rates; a box must not roll at all).
4. `slope_hold`: the braked robot alone on an incline: it holds below the friction angle
   atan(mu) and slides above it (mu along the tracks, mu k across them).
3. `friction_slide`: the braked robot pushed along or across its tracks: does each
   robot-ground contact get the configured coefficient (0.85, x k across)?
5. `obstacle_slide`: the braked robot resting its whole weight on a wide box held fixed
   (its lugs on the box's top), pushed along or across its tracks: the belt against an
   obstacle is isotropic (robot.friction x the obstacle's friction in both directions;
   the lateral ratio k acts against the ground only), in every engine.
`skid_steer` is the kinematic reference: a skid-steer vehicle with track gauge B and
longitudinal track slips s_l, s_r.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from climb.config import ObstacleConfig, TrialConfig
from climb.geometry import quat_to_rpy
from climb.record.engines import make_world


@dataclass(frozen=True)
class FlatMotion:
    heading_deg: float
    forward_m_s: float
    lateral_m_s: float
    yaw_rate_rad_s: float

    @property
    def icr_y_m(self) -> float:
        """Lateral offset of the turning centre in the robot frame (+ = left); inf if straight."""
        if abs(self.yaw_rate_rad_s) < 1e-6:
            return math.inf
        return self.forward_m_s / self.yaw_rate_rad_s


@dataclass(frozen=True)
class SkidSteer:
    forward_m_s: float
    yaw_rate_rad_s: float
    icr_y_m: float


def skid_steer(c_left_rad_s: float, c_right_rad_s: float, radius_m: float, gauge_m: float,
               slip_left: float = 0.0, slip_right: float = 0.0) -> SkidSteer:
    """Skid-steer kinematics with slip: track i moves over the ground at c_i r (1 - s_i)."""
    vl = c_left_rad_s * radius_m * (1 - slip_left)
    vr = c_right_rad_s * radius_m * (1 - slip_right)
    u = (vl + vr) / 2
    w = (vr - vl) / gauge_m
    return SkidSteer(u, w, u / w if abs(w) > 1e-12 else math.inf)


def track_gauge_m(cfg: TrialConfig) -> float:
    """Distance between the crawler centre lines (each crawler is W/2 wide)."""
    return cfg.robot.width_m / 2


def flat_drive(cfg: TrialConfig, c_left_rad_s: float, c_right_rad_s: float, heading_deg: float,
               settle_s: float = 0.5, spin_up_s: float = 1.0, measure_s: float = 2.0) -> FlatMotion:
    """Drive on flat ground; measure over `measure_s` after `spin_up_s` of transient."""
    dt = cfg.physics.timestep_s
    with make_world(cfg) as w:
        w.place_obstacle(0, 50.0, 50.0, 0.0)  # out of the way
        w.place_robot(0.0, 0.0, math.radians(heading_deg), 0.001)
        for _ in range(round(settle_s / dt)):
            w.step()
        w.set_tracks(c_left_rad_s, c_right_rad_s)
        for _ in range(round(spin_up_s / dt)):
            w.step()
        (x1, y1, _), q1 = w.robot_com()
        yaw1 = quat_to_rpy(q1)[2]
        unwrapped = 0.0
        prev = yaw1
        n = round(measure_s / dt)
        for _ in range(n):
            w.step()
            cur = quat_to_rpy(w.robot_com()[1])[2]
            unwrapped += math.atan2(math.sin(cur - prev), math.cos(cur - prev))
            prev = cur
        (x2, y2, _), q2 = w.robot_com()
    t = n * dt
    # Mean velocity in the robot frame at the mid-heading.
    mid = yaw1 + unwrapped / 2
    dx, dy = x2 - x1, y2 - y1
    chord = math.hypot(dx, dy)
    fwd = (dx * math.cos(mid) + dy * math.sin(mid)) / t
    lat = (-dx * math.sin(mid) + dy * math.cos(mid)) / t
    w_rate = unwrapped / t
    # Arc correction: for steady turning the chord underestimates the path length.
    if abs(unwrapped) > 1e-6 and chord > 0:
        k = (unwrapped / 2) / math.sin(unwrapped / 2)
        fwd, lat = fwd * k, lat * k
    return FlatMotion(heading_deg, fwd, lat, w_rate)


@dataclass(frozen=True)
class SphereRoll:
    belt_speed_m_s: float
    center_speed_m_s: float
    spin_rad_s: float
    predicted_center_m_s: float
    predicted_spin_rad_s: float
    max_penetration_m: float = 0.0
    """Deepest sphere contact (belt or ground) at the end of the run (positive = overlap)."""
    turned_deg: float = 0.0
    """Rotation of the obstacle from its start orientation at the end (any axis, deg)."""


def belt_roll(cfg: TrialConfig, omega_rad_s: float = 3.0, side: str = "left",
              settle_s: float = 0.5, spin_up_s: float = 0.5, measure_s: float = 1.5) -> SphereRoll:
    """A sphere between the running belt and the ground (module docstring)."""
    dt = cfg.physics.timestep_s
    rc, R = cfg.robot, cfg.obstacle_list[0].rest_height_m
    y_s = (1 if side == "left" else -1) * (rc.width_m / 2 - rc.grouser_band_m) / 2  # smooth inner half
    with make_world(cfg) as w:
        w.place_obstacle(0, 0.0, y_s, 0.0)
        # Robot level, its smooth belt surface (z = grouser height above the bottom plane) on the sphere.
        w.place_robot(0.0, 0.0, 0.0, 2 * R - rc.grouser_height_m + 1e-4)
        hold = w.hold_robot_vertical()
        for _ in range(round(settle_s / dt)):
            w.step()
        w.set_tracks(omega_rad_s if side == "left" else 0.0, omega_rad_s if side == "right" else 0.0)
        for _ in range(round(spin_up_s / dt)):
            w.step()
        x1 = w.obstacle_pose(0)[0][0]
        spins = []
        n = round(measure_s / dt)
        for _ in range(n):
            w.step()
            spins.append(w.obstacle_velocity(0)[1][1])
        p_end, q_end = w.obstacle_pose(0)
        x2 = p_end[0]
        pen = max([-c.distance_m for c in w.contacts() if "sphere" in (c.body_a, c.body_b)] + [0.0])
        w.release(hold)
    belt = omega_rad_s * rc.sprocket_radius_m
    return SphereRoll(belt, (x2 - x1) / (n * dt), sum(spins) / len(spins), -belt / 2, -belt / (2 * R), pen,
                      math.degrees(2 * math.acos(min(1.0, abs(q_end[3])))) if q_end is not None else 0.0)


@dataclass(frozen=True)
class Slide:
    direction: str
    force_n: float
    expected_mu: float
    displacement_m: float


def friction_slide(cfg: TrialConfig, direction: str, force_ratio: float, settle_s: float = 0.5,
                   push_s: float = 1.0) -> Slide:
    """The robot alone on flat ground, tracks braked (heading 0), pushed at its centre of mass
    along its x ("longitudinal") or y ("lateral") axis by force_ratio * mu * m g, mu the
    coefficient the model should give every robot-ground contact: robot.friction *
    ground.friction (x k laterally). Returns the displacement over push_s: a few mm below
    the friction limit (force_ratio < 1), sliding above it."""
    rc = cfg.robot
    mu = rc.friction * cfg.ground.friction * (rc.lateral_friction_ratio if direction == "lateral" else 1.0)
    force = force_ratio * mu * rc.mass_kg * 9.81
    dt = cfg.physics.timestep_s
    with make_world(cfg) as w:
        w.place_obstacle(0, 50.0, 50.0, 0.0)
        w.place_robot(0.0, 0.0, 0.0, 0.001)
        moved_m = _settle_and_push(w, direction, force, round(settle_s / dt), round(push_s / dt))
    return Slide(direction, force, mu, moved_m)


def _settle_and_push(w, direction: str, force_n: float, settle_steps: int, push_steps: int) -> float:
    """Let the placed, braked robot settle, push it along its x ("longitudinal") or y
    ("lateral") axis with force_n from then on, and return how far its centre of mass
    moved (m) during the push."""
    for _ in range(settle_steps):
        w.step()
    (x1, y1, _), _ = w.robot_com()
    w.push_robot(force_n if direction == "longitudinal" else 0.0, force_n if direction == "lateral" else 0.0)
    for _ in range(push_steps):
        w.step()
    (x2, y2, _), _ = w.robot_com()
    return math.hypot(x2 - x1, y2 - y1)


#: The box of `obstacle_slide`: wider and longer than the robot, 5 cm high.
RIG_BOX_SIZE_M = (1.0, 1.0, 0.05)


def obstacle_slide(cfg: TrialConfig, direction: str, force_ratio: float, settle_s: float = 0.5,
                   push_s: float = 1.0) -> Slide:
    """The braked robot on a fixed box (module docstring, 5), pushed at its centre of mass
    along its x ("longitudinal") or y ("lateral") axis by force_ratio * mu * m g with the
    isotropic belt–obstacle coefficient mu = robot.friction x the obstacle's friction
    (that of the config's first obstacle, the paper's sphere by default). Returns the
    displacement over push_s: a few mm below the limit, sliding above it."""
    rc = cfg.robot
    first = cfg.obstacle_list[0]
    a, b, c = RIG_BOX_SIZE_M
    box = ObstacleConfig(shape="box", length_m=a, width_m=b, height_m=c, friction=first.friction)
    cfg = dataclasses.replace(cfg, sphere=type(cfg.sphere)(), obstacles=(box,))
    mu = rc.friction * box.friction
    force = force_ratio * mu * rc.mass_kg * 9.81
    dt = cfg.physics.timestep_s
    with make_world(cfg) as w:
        w.place_obstacle(0, 0.0, 0.0, 0.0)
        w.hold_obstacle(0)
        w.place_robot(0.0, 0.0, 0.0, c + 0.001)
        moved_m = _settle_and_push(w, direction, force, round(settle_s / dt), round(push_s / dt))
    return Slide(direction, force, mu, moved_m)


@dataclass(frozen=True)
class SlopeHold:
    slope_deg: float
    yaw_deg: float
    friction_angle_deg: float
    """atan(mu) of the direction pulled down the slope (mu, or mu k across the tracks)."""
    displacement_m: float
    """How far the braked robot moved along the ground over `hold_s`."""


def slope_hold(cfg: TrialConfig, slope_deg: float, yaw_deg: float = 0.0, settle_s: float = 0.3,
               hold_s: float = 1.0) -> SlopeHold:
    """The braked robot alone on ground inclined by `slope_deg`, facing `yaw_deg` from
    uphill (0: gravity pulls along the tracks, 90: across them): displacement over hold_s."""
    cfg = cfg.with_overrides({"ground.slope_deg": slope_deg, "ground.yaw_deg": yaw_deg})
    rc = cfg.robot
    mu = rc.friction * cfg.ground.friction
    across = abs(math.sin(math.radians(yaw_deg))) > 0.5
    mu_dir = mu * (rc.lateral_friction_ratio if across else 1.0)
    dt = cfg.physics.timestep_s
    with make_world(cfg) as w:
        w.place_obstacle(0, 50.0, 50.0, 0.0)
        w.place_robot(0.0, 0.0, math.radians(yaw_deg), 0.0005)
        for _ in range(round(settle_s / dt)):
            w.step()
        (x1, y1, z1), _ = w.robot_com()
        for _ in range(round(hold_s / dt)):
            w.step()
        (x2, y2, z2), _ = w.robot_com()
    return SlopeHold(slope_deg, yaw_deg, math.degrees(math.atan(mu_dir)),
                     math.sqrt((x2 - x1) ** 2 + (y2 - y1) ** 2 + (z2 - z1) ** 2))
