"""Track-model validation (issue: each a test), the same acceptance in every engine
(pybullet, MuJoCo and ODE). See tests/record/validation.py for the set-ups, docs/engines.md for
the MuJoCo and ODE numbers."""

import math

import pytest

from climb.config import TrialConfig
from tests.record.validation import (belt_roll, flat_drive, friction_slide, obstacle_slide, skid_steer,
                                     track_gauge_m)
from tests.conftest import ENGINES

pytestmark = pytest.mark.slow

V = 3.0
HEADINGS = (0.0, 30.0, 45.0, 90.0)


@pytest.fixture(scope="module", params=ENGINES)
def cfg(request):
    return TrialConfig().with_overrides({"physics.engine": request.param})


def test_straight_speed_is_omega_r_within_3_percent(cfg):
    expected = V * cfg.robot.sprocket_radius_m
    for heading in (0.0, 45.0):
        m = flat_drive(cfg, V, V, heading)
        assert m.forward_m_s == pytest.approx(expected, rel=0.03)
        assert abs(math.degrees(m.yaw_rate_rad_s)) < 0.5
        assert abs(m.lateral_m_s) < 0.01 * expected + 1e-3


@pytest.mark.parametrize("c_right, c_left", [(V, 0.0), (0.0, -V), (V, -V)])
def test_skid_steer_turns_like_the_model_at_every_heading(cfg, c_right, c_left):
    r, gauge = cfg.robot.sprocket_radius_m, track_gauge_m(cfg)
    ref = skid_steer(c_left, c_right, r, gauge)
    runs = [flat_drive(cfg, c_left, c_right, h) for h in HEADINGS]
    rates = [m.yaw_rate_rad_s for m in runs]
    # Same direction as the kinematic model, a physical fraction of its no-slip rate.
    for m in runs:
        assert math.copysign(1, m.yaw_rate_rad_s) == math.copysign(1, ref.yaw_rate_rad_s)
        assert 0.25 * abs(ref.yaw_rate_rad_s) < abs(m.yaw_rate_rad_s) <= 1.02 * abs(ref.yaw_rate_rad_s)
    # The same command turns the robot the same way whatever its heading in the world.
    mean = sum(rates) / len(rates)
    assert max(abs(x - mean) for x in rates) < 0.2 * abs(mean)
    # Turning centre: on the model's side, and each track moves over the ground no faster
    # than commanded (slip >= 0 for a driven track; a braked track skids forward, never backward).
    for m in runs:
        v_left = m.forward_m_s - m.yaw_rate_rad_s * gauge / 2
        v_right = m.forward_m_s + m.yaw_rate_rad_s * gauge / 2
        for v_ground, c in ((v_left, c_left), (v_right, c_right)):
            if c != 0:
                slip = 1 - v_ground / (c * r)
                assert -0.05 <= slip <= 0.8, (m, slip)
            else:
                assert abs(v_ground) < 0.5 * V * r, m
        if ref.icr_y_m == 0:
            assert abs(m.icr_y_m) < 0.25 * gauge
        else:
            assert math.copysign(1, m.icr_y_m) == math.copysign(1, ref.icr_y_m)
            assert abs(m.icr_y_m) >= 0.9 * abs(ref.icr_y_m)


def test_cone_friction_artefact_makes_turning_heading_dependent():
    """Why `physics.friction_model` defaults to pyramid: with pybullet's implicit cone the
    same pivot command turns at very different rates depending on the world heading
    (pybullet only: MuJoCo's belt contacts use frames aligned with the track)."""
    cone = TrialConfig().with_overrides({"physics.friction_model": "cone", "robot.lateral_friction_ratio": 1.0})
    rates = [abs(flat_drive(cone, 0.0, V, h).yaw_rate_rad_s) for h in (0.0, 30.0)]
    assert rates[1] > 3 * rates[0]


