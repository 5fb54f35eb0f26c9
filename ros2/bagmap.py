"""The map file: where a ROS 2 bag keeps what the analysis needs (one TOML file).

    world_frame = "odom"              # the frame poses and contact positions are in
    time = "header"                   # "header" (message stamps) or "log" (bag log times)
    strategy = "real"                 # label of the trial (a climb export stores its own)

    [robot_pose]                      # Odometry, PoseStamped, PoseWithCovarianceStamped ...
    topic = "/my_robot/odom"
    [obstacle_pose]                   # ... or tf2_msgs/msg/TFMessage with parent and child
    topic = "/tf"
    parent = "odom"
    child = "rock"

    [contacts]                        # optional: gazebo_msgs/msg/ContactsState
    topic = "/bumper_states"
    robot = ["my_robot::*"]           # collision-name patterns (fnmatch) of each body
    ground = ["ground_plane::*"]
    obstacle = ["rock::*"]

    [command]                         # optional: Float64MultiArray [left, right] rad/s,
    topic = "/tracks/cmd"             # or Twist / TwistStamped (needs track_separation_m)

    [robot_frame]                     # our robot frame (bottom plane, under the centre
    xyz_m = [0.0, 0.0, -0.0475]       # of mass) in the robot pose's child frame
    rpy_rad = [0.0, 0.0, 0.0]

    [robot]                           # the config's keys (climb.config), paper defaults
    length_m = 0.47
    [sphere]
    radius_m = 0.05

`load_map(path)` validates the file (one-line `Ros2Error` naming file and key);
`BagMap.check(info)` validates it against a bag (missing topic, unsupported type, frames
that never appear), before any work.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from climb.config import TrialConfig
from climb.errors import ConfigError, Ros2Error
from climb.ros2 import msgdefs

#: Config sections a map may set (same keys as the trial config).
CONFIG_SECTIONS = ("robot", "sphere", "control", "sense")
TIME_SOURCES = ("header", "log")
_TOP_KEYS = {"world_frame", "time", "strategy", "y0_m", "robot_pose", "obstacle_pose",
             "contacts", "command", "robot_frame", *CONFIG_SECTIONS}


@dataclass(frozen=True)
class PoseSource:
    """Where one body's pose is: a topic, and for /tf-like topics a parent and child frame."""

    topic: str
    parent: str | None = None
    """TFMessage only: the parent frame (usually the world frame)."""
    child: str | None = None
    """TFMessage only: the body's frame."""

    def describe(self) -> str:
        return self.topic if self.child is None else f"{self.topic} ({self.parent} -> {self.child})"


@dataclass(frozen=True)
class ContactsSource:
    """A gazebo_msgs/msg/ContactsState topic and which collision names are which body."""

    topic: str
    robot: tuple[str, ...]
    """fnmatch patterns of the robot's collision names (e.g. ``my_robot::*``)."""
    ground: tuple[str, ...]
    obstacle: tuple[str, ...]
    max_age_s: float = 0.1
    """A pose sample takes the latest contacts message at or before it, if not older than this (s)."""


@dataclass(frozen=True)
class CommandSource:
    """Track commands: Float64MultiArray [left, right] (rad/s), or a Twist."""

    topic: str
    track_separation_m: float | None = None
    """Twist only: distance between the track centres (m); default robot.width_m / 2."""


