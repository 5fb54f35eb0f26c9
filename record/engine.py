"""The engine seam: what the runner, the validation and the benchmarks ask of a world.

Three implementations: `record.world.World` (pybullet, the only pybullet code),
`record.mujoco_world.MujocoWorld` (MuJoCo, the only MuJoCo code) and
`record.ode_world.OdeWorld` (ODE set up as Gazebo sets it up, the only ODE code with its
binding `record.ode_binding`). All build ground,
robot and the obstacles of ``cfg.obstacle_list`` (the paper's: one sphere) from one
`TrialConfig`; obstacles are addressed by index (``obstacle_*``), and contacts come as
`RawContact` lists with the same body names ("robot", "ground", "sphere" for obstacle 0,
"obstacle_1", ...) and the URDF's link names ("chassis", "left_belt",
"right_front_sprocket", ...). Sensing, control, messages and the
writer never learn which engine runs; `make_world(cfg)` picks it from
``physics.engine``.
"""

from __future__ import annotations

from typing import Any, Protocol

from climb.config import TrialConfig
from climb.record.sense import RawContact
from climb.record.urdf import RobotGeometry

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


class Engine(Protocol):
    """One simulated world (see module docstring); poses are world frame, quaternions (x, y, z, w)."""

    cfg: TrialConfig
    geom: RobotGeometry
    urdf_text: str
    engine_name: str
    engine_version: str
    obstacle_names: list[str]
    """Body name of each obstacle of ``cfg.obstacle_list`` ("sphere" for the first)."""
    ground_q: Quat
    """Orientation of the ground plane (identity when level, `climb.geometry.ground_quat`)."""

    def attachments(self) -> list[tuple[str, str, bytes]]:
        """(name, media type, bytes) to attach to the recording: the robot model(s)."""
    def place_robot(self, x_m: float, y_m: float, yaw_rad: float, bottom_z_m: float) -> None: ...
    def place_obstacle(self, i: int, x_m: float, y_m: float, yaw_rad: float) -> None:
        """Obstacle i at rest on the ground, over ground-frame (x, y), turned by yaw."""
    def hold_obstacle(self, i: int) -> Any:
        """Fix obstacle i where it is; returns a handle for `release`."""
    def hold_robot_vertical(self) -> Any:
        """Let the robot move only along the world z axis; returns a handle for `release`."""
    def release(self, handle: Any) -> None: ...
    def set_tracks(self, c_left_rad_s: float, c_right_rad_s: float) -> None: ...
    def push_robot(self, fx_n: float, fy_n: float) -> None:
        """A horizontal world-frame force at the robot's centre of mass from now on (validation)."""
    def step(self) -> None: ...
    def robot_com(self) -> tuple[Vec3, Quat]: ...
    def robot_velocity(self) -> tuple[Vec3, Vec3]: ...
    def obstacle_pose(self, i: int) -> tuple[Vec3, Quat]: ...
    def obstacle_velocity(self, i: int) -> tuple[Vec3, Vec3]: ...
    def contacts(self) -> list[RawContact]: ...
    def ground_contacts(self) -> list[RawContact]: ...
    # Optional: ``ground_points() -> list[(point, normal force)]``, `ground_contacts` reduced
    # to what sensing reads of them; the runner builds it from `ground_contacts` otherwise.
    def belt_positions(self) -> dict[str, float]: ...
    def close(self) -> None: ...
    def __enter__(self) -> "Engine": ...
    def __exit__(self, *exc: object) -> None: ...


def make_world(cfg: TrialConfig) -> Engine:
    """The world of ``cfg.physics.engine`` (imports only that engine)."""
    if cfg.physics.engine == "ode":
        from climb.record.ode_world import OdeWorld

        return OdeWorld(cfg)
    if cfg.physics.engine == "mujoco":
        from climb.record.mujoco_world import MujocoWorld

        return MujocoWorld(cfg)
    from climb.record.world import World

    return World(cfg)
