"""The pure conversion pieces: frames, contacts, commands, poses (no bag files)."""

from __future__ import annotations

import math
from types import SimpleNamespace as NS

import pytest

from climb.errors import Ros2Error
from climb.ros2 import msgdefs
from climb.ros2.bagmap import map_from_dict
from climb.ros2.convert import (command_samples, contact_sets, our_frame, pose_samples,
                                rpy_quat)

BASE = {"robot_pose": {"topic": "/odom"}, "obstacle_pose": {"topic": "/rock"}}


def _map(**extra):
    return map_from_dict({**BASE, **extra})


def _v(x, y, z):
    return NS(x=x, y=y, z=z)


def _stamp(t_ns):
    return NS(sec=t_ns // 10**9, nanosec=t_ns % 10**9)


def test_our_frame_from_a_rotated_shifted_child_frame():
    # the child frame sits 5 cm above O and is turned 90 deg about z against it
    q_child = rpy_quat(0.0, 0.0, math.pi / 2)
    origin, q = our_frame((1.0, 2.0, 0.15), q_child, (0.0, 0.0, -0.05), rpy_quat(0.0, 0.0, -math.pi / 2))
    assert origin == pytest.approx((1.0, 2.0, 0.10))
    assert q == pytest.approx((0.0, 0.0, 0.0, 1.0), abs=1e-12)
    origin, _ = our_frame((0.0, 0.0, 0.0), q_child, (0.1, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    assert origin == pytest.approx((0.0, 0.1, 0.0), abs=1e-12)  # child x is world y


def test_contacts_normal_force_friction_and_unmapped_names():
    m = _map(contacts={"topic": "/b", "robot": ["bot::*"], "ground": "floor::*", "obstacle": ["rock::*"]})
    state = NS(collision1_name="bot::left::c", collision2_name="floor::link::c",
               wrenches=[NS(force=_v(3.0, 0.0, 10.0))], contact_positions=[_v(0.1, 0.2, 0.0)],
               contact_normals=[_v(0.0, 0.0, 1.0)], depths=[0.001])
    wall = NS(collision1_name="bot::left::c", collision2_name="wall::c", wrenches=[NS(force=_v(1, 0, 0))],
              contact_positions=[_v(0, 0, 0)], contact_normals=[_v(1, 0, 0)], depths=[0.0])
    msg = NS(header=NS(frame_id="world", stamp=_stamp(5)), states=[state, wall])
    sets, dropped = contact_sets([(7, msg)], m, "bag")
    assert dropped == 1 and sets[0].t_ns == 5
    (c,) = sets[0].contacts
    assert (c.body_a, c.body_b) == ("robot", "ground")
    assert c.normal_force_n == pytest.approx(10.0) and c.friction_1_n == pytest.approx(3.0)
    assert c.friction_1_dir == pytest.approx((1.0, 0.0, 0.0)) and c.distance_m == -0.001
    logged = _map(time="log", contacts={"topic": "/b", "robot": ["bot::*"], "ground": ["floor::*"],
                                        "obstacle": ["rock::*"]})
    assert contact_sets([(7, msg)], logged, "bag")[0][0].t_ns == 7


def test_contacts_in_another_frame_are_refused():
    m = _map(contacts={"topic": "/b", "robot": ["r*"], "ground": ["g*"], "obstacle": ["o*"]})
    msg = NS(header=NS(frame_id="base_link", stamp=_stamp(0)), states=[])
    with pytest.raises(Ros2Error, match="in frame 'base_link', not the world_frame 'world'"):
        contact_sets([(0, msg)], m, "bag")


def test_twist_commands_become_track_speeds():
    m = _map(command={"topic": "/cmd", "track_separation_m": 0.2}, robot={"sprocket_radius_m": 0.03})
    tw = NS(linear=_v(0.1, 0, 0), angular=_v(0, 0, 0.5))
    ((t, cl, cr),) = command_samples([(9, tw)], msgdefs.TWIST, m, "bag")
    assert t == 9 and cl == pytest.approx((0.1 - 0.05) / 0.03) and cr == pytest.approx((0.1 + 0.05) / 0.03)
    arr = NS(data=[1.5])
    with pytest.raises(Ros2Error, match="holds 1 value"):
        command_samples([(0, arr)], msgdefs.FLOAT64_ARRAY, _map(command={"topic": "/cmd"}), "bag")


def _tf(t_ns, parent, child, x):
    return NS(transforms=[NS(header=NS(frame_id=parent, stamp=_stamp(t_ns)), child_frame_id=child,
                             transform=NS(translation=_v(x, 0, 0), rotation=NS(x=0, y=0, z=0, w=1)))])


def test_tf_poses_match_frames_with_or_without_slashes_and_use_stamps_or_log_times():
    src = {"topic": "/tf", "parent": "odom", "child": "rock"}
    msgs = [(100, _tf(2, "/odom", "rock", 0.5)), (50, _tf(1, "odom", "/rock", 0.25)),
            (70, _tf(3, "odom", "other", 9.0))]
    m = map_from_dict({**BASE, "world_frame": "odom", "obstacle_pose": src})
    got = pose_samples(msgs, m.obstacle_pose, msgdefs.TF_MESSAGE, m, "obstacle_pose", "bag")
    assert [(s.t_ns, s.position[0]) for s in got] == [(1, 0.25), (2, 0.5)]
    m = map_from_dict({**BASE, "world_frame": "odom", "obstacle_pose": src, "time": "log"})
    got = pose_samples(msgs, m.obstacle_pose, msgdefs.TF_MESSAGE, m, "obstacle_pose", "bag")
    assert [s.t_ns for s in got] == [50, 100]


def test_odometry_twist_is_turned_into_the_world_frame():
    m = _map()
    q = rpy_quat(0.0, 0.0, math.pi / 2)
    odom = NS(header=NS(frame_id="world", stamp=_stamp(0)),
              pose=NS(pose=NS(position=_v(0, 0, 0), orientation=NS(x=q[0], y=q[1], z=q[2], w=q[3]))),
              twist=NS(twist=NS(linear=_v(1.0, 0, 0), angular=_v(0, 0, 0.3))))
    (s,) = pose_samples([(0, odom)], m.robot_pose, msgdefs.ODOMETRY, m, "robot_pose", "bag")
    assert s.linear == pytest.approx((0.0, 1.0, 0.0), abs=1e-12)  # forward in the child frame = world +y
    assert s.angular == pytest.approx((0.0, 0.0, 0.3))
    bad = NS(header=NS(frame_id="map", stamp=_stamp(0)), pose=odom.pose, twist=odom.twist)
    with pytest.raises(Ros2Error, match="set world_frame = \"map\""):
        pose_samples([(0, bad)], m.robot_pose, msgdefs.ODOMETRY, m, "robot_pose", "bag")


def _odom(t_ns, x, z):
    return NS(header=NS(frame_id="world", stamp=_stamp(t_ns)),
              pose=NS(pose=NS(position=_v(x, 0.0, z), orientation=NS(x=0.0, y=0.0, z=0.0, w=1.0))),
              twist=NS(twist=NS(linear=_v(0, 0, 0), angular=_v(0, 0, 0))))


def _contact(a, b, pos, force):
    return NS(collision1_name=a, collision2_name=b, wrenches=[NS(force=_v(0, 0, force))],
              contact_positions=[_v(*pos)], contact_normals=[_v(0, 0, 1)], depths=[0.0])


@pytest.mark.parametrize("window, defined", [("control_period", True), ("last_step", False)])
def test_a_bumper_faster_than_the_poses_fills_the_contact_window(window, defined):
    """Contacts at twice the pose rate: with sense.contact_window = control_period the
    ground contacts of the message between two poses count (as the recorder's own window)."""
    import orjson

    from climb.ros2.convert import to_recording

    m = map_from_dict({**BASE, "contacts": {"topic": "/b", "robot": ["bot::*"], "ground": ["floor::*"],
                                            "obstacle": ["rock::*"]},
                       "sense": {"ground_points": "crawler_mean", "contact_window": window}})
    left = _contact("bot::left", "floor::g", (-0.1, 0.1, 0.0), 50.0)
    right = _contact("bot::right", "floor::g", (-0.1, -0.1, 0.0), 50.0)
    rock = _contact("bot::right", "rock::s", (0.2, -0.1, 0.05), 30.0)
    cs = lambda t, *st: (t, NS(header=NS(frame_id="world", stamp=_stamp(t)), states=list(st)))  # noqa: E731
    msgs = {"/odom": [(0, _odom(0, 0.0, 0.0)), (10_000_000, _odom(10_000_000, 0.0, 0.0))],
            "/rock": [(0, _odom(0, 0.3, 0.05))],
            "/b": [cs(0, left, right, rock), cs(5_000_000, left, rock), cs(10_000_000, right, rock)]}
    types = {"robot_pose": msgdefs.ODOMETRY, "obstacle_pose": msgdefs.ODOMETRY, "contacts": msgdefs.CONTACTS_STATE}
    conv = to_recording("bag", msgs, types, m)
    stab = [orjson.loads(d) for d in conv.recording.topic("/stability").data]
    assert [s["s_rad"] is not None for s in stab] == [True, defined]
    cmd = [orjson.loads(d) for d in conv.recording.topic("/command").data]
    assert (cmd[1]["motion"] != 0) == defined  # Fig. 7's case: 0 when S is undefined
    assert conv.recording.topic("/contacts").data[1].count(b"normal_force_n") == 2  # the latest message only
