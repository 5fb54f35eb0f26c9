"""The engine seam: the contract every world implements, the builder and its checker.

Three implementations, registered in `climb.engines.ENGINES` (name, config section,
version, what it cannot model, where its world lives):
`record.pybullet_world.PybulletWorld`, `record.mujoco_world.MujocoWorld` and
`record.ode_world.OdeWorld` (ODE set up as Gazebo sets it up, with its binding
`record.ode_binding`), each the only code of its engine. All build ground, robot and the
obstacles of ``cfg.obstacle_list`` from one `TrialConfig`; obstacles are addressed by
index (``obstacle_*``), and contacts come as `RawContact` lists with the same body names
(`record.bodies`: "robot", "ground", "sphere" for obstacle 0, "obstacle_1", ...) and the
URDF's link names ("chassis", "left_belt", "right_front_sprocket", ...). Sensing,
control, messages and the writer never learn which engine runs: `make_world(cfg)` builds
the world of ``physics.engine``. `check_engine(name)` builds a small world and checks
every member of the contract (as Gymnasium's env checker does for an environment); the
tests run it for every registered engine, and so should anyone adding one.
"""

from __future__ import annotations

import importlib
import math
from typing import Any, Protocol

from climb.config import TrialConfig
from climb.engines import ENGINES, engine_spec
from climb.errors import RecordError
from climb.record.sense import MIN_FORCE_N, RawContact, ground_pairs
from climb.record.urdf import RobotGeometry

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


class Engine(Protocol):
    """One simulated world (see module docstring); poses are world frame, quaternions
    (x, y, z, w). A world declares it (``class MyWorld(Engine)``) and `check_engine` checks it."""

    cfg: TrialConfig
    geom: RobotGeometry
    engine_name: str
    """Its `climb.engines.ENGINES` name."""
    engine_version: str
    obstacle_names: list[str]
    """Body name of each obstacle of ``cfg.obstacle_list`` ("sphere" for the first)."""
    ground_q: Quat
    """Orientation of the ground plane (identity when level, `climb.geometry.ground_quat`)."""

    def attachments(self) -> list[tuple[str, str, bytes]]:
        """(name, media type, bytes) to attach to the recording: the robot model(s)."""
        ...

    def place_robot(self, x_m: float, y_m: float, yaw_rad: float, bottom_z_m: float) -> None:
        """The robot level (on the ground's plane) with its frame origin at ground-frame
        (x, y, bottom_z), heading yaw, at rest."""
        ...

    def place_obstacle(self, i: int, x_m: float, y_m: float, yaw_rad: float) -> None:
        """Obstacle i at rest on the ground, over ground-frame (x, y), turned by yaw."""
        ...

    def set_obstacle_velocity(self, i: int, linear_m_s: Vec3, angular_rad_s: Vec3) -> None:
        """Obstacle i's world-frame linear and angular velocity from now (validation rigs:
        tests/record/validation.py's `free_roll`)."""
        ...

    def hold_obstacle(self, i: int) -> Any:
        """Fix obstacle i where it is; returns a handle for `release`."""
        ...

    def hold_robot_vertical(self) -> Any:
        """Let the robot move only along the world z axis; returns a handle for `release`."""
        ...

    def release(self, handle: Any) -> None: ...

    def set_tracks(self, c_left_rad_s: float, c_right_rad_s: float) -> None:
        """Sprocket commands (rad/s) from now on."""
        ...

    def push_robot(self, fx_n: float, fy_n: float) -> None:
        """A horizontal world-frame force at the robot's centre of mass from now on (validation)."""
        ...

    def step(self) -> None:
        """One physics step of ``physics.timestep_s``."""
        ...

    def robot_com(self) -> tuple[Vec3, Quat]:
        """The robot's centre of mass (robot-frame point (0, 0, H/2)) and orientation."""
        ...

    def robot_velocity(self) -> tuple[Vec3, Vec3]:
        """World-frame linear velocity of the centre of mass and angular velocity."""
        ...

    def obstacle_pose(self, i: int) -> tuple[Vec3, Quat]: ...

    def obstacle_velocity(self, i: int) -> tuple[Vec3, Vec3]: ...

    def contacts(self) -> list[RawContact]:
        """Every contact the last physics step was solved with: the robot's (body A the
        robot), then each obstacle's with the ground and with later obstacles."""
        ...

    def ground_contacts(self) -> list[RawContact]:
        """The force-carrying (> `MIN_FORCE_N`) robot–ground contacts, in `contacts()`'s order."""
        ...

    def ground_points(self) -> list[tuple[Vec3, float]]:
        """`ground_contacts` as (point, normal force) pairs (`record.sense.ground_pairs`),
        all that sensing reads of a control period's earlier physics steps."""
        ...

    def to_world(self, p_ground: Vec3) -> Vec3:
        """A point given in the ground's frame, in the world (identity on level ground)."""
        ...

    def close(self) -> None:
        """Release the engine (idempotent)."""
        ...

    def __enter__(self) -> "Engine": ...

    def __exit__(self, *exc: object) -> None: ...


