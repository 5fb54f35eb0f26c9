"""Controllers against the paper's Fig. 7, on hand-made observations."""

import pytest

from climb.config import ControlConfig
from climb.geometry import RobotFrame
from climb.record.control import Baseline, DwellFA, PaperFA, make_controller
from climb.record.sense import Observation

V, L = 3.0, 0.47


def obs(t=0.0, s=0.3, p2=(0.1, -0.05), in_d2=False, missing=()):
    pts = {"p1": (-0.2, 0.15, 0.0), "p2": (p2[0], p2[1], 0.0) if p2 else None, "p3": (-0.2, -0.15, 0.0)}
    for m in missing:
        pts[m] = None
    return Observation(t_s=t, frame=RobotFrame((0, 0, 0), (0, 0, 0, 1)), com=(0, 0, 0.05), p1=pts["p1"],
                       p2=pts["p2"], p3=pts["p3"], p1_robot=None, p2_robot=p2, p3_robot=None, p_robot=(0, 0),
                       s_rad=None if missing else s, theta_rad=(), in_d2=in_d2, in_d1=False, tilt_rad=0.0,
                       sphere_robot=(0.1, -0.05, 0.05), sphere_contact=p2 is not None)


def test_fig7_branches():
    c = PaperFA(V, L)
    m1 = c.step(obs(s=0.3, p2=(0.1, -0.05), in_d2=False))
    assert (m1.motion, m1.c_right_rad_s, m1.c_left_rad_s) == (1, 0.0, -V)
    m2 = c.step(obs(s=0.3, p2=(0.1, -0.12), in_d2=True))
    assert (m2.motion, m2.c_right_rad_s, m2.c_left_rad_s) == (2, V, 0.0)
    m3 = c.step(obs(s=-0.01, p2=(0.1, -0.12), in_d2=True))
    assert (m3.motion, m3.c_right_rad_s, m3.c_left_rad_s) == (3, V, V)
    assert c.guard_fired == 0


def test_front_guard_fires_only_beyond_the_front_edge():
    c = PaperFA(V, L)
    g = c.step(obs(s=0.3, p2=(0.24, -0.05), in_d2=False))
    assert (g.motion, g.c_right_rad_s, g.c_left_rad_s) == (1, V, V) and c.guard_fired == 1
    c.step(obs(s=0.3, p2=(0.235, -0.05), in_d2=False))
    assert c.guard_fired == 1


@pytest.mark.parametrize("missing", [("p2",), ("p1",), ("p3",)])
def test_undefined_s_drives_forward_and_says_why(missing):
    cmd = PaperFA(V, L).step(obs(missing=missing))
    assert (cmd.motion, cmd.c_left_rad_s, cmd.c_right_rad_s) == (0, V, V)
    assert missing[0].upper() in cmd.reason


def test_baseline_always_drives_forward():
    c = Baseline(V, L)
    for o in (obs(), obs(s=-1.0), obs(missing=("p2",))):
        cmd = c.step(o)
        assert (cmd.c_left_rad_s, cmd.c_right_rad_s) == (V, V)


def test_dwell_holds_motion_1_2_switches_but_not_motion_3():
    c = DwellFA(V, L, dwell_s=0.5)
    assert c.step(obs(t=0.0, in_d2=False)).motion == 1
    assert c.step(obs(t=0.1, p2=(0.1, -0.12), in_d2=True)).motion == 1      # held
    assert c.step(obs(t=0.6, p2=(0.1, -0.12), in_d2=True)).motion == 2      # dwell passed
    assert c.step(obs(t=0.7, s=-0.1, p2=(0.1, -0.12), in_d2=True)).motion == 3  # immediately
    assert c.step(obs(t=0.8, in_d2=False)).motion == 3                      # held


def test_fa_is_stateless_as_written():
    c = PaperFA(V, L)
    seq = [c.step(obs(t=i * 0.01, p2=(0.1, -0.08 - 0.01 * (i % 2)), in_d2=bool(i % 2))).motion for i in range(6)]
    assert seq == [1, 2, 1, 2, 1, 2]  # chatters on the D2 boundary, exactly as Fig. 7 reads


def test_factory():
    assert isinstance(make_controller(ControlConfig(strategy="fa"), L), PaperFA)
    assert isinstance(make_controller(ControlConfig(strategy="fa_dwell"), L), DwellFA)
    assert isinstance(make_controller(ControlConfig(strategy="baseline"), L), Baseline)
