"""The residual (calibrate/residual.py): invariant to the world frame, zero for the same
run, bounded per sample, on the common clock up to the horizon."""

from __future__ import annotations

import math

import numpy as np
import pytest

from climb.calibrate.residual import Track, clock, residual_vector, rms_m
from climb.calibrate.space import Objective

OBJ = Objective(horizon_s=2.0, sample_dt_s=0.1, cap_m=0.15, heading_arm_m=0.235)


def track(n=121, dt=1 / 60, v=0.05, yaw_rate=0.1, origin=(0.0, 0.0), yaw0=0.0, contact=None):
    t = np.arange(n) * dt
    yaw = yaw0 + yaw_rate * t
    c, s = math.cos(yaw0), math.sin(yaw0)
    local = np.stack([v * t, 0.01 * t], axis=1)
    robot = local @ np.array([[c, s], [-s, c]]) + origin
    sphere = (local * 0.5 + [0.2, -0.1]) @ np.array([[c, s], [-s, c]]) + origin
    return Track(t, robot, yaw, sphere, contact)


def test_the_same_run_in_another_world_frame_has_no_residual():
    a = track()
    b = track(origin=(3.0, -2.0), yaw0=2.5)
    r = residual_vector(a, b, OBJ)
    assert r.size == 21 * 5 and np.max(np.abs(r)) < 1e-12


def test_a_run_that_drifts_gives_its_drift_and_is_capped():
    a = track()
    b = Track(a.t_s, a.robot_xy + np.outer(a.t_s, [0.01, 0.0]), a.robot_yaw, a.sphere_xy, None)
    r = residual_vector(a, b, OBJ).reshape(-1, 5)
    assert r[-1, 0] == pytest.approx(0.15 * math.tanh(0.02 / 0.15))  # 1 cm/s for 2 s
    far = Track(a.t_s, a.robot_xy + 50.0, a.robot_yaw, a.sphere_xy + 50.0, None)
    assert np.max(np.abs(residual_vector(a, far, OBJ))) <= 0.15


def test_the_clock_ends_at_the_horizon_or_the_data():
    assert clock(track(), OBJ)[-1] == pytest.approx(2.0)
    assert clock(track(n=61), OBJ)[-1] == pytest.approx(1.0)


def test_a_shorter_simulation_holds_its_last_sample():
    a = track()
    r = residual_vector(a, track(n=60), OBJ)
    assert r.size == 21 * 5 and np.all(np.isfinite(r))


def test_contact_events_count_only_when_weighted():
    a = track(contact=np.ones(121, dtype=bool))
    b = track(contact=np.zeros(121, dtype=bool))
    assert rms_m([residual_vector(a, b, OBJ)]) == 0.0
    weighted = Objective(horizon_s=2.0, sample_dt_s=0.1, heading_arm_m=0.235, contact_weight_m=0.05)
    r = residual_vector(a, b, weighted)
    assert r.size == 21 * 6 and r[-21:].tolist() == [0.05] * 21
