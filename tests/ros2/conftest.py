"""Shared fixtures: one short real trial (recorded once per session) and bags written with
rosbags under other topic and frame names than ours (a "foreign" robot)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from climb.geometry import quat_rotate
from climb.ros2 import msgdefs
from climb.ros2.export import command_array, contacts_state, odometry

#: The foreign robot: names, and where its base_link sits above our robot frame O.
BASE_ABOVE_O_M = 0.05
STAMP_OFFSET_NS = 1_700_000_000 * 10**9  # wall-clock stamps, as a real robot writes them
RENAME = {"robot": "tracked_bot", "ground": "ground_plane", "sphere": "rock"}

FOREIGN_MAP = """\
world_frame = "odom"
strategy = "fa"
y0_m = -0.1425

[robot_pose]
topic = "/tracked_bot/odometry"

[obstacle_pose]
topic = "/tf"
parent = "odom"
child = "rock_link"

[robot_frame]
xyz_m = [0.0, 0.0, -0.05]
"""

FOREIGN_CONTACTS = """
[contacts]
topic = "/tracked_bot/bumper_states"
robot = ["tracked_bot::*"]
ground = ["ground_plane::*"]
obstacle = ["rock::*"]

[command]
topic = "/tracked_bot/cmd_vel"
"""

FOREIGN_SENSE = """
[sense]
contact_window = "last_step"
"""


@pytest.fixture(scope="session")
def trial(tmp_path_factory) -> Path:
    """A 3 s fa trial at the paper's y0, sensed with the last physics step's contacts only
    (so its /contacts hold everything its sensing read: an exact round trip)."""
    from climb.config import load_config
    from climb.record.runner import run_trial

    old = os.environ.get("CLIMB_RECORD_WRITER")
    os.environ["CLIMB_RECORD_WRITER"] = "inline"
    try:
        cfg = load_config(overrides={"duration_s": 3.0, "seed": 1, "control.strategy": "fa",
                                     "sense.contact_window": "last_step"})
        return run_trial(cfg, tmp_path_factory.mktemp("trial")).path
    finally:
        if old is None:
            os.environ.pop("CLIMB_RECORD_WRITER", None)
        else:
            os.environ["CLIMB_RECORD_WRITER"] = old


@pytest.fixture(scope="session")
def window_trial(tmp_path_factory) -> Path:
    """The same 3 s fa trial with the default sensing (sense.contact_window =
    control_period): its /contacts/window holds the earlier physics steps' ground contacts."""
    from climb.config import load_config
    from climb.record.runner import run_trial

    old = os.environ.get("CLIMB_RECORD_WRITER")
    os.environ["CLIMB_RECORD_WRITER"] = "inline"
    try:
        cfg = load_config(overrides={"duration_s": 3.0, "seed": 1, "control.strategy": "fa"})
        assert cfg.sense.contact_window == "control_period"
        return run_trial(cfg, tmp_path_factory.mktemp("window_trial")).path
    finally:
        if old is None:
            os.environ.pop("CLIMB_RECORD_WRITER", None)
        else:
            os.environ["CLIMB_RECORD_WRITER"] = old


