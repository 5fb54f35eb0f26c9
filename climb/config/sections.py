"""The one validated configuration of a trial. Defaults are the paper's (Table 1).

A trial is fully described by a `TrialConfig`: one frozen dataclass per concern
(`robot`, `sphere`, `ground`, `physics`, `mujoco`, `pybullet`, `ode`, `control`, `sense`,
`start`), the
scenario's obstacle list (`obstacles`, `[[obstacles]]` in TOML; empty = the paper's single
sphere of `[sphere]`, see docs/scenarios.md) plus the trial's own fields.
Each field is documented where it is declared and validated on construction, so a bad
value stops the command before any simulation with a one-line `ConfigError` naming the
field (``start.y0_m``) and the value.

Load from TOML (sections = concerns, unknown keys are errors)::

    [control]
    strategy = "fa"
    [start]
    y0_m = -0.1425

or override single fields with dotted paths: ``with_overrides({"start.y0_m": -0.1})``.
The trial id is a hash of the fully resolved config, so a recording names what it is.
The scenario fields (`obstacles`, `scenario`, `ground.slope_deg`, `ground.yaw_deg`), the
engine sections added later (`[pybullet]`) and the time limit (`wall_limit_s`) enter
that hash only when they differ from their default: a field that a config leaves at its
default never changes its id (docs/scenarios.md); the `[ode]` section enters it only with
``physics.engine = "ode"`` or when changed.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, cast

from climb.config.fields import as_dict, build, field_names, type_hints
from climb.engines import ENGINES as ENGINE_SPECS
from climb.engines import engine_spec
from climb.errors import ConfigError, StrategyError
from climb.typos import did_you_mean
from climb.strategies.registry import BUILTIN, check_name, strategy_label

#: The built-in strategies' names, as they registered themselves (climb/strategies/builtin.py:
#: `fa` is the paper's Fig. 7 exactly as written, `baseline` drives both tracks forward,
#: `fa_dwell`, `edge_steer` and `robust` (climb/strategies/family.py, found by climb tune) are ours). ``control.strategy`` also accepts a name
#: registered by a package (entry point group ``climb.strategies``) and a reference
#: ``FILE.py:Class`` or ``package.module:Class`` (see climb/strategy.py).
STRATEGIES = tuple(BUILTIN)
#: The recorder's heuristic end rules (record/scene.py), and the ones in force by default.
STOP_RULES = ("riding_steady",)
STOP_RULES_DEFAULT = "riding_steady"
#: How sensing chooses P1 and P3 (``sense.ground_points``, the strategies'
#: `Observation.ground_points`; record/sense.py implements both rules, docs/sensing.md).
SUPPORT_HULL = "support_hull"
CRAWLER_MEAN = "crawler_mean"
GROUND_POINTS = (SUPPORT_HULL, CRAWLER_MEAN)
FRICTION_MODELS = ("pyramid", "cone")
#: Physics engines behind the same recording contract: the names of `climb.engines.ENGINES`.
ENGINES = tuple(ENGINE_SPECS)
#: ODE (record/ode_world.py): its solvers (Gazebo's <solver><type>), track models and
#: Gazebo's rules for combining two surfaces' friction coefficients.
ODE_SOLVERS = ("quick", "world")
ODE_TRACK_MODELS = ("surface_motion", "fixed_lugs")
ODE_FRICTION_COMBINATIONS = ("min", "product")
MUJOCO_INTEGRATORS = ("implicitfast", "implicit", "Euler", "RK4")
TRACK_MODELS = ("belt", "wheels")
MISSING_POINT_MODES = ("none", "hold")
#: Obstacle shapes of a scenario (docs/scenarios.md).
OBSTACLE_SHAPES = ("sphere", "cylinder", "box")
#: The sizes each shape takes (any other size field given is an error).
SHAPE_SIZES = {"sphere": ("radius_m",), "cylinder": ("radius_m", "length_m"),
               "box": ("length_m", "width_m", "height_m")}
MAX_SLOPE_DEG = 40.0
CONTACT_WINDOWS = ("control_period", "last_step")

#: Bounds on values no robot's world can mean (issue 21: each hung the recorder or blew
#: up the physics): the physics step, obstacle sizes and densities, settling time.
MIN_TIMESTEP_S = 1e-5
MIN_SIZE_M, MAX_SIZE_M = 1e-3, 5.0
MIN_DENSITY_KG_M3, MAX_DENSITY_KG_M3 = 1.0, 30000.0
MAX_SETTLE_S = 60.0
#: The range of every physical field that the model supports (issue 34 item 6): dotted
#: field -> (low, high, unit), both ends allowed; a value outside is a one-line
#: `ConfigError` naming the field, the value and the range (docs/recording-format.md,
#: "Physical bounds", lists them with the reasons). They hold values climb cannot
#: simulate honestly, not values it merely finds unusual: a robot of 1e30 kg sinks through
#: the ground, a belt at 1e9 rad/s flings it into the air, and the analysis would report
#: an outcome for either. ``obstacles.*`` bounds each [[obstacles]] entry.
BOUNDS: dict[str, tuple[float, float, str]] = {
    # the robot: from a toy of 5 cm to a vehicle of 5 m; the contact compliance (pybullet's
    # 3e5 N/m, MuJoCo's 0.01 s) keeps up to 200 kg within 7 mm of the surface
    "robot.length_m": (0.05, 5.0, "m"), "robot.width_m": (0.05, 5.0, "m"),
    "robot.height_m": (0.01, 2.0, "m"), "robot.mass_kg": (0.5, 200.0, "kg"),
    "robot.friction": (0.01, 3.0, ""), "robot.grouser_height_m": (0.0, 0.1, "m"),
    "robot.grouser_pitch_m": (0.005, 0.5, "m"), "robot.grouser_thickness_m": (0.001, 0.2, "m"),
    "robot.sprocket_radius_m": (0.005, 0.5, "m"), "robot.lateral_friction_ratio": (0.01, 1.0, ""),
    "robot.max_track_force_n": (1.0, 20000.0, "N"), "robot.road_wheels": (2, 64, ""),
    "sphere.friction": (0.01, 3.0, ""), "sphere.rolling_friction": (0.0, 0.1, "m"),
    "ground.friction": (0.01, 3.0, ""),
    "obstacles.friction": (0.01, 3.0, ""), "obstacles.rolling_friction": (0.0, 0.1, "m"),
    "obstacles.x_m": (-5.0, 5.0, "m"), "obstacles.y_m": (-5.0, 5.0, "m"),
    "obstacles.yaw_deg": (-360.0, 360.0, "deg"),
    "physics.solver_iterations": (1, 10000, ""),
    "pybullet.contact_stiffness_n_m": (0.0, 1e10, "N/m"),
    "mujoco.belt_armature_kg": (0.001, 100.0, "kg"), "mujoco.lug_taper_m": (1e-6, 0.05, "m"),
    "mujoco.contact_timeconst_s": (0.0, 1.0, "s"), "mujoco.impratio": (0.01, 100.0, ""),
    "mujoco.noslip_iterations": (0, 1000, ""),
    # ODE: the step as physics.timestep_s; the solver's documented ranges
    "ode.max_step_size_s": (MIN_TIMESTEP_S, 0.01, "s"), "ode.iterations": (1, 10000, ""),
    "ode.sor": (0.1, 2.0, ""), "ode.cfm": (0.0, 1.0, ""),
    "ode.contact_max_correcting_vel_m_s": (0.001, 10000.0, "m/s"),
    "ode.contact_surface_layer_m": (0.0, 0.05, "m"), "ode.contact_kp_n_m": (100.0, 1e15, "N/m"),
    "ode.contact_kd_n_s_m": (0.0, 1e9, "N s/m"), "ode.lug_taper_m": (1e-6, 0.05, "m"),
    # the controller: a belt of r = 0.0375 m at 50 rad/s runs at 1.9 m/s, 8 mm per
    # physics step; the lugs are moved back by one pitch (4 cm) each time they pass it
    "control.omega_rad_s": (0.001, 50.0, "rad/s"), "control.rate_hz": (1.0, 100000.0, "Hz"),
    "control.dwell_s": (0.0, 60.0, "s"),
    "start.x0_jitter_m": (0.0, 0.1, "m"), "start.yaw_jitter_deg": (0.0, 180.0, "deg"),
    "duration_s": (0.001, 3600.0, "s"), "wall_limit_s": (0.0, 86400.0, "s"),
}


@lru_cache(maxsize=None)
def _bounds_of(prefix: str) -> list[tuple[str, str, float, float, str]]:
    """(field name, dotted key, low, high, unit) of the `BOUNDS` of one section."""
    head = f"{prefix}." if prefix else ""
    return [(key[len(head):], key, lo, hi, unit) for key, (lo, hi, unit) in BOUNDS.items()
            if key.startswith(head) and "." not in key[len(head):]]


def _bounded(obj: Any, prefix: str) -> None:
    """Refuse a field of `obj` outside its `BOUNDS` range (after the field's own checks,
    whose messages stay as they were)."""
    for name, key, lo, hi, unit in _bounds_of(prefix):
        v = getattr(obj, name, None)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            continue
        if not lo <= v <= hi:
            raise ConfigError(f"{key} = {v!r}: outside the range the model supports (must be "
                              f"in [{lo:g}, {hi:g}]{' ' + unit if unit else ''})")


#: Default per-trial time limit (CPU time of the trial process, record/limits.py) (`TrialConfig.wall_limit_s` = 0): a base plus a
#: multiple of the simulated duration (60 s for the default 20 s trial).
WALL_LIMIT_BASE_S, WALL_LIMIT_PER_SIM_S = 20.0, 2.0

#: The paper's nine initial sphere offsets (m, robot frame y).
PAPER_Y0_M = (-0.1425, -0.1225, -0.1025, -0.0825, -0.0625, -0.0425, -0.0225, -0.0025, 0.0)


def _positive(name: str, value: float) -> None:
    if not value > 0:
        raise ConfigError(f"{name} = {value!r}: must be > 0")


def _non_negative(name: str, value: float) -> None:
    if not value >= 0:
        raise ConfigError(f"{name} = {value!r}: must be >= 0")


def _size(name: str, value: float) -> None:
    if not MIN_SIZE_M <= value <= MAX_SIZE_M:
        raise ConfigError(f"{name} = {value!r}: outside any robot's world (must be in "
                          f"[{MIN_SIZE_M}, {MAX_SIZE_M}] m)")


def _density(name: str, value: float) -> None:
    if not MIN_DENSITY_KG_M3 <= value <= MAX_DENSITY_KG_M3:
        raise ConfigError(f"{name} = {value!r}: outside any robot's world (must be in "
                          f"[{MIN_DENSITY_KG_M3:g}, {MAX_DENSITY_KG_M3:g}] kg/m^3)")


def _finite_fields(obj: Any, prefix: str) -> None:
    cls: type = type(obj)
    for name in field_names(cls) or ():
        v = getattr(obj, name)
        if isinstance(v, float) and not math.isfinite(v):
            raise ConfigError(f"{prefix}.{name} = {v!r}: must be a finite number")


@dataclass(frozen=True)
class RobotConfig:
    """The crawler robot (paper Table 1) and its track model."""

    length_m: float = 0.47
    """Length of the robot's bottom (ground-contact length of the crawlers)."""
    width_m: float = 0.33
    """Width of the bottom: two crawlers side by side, each width_m / 2, no belly."""
    height_m: float = 0.095
    """Overall height, grouser tips to top."""
    mass_kg: float = 19.53
    """Total mass."""
    friction: float = 0.85
    """Friction coefficient of every robot surface. Bullet multiplies the two bodies'
    coefficients, so ground and sphere use 1.0 and each robot contact gets exactly this."""
    grouser_height_m: float = 0.02
    """Height of the plate-like lugs below the belt surface."""
    grouser_band_m: float = 0.0825
    """Width of the grousered band on the outer side of each crawler (= paper's b)."""
    grouser_pitch_m: float = 0.04
    """Distance between lugs along the track (not given by the paper)."""
    grouser_thickness_m: float = 0.01
    """Thickness of a lug along the track."""
    sprocket_radius_m: float = 0.0375
    """Sprocket radius r: the belt surface moves at omega * r (not given by the paper)."""
    lateral_friction_ratio: float = 0.5
    """k = mu_lateral / mu_longitudinal on the belts (pybullet anisotropicFriction, in the
    belt's frame: x along the track). A skid-steer vehicle of track gauge B and contact
    length L can turn at all only if k < 2B/L (Steeds' criterion; 0.70 here); the paper's
    robot turned in Gazebo, so 0.5 is the default (validated in tests/record/test_tracks.py,
    swept in data/experiments/sensitivity.toml). 1.0 = isotropic, which pybullet solves in a
    heading-dependent way (see docs/model.md)."""
    max_track_force_n: float = 500.0
    """Force limit of each belt drive and each sprocket motor (N, N·m / r)."""
    track_model: str = "belt"
    """"belt": each crawler a moving plate with lugs (the default, see record/urdf.py);
    "wheels": each crawler a row of `road_wheels` velocity-driven wheels of the sprocket
    radius, no lugs (the classic skid-steer approximation, a cross-check)."""
    road_wheels: int = 8
    """Wheels per crawler for track_model = "wheels"."""

    def __post_init__(self) -> None:
        _finite_fields(self, "robot")
        for name in ("length_m", "width_m", "height_m", "mass_kg", "friction",
                     "grouser_pitch_m", "grouser_thickness_m", "sprocket_radius_m",
                     "lateral_friction_ratio", "max_track_force_n"):
            _positive(f"robot.{name}", getattr(self, name))
        _non_negative("robot.grouser_height_m", self.grouser_height_m)
        if self.track_model not in TRACK_MODELS:
            raise ConfigError(f"robot.track_model = {self.track_model!r}: must be one of {', '.join(TRACK_MODELS)}")
        if not isinstance(self.road_wheels, int) or self.road_wheels < 2:
            raise ConfigError(f"robot.road_wheels = {self.road_wheels!r}: must be an integer >= 2")
        if not 0 < self.grouser_band_m <= self.width_m / 2:
            raise ConfigError(f"robot.grouser_band_m = {self.grouser_band_m!r}: must be in "
                              f"(0, width_m/2 = {self.width_m / 2}]")
        if self.grouser_thickness_m >= self.grouser_pitch_m:
            raise ConfigError("robot.grouser_thickness_m must be smaller than robot.grouser_pitch_m")
        if self.lateral_friction_ratio > 1.0:
            raise ConfigError(f"robot.lateral_friction_ratio = {self.lateral_friction_ratio!r}: "
                              "must be in (0, 1] (lateral friction at most the longitudinal)")
        if 2 * self.sprocket_radius_m + self.grouser_height_m > self.height_m + 1e-9:
            raise ConfigError(f"robot.sprocket_radius_m = {self.sprocket_radius_m!r}: the sprocket "
                              f"(diameter + grousers) must fit in robot.height_m = {self.height_m}")
        _bounded(self, "robot")


