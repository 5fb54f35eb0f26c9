"""Outcome labels from poses alone: each outcome, each failure mode, and the borders,
in the paper's world (one sphere on level ground) and in a scenario (the same trial on a
10 deg slope with a box beside the path): one classifier gives both the same label."""

import math

import numpy as np
import pytest

from climb.analyze.classify import ClassifyConfig, ObstacleTrack, classify, quat_mul_rows, rotate, rotate_inverse
from climb.analyze.metrics import analyze_file
from climb.geometry import ground_quat
from climb.testing import SCENARIOS, rpy_to_quat, scenario, write_trial

EXPECTED = {"climbed": ("climbed", None), "tipped": ("tipped", None),
            "slid_sideways": ("slid", "slid_sideways"), "riding_sphere": ("slid", "riding_sphere"),
            "sphere_ahead": ("slid", "sphere_ahead"), "stalled": ("slid", "stalled"),
            "carried_back": ("carried_back", None)}
WORLDS = ("paper", "scenario")
SLOPE_DEG = 10.0


def _trial(kind, **kw):
    """A synthetic trial of `kind`; "carried_back" is the climb with robot and sphere both
    carried 0.5 m backward (the sphere ends behind the robot, the robot behind its start)."""
    if kind != "carried_back":
        return scenario(kind, **kw)
    tr = scenario("climbed", **kw)
    yaw = tr.robot_rpy[0, 2]
    back = np.clip((tr.t_s - 3.0) / 3.0, 0.0, 1.0) * 0.5
    shift = np.column_stack([-back * math.cos(yaw), -back * math.sin(yaw), np.zeros(tr.n)])
    tr.robot_xyz = tr.robot_xyz + shift
    tr.sphere_xyz = tr.sphere_xyz + shift
    return tr


def _classify(trial, *, complete=True, final_load_n=None, cfg=ClassifyConfig(), world="paper"):
    q = np.array([rpy_to_quat(*r) for r in trial.robot_rpy])
    load = float(np.median(trial.sphere_load_n[-31:])) if final_load_n is None else final_load_n
    rxyz = trial.robot_xyz
    obstacles = [ObstacleTrack.sphere(trial.sphere_xyz, trial.config.sphere.radius_m, load)]
    slope = 0.0
    if world == "scenario":  # a box 1 m to the robot's left (off the path), all on a slope
        n, yaw = trial.n, trial.robot_rpy[0, 2]
        box = rxyz[:1] + np.array([[-math.sin(yaw), math.cos(yaw), 0.0]])
        box = np.tile(box, (n, 1))
        box[:, 2] = 0.05
        obstacles.append(ObstacleTrack("obstacle_1", "box", (0.1, 0.1, 0.1), box,
                                       np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)), 0.0))
        g = np.tile(ground_quat(SLOPE_DEG), (n, 1))
        rxyz, q, slope = rotate(g, rxyz), quat_mul_rows(g, q), SLOPE_DEG
        obstacles = [ObstacleTrack(o.body, o.shape, o.size_m, rotate(g, o.xyz), quat_mul_rows(g, o.q),
                                   o.final_load_n) for o in obstacles]
    return classify(trial.t_s, rxyz, q, obstacles, length_m=trial.config.robot.length_m,
                    width_m=trial.config.robot.width_m, slope_deg=slope, complete=complete, cfg=cfg)


@pytest.mark.parametrize("world", WORLDS)
@pytest.mark.parametrize("kind", [*SCENARIOS, "carried_back"])
def test_each_outcome_gets_its_label_in_every_world(kind, world):
    out = _classify(_trial(kind), world=world)
    assert (out.outcome, out.failure_mode) == EXPECTED[kind], out.reason
    assert out.obstacle == ("sphere" if out.outcome == "slid" else None)


@pytest.mark.parametrize("world", WORLDS)
def test_both_worlds_give_the_same_times(world):
    """Up to one sample (60 Hz): rounding on the slope may move a threshold crossing."""
    for kind in (*SCENARIOS, "carried_back"):
        ref = _classify(_trial(kind))
        out = _classify(_trial(kind), world=world)
        assert out.t_outcome_s == pytest.approx(ref.t_outcome_s, abs=1 / 60 + 1e-9), kind


