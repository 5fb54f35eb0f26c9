"""The sweep's analysis step (sweep/analysis.py): swept columns completed from the experiment."""

from __future__ import annotations

import polars as pl

from climb.sweep.analysis import swept_columns
from climb.sweep.experiment import experiment_from_dict


def _sens_experiment():
    return experiment_from_dict({"name": "s", "grid": [
        {"robot.sprocket_radius_m": [0.03, 0.0375], "control.strategy": ["baseline", "fa"],
         "start.y0_m": [-0.1, 0.0], "seed": [0, 1]},
        {"physics.friction_model": ["pyramid", "cone"], "control.strategy": ["baseline", "fa"],
         "start.y0_m": [-0.1, 0.0], "seed": [0, 1]}]}, "t")


def test_swept_columns_fill_missing_values_from_the_experiment():
    exp = _sens_experiment()
    c0, c1 = exp.configs[0], exp.configs[1]
    trials = pl.DataFrame({"trial_id": [c0.trial_id, c1.trial_id], "outcome": ["climbed", None],
                           "start.y0_m": [c0.start.y0_m, None]})
    out = swept_columns(trials, exp)
    assert out["start.y0_m"].to_list() == [c0.start.y0_m, c1.start.y0_m]
    assert out["robot.sprocket_radius_m"].to_list() == [c0.robot.sprocket_radius_m,
                                                         c1.robot.sprocket_radius_m]
    assert out["sweep"].to_list() == ["s", "s"]
