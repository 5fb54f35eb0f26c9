"""Decoded ROS 2 messages -> the in-memory recording climb's own reader returns (pure).

`to_recording(bag_path, msgs, bag_map, ...)` builds a `climb.trialfile.TrialRecording`
whose topics hold the JSON messages `climb record` writes (``/robot/state``,
``/sphere/state``, ``/tf`` and, with contacts mapped, ``/contacts``, ``/stability``,
``/command``), so the same classifier, regions, metrics and replay run on it:

- The control steps are the robot pose's samples; times are the message stamps (or log
  times, ``time = "log"``) minus the first robot pose's, so t = 0 at the first pose.
- The obstacle pose, contacts and commands are the latest message at or before each step
  (zero-order hold); a step before the first obstacle pose is dropped; contacts older
  than ``contacts.max_age_s`` count as none.
- Our robot frame O = the pose's child frame moved by ``robot_frame`` (map); the centre
  of mass is O + R (0, 0, h) with h the config's centre-of-mass height.
- Velocities come from an Odometry's twist (child frame, ROS convention), moved to the
  centre of mass; other pose types have none (the motion table's velocity columns stay empty).
- Contacts (gazebo_msgs/msg/ContactsState): each state's collision names are matched to
  the map's robot / ground / obstacle patterns (others are dropped and counted); point i
  is ``contact_positions[i]`` (world frame), its normal force ``|wrenches[i].force ·
  contact_normals[i]|``, its friction the rest of that force. With ``sense.contact_window
  = "control_period"`` the robot-ground contacts of every contacts message stamped after
  the previous step and before this step's count too, oldest first, as the recorder's
  sensing reads them (a bumper publishing faster than the poses: Gazebo's at the physics
  rate, or a climb export of a schema-v3 recording, whose /contacts/window steps it
  publishes between the control steps).
- /stability is recomputed with the recorder's own sensing (`climb.record.sense.observe`),
  and /command's ``motion`` is Fig. 7's case for that sensed state (0: S undefined, 1, 2,
  3), as `climb.strategies.builtin.PaperFA` decides it: what the bag's robot was in, not what
  its controller commanded (a bag does not say). ``c_left_rad_s`` / ``c_right_rad_s`` are
  the mapped commands (null without).
"""

from __future__ import annotations

import fnmatch
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import orjson

from climb.errors import Ros2Error
from climb.geometry import quat_mul, quat_rotate
from climb.ros2 import msgdefs
from climb.ros2.bagmap import BagMap, CommandSource, ContactsSource, PoseSource
from climb.trialfile import TopicData, TrialRecording

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]

ROBOT, GROUND, SPHERE = "robot", "ground", "sphere"


@dataclass(frozen=True)
class PoseSample:
    t_ns: int
    position: Vec3
    orientation: Quat
    linear: Vec3 | None = None
    """Velocity of the child frame's origin, world frame (m/s); None without a twist."""
    angular: Vec3 | None = None


@dataclass
class Conversion:
    """The recording and what the conversion noticed (one line each)."""

    recording: TrialRecording
    notes: list[str] = field(default_factory=list)
    has_contacts: bool = False


def stamp_ns(stamp: Any) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _v(v: Any) -> Vec3:
    return (float(v.x), float(v.y), float(v.z))


def _q(q: Any) -> Quat:
    return (float(q.x), float(q.y), float(q.z), float(q.w))