@pytest.mark.parametrize("world", WORLDS)
def test_undecided_without_a_footer_in_every_world(world):
    for kind in ("slid_sideways", "riding_sphere", "carried_back"):
        out = _classify(_trial(kind), complete=False, world=world)
        assert (out.outcome, out.failure_mode, out.t_outcome_s) == (None, None, None), kind
    for kind in ("climbed", "tipped"):  # seen before the cut: decided
        assert _classify(_trial(kind), complete=False, world=world).outcome == kind


def test_carried_back_needs_more_than_carried_back_m():
    tr = _trial("carried_back")
    assert _classify(tr).outcome == "carried_back"
    assert _classify(tr, cfg=ClassifyConfig(carried_back_m=1.0)).outcome == "climbed"


@pytest.mark.parametrize("kind", [*SCENARIOS, "carried_back"])
def test_label_survives_the_file_round_trip(kind, tmp_path):
    row = analyze_file(write_trial(tmp_path / f"{kind}.mcap", _trial(kind)))
    assert row["status"] == "ok", row["error"]
    assert (row["outcome"], row["failure_mode"]) == EXPECTED[kind], row["outcome_reason"]


@pytest.mark.parametrize("yaw", [0.0, 1.2, -2.5, math.pi])
def test_labels_do_not_depend_on_heading_or_position(yaw):
    for kind in ("climbed", "sphere_ahead", "slid_sideways"):
        out = _classify(scenario(kind, yaw_rad=yaw, origin_xy=(-3.0, 7.0)))
        assert (out.outcome, out.failure_mode) == EXPECTED[kind]


def test_recorder_opinion_is_not_used(tmp_path):
    # the file claims climbed_over; the poses say the sphere went out by the side
    p = write_trial(tmp_path / "liar.mcap", scenario("slid_sideways"),
                    termination_reason="climbed_over", recorder_outcome="climbed")
    row = analyze_file(p)
    assert row["outcome"] == "slid"
    assert row["recorder_disagrees"] is True


def test_climbed_time_is_when_sphere_behind_and_robot_level():
    tr = scenario("climbed")
    out = _classify(tr)
    # sphere passes -L/2 - margin at ~6.1 s; the robot is level (tilt < 10 deg) well before 6.5 s
    assert 5.9 < out.t_outcome_s < 6.5


def _sphere_at_rear(offset_m):
    """A level robot on the ground with the sphere parked `offset_m` beyond the rear
    border (-L/2 - rear_margin) from t = 1 s to the end."""
    tr = scenario("sphere_ahead")  # robot level on the ground at the end
    cfg = ClassifyConfig()
    L = tr.config.robot.length_m
    border = -L / 2 - cfg.rear_margin_m
    q = np.array([rpy_to_quat(*r) for r in tr.robot_rpy])
    n = tr.n
    local = np.tile([0.0, -0.05, tr.config.sphere.radius_m], (n, 1))
    local[:, 0] = np.where(tr.t_s > 3.0, border + offset_m, 0.1)
    # place the sphere in the world from its robot-frame position (inverse of rotate_inverse)
    world = np.empty_like(local)
    for i in range(n):
        qi = q[i:i + 1]
        # rotate forward = inverse of inverse: use conj quaternion
        qc = qi * np.array([-1, -1, -1, 1])
        world[i] = tr.robot_xyz[i] + rotate_inverse(qc, local[i:i + 1])[0]
    world[:, 2] = tr.config.sphere.radius_m
    tr.sphere_xyz = world
    return tr


def test_border_rear_margin_one_millimetre_each_side():
    # this robot backs 0.25 m off the sphere: only the rear border is tested here
    cfg = ClassifyConfig(carried_back_m=1.0)
    behind = _classify(_sphere_at_rear(-0.001), final_load_n=0.0, cfg=cfg)
    assert behind.outcome == "climbed"
    short = _classify(_sphere_at_rear(+0.001), final_load_n=0.0, cfg=cfg)
    assert short.outcome == "slid"
    assert _classify(_sphere_at_rear(-0.001), final_load_n=0.0).outcome == "carried_back"


