"""Issue 34 item 6 (analysis side): poses no physical world allows (a body far below the
ground, energy rising faster than the belts can put it in) are refused by the classifier:
status ``diverged``, no outcome, in no rate, counted apart as a timed-out trial is
(16d7abf: a robot of 1e30 kg sunk to z = -69 m was ``ok``, ``slid``). The recordings that
climb really makes stay what they were (data/samples here; the 162 reference trials of
the paper were checked when this went in: none diverged, every outcome as before)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from climb.analyze.batch import analyze_paths
from climb.analyze.metrics import analyze_file
from climb.testing import scenario, write_trial

REPO = Path(__file__).resolve().parents[2]
DIVERGED = "diverged"  # climb.analyze.classify.DIVERGED


def _sunk(tmp_path: Path) -> Path:
    trial = scenario("climbed", duration_s=8.0).copy()
    n = trial.n
    trial.robot_xyz[n // 2:, 2] -= np.linspace(0.0, 69.0, n - n // 2)  # sinks to -69 m
    return write_trial(tmp_path / "sunk.mcap", trial)


def _launched(tmp_path: Path) -> Path:
    """The sphere leaves at 30 m/s from t = 4 s while the robot stands: 700 J from nowhere."""
    trial = scenario("slid_sideways", duration_s=8.0).copy()
    t = trial.t_s
    late = t > 4.0
    trial.sphere_xyz[late, 1] += 30.0 * (t[late] - 4.0)
    return write_trial(tmp_path / "launched.mcap", trial)


@pytest.mark.parametrize("make, words", [(_sunk, "the robot sinks more than 0.05 m below the ground"),
                                         (_launched, "energy from nowhere")])
def test_an_impossible_trajectory_is_diverged_with_no_outcome(tmp_path: Path, make, words) -> None:
    row = analyze_file(make(tmp_path))
    assert row["status"] == DIVERGED and row["outcome"] is None and row["t_outcome_s"] is None
    assert words in row["error"] and "the simulation diverged" in row["error"]


def test_a_diverged_trial_is_in_no_rate_and_counted_apart(tmp_path: Path) -> None:
    from climb.analyze.tables import stopped_mask, with_success

    _sunk(tmp_path)
    write_trial(tmp_path / "fine.mcap", scenario("climbed", duration_s=8.0))
    df = analyze_paths([tmp_path], workers=1)
    assert sorted(df.get_column("status").to_list()) == [DIVERGED, "ok"]
    assert df.filter(stopped_mask(df)).get_column("status").to_list() == [DIVERGED]
    rated = with_success(df)
    assert rated.height == 1 and rated.get_column("success").to_list() == [True]


def test_the_samples_stay_as_they_were() -> None:
    rows = {Path(r["file"]).name.split("_")[0]: r
            for r in analyze_paths([REPO / "data" / "samples"], workers=1).to_dicts()}
    assert (rows["baseline"]["status"], rows["baseline"]["outcome"]) == ("ok", "climbed")
    assert (rows["fa"]["status"], rows["fa"]["outcome"]) == ("ok", "slid")


@pytest.mark.slow  # real physics, 1.5 s of a pybullet trial
def test_a_real_robot_of_1e30_kg_is_diverged(tmp_path: Path, monkeypatch) -> None:
    """The probe's case, recorded for real (the bound that now refuses the mass switched
    off for the test): pybullet sinks the robot tens of metres into the ground."""
    import climb.config.sections as sections
    from climb.config import TrialConfig
    from climb.record.runner import run_trial

    monkeypatch.setattr(sections, "_bounded", lambda *a, **k: None, raising=False)
    cfg = TrialConfig().with_overrides({"robot.mass_kg": 1e30, "duration_s": 1.5})
    row = analyze_file(run_trial(cfg, tmp_path))
    assert row["status"] == DIVERGED and row["outcome"] is None
    assert "below the ground" in row["error"]