@dataclass(frozen=True)
class SphereConfig:
    """The loose spherical obstacle."""

    radius_m: float = 0.05
    """Sphere radius (paper: 0.05 m)."""
    density_kg_m3: float = 3000.0
    """3 g/cm^3: about 1.57 kg for the default radius."""
    friction: float = 1.0
    """Sphere friction coefficient (robot contact = robot.friction x this)."""
    rolling_friction: float = 0.0
    """Bullet rolling-friction coefficient of the sphere (m); 0 = ideal rolling."""

    def __post_init__(self) -> None:
        _finite_fields(self, "sphere")
        _positive("sphere.radius_m", self.radius_m)
        _positive("sphere.density_kg_m3", self.density_kg_m3)
        _size("sphere.radius_m", self.radius_m)
        _density("sphere.density_kg_m3", self.density_kg_m3)
        _positive("sphere.friction", self.friction)
        _non_negative("sphere.rolling_friction", self.rolling_friction)
        _bounded(self, "sphere")

    @property
    def mass_kg(self) -> float:
        return self.density_kg_m3 * 4.0 / 3.0 * math.pi * self.radius_m ** 3


@dataclass(frozen=True)
class GroundConfig:
    """The ground: a plane, level (the paper) or inclined."""

    friction: float = 1.0
    """Ground friction coefficient (robot contact = robot.friction x this)."""
    slope_deg: float = 0.0
    """Inclination of the ground plane (deg, 0 = level, the paper). The plane rises along
    the world +x axis; the robot and its obstacles are placed in the plane's own frame, so
    on a slope the robot starts on the incline, facing `yaw_deg` from straight uphill."""
    yaw_deg: float = 0.0
    """Robot heading at the start relative to the uphill direction (deg, 0 = facing
    uphill, 90 = across the slope with uphill on the robot's right, 180 = downhill).
    Only meaningful with slope_deg > 0."""

    def __post_init__(self) -> None:
        _finite_fields(self, "ground")
        _positive("ground.friction", self.friction)
        if not 0.0 <= self.slope_deg <= MAX_SLOPE_DEG:
            raise ConfigError(f"ground.slope_deg = {self.slope_deg!r}: must be in [0, {MAX_SLOPE_DEG}] deg")
        if not -180.0 <= self.yaw_deg <= 180.0:
            raise ConfigError(f"ground.yaw_deg = {self.yaw_deg!r}: must be in [-180, 180] deg")
        _bounded(self, "ground")