def _cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _add(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _sub(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def rpy_quat(r: float, p: float, y: float) -> Quat:
    """Roll, pitch, yaw (fixed axes X, Y, Z; rad) -> quaternion (x, y, z, w)."""
    cr, sr, cp, sp = math.cos(r / 2), math.sin(r / 2), math.cos(p / 2), math.sin(p / 2)
    cy, sy = math.cos(y / 2), math.sin(y / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def our_frame(position: Vec3, orientation: Quat, xyz_m: Vec3, q_offset: Quat) -> tuple[Vec3, Quat]:
    """Our robot frame (origin, orientation; world) from the pose of the child frame it
    sits in at `xyz_m` with orientation `q_offset` (both in that child frame)."""
    return _add(position, quat_rotate(orientation, xyz_m)), quat_mul(orientation, q_offset)


def _frame_ok(frame_id: str, bag_map: BagMap) -> bool:
    return frame_id in ("", bag_map.world_frame) or frame_id.lstrip("/") == bag_map.world_frame


def pose_samples(msgs: list[tuple[int, Any]], src: PoseSource, msgtype: str, bag_map: BagMap,
                 role: str, bag: str) -> list[PoseSample]:
    """Pose samples of one body, sorted by time; one-line `Ros2Error` when the frames
    never appear or the poses are in another frame than the map's world frame."""
    use_log = bag_map.time == "log"
    out: list[PoseSample] = []
    if msgtype == msgdefs.TF_MESSAGE:
        parent, child = cast(str, src.parent), cast(str, src.child)  # set for a TFMessage (bagmap)
        seen: set[tuple[str, str]] = set()
        for log_ns, m in msgs:
            for tf in m.transforms:
                pair = (tf.header.frame_id.lstrip("/"), tf.child_frame_id.lstrip("/"))
                if pair == (parent.lstrip("/"), child.lstrip("/")):
                    out.append(PoseSample(log_ns if use_log else stamp_ns(tf.header.stamp),
                                          _v(tf.transform.translation), _q(tf.transform.rotation)))
                elif len(seen) < 50:
                    seen.add(pair)
        if not out:
            pairs = ", ".join(f"{a} -> {b}" for a, b in sorted(seen)[:8]) or "none"
            raise Ros2Error(f"{bag}: {role}: no transform {src.parent} -> {src.child} on {src.topic} "
                            f"(frames seen: {pairs}); fix {role}.parent / {role}.child in the map")
        if parent.lstrip("/") != bag_map.world_frame.lstrip("/"):
            raise Ros2Error(f"{bag}: {role}: parent frame {src.parent!r} is not the map's world_frame "
                            f"{bag_map.world_frame!r}; climb reads poses in one world frame")
    else:
        for log_ns, m in msgs:
            frame = m.header.frame_id
            if not _frame_ok(frame, bag_map):
                raise Ros2Error(f"{bag}: {role}: {src.topic} is in frame {frame!r}, not the map's "
                                f"world_frame {bag_map.world_frame!r}; set world_frame = \"{frame}\"")
            t = log_ns if use_log else stamp_ns(m.header.stamp)
            if msgtype == msgdefs.ODOMETRY:
                p, q = m.pose.pose.position, m.pose.pose.orientation
                qq = _q(q)
                lin = quat_rotate(qq, _v(m.twist.twist.linear))  # twist: child frame -> world
                ang = quat_rotate(qq, _v(m.twist.twist.angular))
                out.append(PoseSample(t, _v(p), qq, lin, ang))
            elif msgtype == msgdefs.POSE_STAMPED:
                out.append(PoseSample(t, _v(m.pose.position), _q(m.pose.orientation)))
            else:  # PoseWithCovarianceStamped
                out.append(PoseSample(t, _v(m.pose.pose.position), _q(m.pose.pose.orientation)))
    out.sort(key=lambda s: s.t_ns)
    for s in out:
        if not all(math.isfinite(x) for x in (*s.position, *s.orientation)):
            raise Ros2Error(f"{bag}: {role}: non-finite pose on {src.topic} at stamp {s.t_ns / 1e9:.3f} s")
        if sum(x * x for x in s.orientation) < 1e-12:
            raise Ros2Error(f"{bag}: {role}: zero quaternion on {src.topic} at stamp {s.t_ns / 1e9:.3f} s")
    return out


@dataclass(frozen=True)
class ContactSet:
    t_ns: int
    contacts: tuple  # of climb.record.sense.RawContact


def _role(name: str, bag_map: BagMap) -> str | None:
    c = bag_map.contacts
    assert c is not None
    for role, pats in ((ROBOT, c.robot), (GROUND, c.ground), (SPHERE, c.obstacle)):
        if any(fnmatch.fnmatchcase(name, p) for p in pats):
            return role
    return None


def contact_sets(msgs: list[tuple[int, Any]], bag_map: BagMap, bag: str) -> tuple[list[ContactSet], int]:
    """(one ContactSet per ContactsState message, sorted by time; number of contact states
    dropped because a collision name matched none of the map's patterns)."""
    from climb.record.sense import RawContact

    use_log = bag_map.time == "log"
    out: list[ContactSet] = []
    dropped = 0
    for log_ns, m in msgs:
        if not _frame_ok(m.header.frame_id, bag_map):
            topic = cast(ContactsSource, bag_map.contacts).topic  # called for a map with contacts
            raise Ros2Error(f"{bag}: contacts: {topic} is in frame "
                            f"{m.header.frame_id!r}, not the world_frame {bag_map.world_frame!r} "
                            "(set the bumper plugin's frame to the world frame)")
        pts = []
        for st in m.states:
            a, b = _role(st.collision1_name, bag_map), _role(st.collision2_name, bag_map)
            if a is None or b is None:
                dropped += 1
                continue
            n = len(st.contact_positions)
            for i in range(n):
                pos = _v(st.contact_positions[i])
                nrm = _v(st.contact_normals[i]) if i < len(st.contact_normals) else (0.0, 0.0, 1.0)
                f = _v(st.wrenches[i].force) if i < len(st.wrenches) else (0.0, 0.0, 0.0)
                fn = f[0] * nrm[0] + f[1] * nrm[1] + f[2] * nrm[2]
                ft = (f[0] - fn * nrm[0], f[1] - fn * nrm[1], f[2] - fn * nrm[2])
                ftn = math.sqrt(ft[0] ** 2 + ft[1] ** 2 + ft[2] ** 2)
                d1 = (ft[0] / ftn, ft[1] / ftn, ft[2] / ftn) if ftn > 0 else (0.0, 0.0, 0.0)
                depth = float(st.depths[i]) if i < len(st.depths) else 0.0
                pts.append(RawContact(a, st.collision1_name, b, st.collision2_name, pos, nrm, -depth,
                                      abs(fn), ftn, d1, 0.0, (0.0, 0.0, 0.0)))
        out.append(ContactSet(log_ns if use_log else stamp_ns(m.header.stamp), tuple(pts)))
    out.sort(key=lambda c: c.t_ns)
    return out, dropped


def command_samples(msgs: list[tuple[int, Any]], msgtype: str, bag_map: BagMap,
                    bag: str) -> list[tuple[int, float, float]]:
    """(t_ns, c_left_rad_s, c_right_rad_s) per command message (log time for unstamped types)."""
    rc = bag_map.config.robot
    sep = (bag_map.command.track_separation_m if bag_map.command and bag_map.command.track_separation_m
           else rc.width_m / 2)
    out = []
    for log_ns, m in msgs:
        if msgtype == msgdefs.FLOAT64_ARRAY:
            if len(m.data) < 2:
                topic = cast(CommandSource, bag_map.command).topic  # called for a map with a command
                raise Ros2Error(f"{bag}: command: {topic} holds {len(m.data)} value(s) at "
                                f"log time {log_ns / 1e9:.3f} s; expected [left, right] in rad/s")
            out.append((log_ns, float(m.data[0]), float(m.data[1])))
            continue
        t = log_ns
        if msgtype == msgdefs.TWIST_STAMPED:
            t = log_ns if bag_map.time == "log" else stamp_ns(m.header.stamp)
            m = m.twist
        v, w = float(m.linear.x), float(m.angular.z)
        r = rc.sprocket_radius_m
        out.append((t, (v - w * sep / 2) / r, (v + w * sep / 2) / r))
    out.sort(key=lambda c: c[0])
    return out


def _latest(times: list[int], t: int, start: int) -> int:
    """Index of the last entry of sorted `times` at or before t, searching from `start`; -1 if none."""
    i = start
    while i + 1 < len(times) and times[i + 1] <= t:
        i += 1
    return i if i >= 0 and times[i] <= t else -1


def _dumps(obj: Any) -> bytes:
    return orjson.dumps(obj)


def to_recording(bag_path: str | Path, msgs: dict[str, list[tuple[int, Any]]], types: dict[str, str],
                 bag_map: BagMap, *, custom_data: dict[str, str] | None = None,
                 robot_description: str | None = None, status: str = "ok",
                 reason: str | None = None) -> Conversion:
    """Build the recording (module docstring). `msgs`: topic -> [(log ns, message)] as
    `climb.ros2.bag.read_topics` returns; `types`: role -> message type (`BagMap.check`).
    `status` / `reason`: a damaged bag's (`climb.ros2.bag.BagInfo`): the recording is
    then incomplete or corrupt, as climb's reader says of a damaged recording; a bag that
    `climb doctor --recover` wrote is incomplete."""
    from climb.record import messages_out as mo
    from climb.strategies.builtin import PaperFA
    from climb.record.sense import observe
    from climb.record.urdf import RobotGeometry

    bag = str(bag_path)
    cfg = bag_map.config
    geom = RobotGeometry.from_config(cfg.robot)
    h = geom.com_height_m
    robot = pose_samples(msgs[bag_map.robot_pose.topic], bag_map.robot_pose, types["robot_pose"],
                         bag_map, "robot_pose", bag)
    sphere = pose_samples(msgs[bag_map.obstacle_pose.topic], bag_map.obstacle_pose,
                          types["obstacle_pose"], bag_map, "obstacle_pose", bag)
    notes: list[str] = []
    sets: list[ContactSet] = []
    if bag_map.contacts is not None:
        sets, dropped = contact_sets(msgs[bag_map.contacts.topic], bag_map, bag)
        if dropped:
            notes.append(f"{dropped} contact state(s) between collisions the map does not name were left out")
    cmds = (command_samples(msgs[bag_map.command.topic], types["command"], bag_map, bag)
            if bag_map.command is not None else [])
    # dedupe robot samples on time (first wins), drop steps before the first obstacle pose
    steps: list[PoseSample] = []
    for s in robot:
        if (not steps or s.t_ns != steps[-1].t_ns) and s.t_ns >= sphere[0].t_ns:
            steps.append(s)
    if not steps:
        raise Ros2Error(f"{bag}: the obstacle pose ({bag_map.obstacle_pose.describe()}) starts after "
                        "the last robot pose: no step has both")
    if len(steps) < len(robot):
        notes.append(f"{len(robot) - len(steps)} robot pose sample(s) before the first obstacle pose "
                     "or with a repeated time were left out")
    t0 = steps[0].t_ns
    off_p = bag_map.robot_frame_xyz_m
    off_q = rpy_quat(*bag_map.robot_frame_rpy_rad)
    identity = off_p == (0.0, 0.0, 0.0) and bag_map.robot_frame_rpy_rad == (0.0, 0.0, 0.0)
    controller = PaperFA(cfg)
    held: dict | None = {} if cfg.control.missing_point == "hold" else None
    window = cfg.sense.contact_window == "control_period"
    max_age_ns = int(bag_map.contacts.max_age_s * 1e9) if bag_map.contacts else 0
    topics: dict[str, tuple[str, list[int], list[bytes]]] = {
        name: (schema, [], []) for name, schema in (
            ("/tf", "foxglove.FrameTransform"), ("/robot/state", "climb.BodyState"),
            ("/sphere/state", "climb.BodyState"), ("/contacts", "climb.Contacts"),
            ("/stability", "climb.Stability"), ("/command", "climb.Command"))}

    def emit(topic: str, t_ns: int, obj: dict) -> None:
        topics[topic][1].append(t_ns)
        topics[topic][2].append(_dumps(obj))

    si = ci = ki = -1
    set_times = [c.t_ns for c in sets]
    sphere_times = [s.t_ns for s in sphere]
    cmd_times = [c[0] for c in cmds]
    prev_abs: int | None = None
    start_robot_y: float | None = None
    for s in steps:
        t_ns = s.t_ns - t0
        si = _latest(sphere_times, s.t_ns, si)
        sp = sphere[si]
        origin, q = (s.position, s.orientation) if identity else \
            our_frame(s.position, s.orientation, off_p, off_q)
        com = _add(origin, quat_rotate(q, (0.0, 0.0, h)))
        lin = ang = None
        if s.linear is not None and s.angular is not None:
            ang = s.angular
            lin = _add(s.linear, _cross(ang, _sub(com, s.position)))
        emit("/tf", t_ns, mo.frame_transform(t_ns, ROBOT, origin, q))
        emit("/tf", t_ns, mo.frame_transform(t_ns, SPHERE, sp.position, sp.orientation))
        emit("/robot/state", t_ns, mo.body_state(t_ns, ROBOT, origin, q, lin, ang))
        emit("/sphere/state", t_ns, mo.body_state(t_ns, SPHERE, sp.position, sp.orientation,
                                                  sp.linear, sp.angular))
        if bag_map.contacts is not None:
            j = _latest(set_times, s.t_ns, ci)
            contacts: list = []
            recent: list = []
            if j >= 0 and s.t_ns - set_times[j] <= max_age_ns:
                contacts = list(sets[j].contacts)
                if window and prev_abs is not None:
                    k = j  # the messages stamped in (previous step, this step), oldest first
                    while k > 0 and set_times[k - 1] > prev_abs:
                        k -= 1
                    for i in range(k, j):
                        recent.extend(sets[i].contacts)
            ci = max(j, ci)
            obs = observe(t_ns * 1e-9, contacts, com, q, sp.position, com_height_m=h,
                          length_m=cfg.robot.length_m, width_m=cfg.robot.width_m,
                          region_b_m=cfg.control.region_b_m, held=held,
                          ground_points=cfg.sense.ground_points, recent_contacts=recent)
            if start_robot_y is None:
                start_robot_y = obs.sphere_robot[1]
            emit("/contacts", t_ns, mo.contacts_msg(t_ns, contacts, obs))
            emit("/stability", t_ns, mo.stability_msg(t_ns, obs))
            case = controller.decide(obs)
            ki = _latest(cmd_times, s.t_ns, ki)
            c_l, c_r = (cmds[ki][1], cmds[ki][2]) if ki >= 0 else (None, None)
            emit("/command", t_ns, {"timestamp": {"sec": t_ns // 10**9, "nsec": t_ns % 10**9},
                                    "strategy": bag_map.strategy, "motion": case.motion,
                                    "c_left_rad_s": c_l, "c_right_rad_s": c_r,
                                    "reason": "Fig. 7 case of the sensed state: " + case.reason})
        elif start_robot_y is None:
            from climb.geometry import RobotFrame
            start_robot_y = RobotFrame(origin, q).to_robot(sp.position)[1]
        prev_abs = s.t_ns
    if bag_map.contacts is None:
        for name in ("/contacts", "/stability", "/command"):
            del topics[name]
    elif not any(c.contacts for c in sets):
        notes.append(f"no contact on {bag_map.contacts.topic} matched the map's robot / ground / "
                     "obstacle patterns (`climb doctor BAG --ros2-map MAP` names each pattern "
                     "that matches nothing and lists the bag's collision names)")
    meta = _metadata(bag_path, bag_map, custom_data or {}, start_robot_y, len(steps))
    attachments = {"robot.urdf": robot_description.encode()} if robot_description else {}
    recovered = (custom_data or {}).get(RECOVERED_KEY)
    if status == "ok" and recovered is not None:
        status = "incomplete"
        reason = f"recovered by climb doctor --recover ({recovered[:200]}): the trial itself is incomplete"
    rec = TrialRecording(path=Path(bag_path),
                         topics={k: TopicData(v[0], v[1], v[2]) for k, v in topics.items()},
                         metadata=meta, attachments=attachments, complete=status == "ok",
                         error=reason if status != "ok" else None, status=status)
    return Conversion(rec, notes, has_contacts=bag_map.contacts is not None)


#: rosbag2 custom_data key under which `climb export` keeps the trial's own metadata (JSON).
CUSTOM_TRIAL_KEY = "climb.trial"
#: ... and the one `climb doctor --recover` adds to a bag it recovered (climb.ros2.bag).
RECOVERED_KEY = "climb.recovered"


def _metadata(bag_path: str | Path, bag_map: BagMap, custom: dict[str, str],
              start_robot_y: float | None, n_steps: int) -> dict[str, dict[str, str]]:
    from climb.ros2.bagmap import CONFIG_SECTIONS

    full = bag_map.config.to_dict()  # only the map's sections: no start pose, seed, physics
    cfg = {k: full[k] for k in CONFIG_SECTIONS}
    cfg["control"].pop("strategy", None)  # a bag's strategy is its label, not ours
    trial: dict[str, str] = {}
    raw = custom.get(CUSTOM_TRIAL_KEY)
    if raw:
        try:
            value = json.loads(raw)
            if isinstance(value, dict):
                trial = {str(k): str(v) for k, v in value.items()}
        except ValueError:
            trial = {}
    y0 = bag_map.y0_m if bag_map.y0_m is not None else (
        None if start_robot_y is None else round(start_robot_y, 4))
    base = {"trial_id": Path(bag_path).name, "strategy": bag_map.strategy,
            "y0_m": "" if y0 is None else repr(y0), "seed": ""}
    base.update({k: v for k, v in trial.items() if k in ("trial_id", "strategy", "y0_m", "seed",
                                                         "climb_version", "pybullet_version")})
    base["config"] = json.dumps(cfg)
    out = {"trial_config": base,
           "ros2": {"bag": str(bag_path), "map": bag_map.source, "steps": str(n_steps)}}
    if "termination_reason" in trial or "recorder_outcome" in trial:
        final = dict(base)
        final.update({k: trial[k] for k in ("termination_reason", "recorder_outcome") if k in trial})
        out["trial"] = final
    return out
