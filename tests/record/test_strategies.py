"""The built-in strategies behind climb.strategy: constructed from the config; EdgeSteer's
decisions on hand-made observations (both sides)."""

from __future__ import annotations

import pytest

from climb.config import TrialConfig
from climb.geometry import RobotFrame
from climb.record import control
from climb.record.sense import Observation
from climb.record.strategies import Baseline, DwellFA, EdgeSteer, PaperFA

V = 3.0


def obs(t=0.0, p2=(0.1, -0.02), contact=True):
    return Observation(t_s=t, frame=RobotFrame((0, 0, 0), (0, 0, 0, 1)), com=(0, 0, 0.05),
                       p1=(-0.2, 0.15, 0), p2=(p2[0], p2[1], 0) if contact else None,
                       p3=(-0.2, -0.15, 0), p1_robot=(-0.2, 0.15),
                       p2_robot=p2 if contact else None, p3_robot=(-0.2, -0.15), p_robot=(0, 0),
                       s_rad=0.3, theta_rad=(), in_d2=False, in_d1=False, tilt_rad=0.1,
                       sphere_robot=(p2[0], p2[1], -0.04), sphere_contact=contact)


def test_builtins_take_their_parameters_from_the_config():
    cfg = TrialConfig().with_overrides({"control.omega_rad_s": 2.0, "control.dwell_s": 0.3})
    assert isinstance(Baseline(cfg), control.Baseline) and Baseline(cfg).v == 2.0
    assert PaperFA(cfg).half_length_m == pytest.approx(0.235)
    assert DwellFA(cfg).dwell_s == 0.3


def test_edge_steer_right_side_steers_then_drives_over():
    s = EdgeSteer(TrialConfig())
    c = s.step(obs(0.0, (0.1, -0.02)))
    assert (c.motion, c.c_left_rad_s, c.c_right_rad_s) == (2, 0.5 * V, V)  # inner = left
    c = s.step(obs(0.1, (0.1, -0.07)))
    assert (c.motion, c.c_left_rad_s, c.c_right_rad_s) == (3, V, V)


def test_edge_steer_mirrors_for_spheres_on_the_left():
    s = EdgeSteer(TrialConfig())
    c = s.step(obs(0.0, (0.1, 0.02)))
    assert (c.motion, c.c_left_rad_s, c.c_right_rad_s) == (1, V, 0.5 * V)  # inner = right
    # small excursions past the centre line keep the side (hysteresis) ...
    assert s.step(obs(0.1, (0.1, -0.02))).motion == 1
    # ... a clear crossing switches it
    c = s.step(obs(0.2, (0.1, -0.04)))
    assert (c.motion, c.c_left_rad_s, c.c_right_rad_s) == (2, 0.5 * V, V)


def test_edge_steer_gives_up_steering_after_its_budget():
    s = EdgeSteer(TrialConfig())
    dt = 1 / 60
    motions = [s.step(obs(k * dt, (0.05, -0.01))).motion for k in range(round(3.5 / dt))]
    first_over = motions.index(3)
    assert first_over == pytest.approx(3.0 / dt, abs=2) and set(motions[first_over:]) == {3}


def test_edge_steer_without_sphere_contact_drives_forward():
    c = EdgeSteer(TrialConfig()).step(obs(contact=False))
    assert (c.motion, c.c_left_rad_s, c.c_right_rad_s) == (0, V, V)
