"""The hot-path message builders write exactly what the dataclasses encode to."""

from climb.geometry import quat_to_rpy
from climb.record import messages_out as mo
from climb.strategy import Command as Cmd
from climb.record.sense import RawContact, observe
from climb.schemas.messages import (BodyState, Command, ContactPoint, Contacts, ContactWindow, GroundContact,
                                    PhysicsStepContacts, Pose, Quaternion, Stability, Time, Vector2, Vector3,
                                    encode)

T_NS = 1_234_567_891
Q = (0.01, -0.02, 0.1, 0.9947)
CONTACTS = [RawContact("robot", "left_belt", "ground", "base", (-0.2, 0.1, 0.0), (0, 0, 1), -1e-4, 30.0, 1.5,
                       (1, 0, 0), -0.5, (0, 1, 0)),
            RawContact("robot", "right_belt", "sphere", "base", (0.2, -0.12, 0.1), (0, 0, -1), 0.0, 8.0, 0.0,
                       (1, 0, 0), 0.0, (0, 1, 0)),
            RawContact("robot", "right_belt", "ground", "base", (-0.2, -0.1, 0.0), (0, 0, 1), 0.0, 20.0, 0.0,
                       (1, 0, 0), 0.0, (0, 1, 0))]
OBS = observe(T_NS * 1e-9, CONTACTS, (0.0, 0.0, 0.0475), Q, (0.2, -0.12, 0.05), com_height_m=0.0475,
              length_m=0.47, width_m=0.33, region_b_m=0.0825)


def v3(p):
    return None if p is None else Vector3(*p)


def v2(p):
    return None if p is None else Vector2(*p)


def test_body_state():
    got = mo.body_state(T_NS, "robot", (1, 2, 3), Q, (0.1, 0, 0), (0, 0, 0.2))
    r, p, y = quat_to_rpy(Q)
    assert got == encode(BodyState(Time.from_ns(T_NS), "robot", "world", Pose(Vector3(1, 2, 3), Quaternion(*Q)),
                                   Vector3(0.1, 0, 0), Vector3(0, 0, 0.2), r, p, y))


def test_contacts():
    got = mo.contacts_msg(T_NS, CONTACTS, OBS)
    pts = [ContactPoint(c.body_a, c.link_a, c.body_b, c.link_b, Vector3(*c.position_on_b),
                        Vector3(*OBS.frame.to_robot(c.position_on_b)), Vector3(*c.normal_on_b), c.normal_force_n,
                        c.friction_1_n, Vector3(*c.friction_1_dir), c.friction_2_n, Vector3(*c.friction_2_dir),
                        c.distance_m) for c in CONTACTS]
    assert got == encode(Contacts(Time.from_ns(T_NS), pts))


def test_contact_window():
    ground = [c for c in CONTACTS if c.body_b == "ground"]
    steps = [(T_NS - 12_500_000, ground), (T_NS - 8_333_334, []), (T_NS - 4_166_667, ground[:1])]
    got = mo.contact_window_msg(T_NS, steps)
    want = ContactWindow(Time.from_ns(T_NS), [
        PhysicsStepContacts(Time.from_ns(t), [GroundContact(c.link_a, Vector3(*c.position_on_b),
                                                            Vector3(*c.normal_on_b), c.normal_force_n) for c in cs])
        for t, cs in steps])
    assert got == encode(want)
    assert [len(s["contacts"]) for s in got["steps"]] == [2, 0, 1]


def test_stability():
    got = mo.stability_msg(T_NS, OBS)
    assert OBS.s_rad is not None and len(OBS.theta_rad) == 3
    assert got == encode(Stability(Time.from_ns(T_NS), OBS.s_rad, list(OBS.theta_rad), v3(OBS.p1), v3(OBS.p2),
                                   v3(OBS.p3), v3(OBS.com), v2(OBS.p1_robot), v2(OBS.p2_robot), v2(OBS.p3_robot),
                                   v2(OBS.p_robot), OBS.in_d2, OBS.in_d1, OBS.in_d1_d2))


def test_command():
    c = Cmd(2, 0.0, 3.0, "in D2")
    assert mo.command_msg(T_NS, "fa", c) == encode(Command(Time.from_ns(T_NS), "fa", 2, 0.0, 3.0, "in D2"))
