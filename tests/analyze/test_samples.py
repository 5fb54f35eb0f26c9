"""The committed sample recordings (data/samples/) stay readable and analysable: the
recording contract does not drift away from files users already have."""

from pathlib import Path

import pytest

from climb.analyze.batch import analyze_paths
from climb.trialfile import read_trial

SAMPLES = sorted((Path(__file__).resolve().parents[2] / "data" / "samples").glob("*.mcap"))


def test_there_are_samples():
    assert len(SAMPLES) >= 2


@pytest.mark.parametrize("path", SAMPLES, ids=lambda p: p.name)
def test_sample_is_complete_and_names_its_config(path):
    rec = read_trial(path)
    assert rec.complete and rec.error is None
    assert rec.trial_meta["trial_id"] in path.name
    assert rec.trial_meta["termination_reason"] == "climbed_over"


def test_samples_analyse_as_climbed():
    df = analyze_paths(SAMPLES, workers=1)
    assert df["status"].to_list() == ["ok"] * len(SAMPLES)
    assert df["outcome"].to_list() == ["climbed"] * len(SAMPLES)
    assert set(df["strategy"].to_list()) == {"baseline", "fa"}