def world_class(name: str) -> type:
    """The world class of engine `name` (imports only that engine's module)."""
    spec = engine_spec(name)
    module, _, attr = spec.world.partition(":")
    return getattr(importlib.import_module(module), attr)


def make_world(cfg: TrialConfig) -> Engine:
    """The world of ``cfg.physics.engine`` (imports only that engine)."""
    return world_class(cfg.physics.engine)(cfg)


# ------------------------------------------------------------------ the checker
class EngineContractError(RecordError):
    """`check_engine` found members of the contract that a world does not keep."""


#: What `check_engine` calls and reads (every member of `Engine`).
CONTRACT = ("cfg", "geom", "engine_name", "engine_version", "obstacle_names", "ground_q",
            "attachments", "place_robot", "place_obstacle", "set_obstacle_velocity", "hold_obstacle",
            "hold_robot_vertical",
            "release", "set_tracks", "push_robot", "step", "robot_com", "robot_velocity",
            "obstacle_pose", "obstacle_velocity", "contacts", "ground_contacts", "ground_points",
            "to_world", "close", "__enter__", "__exit__")


def _finite(values) -> bool:
    return all(isinstance(v, float) and math.isfinite(v) for v in values)


def _vec(value, n: int) -> bool:
    return isinstance(value, tuple) and len(value) == n and _finite(value)


def _unit(q) -> bool:
    return _vec(q, 4) and abs(math.sqrt(sum(c * c for c in q)) - 1.0) < 1e-6


def _contact_problems(where: str, contacts, names: set[str]) -> list[str]:
    out = []
    if not isinstance(contacts, list):
        return [f"{where}: expected a list of RawContact, got {type(contacts).__name__}"]
    for c in contacts:
        if not isinstance(c, RawContact):
            return [f"{where}: expected RawContact items, got {type(c).__name__}"]
        if c.body_a not in names or c.body_b not in names:
            out.append(f"{where}: unknown body name in {c.body_a!r} / {c.body_b!r} (expected {sorted(names)})")
        if not (_vec(c.position_on_b, 3) and _vec(c.normal_on_b, 3) and _finite(
                (c.distance_m, c.normal_force_n, c.friction_1_n, c.friction_2_n))):
            out.append(f"{where}: a contact with non-float or non-finite values: {c}")
        elif abs(math.sqrt(sum(v * v for v in c.normal_on_b)) - 1.0) > 1e-6:
            out.append(f"{where}: normal_on_b is not a unit vector: {c.normal_on_b}")
        if out:
            break
    return out


