"""Rolling resistance (record/rolling.py): one field, the same deceleration in every engine."""

from __future__ import annotations

import math

import pytest

from climb.config import ObstacleConfig, TrialConfig
from climb.record.rolling import couple, rolling_bodies, rolling_deceleration_m_s2
from tests.record.validation import free_roll

UP = (0.0, 0.0, 1.0)


def test_the_couple_opposes_rolling_with_rho_n():
    tau = couple(0.005, 20.0, (0.0, 6.0, 0.0), UP, 1e-3, 1 / 240)
    assert tau == pytest.approx((0.0, -0.1, 0.0))  # rho N = 0.1 N m against the rotation


def test_the_couple_ignores_spin_about_the_normal():
    assert couple(0.005, 20.0, (0.0, 0.0, 9.0), UP, 1e-3, 1 / 240) == (0.0, 0.0, 0.0)
    tau = couple(0.005, 20.0, (3.0, 0.0, 9.0), UP, 1e-3, 1 / 240)
    assert tau[2] == 0.0 and tau[0] == pytest.approx(-0.1)


def test_the_couple_never_reverses_a_slow_rotation():
    """Capped at I w / dt: it stops the rotation within a step, it does not turn it back."""
    dt, inertia = 1 / 240, 1e-3
    tau = couple(0.005, 200.0, (0.0, 0.01, 0.0), UP, inertia, dt)
    assert tau[1] == pytest.approx(-inertia * 0.01 / dt)
    assert abs(tau[1]) < 0.005 * 200.0


def test_no_couple_without_ground_contact_or_rotation():
    assert couple(0.005, 0.0, (0.0, 6.0, 0.0), UP, 1e-3, 1 / 240) == (0.0, 0.0, 0.0)
    assert couple(0.005, 20.0, (0.0, 0.0, 0.0), UP, 1e-3, 1 / 240) == (0.0, 0.0, 0.0)


def test_the_default_has_no_rolling_body():
    """At the default 0 the worlds do nothing new: every default recording stays as it was."""
    assert rolling_bodies(TrialConfig()) == ()
    cfg = TrialConfig().with_overrides({"sphere.rolling_friction": 0.003})
    (body,) = rolling_bodies(cfg)
    assert body.index == 0 and body.rho_m == 0.003


def test_rolling_deceleration_of_the_shapes():
    sphere = ObstacleConfig(shape="sphere", radius_m=0.05, rolling_friction=0.005)
    log = ObstacleConfig(shape="cylinder", radius_m=0.05, length_m=0.3, rolling_friction=0.005)
    assert rolling_deceleration_m_s2(sphere) == pytest.approx(5 / 7 * 9.81 * 0.1)
    assert rolling_deceleration_m_s2(log) == pytest.approx(2 / 3 * 9.81 * 0.1)


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["pybullet", "mujoco", "ode"])
@pytest.mark.parametrize("rho_m", [0.002, 0.005])
def test_a_rolled_sphere_decelerates_at_the_same_rate_in_every_engine(engine, rho_m):
    """The rig (tests/record/validation.py `free_roll`): within 5 % of 5/7 g rho / R in each
    engine, and at rest afterwards (benchmarks/rolling_validation.py prints the table)."""
    cfg = TrialConfig().with_overrides({"physics.engine": engine, "sphere.rolling_friction": rho_m})
    r = free_roll(cfg, speed_m_s=0.3)
    assert r.ratio == pytest.approx(1.0, abs=0.05)
    assert r.stopped_after_s == pytest.approx(0.3 / r.predicted_m_s2, rel=0.1)
    assert r.final_speed_m_s < 1e-3


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["pybullet", "mujoco", "ode"])
def test_without_rolling_resistance_the_sphere_keeps_rolling(engine):
    r = free_roll(TrialConfig().with_overrides({"physics.engine": engine}), speed_m_s=0.3, run_s=1.0)
    assert r.deceleration_m_s2 < 0.01 and math.isinf(r.stopped_after_s)
