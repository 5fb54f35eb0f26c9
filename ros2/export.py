"""One of our recordings -> a rosbag2 folder (MCAP storage, CDR) and the map file for it.

    climb export data/samples/fa_pybullet_y-0.1425_s1_c3cb9fd32d1f.mcap --ros2 data/bags/fa
    climb export data/runs --ros2 data/bags/           # one bag folder per recording

Topics written (log time = header stamp = the recording's simulation time):

=====================  ===============================  =======================================
topic                  type                             from
=====================  ===============================  =======================================
/tf                    tf2_msgs/msg/TFMessage           /tf (world -> robot, sphere, obstacles)
/robot/odom            nav_msgs/msg/Odometry            /robot/state (child frame "robot" = O)
/sphere/odom           nav_msgs/msg/Odometry            /sphere/state (child frame "sphere")
/<body>/odom           nav_msgs/msg/Odometry            /obstacles/state, every other obstacle
/contacts              gazebo_msgs/msg/ContactsState    /contacts (collision "body::link") and
                                                        /contacts/window, each at its own time
/tracks/command        std_msgs/msg/Float64MultiArray   /command: [c_left, c_right] rad/s
/robot_description     std_msgs/msg/String              the robot.urdf attachment, at t = 0
=====================  ===============================  =======================================

/contacts is published as Gazebo's bumper plugin would at the physics rate: one
ContactsState per control step (every contact) and, for a recording sensed with
``sense.contact_window = "control_period"`` (schema v3), one per earlier physics step of
the control period in between, stamped at that physics step, holding the force-carrying
robot-ground contacts that sensing also read (/contacts/window; their wrench is the normal
force alone and ``depths`` is empty: friction and depth of those steps are not recorded).
Analysed with the written map (its ``[sense]`` is the recording's), the bag's sensing
rebuilds each control step's window from the contacts stamped in (previous step, this
step]: the same S and regions as recorded.

Odometry twists are in the child frame (ROS convention): the velocity of the child
frame's origin and the angular velocity. A contact's wrench is the force on body 1:
the normal force along the normal plus the tangential part of its two friction forces
(the engine's friction directions are not exactly perpendicular to the normal; dropping
that sliver keeps ``force · normal`` equal to the recorded normal force), depth = -distance. The
trial's labels and recorder opinion go to the rosbag2 metadata's ``custom_data``
(``climb.trial``, JSON). The map (``climb_map.toml`` inside the bag folder) names these
topics and carries the recording's robot, sphere, control and sense sections.

The bag is written to ``OUT.part/`` and renamed to ``OUT/`` when finished, so a folder
never holds a finished-looking bag that is not.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from climb.errors import Ros2Error, TrialFileError
from climb.geometry import quat_conj, quat_rotate
from climb.ros2 import msgdefs
from climb.ros2.bagmap import BagMap, CommandSource, ContactsSource, PoseSource, map_toml
from climb.ros2.convert import CUSTOM_TRIAL_KEY

MAP_NAME = "climb_map.toml"
ROBOT_ODOM, SPHERE_ODOM = "/robot/odom", "/sphere/odom"
CONTACTS, COMMAND, TF, DESCRIPTION = "/contacts", "/tracks/command", "/tf", "/robot_description"
#: Our topic of the control period's earlier physics steps' ground contacts (schema v3).
WINDOW = "/contacts/window"
_TRIAL_KEYS = ("trial_id", "strategy", "y0_m", "seed", "termination_reason", "recorder_outcome",
               "climb_version", "pybullet_version", "schema_version")


#: What a recording whose config has no ``sense`` section was sensed with (docs/sensing.md).
PRE_SENSE_SENSING = {"ground_points": "crawler_mean", "contact_window": "last_step"}


WINDOW_WARNING = ("recorded with sense.contact_window = control_period before schema version 3: "
                  "its sensing also read ground contacts of the control period's earlier physics "
                  "steps, which the recording does not hold (no /contacts/window); S and the "
                  "regions recomputed from the bag's contacts can differ from the recorded ones "
                  "(re-record it with this climb for an exact round trip)")


@dataclass(frozen=True)
class Exported:
    bag: Path
    map_path: Path
    messages: int
    warnings: tuple[str, ...] = ()


def _vec(store, v) -> Any:
    V = store.types["geometry_msgs/msg/Vector3"]
    return V(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _header(store, t_ns: int, frame: str) -> Any:
    H, T = store.types["std_msgs/msg/Header"], store.types["builtin_interfaces/msg/Time"]
    return H(stamp=T(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000), frame_id=frame)


def _xyz(d: dict | None) -> tuple[float, float, float]:
    if not d:
        return (0.0, 0.0, 0.0)
    return tuple(float(d[k]) if d.get(k) is not None else 0.0 for k in ("x", "y", "z"))  # type: ignore[return-value]


def _quat(d: dict) -> tuple[float, float, float, float]:
    return tuple(float(d[k]) for k in ("x", "y", "z", "w"))  # type: ignore[return-value]


def odometry(store, t_ns: int, child: str, position, q, lin_com, ang, com_offset) -> Any:
    """Odometry of frame `child` (origin `position`): twist in the child frame, the linear
    part that of the child's origin (`lin_com` is the centre of mass's, `com_offset` the
    centre of mass minus the origin, world frame)."""
    T = store.types
    v_origin = lin_com
    if ang is not None and lin_com is not None:
        w, r = ang, com_offset
        v_origin = (lin_com[0] - (w[1] * r[2] - w[2] * r[1]), lin_com[1] - (w[2] * r[0] - w[0] * r[2]),
                    lin_com[2] - (w[0] * r[1] - w[1] * r[0]))
    qi = quat_conj(q)
    lin_c = quat_rotate(qi, v_origin) if v_origin is not None else (0.0, 0.0, 0.0)
    ang_c = quat_rotate(qi, ang) if ang is not None else (0.0, 0.0, 0.0)
    pose = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=position[0], y=position[1], z=position[2]),
                                       orientation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]))
    twist = T["geometry_msgs/msg/Twist"](linear=_vec(store, lin_c), angular=_vec(store, ang_c))
    zero = np.zeros(36, dtype=np.float64)
    return T[msgdefs.ODOMETRY](
        header=_header(store, t_ns, "world"), child_frame_id=child,
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=zero),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=zero.copy()))


def contacts_state(store, t_ns: int, msg: dict) -> Any:
    """gazebo_msgs/msg/ContactsState from one /contacts message: one ContactState per
    (body_a::link_a, body_b::link_b) pair, in first-seen order."""
    T = store.types
    W = T["geometry_msgs/msg/Wrench"]
    groups: dict[tuple[str, str], list[dict]] = {}
    for c in msg.get("contacts") or []:
        key = (f"{c['body_a']}::{c.get('link_a') or 'base'}", f"{c['body_b']}::{c.get('link_b') or 'base'}")
        groups.setdefault(key, []).append(c)
    states = []
    for (a, b), pts in groups.items():
        wrenches, positions, normals, depths = [], [], [], []
        total = [0.0, 0.0, 0.0]
        for c in pts:
            n, d1, d2 = _xyz(c.get("normal_world")), _xyz(c.get("friction_1_dir")), _xyz(c.get("friction_2_dir"))
            fn = float(c.get("normal_force_n") or 0.0)
            f1, f2 = float(c.get("friction_1_n") or 0.0), float(c.get("friction_2_n") or 0.0)
            fr = [f1 * d1[i] + f2 * d2[i] for i in range(3)]
            along = fr[0] * n[0] + fr[1] * n[1] + fr[2] * n[2]  # the engine's friction directions
            fr = [fr[i] - along * n[i] for i in range(3)]      # are not exactly tangential: keep
            force = tuple(fn * n[i] + fr[i] for i in range(3))  # force . n == the normal force
            total = [total[i] + force[i] for i in range(3)]
            wrenches.append(W(force=_vec(store, force), torque=_vec(store, (0.0, 0.0, 0.0))))
            positions.append(_vec(store, _xyz(c.get("position_world"))))
            normals.append(_vec(store, n))
            if "distance_m" in c:  # not recorded for a /contacts/window step: depths stay empty
                depths.append(-float(c.get("distance_m") or 0.0))
        states.append(T["gazebo_msgs/msg/ContactState"](
            info="climb", collision1_name=a, collision2_name=b, wrenches=wrenches,
            total_wrench=W(force=_vec(store, total), torque=_vec(store, (0.0, 0.0, 0.0))),
            contact_positions=positions, contact_normals=normals,
            depths=np.array(depths, dtype=np.float64)))
    return T[msgdefs.CONTACTS_STATE](header=_header(store, t_ns, "world"), states=states)


def command_array(store, c_left: float, c_right: float) -> Any:
    T = store.types
    layout = T["std_msgs/msg/MultiArrayLayout"](
        dim=[T["std_msgs/msg/MultiArrayDimension"](label="left_right_rad_s", size=2, stride=2)],
        data_offset=0)
    return T[msgdefs.FLOAT64_ARRAY](layout=layout, data=np.array([c_left, c_right], dtype=np.float64))


def export_map(rec, strategy: str, y0: float | None) -> BagMap:
    """The map of an exported recording (its config's robot, sphere, control, sense)."""
    from climb.config import TrialConfig
    from climb.ros2.bagmap import CONFIG_SECTIONS

    raw = rec.config or {}
    sections = {k: raw[k] for k in CONFIG_SECTIONS if isinstance(raw.get(k), dict)}
    if "sense" not in sections:  # recorded before sense.* existed: the earlier sensing
        sections["sense"] = dict(PRE_SENSE_SENSING)
    try:
        cfg = TrialConfig.from_dict(sections, source=str(rec.path))
    except Exception as exc:  # an old or hand-made config: the paper's defaults
        raise Ros2Error(f"{rec.path}: its config does not load ({exc})") from exc
    return BagMap(robot_pose=PoseSource(ROBOT_ODOM), obstacle_pose=PoseSource(SPHERE_ODOM),
                  contacts=ContactsSource(CONTACTS, ("robot::*",), ("ground::*",),
                                          _obstacle_patterns(rec)),
                  command=CommandSource(COMMAND), world_frame="world", time="header",
                  strategy=strategy, y0_m=y0, config=cfg, source=MAP_NAME)


def _obstacle_patterns(rec) -> tuple[str, ...]:
    """``BODY::*`` for each obstacle body the recording's contacts name (``sphere``, then
    ``obstacle_1``, ...), so that every pattern of the map matches a contact in the bag
    (`climb doctor` calls one that matches none a problem); ``sphere::*`` if none is."""
    import json

    bodies: set[str] = set()
    for topic in ("/contacts", "/contacts/window"):
        for data in rec.topic(topic).data:
            for c in json.loads(data).get("contacts") or []:
                bodies.update((c.get("body_a"), c.get("body_b")))
    found = sorted(b for b in bodies if isinstance(b, str) and b not in ("robot", "ground"))
    found.sort(key=lambda b: (b != "sphere", b))
    return tuple(f"{b}::*" for b in found) or ("sphere::*",)


def export_recording(path: str | Path, out: str | Path) -> Exported:
    """Write the recording at `path` as the rosbag2 folder `out` (must not exist).

    One writer per bag folder: the export holds ``.OUT.climb-export.lock`` beside it
    (climb/locks.py) from before it looks at `out` until the folder is finished, so a
    second export to the same folder at the same time refuses in one line."""
    from climb.locks import FolderLock, LockHeld

    out = Path(out)
    try:
        lock = FolderLock(out.parent, what="climb export", name=f".{out.name}.climb-export.lock")
    except LockHeld:
        raise Ros2Error(f"--ros2 {out}: another climb export is writing this bag folder now; "
                        "wait for it to finish, or give another folder") from None
    except TrialFileError as exc:  # the folder cannot be written
        raise Ros2Error(f"--ros2 {out}: {exc}") from None
    with lock:
        return _export_locked(Path(path), out)


def _export_locked(src: Path, out: Path) -> Exported:
    from rosbags.rosbag2 import StoragePlugin, Writer

    from climb.record.urdf import RobotGeometry
    from climb.trialfile import read_trial

    if out.exists():
        raise Ros2Error(f"--ros2 {out}: exists already; give a new folder (it is created)")
    rec = read_trial(src)
    if not len(rec.topic("/robot/state")):
        raise Ros2Error(f"{src}: no /robot/state messages: not a climb recording, or empty")
    if not rec.complete:
        raise Ros2Error(f"{src}: {rec.error or 'incomplete recording'}; export only finished recordings")
    store = msgdefs.typestore()
    meta = rec.trial_meta
    final = rec.metadata.get("trial", {})
    trial: dict[str, Any] = {k: (final.get(k) or meta.get(k)) for k in _TRIAL_KEYS
                             if final.get(k) or meta.get(k)}
    from climb.config import TrialConfig
    try:
        rc = TrialConfig.from_dict({"robot": (rec.config or {}).get("robot", {})}).robot
    except Exception:
        rc = TrialConfig().robot
    h = RobotGeometry.from_config(rc).com_height_m
    y0 = None
    try:
        y0 = float(trial["y0_m"]) if trial.get("y0_m") not in (None, "") else None
    except ValueError:
        y0 = None
    bag_map = export_map(rec, trial.get("strategy", "unknown"), y0)
    staging = out.with_name(out.name + ".part")  # rosbags names the storage file after the folder
    part = staging / out.name
    if staging.exists():
        shutil.rmtree(staging)
    staging.mkdir(parents=True)
    count = 0
    try:
        writer = Writer(part, version=9, storage_plugin=StoragePlugin.MCAP)
        writer.set_custom_data(CUSTOM_TRIAL_KEY, json.dumps(trial))
        writer.open()
        conns: dict[str, Any] = {}

        def conn(topic: str, msgtype: str):
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=store)
            return conns[topic]

        def write(topic: str, msgtype: str, t_ns: int, msg: Any) -> None:
            nonlocal count
            writer.write(conn(topic, msgtype), t_ns, bytes(store.serialize_cdr(msg, msgtype)))
            count += 1

        urdf = rec.attachments.get("robot.urdf")
        first_t = rec.topic("/robot/state").log_time_ns[0]
        if urdf:
            write(DESCRIPTION, msgdefs.STRING, first_t, store.types[msgdefs.STRING](data=urdf.decode("utf-8", "replace")))
        _write_tf(rec, store, write)
        _write_odometry(rec, store, write, h)
        for t_ns, m in _contact_messages(rec):
            write(CONTACTS, msgdefs.CONTACTS_STATE, t_ns, contacts_state(store, t_ns, m))
        cmd = rec.topic("/command")
        for t_ns, m in zip(cmd.log_time_ns, cmd.decoded()):
            write(COMMAND, msgdefs.FLOAT64_ARRAY, t_ns,
                  command_array(store, float(m.get("c_left_rad_s") or 0.0), float(m.get("c_right_rad_s") or 0.0)))
        writer.close()
        for storage in part.glob("*.mcap"):
            recompress(storage)
        (part / MAP_NAME).write_text(map_toml(bag_map, comment=(
            f"climb map for the ROS 2 bag exported from {src.name}\n"
            f"climb analyze {out} --ros2-map {out / MAP_NAME}")), encoding="utf-8")
        part.rename(out)
        staging.rmdir()
    except Ros2Error:
        raise
    except OSError as exc:
        raise Ros2Error(f"--ros2 {out}: cannot write the bag ({exc.strerror or exc}); "
                        f"the unfinished {part} is kept") from exc
    except Exception as exc:  # rosbags' WriterError and serialisation errors
        raise Ros2Error(f"{src}: export failed ({type(exc).__name__}: {' '.join(str(exc).split())[:160]}); "
                        f"the unfinished {part} is kept") from exc
    warnings: tuple[str, ...] = ()
    if (bag_map.config.sense.contact_window == "control_period" and not len(rec.topic(WINDOW))
            and len(rec.topic("/contacts")) > 1):
        warnings = (WINDOW_WARNING,)
    return Exported(out, out / MAP_NAME, count, warnings)