@pytest.mark.parametrize("side", ["left", "right"])
def test_sphere_under_running_belt_rolls_without_slip(cfg, side):
    roll = belt_roll(cfg, V, side=side)
    assert roll.center_speed_m_s == pytest.approx(roll.predicted_center_m_s, rel=0.03)
    assert roll.spin_rad_s == pytest.approx(roll.predicted_spin_rad_s, rel=0.03)


def test_mujoco_turning_does_not_depend_on_the_heading_in_either_cone():
    """MuJoCo's belt-ground contact frames follow the belt (capsule axes), so pyramidal and
    elliptic cones alike turn at the same rate at every heading (spread < 1 %)."""
    for model in ("pyramid", "cone"):
        c = TrialConfig().with_overrides({"physics.engine": "mujoco", "physics.friction_model": model})
        rates = [flat_drive(c, 0.0, V, h).yaw_rate_rad_s for h in (0.0, 30.0)]
        assert rates[0] > 0 and rates[1] == pytest.approx(rates[0], rel=0.01)


@pytest.mark.parametrize("direction", ["longitudinal", "lateral"])
def test_every_robot_ground_contact_gets_the_configured_coefficient(cfg, direction):
    """Bullet multiplies the two coefficients, MuJoCo's explicit pairs carry the product,
    ODE takes Gazebo's minimum (0.85 with the default ground 1.0): in all three the braked
    robot holds at 0.9 x (0.85 m g, laterally x k) and slides at 1.1 x."""
    assert friction_slide(cfg, direction, 0.9).displacement_m < 0.03
    assert friction_slide(cfg, direction, 1.1).displacement_m > 0.15


@pytest.mark.parametrize("direction", ["longitudinal", "lateral"])
def test_belt_against_an_obstacle_is_isotropic(cfg, direction):
    """The belt's lateral ratio k acts against the ground only: on a fixed box the braked
    robot holds at 0.9 x robot.friction x obstacle friction x m g and slides at 1.1 x, along
    and across its tracks alike, in both engines (before the fix pybullet's per-link
    anisotropy made the belt slide sideways at 0.9, at half the limit)."""
    assert obstacle_slide(cfg, direction, 0.9).displacement_m < 0.03
    assert obstacle_slide(cfg, direction, 1.1).displacement_m > 0.15


def test_belt_contacts_with_obstacles_keep_the_belt_link_names(cfg):
    """Sensing (P2) counts the belt's obstacle contacts as "left_belt" / "right_belt", also
    in pybullet, where they come from the belt's isotropic twin link."""
    from climb.record.engines import make_world

    with make_world(cfg) as w:
        w.place_obstacle(0, 0.0, cfg.robot.width_m / 8, 0.0)
        w.place_robot(0.0, 0.0, 0.0, 2 * cfg.sphere.radius_m - cfg.robot.grouser_height_m + 1e-4)
        hold = w.hold_robot_vertical()
        for _ in range(120):
            w.step()
        links = {c.link_a for c in w.contacts() if c.body_b == "sphere" and c.normal_force_n > 0}
        w.release(hold)
    assert links == {"left_belt"}


def test_pybullet_soft_contacts_sink_the_sphere_as_far_as_the_spring_says():
    """pybullet.contact_stiffness_n_m (issue 16): the sphere under the robot's weight sinks
    about load / k (3e5 N/m, the default: 0.70 mm, near MuJoCo's 0.74 mm at its base
    softness) and still rolls under the running belt without slip; 0 is Bullet's rigid contact."""
    rigid = belt_roll(TrialConfig().with_overrides({"pybullet.contact_stiffness_n_m": 0.0}), V)
    soft = belt_roll(TrialConfig(), V)
    assert rigid.max_penetration_m < 0.2e-3 and 0.5e-3 < soft.max_penetration_m < 1.0e-3
    assert soft.center_speed_m_s == pytest.approx(soft.predicted_center_m_s, rel=0.03)
