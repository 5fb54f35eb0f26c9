"""The default layout (pure) and the rerun blueprint built from it, without a viewer."""

from __future__ import annotations

import pytest
import rerun.blueprint as rrb

from replay import layout as L
from replay.rerun_io import build_blueprint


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