def _state_problems(world: Engine, when: str) -> list[str]:
    out = []
    com, q = world.robot_com()
    lin, ang = world.robot_velocity()
    if not (_vec(com, 3) and _unit(q)):
        out.append(f"robot_com() {when}: expected ((x, y, z), unit (x, y, z, w)) of floats, got {com}, {q}")
    if not (_vec(lin, 3) and _vec(ang, 3)):
        out.append(f"robot_velocity() {when}: expected two 3-tuples of floats, got {lin}, {ang}")
    for i in range(len(world.obstacle_names)):
        p, oq = world.obstacle_pose(i)
        v, w = world.obstacle_velocity(i)
        if not (_vec(p, 3) and _unit(oq) and _vec(v, 3) and _vec(w, 3)):
            out.append(f"obstacle {i} pose/velocity {when}: expected float tuples, got {p}, {oq}, {v}, {w}")
    return out


def _settled_world(cls: type, cfg: TrialConfig, steps: int) -> tuple[Engine, list[str]]:
    """A world with the robot dropped onto the sphere (the scene's start), `steps` physics
    steps on; the problems found on the way."""
    from climb.record.scene import draw_perturbation, settle

    problems: list[str] = []
    world = cls(cfg)
    settle(world, cfg, draw_perturbation(cfg))
    problems += _state_problems(world, "after settling")
    world.set_tracks(cfg.control.omega_rad_s, cfg.control.omega_rad_s)
    for _ in range(steps):
        world.step()
    return world, problems


def check_engine(name: str, cfg: TrialConfig | None = None, *, steps: int = 120) -> list[str]:
    """Build engine `name`'s world on a short default trial (or `cfg` with that engine),
    exercise every member of `Engine` and return what it found wrong (empty: the world
    keeps the contract). Checks types, units (unit quaternions and normals, finite values),
    body names, that ``ground_contacts`` are ``contacts``' force-carrying robot–ground ones
    and ``ground_points`` their pairs, that the drive moves the robot forward, that holds
    hold, that two worlds of one config step identically (determinism) and that ``close``
    is idempotent.

    Raises:
        EngineContractError: when the world cannot even be built (the message says why).
    """
    spec = engine_spec(name)
    base = cfg if cfg is not None else TrialConfig()
    cfg = base.with_overrides({"physics.engine": name, "duration_s": 2.0})
    try:
        cls = world_class(name)
    except (ImportError, AttributeError) as exc:
        raise EngineContractError(f"engine {name!r}: cannot import its world {spec.world} ({exc})") from exc
    problems = [f"missing member {m!r}" for m in CONTRACT if not hasattr(cls, m) and m not in
                ("cfg", "geom", "engine_version", "obstacle_names", "ground_q")]
    if problems:
        return problems
    try:
        world, found = _settled_world(cls, cfg, steps)
    except Exception as exc:
        raise EngineContractError(f"engine {name!r}: building and settling its world failed: "
                                  f"{type(exc).__name__}: {exc}") from exc
    problems += found
    try:
        twin, _ = _settled_world(cls, cfg, steps)
        try:
            if (world.robot_com(), world.obstacle_pose(0)) != (twin.robot_com(), twin.obstacle_pose(0)):
                problems.append("two worlds of one config differ after the same steps (not deterministic)")
        finally:
            twin.close()
        problems += _check_members(world, spec, cfg)
    finally:
        world.close()
    try:
        world.close()
    except Exception as exc:
        problems.append(f"close() a second time raised {type(exc).__name__}: {exc}")
    return problems