@dataclass(frozen=True)
class ObstacleConfig:
    """One loose obstacle of the scenario (an ``[[obstacles]]`` table in TOML).

    Its start pose is relative to the robot at placement: the centre (seen from above)
    lies at robot-frame (start.x0_m + x_m, start.y0_m + y_m), so the first obstacle
    (x_m = y_m = 0) sits where the paper's sphere would and ``--y0`` / ``start.y0_m``
    moves the whole group. It rests on the ground (a sphere or lying cylinder on its
    curved side, a box on its bottom face)."""

    shape: str = "sphere"
    """sphere | cylinder (lying on the ground, a log) | box."""
    radius_m: float | None = None
    """sphere, cylinder: radius (required for them, refused for a box)."""
    length_m: float | None = None
    """cylinder: length along its axis; box: edge along its own x axis."""
    width_m: float | None = None
    """box only: edge along its own y axis."""
    height_m: float | None = None
    """box only: vertical edge."""
    density_kg_m3: float = 3000.0
    """The paper's sphere: 3 g/cm^3."""
    friction: float = 1.0
    """Friction coefficient (robot contact = robot.friction x this, as for the sphere)."""
    rolling_friction: float = 0.0
    """Bullet rolling-friction coefficient (m); 0 = ideal rolling."""
    x_m: float = 0.0
    """Offset along the robot's x axis from the start anchor (start.x0_m)."""
    y_m: float = 0.0
    """Offset along the robot's y axis from the start anchor (start.y0_m)."""
    yaw_deg: float = 0.0
    """Rotation about the ground normal relative to the robot (deg). cylinder: the angle
    between its axis and the robot's y axis (0 = across the robot's path, the 2D case of
    the paper's predecessors: it rolls straight back; 90 = along the path); box: the angle
    between its x edge and the robot's x axis."""

    def __post_init__(self) -> None:
        if self.shape not in OBSTACLE_SHAPES:
            raise ConfigError(f"obstacles.shape = {self.shape!r}: must be one of {', '.join(OBSTACLE_SHAPES)}")
        needs = SHAPE_SIZES[self.shape]
        for name in ("radius_m", "length_m", "width_m", "height_m"):
            v = getattr(self, name)
            if v is None:
                if name in needs:
                    raise ConfigError(f"obstacles.{name}: missing, a {self.shape} needs "
                                      f"{', '.join(needs)}")
                continue
            if name not in needs:
                raise ConfigError(f"obstacles.{name} = {v!r}: a {self.shape} takes only "
                                  f"{', '.join(needs)} (remove {name})")
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ConfigError(f"obstacles.{name} = {v!r}: expected float")
            object.__setattr__(self, name, float(v))
            if not (math.isfinite(float(v)) and v > 0):
                raise ConfigError(f"obstacles.{name} = {v!r}: must be a finite number > 0")
            _size(f"obstacles.{name}", v)
        _finite_fields(self, "obstacles")
        _positive("obstacles.density_kg_m3", self.density_kg_m3)
        _density("obstacles.density_kg_m3", self.density_kg_m3)
        _positive("obstacles.friction", self.friction)
        _non_negative("obstacles.rolling_friction", self.rolling_friction)
        _bounded(self, "obstacles")

    def _sizes(self) -> tuple[float, float, float, float]:
        """radius, length, width, height: the ones the shape takes are floats once
        __post_init__ has passed (the others are None, never read for that shape)."""
        return (cast(float, self.radius_m), cast(float, self.length_m), cast(float, self.width_m),
                cast(float, self.height_m))

    @property
    def volume_m3(self) -> float:
        r, length, width, height = self._sizes()
        if self.shape == "sphere":
            return 4.0 / 3.0 * math.pi * r ** 3
        if self.shape == "cylinder":
            return math.pi * r ** 2 * length
        return length * width * height

    @property
    def mass_kg(self) -> float:
        if self.shape == "sphere":  # the same float as SphereConfig.mass_kg
            return self.density_kg_m3 * 4.0 / 3.0 * math.pi * self._sizes()[0] ** 3
        return self.density_kg_m3 * self.volume_m3

    @property
    def rest_height_m(self) -> float:
        """Height of the obstacle's centre above the ground when it rests."""
        r, _, _, height = self._sizes()
        return height / 2 if self.shape == "box" else r

    @property
    def top_m(self) -> float:
        """Height of its top above the ground at rest."""
        return 2 * self.rest_height_m

    @property
    def size_m(self) -> tuple[float, float, float]:
        """Full extents in the body's own frame (a cylinder's axis is its body z axis, as in
        pybullet and Foxglove; placed lying, that axis is horizontal)."""
        r, length, width, height = self._sizes()
        if self.shape == "sphere":
            return (2 * r,) * 3
        if self.shape == "cylinder":
            return (2 * r, 2 * r, length)
        return (length, width, height)

    @property
    def footprint_radius_m(self) -> float:
        """Radius of the circle (seen from above) that holds the obstacle at any yaw."""
        r, length, width, _ = self._sizes()
        if self.shape == "sphere":
            return r
        if self.shape == "cylinder":
            return math.hypot(r, length / 2)
        return math.hypot(length / 2, width / 2)

    @classmethod
    def from_sphere(cls, sc: "SphereConfig") -> "ObstacleConfig":
        """The paper's sphere as an obstacle (the default scenario)."""
        return cls(shape="sphere", radius_m=sc.radius_m, density_kg_m3=sc.density_kg_m3,
                   friction=sc.friction, rolling_friction=sc.rolling_friction)