def write_foreign_bag(rec_path: Path, out: Path, *, contacts: bool = True, bare: bool = False,
                      extra_topics: dict[str, str] | None = None) -> Path:
    """Our trial rewritten as a foreign robot's bag: Odometry of base_link (5 cm above O)
    in frame "odom" on /tracked_bot/odometry, the obstacle as /tf odom -> rock_link (with
    odom -> base_link beside it), contacts as Gazebo names them, commands as a Twist;
    stamps and log times on a wall clock. `bare`: return the .mcap file inside the folder."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    from climb.record.urdf import RobotGeometry
    from climb.config import TrialConfig
    from climb.trialfile import read_trial

    rec = read_trial(rec_path)
    store = msgdefs.typestore()
    T = store.types
    h = RobotGeometry.from_config(TrialConfig().robot).com_height_m
    r, sep = TrialConfig().robot.sprocket_radius_m, TrialConfig().robot.width_m / 2
    with Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        odom = w.add_connection("/tracked_bot/odometry", msgdefs.ODOMETRY, typestore=store)
        tf = w.add_connection("/tf", msgdefs.TF_MESSAGE, typestore=store)
        bump = w.add_connection("/tracked_bot/bumper_states", msgdefs.CONTACTS_STATE, typestore=store) \
            if contacts else None
        cmd = w.add_connection("/tracked_bot/cmd_vel", msgdefs.TWIST, typestore=store)
        extra = {t: w.add_connection(t, typ, typestore=store) for t, typ in (extra_topics or {}).items()}
        robot, sphere = rec.topic("/robot/state"), rec.topic("/sphere/state")
        for t_ns, m, s in zip(robot.log_time_ns, robot.decoded(), sphere.decoded()):
            t = t_ns + STAMP_OFFSET_NS
            o = tuple(m["pose"]["position"][k] for k in "xyz")
            q = tuple(m["pose"]["orientation"][k] for k in "xyzw")
            base = tuple(a + b for a, b in zip(o, quat_rotate(q, (0.0, 0.0, BASE_ABOVE_O_M))))
            com_off = quat_rotate(q, (0.0, 0.0, h - BASE_ABOVE_O_M))
            msg = odometry(store, t, "base_link", base, q,
                           tuple(m["linear_velocity_m_s"][k] for k in "xyz"),
                           tuple(m["angular_velocity_rad_s"][k] for k in "xyz"), com_off)
            msg.header.frame_id = "odom"
            w.write(odom, t, bytes(store.serialize_cdr(msg, msgdefs.ODOMETRY)))
            sp = s["pose"]
            tfs = []
            for child, pos, rot in (("base_link", base, q),
                                    ("rock_link", tuple(sp["position"][k] for k in "xyz"),
                                     tuple(sp["orientation"][k] for k in "xyzw"))):
                hdr = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](
                    sec=t // 10**9, nanosec=t % 10**9), frame_id="odom")
                tfs.append(T["geometry_msgs/msg/TransformStamped"](
                    header=hdr, child_frame_id=child, transform=T["geometry_msgs/msg/Transform"](
                        translation=T["geometry_msgs/msg/Vector3"](x=pos[0], y=pos[1], z=pos[2]),
                        rotation=T["geometry_msgs/msg/Quaternion"](x=rot[0], y=rot[1], z=rot[2], w=rot[3]))))
            w.write(tf, t, bytes(store.serialize_cdr(T[msgdefs.TF_MESSAGE](transforms=tfs), msgdefs.TF_MESSAGE)))
        if bump is not None:
            ct = rec.topic("/contacts")
            for t_ns, m in zip(ct.log_time_ns, ct.decoded()):
                for c in m["contacts"]:
                    c["body_a"], c["body_b"] = RENAME[c["body_a"]], RENAME[c["body_b"]]
                msg = contacts_state(store, t_ns + STAMP_OFFSET_NS, m)
                msg.header.frame_id = "odom"
                w.write(bump, t_ns + STAMP_OFFSET_NS, bytes(store.serialize_cdr(msg, msgdefs.CONTACTS_STATE)))
        cm = rec.topic("/command")
        for t_ns, m in zip(cm.log_time_ns, cm.decoded()):
            cl, cr = m["c_left_rad_s"], m["c_right_rad_s"]
            tw = T[msgdefs.TWIST](linear=T["geometry_msgs/msg/Vector3"](x=r * (cl + cr) / 2, y=0.0, z=0.0),
                                  angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=r * (cr - cl) / sep))
            w.write(cmd, t_ns + STAMP_OFFSET_NS, bytes(store.serialize_cdr(tw, msgdefs.TWIST)))
        for topic, conn in extra.items():
            msg = command_array(store, 1.0, 2.0)
            w.write(conn, STAMP_OFFSET_NS, bytes(store.serialize_cdr(msg, msgdefs.FLOAT64_ARRAY)))
    if bare:
        return next(out.glob("*.mcap"))
    return out


def write_map(path: Path, *, contacts: bool = True, extra: str = "") -> Path:
    text = FOREIGN_MAP + (FOREIGN_CONTACTS if contacts else "") + FOREIGN_SENSE + extra
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture(scope="session")
def foreign_bag(trial, tmp_path_factory) -> Path:
    return write_foreign_bag(trial, tmp_path_factory.mktemp("bags") / "foreign")


@pytest.fixture(scope="session")
def original_row(trial) -> dict:
    from climb.analyze.metrics import analyze_file
    return analyze_file(trial)


def assert_same_analysis(row: dict, orig: dict, step_s: float, *, contacts: bool = True) -> None:
    assert row["status"] == "ok", row["error"]
    assert row["outcome"] == orig["outcome"]
    assert row["failure_mode"] == orig["failure_mode"]
    assert row["n_steps"] == orig["n_steps"]
    assert abs(row["t_outcome_s"] - orig["t_outcome_s"]) <= step_s
    cols = ("t_enter_d2_s", "t_enter_d1_d2_s", "t_s_negative_s")
    if not contacts:
        assert all(row[c] is None for c in cols + ("min_s_rad",))
        return
    for c in cols:
        assert (row[c] is None) == (orig[c] is None), c
        if orig[c] is not None:
            assert abs(row[c] - orig[c]) <= step_s, c
    assert abs(row["min_s_rad"] - orig["min_s_rad"]) <= 1e-6
    assert np.isclose(row["max_tilt_rad"], orig["max_tilt_rad"], atol=1e-9)


def assert_same_sensing(bag_rec, rec, tol_rad: float = 1e-6) -> float:
    """Every control step's S within `tol_rad` (and defined at the same steps) and the
    same region flags in a bag's recomputed /stability as in the recording's own; returns
    the largest |S difference| (rad)."""
    a, b = bag_rec.topic("/stability").decoded(), rec.topic("/stability").decoded()
    assert len(a) == len(b)
    worst = 0.0
    for x, y in zip(a, b):
        assert (x["s_rad"] is None) == (y["s_rad"] is None), y["timestamp"]
        if x["s_rad"] is not None:
            worst = max(worst, abs(x["s_rad"] - y["s_rad"]))
        assert (x["in_d2"], x["in_d1_d2"]) == (y["in_d2"], y["in_d1_d2"]), y["timestamp"]
    assert worst <= tol_rad
    return worst