def _check_members(world: Engine, spec, cfg: TrialConfig) -> list[str]:
    out = []
    if world.engine_name != spec.name:
        out.append(f"engine_name = {world.engine_name!r}, registered as {spec.name!r}")
    if world.engine_version != (spec.version() or ""):
        out.append(f"engine_version = {world.engine_version!r}, the registry says {spec.version()!r}")
    if not isinstance(world.geom, RobotGeometry):
        out.append(f"geom: expected a RobotGeometry, got {type(world.geom).__name__}")
    if world.cfg != cfg:
        out.append("cfg: not the config the world was built from")
    want_names = [("sphere" if i == 0 else f"obstacle_{i}") for i in range(len(cfg.obstacle_list))]
    if list(world.obstacle_names) != want_names:
        out.append(f"obstacle_names = {world.obstacle_names!r}, expected {want_names!r}")
    if not _unit(tuple(float(c) for c in world.ground_q)):
        out.append(f"ground_q = {world.ground_q!r}: expected a unit quaternion (x, y, z, w)")
    att = world.attachments()
    if not (isinstance(att, list) and att and all(
            isinstance(a, tuple) and len(a) == 3 and isinstance(a[0], str) and isinstance(a[2], bytes) for a in att)):
        out.append("attachments(): expected a non-empty list of (name, media type, bytes)")
    out += _state_problems(world, "after driving")
    names = {"robot", "ground", *world.obstacle_names}
    contacts = world.contacts()
    out += _contact_problems("contacts()", contacts, names)
    ground = world.ground_contacts()
    out += _contact_problems("ground_contacts()", ground, names)
    want = [c for c in contacts if c.body_a == "robot" and c.body_b == "ground" and c.normal_force_n > MIN_FORCE_N]
    if ground != want:
        out.append(f"ground_contacts(): {len(ground)} contacts, not the {len(want)} force-carrying "
                   "robot-ground ones of contacts() in its order")
    if world.ground_points() != ground_pairs(ground):
        out.append("ground_points() differs from the (point, force) pairs of ground_contacts()")
    if not any(c.body_b == "sphere" or c.body_a == "sphere" for c in contacts):
        out.append("contacts(): the robot dropped onto the sphere touches no sphere")
    if world.to_world((0.1, 0.2, 0.3)) != (0.1, 0.2, 0.3) and cfg.ground.slope_deg == 0.0:
        out.append("to_world() is not the identity on level ground")
    # the drive: tracks forward move the robot forward (along its heading)
    (x0, y0, _), q = world.robot_com()
    for _ in range(60):
        world.step()
    (x1, y1, _), _ = world.robot_com()
    fx = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2])
    fy = 2.0 * (q[0] * q[1] + q[3] * q[2])
    if (x1 - x0) * fx + (y1 - y0) * fy <= 0.0:
        out.append("set_tracks(v, v): the robot did not move forward")
    # holds: an obstacle held does not move; release lets it go
    p0, _ = world.obstacle_pose(0)
    handle = world.hold_obstacle(0)
    for _ in range(30):
        world.step()
    p1, _ = world.obstacle_pose(0)
    world.release(handle)
    if max(abs(a - b) for a, b in zip(p0, p1)) > 2e-3:
        out.append(f"hold_obstacle(0): the obstacle moved {p0} -> {p1} while held")
    world.set_tracks(0.0, 0.0)
    hold = world.hold_robot_vertical()
    world.push_robot(50.0, 0.0)
    (hx, hy, _), _ = world.robot_com()
    for _ in range(30):
        world.step()
    (gx, gy, _), _ = world.robot_com()
    world.push_robot(0.0, 0.0)
    world.release(hold)
    if math.hypot(gx - hx, gy - hy) > 5e-3:
        out.append(f"hold_robot_vertical(): the pushed robot moved {math.hypot(gx - hx, gy - hy):.4f} m sideways")
    return out


def main(argv: list[str] | None = None) -> int:
    """``python -m climb.record.engines [NAME ...]``: run `check_engine` (default: every
    registered engine) and print what it finds."""
    import sys

    names = (argv if argv is not None else sys.argv[1:]) or list(ENGINES)
    bad = 0
    for name in names:
        try:
            problems = check_engine(name)
        except RecordError as exc:
            problems = [str(exc)]
        except Exception as exc:  # a ConfigError for an unknown name, a missing library
            problems = [f"{type(exc).__name__}: {exc}"]
        print(f"{name}: {'keeps the contract' if not problems else f'{len(problems)} problem(s)'}")
        for p in problems:
            print(f"  - {p}")
        bad += bool(problems)
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