@dataclass(frozen=True)
class PhysicsConfig:
    """Physics engine settings (both engines; MuJoCo-only settings are in `MujocoConfig`)."""

    engine: str = "pybullet"
    """"pybullet" (record/pybullet_world.py, the default), "mujoco" (record/mujoco_world.py, the
    same robot as MJCF) or "ode" (record/ode_world.py, set up as Gazebo sets up ODE, the
    paper's engine; needs Debian's libode8); see docs/engines.md. All run behind the same
    recording contract."""
    timestep_s: float = 1.0 / 240.0
    """Physics step (240 Hz, pybullet's default)."""
    solver_iterations: int = 50
    """pybullet: numSolverIterations; MuJoCo: opt.iterations (its Newton solver's cap)."""
    friction_model: str = "pyramid"
    """"pyramid" (enableConeFriction=0, friction directions independent of heading, as ODE's
    default in Gazebo) or "cone" (pybullet's default implicit cone, which makes skid-steer
    turning depend on the robot's heading in the world; kept to measure that artefact).
    MuJoCo: "pyramid" = cone="pyramidal", "cone" = cone="elliptic" (both with the contact
    frame aligned to the track, so neither depends on the heading there)."""

    def __post_init__(self) -> None:
        _finite_fields(self, "physics")
        engine_spec(self.engine)  # an unknown engine: one line with the closest names
        _positive("physics.timestep_s", self.timestep_s)
        if not MIN_TIMESTEP_S <= self.timestep_s <= 0.01:
            raise ConfigError(f"physics.timestep_s = {self.timestep_s!r}: must be in "
                              f"[{MIN_TIMESTEP_S:g}, 0.01] s")
        if not isinstance(self.solver_iterations, int) or self.solver_iterations < 1:
            raise ConfigError(f"physics.solver_iterations = {self.solver_iterations!r}: must be an integer >= 1")
        if self.friction_model not in FRICTION_MODELS:
            raise ConfigError(f"physics.friction_model = {self.friction_model!r}: must be one of "
                              f"{', '.join(FRICTION_MODELS)}")
        _bounded(self, "physics")


@dataclass(frozen=True)
class PybulletConfig:
    """pybullet-only modelling parameters (used when physics.engine = "pybullet"; see
    record/pybullet_world.py and docs/engines.md). Added with issue 16: every field enters the trial
    id only when it differs from its default (`TrialConfig.canonical_dict`), so the ids of
    earlier trials stay valid."""

    contact_stiffness_n_m: float = 3.0e5
    """Every contact of the world is a spring-damper of this stiffness (N/m) with damping
    2 sqrt(k m), m = robot.mass_kg (critical for the robot on one contact), through
    pybullet's contactStiffness / contactDamping. The default, 3e5 N/m, makes the sphere
    sink 0.70 mm under the robot's weight, as MuJoCo's default (mujoco.contact_timeconst_s
    = 0.01 s, 0.74 mm) does: the same compliance in both engines, about the Hertz
    indentation of a 5 cm sphere under 192 N on a hard track compound (docs/engines.md,
    "Modelling choices"). 0 = Bullet's rigid contacts (0.07 mm; the default before issue 16
    chose the compliance)."""

    def __post_init__(self) -> None:
        _finite_fields(self, "pybullet")
        _non_negative("pybullet.contact_stiffness_n_m", self.contact_stiffness_n_m)
        _bounded(self, "pybullet")


