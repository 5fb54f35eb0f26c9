"""Message dataclasses of the recording, mirrored one-to-one by ``schemas/climb.*.json``.

These are the contract between record/ (which writes them), analyze/ and replay/ (which
read them). Every message is JSON; the MCAP schema of each topic is the JSON Schema file
generated from these classes by `schema_for` (``python -m climb.schemas.generate`` rewrites the
files; tests/schemas/test_messages.py fails when a file and its class disagree).

Topics (all log times = simulation time, t = 0 when the controller starts):

==================  =========================  ==========================================
topic               schema                     when
==================  =========================  ==========================================
/tf                 foxglove.FrameTransform    every control step: world->robot, world->sphere
/scene              foxglove.SceneUpdate       once at t = 0: ground, robot, sphere shapes
/robot/state        climb.BodyState            every control step
/sphere/state       climb.BodyState            every control step (obstacle 0, "sphere")
/obstacles/state    climb.ObstacleStates       every control step: every obstacle (v2)
/contacts           climb.Contacts             every control step: every contact point
/contacts/window    climb.ContactWindow        every control step (v3, sense.contact_window =
                                               control_period): the ground contacts of the
                                               control period's earlier physics steps
/stability          climb.Stability            every control step
/command            climb.Command              every control step (same timestamp)
/events             foxglove.Log               motion switches, start and end of the trial
==================  =========================  ==========================================

Schema versions: "1" had no /obstacles/state (one sphere on level ground); "2" adds it
(scenarios, docs/scenarios.md); "3" adds /contacts/window: the force-carrying robot-ground
contacts of the control period's earlier physics steps, which sensing also read
(``sense.contact_window = "control_period"``, docs/sensing.md), so that S and the regions
can be recomputed from the recorded contacts alone (a v1 / v2 file holds only each
control step's last physics step). Every reader reads all three; a v1 file is the
paper's world.

Units are in the field names (``_m``, ``_rad``, ``_n``, ``_rad_s``, ``_m_s``). Positions
are in the world frame unless the name says ``_robot`` (the paper's robot frame, see
`climb.geometry`). A point that does not exist at that instant (no ground contact under
a crawler, no sphere contact) is ``null``.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import dataclass
from typing import Any, Optional, Union

SCHEMA_VERSION = "3"
#: Every schema version this climb reads (v1: before /obstacles/state existed; v2: before
#: /contacts/window existed).
SCHEMA_VERSIONS = ("1", "2", "3")


@dataclass(slots=True)
class Time:
    """Simulation time: seconds and nanoseconds (Foxglove's time layout)."""

    sec: int
    nsec: int

    @classmethod
    def from_ns(cls, t_ns: int) -> "Time":
        return cls(t_ns // 1_000_000_000, t_ns % 1_000_000_000)


@dataclass(slots=True)
class Vector3:
    x: float
    y: float
    z: float


@dataclass(slots=True)
class Vector2:
    x: float
    y: float


@dataclass(slots=True)
class Quaternion:
    x: float
    y: float
    z: float
    w: float


@dataclass(slots=True)
class Pose:
    position: Vector3
    orientation: Quaternion


@dataclass(slots=True)
class BodyState:
    """Pose and velocities of one body (topics /robot/state and /sphere/state).

    For the robot the pose is that of the robot frame (origin O under the centre of
    mass, on the bottom plane); for the sphere, its centre.
    """

    timestamp: Time
    body: str
    frame_id: str
    pose: Pose
    linear_velocity_m_s: Vector3
    angular_velocity_rad_s: Vector3
    roll_rad: float
    pitch_rad: float
    yaw_rad: float


@dataclass(slots=True)
class ContactPoint:
    """One contact point between body A and body B (pybullet's getContactPoints)."""

    body_a: str
    link_a: str
    body_b: str
    link_b: str
    position_world: Vector3
    """On body B's surface (world frame, m)."""
    position_robot: Vector3
    """The same point in the robot frame (m)."""
    normal_world: Vector3
    """Contact normal on B, pointing from B towards A."""
    normal_force_n: float
    friction_1_n: float
    friction_1_dir: Vector3
    friction_2_n: float
    friction_2_dir: Vector3
    distance_m: float
    """Signed separation (negative = penetration)."""


@dataclass(slots=True)
class Contacts:
    """Every contact point of the world at one instant (topic /contacts)."""

    timestamp: Time
    contacts: list[ContactPoint]


@dataclass(slots=True)
class GroundContact:
    """One force-carrying robot-ground contact point of one physics step (what sensing
    reads of it: where, and how much normal force)."""

    link: str
    """The robot's link touching the ground (its body is "robot", the other "ground")."""
    position_world: Vector3
    """On the ground's surface (world frame, m), as ContactPoint.position_world."""
    normal_world: Vector3
    """Contact normal on the ground, pointing towards the robot."""
    normal_force_n: float


@dataclass(slots=True)
class PhysicsStepContacts:
    """The force-carrying robot-ground contacts after one physics step."""

    timestamp: Time
    """That physics step's simulation time (between the two control steps)."""
    contacts: list[GroundContact]


@dataclass(slots=True)
class ContactWindow:
    """The control period's earlier physics steps (topic /contacts/window, schema v3).

    With sense.contact_window = "control_period" sensing counts the force-carrying
    robot-ground contacts of every physics step since the previous control step: those of
    this step's last physics step are in /contacts (same log time), the earlier ones
    (physics.timestep_s apart, oldest first) here. Friction, depth and the robot-frame
    position of these contacts are not recorded (sensing reads none of them). Written
    only by recordings with that window, from the second control step on.
    """

    timestamp: Time
    """The control step whose sensing read these contacts (= its /contacts log time)."""
    steps: list[PhysicsStepContacts]


@dataclass(slots=True)
class Stability:
    """The sensing step: P1, P2, P3, Force-Angle stability and regions (topic /stability).

    P2: force-weighted mean of the robot-sphere contacts. P1/P3 as the trial's
    sense.ground_points says (record/sense.py): support_hull = P2's neighbours on the
    support polygon (convex hull of ground contacts and P2, clockwise from above);
    crawler_mean = force-weighted mean of the ground contacts left/right of the robot's x
    axis. theta_rad holds (theta_1, theta_2, theta_3) for axes P1P2, P2P3, P3P1 (sign by
    geometry: > 0 when the centre of mass is on the third point's side), or two values
    for a line support (P1 = P3); s_rad = min(theta_1, theta_2) (the paper ignores a3).
    All null/empty when a point is missing.
    """

    timestamp: Time
    s_rad: Optional[float]
    theta_rad: list[float]
    p1: Optional[Vector3]
    p2: Optional[Vector3]
    p3: Optional[Vector3]
    com: Optional[Vector3]
    p1_robot: Optional[Vector2]
    p2_robot: Optional[Vector2]
    p3_robot: Optional[Vector2]
    p_robot: Optional[Vector2]
    """P: the gravity line through the centre of mass on the bottom plane."""
    in_d2: bool
    in_d1: bool
    in_d1_d2: bool


@dataclass(slots=True)
class Command:
    """The controller's output for one control step (topic /command)."""

    timestamp: Time
    strategy: str
    motion: int
    """0 = none of Fig. 7's cases (a contact point is missing; drive forward), 1, 2, 3."""
    c_left_rad_s: float
    c_right_rad_s: float
    reason: str


@dataclass(slots=True)
class ObstacleState:
    """One loose obstacle at one instant (world frame)."""

    body: str
    """Its body name in /contacts and its /tf frame ("sphere" for obstacle 0)."""
    shape: str
    """sphere | cylinder | box."""
    size_m: Vector3
    """Full extents in the body's own frame (cylinder: its axis along the body's z)."""
    pose: Pose
    linear_velocity_m_s: Vector3
    angular_velocity_rad_s: Vector3
    robot_load_n: float
    """Total normal force of its contacts with the robot (N)."""
    supports_p2: bool
    """P2 of this control step comes from this obstacle (the most-loaded one)."""


@dataclass(slots=True)
class ObstacleStates:
    """Every obstacle of the scenario at one control step (topic /obstacles/state)."""

    timestamp: Time
    obstacles: list[ObstacleState]
    ground_slope_deg: float
    """Inclination of the ground plane (rising along world +x)."""


#: Our message classes by schema name (the JSON file is ``schemas/<name>.json``).
MESSAGES: dict[str, type] = {
    "climb.BodyState": BodyState,
    "climb.Contacts": Contacts,
    "climb.ContactWindow": ContactWindow,
    "climb.Stability": Stability,
    "climb.Command": Command,
    "climb.ObstacleStates": ObstacleStates,
}

#: Topic -> schema name. Foxglove schemas are vendored in ``schemas/foxglove/``.
TOPICS: dict[str, str] = {
    "/tf": "foxglove.FrameTransform",
    "/scene": "foxglove.SceneUpdate",
    "/robot/state": "climb.BodyState",
    "/sphere/state": "climb.BodyState",
    "/obstacles/state": "climb.ObstacleStates",
    "/contacts": "climb.Contacts",
    "/contacts/window": "climb.ContactWindow",
    "/stability": "climb.Stability",
    "/command": "climb.Command",
    "/events": "foxglove.Log",
}


# ----------------------------------------------------------------------- encoding
_FIELDS: dict[type, tuple[str, ...]] = {}


def encode(obj: Any) -> Any:
    """Dataclass -> plain JSON value (faster than dataclasses.asdict). NaN/inf -> None."""
    cls = type(obj)
    if cls is float:
        return obj if math.isfinite(obj) else None
    if obj is None or cls in (int, str, bool):
        return obj
    if cls is list or cls is tuple:
        return [encode(v) for v in obj]
    names = _FIELDS.get(cls)
    if names is None:
        names = tuple(f.name for f in dataclasses.fields(obj))
        _FIELDS[cls] = names
    return {n: encode(getattr(obj, n)) for n in names}


# ----------------------------------------------------------------------- JSON Schema
def _type_schema(tp: Any, defs: dict[str, Any]) -> dict[str, Any]:
    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        inner = _type_schema(args[0], defs)
        return {"anyOf": [inner, {"type": "null"}]}
    if origin is list:
        (item,) = typing.get_args(tp)
        return {"type": "array", "items": _type_schema(item, defs)}
    if tp is float:
        return {"type": "number"}
    if tp is int:
        return {"type": "integer"}
    if tp is str:
        return {"type": "string"}
    if tp is bool:
        return {"type": "boolean"}
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        name = tp.__name__
        if name not in defs:
            defs[name] = {}  # placeholder against recursion
            defs[name] = _object_schema(tp, defs)
        return {"$ref": f"#/$defs/{name}"}
    raise TypeError(f"no JSON Schema for {tp!r}")


def _object_schema(cls: type, defs: dict[str, Any]) -> dict[str, Any]:
    hints = typing.get_type_hints(cls)
    props = {f.name: _type_schema(hints[f.name], defs) for f in dataclasses.fields(cls)}
    out: dict[str, Any] = {"type": "object", "properties": props,
                           "required": list(props), "additionalProperties": False}
    if cls.__doc__:
        out["description"] = " ".join(cls.__doc__.split())
    return out


def schema_for(name: str) -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of message `name`, generated from its dataclass."""
    cls = MESSAGES[name]
    defs: dict[str, Any] = {}
    body = _object_schema(cls, defs)
    schema = {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": name,
              "$comment": f"climb schema version {SCHEMA_VERSION}; generated from "
                          f"schemas/messages.py:{cls.__name__}",
              **body}
    if defs:
        schema["$defs"] = dict(sorted(defs.items()))
    return schema