def _contact_messages(rec) -> list[tuple[int, dict]]:
    """(time, climb.Contacts-like message) of /contacts and of every physics step in
    /contacts/window, in time order: what a bumper at the physics rate publishes. A window
    step's contacts are robot-ground with the normal force only (no friction or distance
    recorded)."""
    td = rec.topic("/contacts")
    out = list(zip(td.log_time_ns, td.decoded()))
    win = rec.topic(WINDOW)
    for m in win.decoded():
        for st in m.get("steps") or []:
            t = int(st["timestamp"]["sec"]) * 1_000_000_000 + int(st["timestamp"]["nsec"])
            out.append((t, {"contacts": [
                {"body_a": "robot", "link_a": c.get("link"), "body_b": "ground", "link_b": "base",
                 "position_world": c.get("position_world"), "normal_world": c.get("normal_world"),
                 "normal_force_n": c.get("normal_force_n")} for c in st.get("contacts") or []]}))
    out.sort(key=lambda tm: tm[0])  # stable: never two messages at one time
    return out


def recompress(path: Path) -> None:
    """Rewrite an MCAP file with zstd-compressed chunks (as rosbag2's MCAP plugin writes by
    default): same header, schemas, channels, messages and metadata records."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer as McapWriter

    tmp = path.with_name(path.name + ".tmp")
    with path.open("rb") as src, tmp.open("wb") as dst:
        reader = make_reader(src)
        header = reader.get_header()
        w = McapWriter(dst, compression=CompressionType.ZSTD, chunk_size=1024 * 1024)
        w.start(profile=header.profile, library=header.library)
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if schema is not None and schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = w.register_channel(
                    channel.topic, channel.message_encoding,
                    schemas.get(channel.schema_id, 0), channel.metadata)
            w.add_message(channels[channel.id], message.log_time, message.data,
                          message.publish_time, message.sequence)
        for md in reader.iter_metadata():
            w.add_metadata(md.name, md.metadata)
        w.finish()
    tmp.replace(path)


def _write_tf(rec, store, write) -> None:
    T = store.types
    td = rec.topic("/tf")
    groups: dict[int, list] = {}
    for t_ns, m in zip(td.log_time_ns, td.decoded()):
        tr, rot = m["translation"], m["rotation"]
        groups.setdefault(t_ns, []).append(T["geometry_msgs/msg/TransformStamped"](
            header=_header(store, t_ns, m.get("parent_frame_id") or "world"),
            child_frame_id=m["child_frame_id"],
            transform=T["geometry_msgs/msg/Transform"](translation=_vec(store, _xyz(tr)),
                                                       rotation=T["geometry_msgs/msg/Quaternion"](**dict(zip("xyzw", _quat(rot)))))))
    for t_ns in sorted(groups):
        write(TF, msgdefs.TF_MESSAGE, t_ns, T[msgdefs.TF_MESSAGE](transforms=groups[t_ns]))


def _write_odometry(rec, store, write, com_height_m: float) -> None:
    for topic, out_topic, child in (("/robot/state", ROBOT_ODOM, "robot"), ("/sphere/state", SPHERE_ODOM, "sphere")):
        td = rec.topic(topic)
        for t_ns, m in zip(td.log_time_ns, td.decoded()):
            p, q = _xyz(m["pose"]["position"]), _quat(m["pose"]["orientation"])
            lin = m.get("linear_velocity_m_s")
            ang = m.get("angular_velocity_rad_s")
            off = quat_rotate(q, (0.0, 0.0, com_height_m)) if child == "robot" else (0.0, 0.0, 0.0)
            write(out_topic, msgdefs.ODOMETRY, t_ns, odometry(store, t_ns, child, p, q,
                                                              _xyz(lin) if lin else None,
                                                              _xyz(ang) if ang else None, off))
    td = rec.topic("/obstacles/state")
    for t_ns, m in zip(td.log_time_ns, td.decoded()):
        for ob in m.get("obstacles") or []:
            if ob.get("body") in (None, "sphere"):
                continue
            p, q = _xyz(ob["pose"]["position"]), _quat(ob["pose"]["orientation"])
            lin, ang = ob.get("linear_velocity_m_s"), ob.get("angular_velocity_rad_s")
            write(f"/{ob['body']}/odom", msgdefs.ODOMETRY, t_ns,
                  odometry(store, t_ns, ob["body"], p, q, _xyz(lin) if lin else None,
                           _xyz(ang) if ang else None, (0.0, 0.0, 0.0)))


def export_paths(paths: Sequence[str | Path], out: str | Path) -> list[Exported]:
    """One recording -> the bag folder `out`; several (or a folder) -> `out/<name>/` each."""
    from climb.analyze.batch import find_trials

    found = find_trials([Path(p) for p in paths])
    if not found.files:
        raise Ros2Error("no recordings (*.mcap) found in " + ", ".join(map(str, paths)))
    single = len(found.files) == 1 and not Path(paths[0]).is_dir()
    if single:
        return [export_recording(found.files[0], out)]
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise Ros2Error(f"--ros2 {out}: exists and is not a folder")
    return [export_recording(f, out / f.stem) for f in found.files]