@dataclass(frozen=True)
class MujocoConfig:
    """MuJoCo-only modelling parameters (used when physics.engine = "mujoco"; see
    record/mjcf.py and docs/engines.md for why each has its default)."""

    integrator: str = "implicitfast"
    """MuJoCo's integrator (implicitfast: MuJoCo's recommended default for robots; the
    probe's Euler blew up with stiff belt drives)."""
    belt_armature_kg: float = 0.5
    """Armature (reflected inertia) of each belt's slide joint: the belt's drive inertia
    (the probe's belts were stable with 0.5; the plate itself weighs 0.3 kg)."""
    lug_taper_m: float = 0.01
    """Travel over which a lug appearing at an end of the belt grows from zero to full
    height (and a leaving one shrinks), at the same end positions as pybullet's lugs: the
    teleport by one pitch then maps the set of lug shapes onto itself, where otherwise a
    full-height lug would appear inside a sphere under the robot's front (MuJoCo's soft
    contact then fires the sphere off at about 2 m/s; docs/engines.md)."""
    contact_timeconst_s: float = 0.01
    """solref time constant of every contact pair and of the drive and hold constraints (MuJoCo's
    default is 0.02 s; it must be >= 2 physics.timestep_s): how soft contacts are. 0.01 s
    keeps the sphere's penetration under the full robot weight near 1 mm (see
    docs/engines.md)."""
    impratio: float = 1.0
    """Ratio of frictional to normal constraint impedance (elliptic cones only; MuJoCo's
    default 1)."""
    noslip_iterations: int = 0
    """Iterations of MuJoCo's noslip post-solver (0 = off, MuJoCo's default): removes the
    slip that MuJoCo's soft (velocity-regularised) friction allows below the Coulomb limit."""

    def __post_init__(self) -> None:
        _finite_fields(self, "mujoco")
        if self.integrator not in MUJOCO_INTEGRATORS:
            raise ConfigError(f"mujoco.integrator = {self.integrator!r}: must be one of "
                              f"{', '.join(MUJOCO_INTEGRATORS)}")
        for name in ("belt_armature_kg", "lug_taper_m", "contact_timeconst_s", "impratio"):
            _positive(f"mujoco.{name}", getattr(self, name))
        if not isinstance(self.noslip_iterations, int) or self.noslip_iterations < 0:
            raise ConfigError(f"mujoco.noslip_iterations = {self.noslip_iterations!r}: must be an integer >= 0")
        _bounded(self, "mujoco")


@dataclass(frozen=True)
class OdeConfig:
    """ODE-only parameters (used when physics.engine = "ode"; record/ode_world.py,
    docs/engines.md). Defaults are Gazebo's: its world defaults (SDFormat's <physics><ode>,
    the osrf/gazebo_tutorials physics_params tutorial) and its collision defaults
    (<surface><contact><ode> kp, kd), so the world is set up as the paper's Gazebo set it up
    unless a field says otherwise."""

    max_step_size_s: float = 0.001
    """Largest ODE step (Gazebo's max_step_size, 1 ms). Each physics.timestep_s is split
    into the fewest equal ODE steps no longer than this (1/240 s: 5 steps of 0.833 ms), so
    the control loop runs at the same rate in all engines."""
    solver: str = "quick"
    """"quick" (dWorldQuickStep, projected Gauss-Seidel; Gazebo's default) or "world"
    (dWorldStep, ODE's direct Dantzig LCP solver)."""
    iterations: int = 50
    """QuickStep iterations per step (Gazebo's <iters>, 50)."""
    sor: float = 1.3
    """QuickStep successive over-relaxation factor (Gazebo's <sor>, 1.3)."""
    erp: float = 0.2
    """World error reduction parameter (Gazebo's <erp>, 0.2): joints (the holds). Contacts
    use the soft ERP of `contact_kp_n_m` and `contact_kd_n_s_m`, as in Gazebo."""
    cfm: float = 0.0
    """World constraint force mixing (Gazebo's <cfm>, 0)."""
    contact_max_correcting_vel_m_s: float = 100.0
    """Largest velocity at which a contact's penetration is corrected (Gazebo's
    <contact_max_correcting_vel>, 100 m/s)."""
    contact_surface_layer_m: float = 0.001
    """Penetration allowed without correction (Gazebo's <contact_surface_layer>, 1 mm)."""
    contact_kp_n_m: float = 1e12
    """Contact stiffness of every surface (Gazebo's <kp>, 1e12 N/m). Gazebo combines two
    surfaces' kp in series and their kd in sum, and sets each contact's soft ERP = h kp /
    (h kp + kd) and soft CFM = 1 / (h kp + kd) (h = the ODE step): with the defaults a
    hard contact (ERP ~ 1, CFM ~ 2e-9)."""
    contact_kd_n_s_m: float = 1.0
    """Contact damping of every surface (Gazebo's <kd>, 1)."""
    friction_combination: str = "min"
    """How two surfaces' coefficients combine: "min" (Gazebo's ODE: mu = min(mu_a, mu_b),
    mu2 likewise) or "product" (Bullet's rule, for comparison). With the defaults (robot
    0.85, ground and sphere 1.0) both give the paper's 0.85."""
    track_model: str = "surface_motion"
    """"surface_motion": the belts are parts of the robot's one body (plate, lugs and
    sprockets as in the other engines) and each of their contacts carries the belt
    surface's velocity (dContactMotion1 along dContactFDir1 = the belt's direction there,
    dContactMotionN for a lug's face), as Gazebo's tracked-vehicle plugins drive a track
    without moving parts; the lugs' shapes travel with the belt (moved every ODE step and
    put back by one pitch, as the other engines' belts). "fixed_lugs": Gazebo's plugin
    literally: the lugs stay where they are on the body and only Motion1 drives (a lug
    then carries a sphere caught between two lugs along; docs/engines.md)."""
    lug_taper_m: float = 0.01
    """surface_motion: travel over which a lug appearing at an end of the belt grows from
    zero to full height (and a leaving one shrinks), so that putting the belt back by one
    pitch never puts a full-height lug inside a sphere (as mujoco.lug_taper_m)."""

    def __post_init__(self) -> None:
        _finite_fields(self, "ode")
        for name in ("max_step_size_s", "sor", "contact_max_correcting_vel_m_s", "contact_kp_n_m", "lug_taper_m"):
            _positive(f"ode.{name}", getattr(self, name))
        for name in ("cfm", "contact_surface_layer_m", "contact_kd_n_s_m"):
            _non_negative(f"ode.{name}", getattr(self, name))
        if self.max_step_size_s > 0.01:
            raise ConfigError(f"ode.max_step_size_s = {self.max_step_size_s!r}: must be <= 0.01 s")
        if not 0.0 < self.erp <= 1.0:
            raise ConfigError(f"ode.erp = {self.erp!r}: must be in (0, 1]")
        if not isinstance(self.iterations, int) or self.iterations < 1:
            raise ConfigError(f"ode.iterations = {self.iterations!r}: must be an integer >= 1")
        for name, value, choices in (("solver", self.solver, ODE_SOLVERS),
                                     ("track_model", self.track_model, ODE_TRACK_MODELS),
                                     ("friction_combination", self.friction_combination,
                                      ODE_FRICTION_COMBINATIONS)):
            if value not in choices:
                raise ConfigError(f"ode.{name} = {value!r}: must be one of {', '.join(choices)}")
        _bounded(self, "ode")


