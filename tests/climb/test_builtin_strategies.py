"""The built-in strategies (climb/strategies/builtin.py) on hand-made observations: the
paper's Fig. 7, the dwell, EdgeSteer on both sides; constructed from the config and
registered under their names."""

import pytest

from climb.strategies.builtin import Baseline, DwellFA, EdgeSteer, PaperFA
from climb.config import STRATEGIES, TrialConfig
from climb.geometry import RobotFrame
from climb.strategy import BUILTIN, Observation, load_strategy

V, L = 3.0, 0.47
CFG = TrialConfig()  # v = 3 rad/s, L = 0.47 m, dwell 0.5 s
assert (CFG.control.omega_rad_s, CFG.robot.length_m, CFG.control.dwell_s) == (V, L, 0.5)


def obs(t=0.0, s=0.3, p2=(0.1, -0.05), in_d2=False, missing=()):
    pts = {"p1": (-0.2, 0.15, 0.0), "p2": (p2[0], p2[1], 0.0) if p2 else None, "p3": (-0.2, -0.15, 0.0)}
    for m in missing:
        pts[m] = None
    return Observation(t_s=t, frame=RobotFrame((0, 0, 0), (0, 0, 0, 1)), com=(0, 0, 0.05), p1=pts["p1"],
                       p2=pts["p2"], p3=pts["p3"], p1_robot=None, p2_robot=p2, p3_robot=None, p_robot=(0, 0),
                       s_rad=None if missing else s, theta_rad=(), in_d2=in_d2, in_d1=False, tilt_rad=0.0,
                       sphere_robot=(0.1, -0.05, 0.05), sphere_contact=p2 is not None)


def test_fig7_branches():
    c = PaperFA(CFG)
    m1 = c.step(obs(s=0.3, p2=(0.1, -0.05), in_d2=False))
    assert (m1.motion, m1.c_right_rad_s, m1.c_left_rad_s) == (1, 0.0, -V)
    m2 = c.step(obs(s=0.3, p2=(0.1, -0.12), in_d2=True))
    assert (m2.motion, m2.c_right_rad_s, m2.c_left_rad_s) == (2, V, 0.0)
    m3 = c.step(obs(s=-0.01, p2=(0.1, -0.12), in_d2=True))
    assert (m3.motion, m3.c_right_rad_s, m3.c_left_rad_s) == (3, V, V)
    assert c.guard_fired == 0


def test_front_guard_fires_only_beyond_the_front_edge():
    c = PaperFA(CFG)
    g = c.step(obs(s=0.3, p2=(0.24, -0.05), in_d2=False))
    assert (g.motion, g.c_right_rad_s, g.c_left_rad_s) == (1, V, V) and c.guard_fired == 1
    c.step(obs(s=0.3, p2=(0.235, -0.05), in_d2=False))
    assert c.guard_fired == 1


@pytest.mark.parametrize("missing", [("p2",), ("p1",), ("p3",)])
def test_undefined_s_drives_forward_and_says_why(missing):
    cmd = PaperFA(CFG).step(obs(missing=missing))
    assert (cmd.motion, cmd.c_left_rad_s, cmd.c_right_rad_s) == (0, V, V)
    assert missing[0].upper() in cmd.reason


def test_baseline_always_drives_forward():
    c = Baseline(CFG)
    for o in (obs(), obs(s=-1.0), obs(missing=("p2",))):
        cmd = c.step(o)
        assert (cmd.c_left_rad_s, cmd.c_right_rad_s) == (V, V)


def test_dwell_holds_motion_1_2_switches_but_not_motion_3():
    c = DwellFA(CFG)
    assert c.step(obs(t=0.0, in_d2=False)).motion == 1
    assert c.step(obs(t=0.1, p2=(0.1, -0.12), in_d2=True)).motion == 1      # held
    assert c.step(obs(t=0.6, p2=(0.1, -0.12), in_d2=True)).motion == 2      # dwell passed
    assert c.step(obs(t=0.7, s=-0.1, p2=(0.1, -0.12), in_d2=True)).motion == 3  # immediately
    assert c.step(obs(t=0.8, in_d2=False)).motion == 3                      # held


