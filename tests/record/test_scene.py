"""record/scene.py without physics: the end conditions on hand-made observations, and the
settling's placement of every obstacle (a recording world stub)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from climb.config import ObstacleConfig, TrialConfig
from climb.geometry import RobotFrame
from climb.record.scene import CLIMBED_HOLD_S, EndConditions, StartPerturbation, settle

LEVEL = (0.0, 0.0, 0.0, 1.0)
PERIOD_S = 1 / 60


def _obs(q=LEVEL, contact=False, left=True, right=True, sphere_robot=(1.0, 0.0, 0.05), loads=()):
    return SimpleNamespace(frame=RobotFrame((0.0, 0.0, 0.0), q), sphere_contact=contact,
                           left_on_ground=left, right_on_ground=right, sphere_robot=sphere_robot,
                           obstacle_loads_n=loads)


def _state(x, y=0.0, body="sphere", size=(0.1, 0.1, 0.1)):
    return (body, "sphere", size, (x, y, 0.05), LEVEL, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def test_tipped_over_beyond_sixty_degrees_from_the_ground_normal():
    end = EndConditions(TrialConfig(), PERIOD_S)
    def roll(deg):
        return (math.sin(math.radians(deg) / 2), 0.0, 0.0, math.cos(math.radians(deg) / 2))

    assert end.check(_obs(roll(59.0)), roll(59.0), [_state(0.2)]) is None
    assert end.check(_obs(roll(61.0)), roll(61.0), [_state(0.2)]) == "tipped_over"


def test_climbed_over_after_the_hold_time_with_the_sphere_behind_the_idler():
    cfg = TrialConfig()
    rc = cfg.robot
    behind = -rc.length_m / 2 - rc.sprocket_radius_m - 0.05 - 0.001
    end = EndConditions(cfg, PERIOD_S)
    steps = round(CLIMBED_HOLD_S / PERIOD_S)
    assert end.check(_obs(), LEVEL, [_state(0.2)]) is None  # t = 0: the sphere is in the path
    got = [end.check(_obs(), LEVEL, [_state(behind)]) for _ in range(steps)]
    assert got[:-1] == [None] * (steps - 1) and got[-1] == "climbed_over"
    # a contact with the sphere, or a crawler off the ground, restarts the hold
    end = EndConditions(cfg, PERIOD_S)
    for obs in (_obs(contact=True), _obs(left=False)):
        assert all(end.check(obs, LEVEL, [_state(behind)]) is None for _ in range(2 * steps))
    # just short of the idler: never
    end = EndConditions(cfg, PERIOD_S)
    assert all(end.check(_obs(), LEVEL, [_state(behind + 0.002)]) is None for _ in range(2 * steps))


def test_an_obstacle_out_of_the_path_at_the_start_does_not_count():
    cfg = TrialConfig(obstacles=(ObstacleConfig(radius_m=0.05), ObstacleConfig(radius_m=0.05, y_m=0.5)))
    rc = cfg.robot
    behind = -rc.length_m / 2 - rc.sprocket_radius_m - 0.06
    end = EndConditions(cfg, PERIOD_S)
    end.check(_obs(), LEVEL, [_state(0.2), _state(0.2, 0.6, "obstacle_1")])
    got = [end.check(_obs(), LEVEL, [_state(behind), _state(0.2, 0.6, "obstacle_1")]) for _ in range(60)]
    assert "climbed_over" in got


class _StubWorld:
    """Records what `settle` asks of an engine."""

    def __init__(self):
        self.calls = []

    def __getattr__(self, name):
        def call(*args):
            self.calls.append((name, args))
            return name
        return call


def test_settle_places_every_obstacle_relative_to_the_robot_and_drops_onto_the_highest():
    cfg = TrialConfig(obstacles=(ObstacleConfig(radius_m=0.05),
                                 ObstacleConfig(shape="box", length_m=0.1, width_m=0.1, height_m=0.2,
                                                x_m=-0.1, y_m=0.05, yaw_deg=30.0)))
    w = _StubWorld()
    settle(w, cfg, StartPerturbation(0.0, math.radians(90.0)))
    placed = [a for n, a in w.calls if n == "place_obstacle"]
    st = cfg.start
    # heading 90 deg: robot-frame (x, y) lands at world (-y, x)
    assert placed[0][:3] == pytest.approx((0, -st.y0_m, st.x0_m))
    assert placed[1][:3] == pytest.approx((1, -(st.y0_m + 0.05), st.x0_m - 0.1))
    assert placed[1][3] == pytest.approx(math.radians(120.0))
    robot = [a for n, a in w.calls if n == "place_robot"][0]
    assert robot[3] == pytest.approx(0.2 + 0.002)  # the box's top, under the footprint
    assert [a for n, a in w.calls if n == "release"] == [("hold_obstacle",), ("hold_obstacle",)]
    names = [n for n, _ in w.calls]
    assert names.index("release") > names.index("place_robot")


def _ride(end, xs, load=100.0):
    """`end.check` for one riding step per x (the sphere under the footprint, loaded)."""
    return [end.check(_obs(contact=True, sphere_robot=(x, 0.01, 0.05), loads=(("sphere", load),)),
                      LEVEL, [_state(x)]) for x in xs]


def test_riding_steady_fires_after_three_seconds_of_a_steady_ride():
    from climb.record.scene import RIDING_STEADY_S, RIDING_STEADY_TOL_M

    n = round(RIDING_STEADY_S / PERIOD_S) + 1  # the window holds both ends
    got = _ride(EndConditions(TrialConfig(), PERIOD_S), [0.01 + 0.5 * RIDING_STEADY_TOL_M * (k % 2) for k in range(n)])
    assert got[:-1] == [None] * (n - 1) and got[-1] == "riding_steady"
    # the sphere moving under the robot by more than the tolerance: no
    drift = [0.01 + 1.5 * RIDING_STEADY_TOL_M * k / n for k in range(2 * n)]
    assert set(_ride(EndConditions(TrialConfig(), PERIOD_S), drift)) == {None}
    # not carrying weight (the classifier's riding load), or off the footprint: no
    assert set(_ride(EndConditions(TrialConfig(), PERIOD_S), [0.01] * 2 * n, load=19.0)) == {None}
    assert set(_ride(EndConditions(TrialConfig(), PERIOD_S), [0.3] * 2 * n)) == {None}
    # a step off the ride restarts the window
    end = EndConditions(TrialConfig(), PERIOD_S)
    assert set(_ride(end, [0.01] * (n - 1))) == {None}
    assert end.check(_obs(), LEVEL, [_state(0.01)]) is None
    assert set(_ride(end, [0.01] * (n - 1))) == {None} and _ride(end, [0.01]) == ["riding_steady"]


def test_riding_steady_is_off_without_it_in_stop_rules_and_beyond_one_sphere_on_level_ground():
    n = 2 * round(3.0 / PERIOD_S)
    for cfg in (TrialConfig().with_overrides({"stop_rules": ""}),
                TrialConfig().with_overrides({"ground.slope_deg": 5.0}),
                TrialConfig(obstacles=(ObstacleConfig(radius_m=0.05), ObstacleConfig(radius_m=0.05, y_m=0.5)))):
        assert set(_ride(EndConditions(cfg, PERIOD_S), [0.01] * n)) == {None}


def test_the_riding_load_is_the_classifiers():
    from climb.analyze.classify import ClassifyConfig
    from climb.record.scene import RIDING_LOAD_N

    assert RIDING_LOAD_N == ClassifyConfig().riding_load_n