@dataclass(frozen=True)
class ControlConfig:
    """The strategy and its rate."""

    strategy: str = "fa"
    """baseline | fa (paper Fig. 7 as written) | fa_dwell (ours: fa plus a minimum dwell) |
    a registered name | FILE.py:Class | package.module:Class (climb/strategy.py)."""
    omega_rad_s: float = 3.0
    """v: sprocket angular velocity command (paper: 3 rad/s)."""
    rate_hz: float = 60.0
    """Control rate; every control step logs /stability and /command (and the states).
    Its period must be a whole number of physics steps (1 / (rate_hz * physics.timestep_s)
    an integer: 240/n Hz at the default step), else a one-line error names the nearest
    valid rates; what runs is exactly what is asked and recorded."""
    region_b_m: float = 0.0825
    """b: width of region D2 along the right edge (paper: the grouser band width)."""
    dwell_s: float = 0.5
    """fa_dwell only: minimum time a Motion 1/2 choice is kept before switching."""
    missing_point: str = "none"
    """What sensing does when a crawler has no ground contact (P1 or P3 missing):
    "none" = the point is missing, S undefined, the controller's motion 0 (default);
    "hold" = use the last point seen on that side, carried with the robot frame (as a
    controller reading its latest contact message would; ours, for the sensitivity study)."""

    def __post_init__(self) -> None:
        _finite_fields(self, "control")
        if self.strategy not in STRATEGIES:
            try:
                check_name(self.strategy)
            except StrategyError as exc:
                raise ConfigError(str(exc)) from None
        _positive("control.omega_rad_s", self.omega_rad_s)
        _positive("control.rate_hz", self.rate_hz)
        _positive("control.region_b_m", self.region_b_m)
        _non_negative("control.dwell_s", self.dwell_s)
        if self.missing_point not in MISSING_POINT_MODES:
            raise ConfigError(f"control.missing_point = {self.missing_point!r}: must be one of "
                              f"{', '.join(MISSING_POINT_MODES)}")
        _bounded(self, "control")


@dataclass(frozen=True)
class SenseConfig:
    """How the controller's sensing turns the contact set into P1, P2, P3 (record/sense.py;
    the choices `GROUND_POINTS`)."""

    ground_points: str = "support_hull"
    """"support_hull" (default): P1, P3 = P2's two neighbours on the support polygon, the
    convex hull of {robot–ground contacts} ∪ {P2} seen along gravity, so that P1P2 and P2P3
    are the polygon's edges at P2, the tipover axes of the Force-Angle measure
    (Papadopoulos & Rey 1996, which the paper uses); if P2 lies inside the ground
    contacts' hull, the edge of that hull nearest to P2; fewer than two ground contacts:
    missing. "crawler_mean": the force-weighted mean of the ground contacts left / right
    of the robot's x axis (a lifted crawler removes its point; docs/sensing.md)."""
    contact_window: str = "control_period"
    """Which robot–ground contacts sensing sees: "control_period" (default) = every
    contact that carried force at any physics step since the last control step (the
    robot's contacts chatter at the physics rate: in a single step the ground contacts
    drop out often, see docs/sensing.md); "last_step" = only those of the last physics
    step. P2 always comes from the last physics step."""

    def __post_init__(self) -> None:
        if self.ground_points not in GROUND_POINTS:
            raise ConfigError(f"sense.ground_points = {self.ground_points!r}: must be one of "
                              f"{', '.join(GROUND_POINTS)}")
        if self.contact_window not in CONTACT_WINDOWS:
            raise ConfigError(f"sense.contact_window = {self.contact_window!r}: must be one of "
                              f"{', '.join(CONTACT_WINDOWS)}")


@dataclass(frozen=True)
class StartConfig:
    """Where the sphere starts under the robot, and the seeded perturbations."""

    y0_m: float = -0.1425
    """Sphere offset along the robot's y axis (left +), the paper's varied parameter."""
    x0_m: float = 0.21
    """Sphere offset along the robot's x axis (forward +) at placement; the paper does
    not give it. 0.15 m puts the sphere under the front third: riding on it (Fig. 1 (1))."""
    x0_jitter_m: float = 0.005
    """Seeded uniform perturbation of x0 in [-j, +j] (trials differ only by these)."""
    yaw_jitter_deg: float = 1.0
    """Seeded uniform perturbation of the robot's heading in [-j, +j] degrees."""
    settle_s: float = 1.5
    """Settling: the sphere is held by a fixed constraint, the level robot (tracks
    braked) is dropped onto it for settle_s, then the sphere is released."""
    release_s: float = 0.25
    """Time after releasing the sphere, tracks still braked, before t = 0."""

    def __post_init__(self) -> None:
        _finite_fields(self, "start")
        _non_negative("start.x0_jitter_m", self.x0_jitter_m)
        _non_negative("start.yaw_jitter_deg", self.yaw_jitter_deg)
        _positive("start.settle_s", self.settle_s)
        _non_negative("start.release_s", self.release_s)
        if self.settle_s + self.release_s > MAX_SETTLE_S:
            raise ConfigError(f"start.settle_s + start.release_s = {self.settle_s + self.release_s!r}: "
                              f"settling takes at most {MAX_SETTLE_S:g} s")
        _bounded(self, "start")


