"""The default layout (pure) and the rerun blueprint built from it, without a viewer."""

from __future__ import annotations

import pytest
import rerun.blueprint as rrb

from climb.replay import layout as L
from climb.replay.rerun_io import build_blueprint


def test_3d_view_beside_the_time_series_column():
    root = L.default_layout().root
    assert root.direction == "horizontal" and len(root.children) == 2
    left, right = root.children
    assert [v.kind for v in L.views(left)] == ["spatial3d", "textlog"]
    assert L.views(left)[0].origin == L.WORLD
    assert {v.kind for v in L.views(right)} == {"timeseries"}
    assert [v.origin for v in L.views(right)] == [L.PLOT_S, L.PLOT_THETA, L.PLOT_P2,
                                                  L.PLOT_TRACKS, L.PLOT_MOTION]
    assert root.shares[0] > root.shares[1]  # the 3D view gets the larger share


def test_every_series_is_inside_one_time_series_view():
    origins = [v.origin for v in L.views(L.default_layout().root) if v.kind == "timeseries"]
    for entity in L.SERIES:
        assert sum(entity.startswith(o + "/") for o in origins) == 1, entity


def test_camera_frames_where_the_robot_goes():
    near = L.views(L.default_layout(((0.0, 0.0, 0.0), (0.2, 0.0, 0.1))).root)[0].camera
    far = L.views(L.default_layout(((0.0, 0.0, 0.0), (0.0, 3.0, 0.1))).root)[0].camera
    assert near.look_target_m == pytest.approx((0.1, 0.0, 0.05))
    assert far.look_target_m == pytest.approx((0.0, 1.5, 0.05))
    dist = lambda c: sum((a - b) ** 2 for a, b in zip(c.position_m, c.look_target_m)) ** 0.5  # noqa: E731
    assert dist(near) == pytest.approx(L.MIN_EYE_DISTANCE_M)
    assert dist(far) > 3.0  # a 3 m run is seen whole
    assert near.position_m[2] > near.look_target_m[2]  # from above


def test_blueprint_mirrors_the_layout():
    bp = build_blueprint(L.default_layout())
    assert isinstance(bp, rrb.Blueprint)
    root = bp.root_container
    assert isinstance(root, rrb.Horizontal)
    left, right = root.contents
    assert isinstance(left, rrb.Vertical) and isinstance(right, rrb.Vertical)
    assert isinstance(left.contents[0], rrb.Spatial3DView)
    assert isinstance(left.contents[1], rrb.TextLogView)
    assert all(isinstance(v, rrb.TimeSeriesView) for v in right.contents)
    assert [str(v.origin) for v in right.contents] == [L.PLOT_S, L.PLOT_THETA, L.PLOT_P2,
                                                       L.PLOT_TRACKS, L.PLOT_MOTION]
    assert bp.time_panel is not None and bp.auto_views is False


def test_start_camera_is_near_the_robot_and_sphere_and_follows_the_robot():
    import math

    start = L.StartPose((1.0, 2.0, 0.0), math.pi / 2, (1.0, 2.2, 0.05))
    cam = L.views(L.default_layout(((0.0, 0.0, 0.0), (3.0, 3.0, 0.1)), start=start).root)[0].camera
    assert cam.look_target_m == pytest.approx((1.0, 2.1, 0.025))
    dist = sum((a - b) ** 2 for a, b in zip(cam.position_m, cam.look_target_m)) ** 0.5
    assert dist == pytest.approx(L.START_EYE_DISTANCE_M)  # not the whole 3 m path
    assert dist < 2.0
    # behind and to the right of the robot in its own heading (facing +y here): the eye
    # has smaller y (behind) and larger x (the robot's right is +x when it faces +y)
    assert cam.position_m[1] < cam.look_target_m[1] and cam.position_m[0] > cam.look_target_m[0]
    assert cam.position_m[2] > cam.look_target_m[2]
    assert cam.tracking_entity == L.ROBOT


def test_replay_of_a_real_recording_starts_on_the_robot():
    from pathlib import Path

    from climb.replay.load import load_replay
    from climb.replay.rerun_io import build_blueprint, data_layout

    sample = next((Path(__file__).resolve().parents[2] / "data" / "samples").glob("fa_*.mcap"))
    data = load_replay(sample, with_analysis=False)
    cam = L.views(data_layout(data).root)[0].camera
    robot0 = data.poses["robot"].translation_m[0]
    dist = sum((a - b) ** 2 for a, b in zip(cam.position_m, robot0)) ** 0.5
    assert dist < 1.5 and cam.tracking_entity == L.ROBOT
    view = build_blueprint(data_layout(data)).root_container.contents[0].contents[0]
    assert isinstance(view, rrb.Spatial3DView)