def test_fa_is_stateless_as_written():
    c = PaperFA(CFG)
    seq = [c.step(obs(t=i * 0.01, p2=(0.1, -0.08 - 0.01 * (i % 2)), in_d2=bool(i % 2))).motion for i in range(6)]
    assert seq == [1, 2, 1, 2, 1, 2]  # chatters on the D2 boundary, exactly as Fig. 7 reads


def test_the_builtins_register_themselves_and_the_config_lists_them():
    from climb.strategies.robust import Robust

    classes = {"baseline": Baseline, "fa": PaperFA, "fa_dwell": DwellFA, "edge_steer": EdgeSteer,
               "robust": Robust}
    assert STRATEGIES == tuple(BUILTIN) == tuple(classes)
    for name, cls in classes.items():
        assert load_strategy(name).cls is cls
        assert BUILTIN[name] == f"{cls.__module__}:{cls.__name__}"



def steer_obs(t=0.0, p2=(0.1, -0.02), contact=True):
    return Observation(t_s=t, frame=RobotFrame((0, 0, 0), (0, 0, 0, 1)), com=(0, 0, 0.05),
                       p1=(-0.2, 0.15, 0), p2=(p2[0], p2[1], 0) if contact else None,
                       p3=(-0.2, -0.15, 0), p1_robot=(-0.2, 0.15),
                       p2_robot=p2 if contact else None, p3_robot=(-0.2, -0.15), p_robot=(0, 0),
                       s_rad=0.3, theta_rad=(), in_d2=False, in_d1=False, tilt_rad=0.1,
                       sphere_robot=(p2[0], p2[1], -0.04), sphere_contact=contact)


def test_builtins_take_their_parameters_from_the_config():
    cfg = TrialConfig().with_overrides({"control.omega_rad_s": 2.0, "control.dwell_s": 0.3})
    assert Baseline(cfg).v == 2.0
    assert PaperFA(cfg).half_length_m == pytest.approx(0.235)
    assert DwellFA(cfg).dwell_s == 0.3


def test_edge_steer_right_side_steers_then_drives_over():
    s = EdgeSteer(TrialConfig())
    c = s.step(steer_obs(0.0, (0.1, -0.02)))
    assert (c.motion, c.c_left_rad_s, c.c_right_rad_s) == (2, 0.5 * V, V)  # inner = left
    c = s.step(steer_obs(0.1, (0.1, -0.07)))
    assert (c.motion, c.c_left_rad_s, c.c_right_rad_s) == (3, V, V)


def test_edge_steer_mirrors_for_spheres_on_the_left():
    s = EdgeSteer(TrialConfig())
    c = s.step(steer_obs(0.0, (0.1, 0.02)))
    assert (c.motion, c.c_left_rad_s, c.c_right_rad_s) == (1, V, 0.5 * V)  # inner = right
    # small excursions past the centre line keep the side (hysteresis) ...
    assert s.step(steer_obs(0.1, (0.1, -0.02))).motion == 1
    # ... a clear crossing switches it
    c = s.step(steer_obs(0.2, (0.1, -0.04)))
    assert (c.motion, c.c_left_rad_s, c.c_right_rad_s) == (2, 0.5 * V, V)


def test_edge_steer_gives_up_steering_after_its_budget():
    s = EdgeSteer(TrialConfig())
    dt = 1 / 60
    motions = [s.step(steer_obs(k * dt, (0.05, -0.01))).motion for k in range(round(3.5 / dt))]
    first_over = motions.index(3)
    assert first_over == pytest.approx(3.0 / dt, abs=2) and set(motions[first_over:]) == {3}


def test_edge_steer_without_sphere_contact_drives_forward():
    c = EdgeSteer(TrialConfig()).step(steer_obs(contact=False))
    assert (c.motion, c.c_left_rad_s, c.c_right_rad_s) == (0, V, V)