def test_border_tip_angle():
    tr = scenario("tipped")
    cfg = ClassifyConfig()
    peak = math.radians(60.0)
    for factor, expected in ((0.99, "slid"), (1.01, "tipped")):
        t2 = tr.copy()
        t2.robot_rpy[:, 0] = np.minimum(t2.robot_rpy[:, 0], peak * factor)
        out = _classify(t2, cfg=cfg)
        assert out.outcome == expected, (factor, out.reason)


def test_climbed_needs_hold_time_unless_recording_ends():
    tr = scenario("climbed", duration_s=10.0)
    # break the climbed condition 0.1 s after it starts: tilt the robot for the rest
    t_climb = _classify(tr).t_outcome_s
    t2 = tr.copy()
    cut = t2.t_s > t_climb + 0.1
    t2.robot_rpy[cut, 0] = 0.5   # 29 deg: not upright, not tipped
    out = _classify(t2)
    assert out.outcome != "climbed"
    # the same short run at the very end of the recording counts
    end = int(np.argmax(t2.t_s > t_climb + 0.1))
    t3 = tr.copy()
    for name in ("t_s", "robot_xyz", "robot_rpy", "sphere_xyz", "sphere_load_n"):
        setattr(t3, name, getattr(t3, name)[:end])
    assert _classify(t3).outcome == "climbed"


def test_riding_versus_stalled_by_load():
    tr = scenario("stalled")
    assert _classify(tr, final_load_n=19.0).failure_mode == "stalled"
    assert _classify(tr, final_load_n=21.0).failure_mode == "riding_sphere"


def test_incomplete_recording_without_outcome_is_undecided():
    tr = scenario("slid_sideways")
    out = _classify(tr, complete=False)
    assert out.outcome is None and out.failure_mode is None
    # but a tip-over seen before the cut is still a tip-over
    assert _classify(scenario("tipped"), complete=False).outcome == "tipped"


def test_too_few_samples():
    tr = scenario("climbed")
    out = classify(tr.t_s[:1], tr.robot_xyz[:1], np.array([[0, 0, 0, 1.0]]),
                   [ObstacleTrack.sphere(tr.sphere_xyz[:1], 0.05)], length_m=0.47, width_m=0.33,
                   complete=True)
    assert out.outcome is None


@pytest.mark.parametrize("world", WORLDS)
def test_riding_sphere_is_decided_at_the_end_not_at_the_start(world):
    """The robot rides the sphere from t = 0 to the time limit: the failure is decided
    by the end of the trial, so its time is the end (not 0.00 s, a failure at the start),
    in every world (the scenario classifier used to say 0.00 s)."""
    tr = scenario("riding_sphere")
    out = _classify(tr, world=world)
    assert (out.outcome, out.failure_mode) == ("slid", "riding_sphere")
    assert out.t_outcome_s == pytest.approx(float(tr.t_s[-1]))
    assert out.t_outcome_s > 0.5 * float(tr.t_s[-1])


def test_a_failure_that_happened_keeps_the_time_it_happened():
    tr = scenario("slid_sideways")
    out = _classify(tr)
    assert out.failure_mode == "slid_sideways"
    assert 0 < out.t_outcome_s < float(tr.t_s[-1])  # when the sphere left by the side


def test_measured_duration_and_the_configured_limit_are_two_columns(tmp_path):
    """A 20 s limit, a trial recorded for 8 s: duration_s (config) says 20, the measured
    recorded_duration_s says 8 (they used to share one column, the measured one winning)."""
    from climb.config import TrialConfig

    cfg = TrialConfig().with_overrides({"duration_s": 20.0})
    tr = scenario("climbed", duration_s=8.0, config=cfg)
    row = analyze_file(write_trial(tmp_path / "t.mcap", tr))
    assert row["duration_s"] == pytest.approx(20.0)
    assert row["recorded_duration_s"] == pytest.approx(8.0)