@dataclass(frozen=True)
class BagMap:
    """One map file, validated. Dimensions live in `config` (a full `TrialConfig`)."""

    robot_pose: PoseSource
    obstacle_pose: PoseSource
    contacts: ContactsSource | None = None
    command: CommandSource | None = None
    world_frame: str = "world"
    """Frame the poses and contact positions are expressed in."""
    time: str = "header"
    """``header``: message stamps (a TFMessage's per transform); ``log``: bag log times."""
    robot_frame_xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Origin of our robot frame in the robot pose's child frame (m)."""
    robot_frame_rpy_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Orientation of our robot frame in that child frame (roll, pitch, yaw; rad)."""
    strategy: str = "unknown"
    """Label of the trial (the table's strategy column) when the bag does not say."""
    y0_m: float | None = None
    """Label: the initial offset, when the bag does not say (else measured at t = 0)."""
    config: TrialConfig = field(default_factory=TrialConfig)
    """robot, sphere, control (region_b_m, rate_hz, ...), sense: the config's keys."""
    source: str = "<map>"

    def topics(self) -> dict[str, str]:
        """Role -> topic of every mapped entry."""
        out = {"robot_pose": self.robot_pose.topic, "obstacle_pose": self.obstacle_pose.topic}
        if self.contacts is not None:
            out["contacts"] = self.contacts.topic
        if self.command is not None:
            out["command"] = self.command.topic
        return out

    def check(self, topic_types: dict[str, str | None], bag: str) -> dict[str, str]:
        """Role -> message type; one-line `Ros2Error` for a missing topic or a type the
        role cannot use. `topic_types`: the bag's topic -> type."""
        allowed = {"robot_pose": msgdefs.POSE_TYPES, "obstacle_pose": msgdefs.POSE_TYPES,
                   "contacts": msgdefs.CONTACT_TYPES, "command": msgdefs.COMMAND_TYPES}
        out: dict[str, str] = {}
        for role, topic in self.topics().items():
            if topic not in topic_types:
                raise Ros2Error(f"{bag}: topic {topic!r} ({self.source}: {role}.topic) is not in "
                                f"the bag (it has {', '.join(sorted(topic_types)) or 'no topics'}); "
                                "fix the map or run `climb doctor` on the bag")
            typ = topic_types[topic] or "?"
            if typ not in allowed[role]:
                raise Ros2Error(f"{bag}: topic {topic!r} ({role}) has type {typ}, which climb cannot "
                                f"use there (supported: {', '.join(allowed[role])})")
            src = getattr(self, role)
            if isinstance(src, PoseSource) and (typ == msgdefs.TF_MESSAGE) != (src.child is not None):
                if src.child is None:
                    raise Ros2Error(f"{self.source}: {role}: topic {topic!r} is a {typ}; give "
                                    f"{role}.parent and {role}.child (frame names)")
                raise Ros2Error(f"{self.source}: {role}: parent/child are for tf2_msgs/msg/TFMessage "
                                f"topics; {topic!r} is a {typ}")
            out[role] = typ
        return out


def _err(source: str, msg: str) -> Ros2Error:
    return Ros2Error(f"{source}: {msg}")


def _str(d: dict[str, Any], key: str, where: str, source: str, default: str | None = None) -> str | None:
    v = d.get(key, default)
    if v is None:
        return None
    if not isinstance(v, str) or not v:
        raise _err(source, f"{where}{key} = {v!r}: expected a non-empty string")
    return v


def _table(d: dict[str, Any], key: str, source: str, required: bool) -> dict[str, Any] | None:
    v = d.get(key)
    if v is None:
        if required:
            raise _err(source, f"[{key}] missing: give {key}.topic (and parent/child for /tf)")
        return None
    if not isinstance(v, dict):
        raise _err(source, f"{key} must be a table ([{key}])")
    return v


def _known(d: dict[str, Any], keys: set[str], where: str, source: str) -> None:
    for k in d:
        if k not in keys:
            raise _err(source, f"unknown key {where}{k!r} (known: {', '.join(sorted(keys))})")


def _pose(d: dict[str, Any], role: str, source: str) -> PoseSource:
    t = _table(d, role, source, required=True)
    assert t is not None
    _known(t, {"topic", "parent", "child"}, f"{role}.", source)
    topic = _str(t, "topic", f"{role}.", source)
    if topic is None:
        raise _err(source, f"{role}.topic missing")
    parent, child = _str(t, "parent", f"{role}.", source), _str(t, "child", f"{role}.", source)
    if (parent is None) != (child is None):
        raise _err(source, f"[{role}]: give both parent and child (frame names) or neither")
    return PoseSource(topic, parent, child)


def _patterns(t: dict[str, Any], key: str, source: str) -> tuple[str, ...]:
    v = t.get(key)
    if isinstance(v, str):
        v = [v]
    if not isinstance(v, list) or not v or not all(isinstance(x, str) and x for x in v):
        raise _err(source, f"contacts.{key} = {v!r}: expected collision-name patterns, "
                           f"e.g. [\"my_{key}::*\"]")
    return tuple(v)


def _number(v: Any, where: str, source: str, positive: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
            or (positive and v <= 0):
        raise _err(source, f"{where} = {v!r}: expected a {'positive ' if positive else ''}number")
    return float(v)


def _triple(t: dict[str, Any], key: str, source: str) -> tuple[float, float, float]:
    v = t.get(key, [0.0, 0.0, 0.0])
    if not isinstance(v, list) or len(v) != 3:
        raise _err(source, f"robot_frame.{key} = {v!r}: expected three numbers")
    x, y, z = (_number(x, f"robot_frame.{key}", source) for x in v)
    return (x, y, z)


def map_from_dict(d: dict[str, Any], source: str = "<map>") -> BagMap:
    """Build and validate a `BagMap` from a parsed TOML table."""
    if not isinstance(d, dict):
        raise _err(source, "the map must be a TOML table")
    _known(d, _TOP_KEYS, "", source)
    robot, obstacle = _pose(d, "robot_pose", source), _pose(d, "obstacle_pose", source)
    contacts = None
    t = _table(d, "contacts", source, required=False)
    if t is not None:
        _known(t, {"topic", "robot", "ground", "obstacle", "max_age_s"}, "contacts.", source)
        topic = _str(t, "topic", "contacts.", source)
        if topic is None:
            raise _err(source, "contacts.topic missing")
        contacts = ContactsSource(topic, _patterns(t, "robot", source), _patterns(t, "ground", source),
                                  _patterns(t, "obstacle", source),
                                  _number(t.get("max_age_s", 0.1), "contacts.max_age_s", source, True))
    command = None
    t = _table(d, "command", source, required=False)
    if t is not None:
        _known(t, {"topic", "track_separation_m"}, "command.", source)
        topic = _str(t, "topic", "command.", source)
        if topic is None:
            raise _err(source, "command.topic missing")
        sep = t.get("track_separation_m")
        command = CommandSource(topic, None if sep is None else
                                _number(sep, "command.track_separation_m", source, True))
    frame = d.get("robot_frame", {})
    if not isinstance(frame, dict):
        raise _err(source, "robot_frame must be a table ([robot_frame])")
    _known(frame, {"xyz_m", "rpy_rad"}, "robot_frame.", source)
    time = _str(d, "time", "", source, "header")
    if time not in TIME_SOURCES:
        raise _err(source, f"time = {time!r}: must be one of {', '.join(TIME_SOURCES)}")
    y0 = d.get("y0_m")
    try:
        config = TrialConfig.from_dict({k: d[k] for k in CONFIG_SECTIONS if k in d}, source=source)
    except ConfigError as exc:
        raise Ros2Error(str(exc)) from None
    return BagMap(robot_pose=robot, obstacle_pose=obstacle, contacts=contacts, command=command,
                  world_frame=_str(d, "world_frame", "", source, "world") or "world", time=time,
                  robot_frame_xyz_m=_triple(frame, "xyz_m", source),
                  robot_frame_rpy_rad=_triple(frame, "rpy_rad", source),
                  strategy=_str(d, "strategy", "", source, "unknown") or "unknown",
                  y0_m=None if y0 is None else _number(y0, "y0_m", source),
                  config=config, source=source)


def load_map(path: str | Path) -> BagMap:
    """Read and validate a map file (TOML)."""
    from climb.config import load_toml

    p = Path(path)
    try:
        data = load_toml(p)
    except ConfigError as exc:
        raise Ros2Error(str(exc).replace("config file", "map file")) from None
    return map_from_dict(data, source=str(p))


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(type(v))


def map_toml(m: BagMap, comment: str = "") -> str:
    """The map as TOML text (what `load_map` reads back to an equal map)."""
    lines = [f"# {line}" for line in comment.splitlines()] + [
        f"world_frame = {_toml_value(m.world_frame)}", f"time = {_toml_value(m.time)}",
        f"strategy = {_toml_value(m.strategy)}"]
    if m.y0_m is not None:
        lines.append(f"y0_m = {_toml_value(m.y0_m)}")
    for role in ("robot_pose", "obstacle_pose"):
        src: PoseSource = getattr(m, role)
        lines += ["", f"[{role}]", f"topic = {_toml_value(src.topic)}"]
        if src.child is not None:
            lines += [f"parent = {_toml_value(src.parent)}", f"child = {_toml_value(src.child)}"]
    if m.contacts is not None:
        c = m.contacts
        lines += ["", "[contacts]", f"topic = {_toml_value(c.topic)}", f"robot = {_toml_value(c.robot)}",
                  f"ground = {_toml_value(c.ground)}", f"obstacle = {_toml_value(c.obstacle)}",
                  f"max_age_s = {_toml_value(c.max_age_s)}"]
    if m.command is not None:
        lines += ["", "[command]", f"topic = {_toml_value(m.command.topic)}"]
        if m.command.track_separation_m is not None:
            lines.append(f"track_separation_m = {_toml_value(m.command.track_separation_m)}")
    lines += ["", "[robot_frame]", f"xyz_m = {_toml_value(m.robot_frame_xyz_m)}",
              f"rpy_rad = {_toml_value(m.robot_frame_rpy_rad)}"]
    cfg = m.config.to_dict()
    for section in CONFIG_SECTIONS:
        lines += ["", f"[{section}]"]
        lines += [f"{k} = {_toml_value(v)}" for k, v in cfg[section].items()
                  if v is not None and not isinstance(v, dict)]
    return "\n".join(lines) + "\n"
