"""The sensor: what a control step reads of the world, and the Observation built from it.

`Sensor.read` makes, at every control step, the engine calls sensing needs (robot pose
and velocity, every obstacle's state, the contact set) in a fixed order and builds the
strategy's `climb.strategy.Observation` with the pure `record.sense.observe`. Between two
control steps the episode (record/episode.py) calls `Sensor.sample` after each of the
control period's earlier physics steps: with ``sense.contact_window = "control_period"``
(default) their force-carrying ground contacts count for the next step's sensing, and,
when recorded (/contacts/window), they are kept as contacts too. The sensor never steps
the physics.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from climb.config import TrialConfig
from climb.record.sense import RawContact, ground_pairs, observe
from climb.strategies.contract import Observation

if TYPE_CHECKING:
    from climb.record.engines import Engine

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
#: One obstacle's state: (body, shape, size_m, position, q, linear velocity, angular velocity).
ObstacleState = tuple[Any, ...]
#: The window of a control step: (physics step t_ns, its force-carrying ground contacts) each.
Window = list[tuple[int, list[RawContact]]]


@dataclass(frozen=True, slots=True)
class Reading:
    """What one control step read of the world, and what sensing made of it."""

    t_ns: int
    com: Vec3
    """The robot's centre of mass (world, m)."""
    q: Quat
    """The robot's orientation (x, y, z, w)."""
    lin: Vec3
    """Linear velocity of the centre of mass (world, m/s)."""
    ang: Vec3
    """Angular velocity (world, rad/s)."""
    states: list[ObstacleState]
    """Every obstacle's state, the sphere (obstacle 0) first."""
    contacts: list[RawContact]
    """The contact set of the last physics step."""
    window: Window
    """The control period's earlier physics steps' ground contacts, when recorded (else [])."""
    obs: Observation


class Sensor:
    """Reads one world for one trial (module docstring).

    Args:
        world: the engine's world.
        cfg: the trial's config (robot geometry, ``sense.*``, ``control.region_b_m``,
            ``control.missing_point``).
        keep_window: keep the window's contacts themselves (for /contacts/window), not
            only the (point, force) pairs sensing reads.
    """

    def __init__(self, world: "Engine", cfg: TrialConfig, *, keep_window: bool = True) -> None:
        self.world = world
        rc, cc = cfg.robot, cfg.control
        self._observe_kw: dict[str, Any] = dict(com_height_m=world.geom.com_height_m, length_m=rc.length_m,
                                width_m=rc.width_m, region_b_m=cc.region_b_m,
                                ground_points=cfg.sense.ground_points)
        self._held: dict | None = {} if cc.missing_point == "hold" else None
        self.windowed = cfg.sense.contact_window == "control_period"
        self.keep_window = self.windowed and keep_window
        self.shapes = [(n, ob.shape, ob.size_m) for n, ob in zip(world.obstacle_names, cfg.obstacle_list)]
        self._recent: list = []  # (point, force) pairs of the period's earlier physics steps
        self._window: Window = []

    def read(self, t_ns: int) -> Reading:
        """The world now (after the control period's last physics step), as sensed at `t_ns`."""
        w = self.world
        com, q = w.robot_com()
        lin, ang = w.robot_velocity()
        pose, velocity = w.obstacle_pose, w.obstacle_velocity
        states = [(*shape, *pose(i), *velocity(i)) for i, shape in enumerate(self.shapes)]
        contacts = w.contacts()
        obs = observe(t_ns * 1e-9, contacts, com, q, states[0][3], held=self._held,
                      recent_ground=self._recent, **self._observe_kw)
        return Reading(t_ns, com, q, lin, ang, states, contacts, self._window, obs)

    def begin_period(self) -> None:
        """A new control period starts: forget the last one's window."""
        self._recent = []
        self._window = []

    def sample(self, t_ns: int) -> None:
        """After one of the control period's earlier physics steps (at `t_ns`): its
        force-carrying ground contacts count for the next step's sensing."""
        if not self.windowed:
            return
        if self.keep_window:
            ground = self.world.ground_contacts()
            self._recent += ground_pairs(ground)
            self._window.append((t_ns, ground))
        else:
            self._recent += self.world.ground_points()