def _check_rate(rate_hz: float, timestep_s: float) -> None:
    """The control period must be a whole number of physics steps (`ControlConfig.rate_hz`)."""
    n = 1.0 / (rate_hz * timestep_s)
    if n < 1 - 1e-9:
        raise ConfigError(f"control.rate_hz = {rate_hz!r}: faster than the physics (1 / "
                          f"physics.timestep_s = {1 / timestep_s:.6g} Hz)")
    if abs(n - round(n)) > 1e-6 * n:
        lo, hi = math.floor(n), math.ceil(n)
        near = sorted({1.0 / (k * timestep_s) for k in (lo, hi) if k >= 1}, reverse=True)
        raise ConfigError(f"control.rate_hz = {rate_hz!r}: the physics step ({timestep_s:.6g} s) "
                          f"does not divide its period; nearest valid rates: "
                          f"{' or '.join(f'{r:.6g}' for r in near)} Hz")


@dataclass(frozen=True)
class TrialConfig:
    """One trial: every parameter of the world, the controller and the run."""

    robot: RobotConfig = field(default_factory=RobotConfig)
    sphere: SphereConfig = field(default_factory=SphereConfig)
    ground: GroundConfig = field(default_factory=GroundConfig)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    mujoco: MujocoConfig = field(default_factory=MujocoConfig)
    pybullet: PybulletConfig = field(default_factory=PybulletConfig)
    ode: OdeConfig = field(default_factory=OdeConfig)
    """ODE-only settings; in the trial id only with physics.engine = "ode" or when changed
    (`canonical_dict`)."""
    control: ControlConfig = field(default_factory=ControlConfig)
    sense: SenseConfig = field(default_factory=SenseConfig)
    start: StartConfig = field(default_factory=StartConfig)
    obstacles: tuple[ObstacleConfig, ...] = ()
    """The scenario's loose obstacles (``[[obstacles]]`` tables). Empty (default) = the
    paper's single sphere, described by ``[sphere]``; giving both a non-default
    ``[sphere]`` and an obstacles list is an error (which one would count?)."""
    scenario: str = ""
    """A label naming the scenario (reports group trials by it; "" = unnamed)."""
    seed: int = 0
    """Seeds the start perturbations (numpy Generator)."""
    duration_s: float = 20.0
    """Cap on simulated time after t = 0."""
    stop_early: bool = True
    """Stop before duration_s on a documented end condition (record/scene.py): the robot
    tipped over or climbed over, and the measured heuristic rules of `stop_rules`."""
    stop_rules: str = "riding_steady"
    """With stop_early: the heuristic end rules in force besides tipped_over and
    climbed_over, comma-separated ("" = none): ``riding_steady`` ends a trial whose robot
    has ridden the sphere in a steady state for 3 s (record/scene.py; validated on 1500
    trials: docs/benchmarks.md). Enters the trial id only when changed."""
    wall_limit_s: float = 0.0
    """Time limit of one trial (s, from the start of `run_trial`), counted in the CPU time
    of the trial's process so that a loaded machine does not cut trials short (with a
    wall-clock backstop of 5 x the limit for a strategy that waits; record/limits.py): past
    it the trial ends with termination reason ``timeout`` and its file is finished (a
    strategy whose step never returns is stopped too; one whose constructor never returns
    fails, no file). 0 (default) = 20 s + 2 x duration_s (60 s for the default 20 s trial).
    The limit used is recorded (``wall_limit_s`` metadata). Enters the trial id only when
    not 0."""

    def __post_init__(self) -> None:
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ConfigError(f"seed = {self.seed!r}: must be an integer >= 0")
        if not (isinstance(self.duration_s, (int, float)) and math.isfinite(self.duration_s)
                and self.duration_s > 0):
            raise ConfigError(f"duration_s = {self.duration_s!r}: must be a number > 0")
        half = self.robot.width_m / 2
        if not -half <= self.start.y0_m <= half:
            raise ConfigError(f"start.y0_m = {self.start.y0_m!r}: outside the robot "
                              f"(must be within +-width_m/2 = +-{half})")
        half_l = self.robot.length_m / 2
        if not -half_l <= self.start.x0_m <= half_l:
            raise ConfigError(f"start.x0_m = {self.start.x0_m!r}: outside the robot "
                              f"(must be within +-length_m/2 = +-{half_l})")
        engine_spec(self.physics.engine).check(self)  # what the engine cannot model (climb/engines.py)
        if self.control.region_b_m > self.robot.width_m:
            raise ConfigError(f"control.region_b_m = {self.control.region_b_m!r}: wider than the robot")
        if not isinstance(self.obstacles, tuple) or not all(isinstance(o, ObstacleConfig) for o in self.obstacles):
            raise ConfigError("obstacles: must be a list of [[obstacles]] tables")
        if self.obstacles and self.sphere != SphereConfig():
            raise ConfigError("both [sphere] and [[obstacles]] given: with an obstacles list describe "
                              "the sphere as an [[obstacles]] entry (shape = \"sphere\") and drop [sphere]")
        if not isinstance(self.scenario, str):
            raise ConfigError(f"scenario = {self.scenario!r}: expected a string")
        if not isinstance(self.stop_rules, str):
            raise ConfigError(f"stop_rules = {self.stop_rules!r}: expected a comma-separated string")
        bad = [r for r in self.stop_rule_names if r not in STOP_RULES]
        if bad:
            hint = did_you_mean(bad[0], list(STOP_RULES))
            raise ConfigError(f"stop_rules = {self.stop_rules!r}: no end rule {bad[0]!r}"
                              + (f" ({hint})" if hint else "")
                              + f"; the rules are {', '.join(STOP_RULES)} (\"\" for none)")
        if not (isinstance(self.wall_limit_s, (int, float)) and math.isfinite(self.wall_limit_s)
                and self.wall_limit_s >= 0):
            raise ConfigError(f"wall_limit_s = {self.wall_limit_s!r}: must be a number >= 0 "
                              "(0 = the default limit)")
        _check_rate(self.control.rate_hz, self.physics.timestep_s)
        _bounded(self, "")

    @property
    def stop_rule_names(self) -> tuple[str, ...]:
        """`stop_rules` as names (none for "")."""
        return tuple(r.strip() for r in self.stop_rules.split(",") if r.strip())

    @property
    def wall_limit_used_s(self) -> float:
        """The time limit a trial of this config gets (`wall_limit_s`, 0 = default)."""
        if self.wall_limit_s > 0:
            return float(self.wall_limit_s)
        return WALL_LIMIT_BASE_S + WALL_LIMIT_PER_SIM_S * self.duration_s

    @property
    def obstacle_list(self) -> tuple[ObstacleConfig, ...]:
        """The obstacles of the world: `obstacles`, or the paper's sphere when it is empty."""
        return self.obstacles or (ObstacleConfig.from_sphere(self.sphere),)

    # ----------------------------------------------------------------- conversions
    def to_dict(self) -> dict[str, Any]:
        return as_dict(self)

    def canonical_dict(self) -> dict[str, Any]:
        """`to_dict` without the scenario fields that hold their default (module docstring):
        what the trial id hashes and the recording's ``config`` metadata holds."""
        d = self.to_dict()
        if not d["obstacles"]:
            del d["obstacles"]
        else:
            d["obstacles"] = [dict(o) for o in d["obstacles"]]
        if not d["scenario"]:
            del d["scenario"]
        for spec in ENGINE_SPECS.values():  # when each engine's section enters the id (climb/engines.py)
            if spec.section is None or spec.section_in_id == "always":
                continue
            defaults = dataclasses.asdict(type(getattr(self, spec.section))())
            changed = {k: v for k, v in d[spec.section].items() if v != defaults[k]}
            if spec.section_in_id == "changed":
                if changed:
                    d[spec.section] = changed
                else:
                    del d[spec.section]
            elif self.physics.engine != spec.name and not changed:
                del d[spec.section]  # added after the ids were in use: other engines' ids stay
        for key in ("slope_deg", "yaw_deg"):
            if d["ground"][key] == 0.0:
                del d["ground"][key]
        if d["wall_limit_s"] == 0.0:
            del d["wall_limit_s"]
        if d["stop_rules"] == STOP_RULES_DEFAULT:
            del d["stop_rules"]  # added after the ids were in use: the default keeps them
        return d

    def canonical_json(self) -> str:
        cached = self.__dict__.get("_canonical_json")  # frozen: computed once per config
        if cached is None:
            cached = json.dumps(self.canonical_dict(), sort_keys=True, separators=(",", ":"))
            self.__dict__["_canonical_json"] = cached
        return cached

    @property
    def trial_id(self) -> str:
        """12 hex digits of the SHA-256 of the fully resolved config (seed included)."""
        return hashlib.sha256(self.canonical_json().encode()).hexdigest()[:12]

    @property
    def file_stem(self) -> str:
        """The recording's file name without ``.mcap``: strategy, engine, offset, seed and
        trial id, e.g. ``fa_ode_y-0.0425_s0_c848de6f36d3`` (climb/trialnames.py)."""
        from climb.trialnames import stem

        return stem(self._strategy_label, self.physics.engine, self.start.y0_m, self.seed,
                    self.trial_id)

    @property
    def legacy_file_stem(self) -> str:
        """The name recordings of this trial had before the engine entered it (issue 33),
        e.g. ``fa_y-0.0425_s0_c848de6f36d3``: folders recorded then still hold it."""
        from climb.trialnames import legacy_stem

        return legacy_stem(self._strategy_label, self.start.y0_m, self.seed, self.trial_id)

    @property
    def _strategy_label(self) -> str:
        strategy = self.control.strategy
        if ":" in strategy or "/" in strategy:  # a reference: its short label
            strategy = strategy_label(strategy)
        return strategy

    def _replaced(self, overrides: dict[str, Any]) -> "TrialConfig | None":
        """`with_overrides` by `dataclasses.replace` of the sections touched: the same
        config (every section's and the trial's checks run), without rebuilding the rest
        from dicts. None (the general path decides, with its messages) for anything but
        ``section.field`` / ``field`` paths to scalars given a value of the field's type,
        and when a check refuses."""
        sections: dict[str, dict[str, Any]] = {}
        top: dict[str, Any] = {}
        hints = type_hints(TrialConfig)
        for path, value in overrides.items():
            parts = path.split(".")
            if len(parts) == 1:
                owner, name, changes = TrialConfig, parts[0], top
            elif len(parts) == 2 and parts[0] in hints and dataclasses.is_dataclass(hints[parts[0]]):
                if parts[0] == "sphere" and self.obstacles:
                    return None
                owner, name = hints[parts[0]], parts[1]
                changes = sections.setdefault(parts[0], {})
            else:
                return None
            expected = type_hints(owner).get(name)
            if expected is float and type(value) in (int, float):
                value = float(value)
            elif expected not in (int, str, bool) or type(value) is not expected:
                return None
            changes[name] = value
        try:
            for name, changes in sections.items():
                top[name] = dataclasses.replace(getattr(self, name), **changes)
            return dataclasses.replace(self, **top)
        except (ConfigError, TypeError, ValueError):
            return None

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "config") -> "TrialConfig":
        """Build from nested dicts (TOML layout); unknown keys and wrong types are errors."""
        return build(cls, data, prefix="", source=source)

    def with_overrides(self, overrides: dict[str, Any], source: str = "override") -> "TrialConfig":
        """Return a copy with dotted-path fields replaced (``{"start.y0_m": -0.1}``)."""
        fast = self._replaced(overrides)
        if fast is not None:
            return fast
        data = self.to_dict()
        data["obstacles"] = [dict(o) for o in data["obstacles"]]
        for path, value in overrides.items():
            parts = path.split(".")
            if parts[0] == "sphere" and self.obstacles:
                raise ConfigError(f"{source}: {path!r}: this config has an obstacles list; set the "
                                  f"obstacle's field instead (e.g. obstacles.0.radius_m)")
            node = data
            for i, part in enumerate(parts):
                if isinstance(node, list) and part.isdigit() and int(part) < len(node):
                    part = int(part)
                    if i == len(parts) - 1:
                        raise ConfigError(f"{source}: {path!r} is an obstacle, not a field")
                    node = node[part]
                    continue
                if not isinstance(node, dict) or part not in node:
                    from climb.config.catalog import unknown_field_message

                    raise ConfigError(f"{source}: {unknown_field_message(path)}")
                if i == len(parts) - 1:
                    if isinstance(node[part], (dict, list, tuple)):
                        raise ConfigError(f"{source}: {path!r} is a section, not a field")
                    node[part] = value
                else:
                    node = node[part]
        return TrialConfig.from_dict(data, source=source)
