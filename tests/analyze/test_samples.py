"""The committed sample recordings (data/samples/) stay readable and analysable: the
recording contract does not drift away from files users already have."""

import json
from pathlib import Path

import pytest

from climb.analyze.batch import analyze_paths
from climb.trialfile import read_trial

SAMPLES = sorted((Path(__file__).resolve().parents[2] / "data" / "samples").glob("*.mcap"))
#: What each sample shows (the model at the commit that recorded them, docs/results.md):
#: the baseline climbs at the paper's Fig. 10 offset; the paper's strategy does not (it
#: cycles between its motions and ends on the sphere; the recorder stops at duration_s).
EXPECTED = {"baseline": ("climbed", "climbed_over"), "fa": ("slid", "duration")}


def test_there_are_samples():
    assert len(SAMPLES) >= 2


@pytest.mark.parametrize("path", SAMPLES, ids=lambda p: p.name)
def test_sample_is_complete_and_names_its_config(path):
    rec = read_trial(path)
    assert rec.complete and rec.error is None
    assert rec.trial_meta["trial_id"] in path.name
    strategy = rec.trial_meta["strategy"]
    assert rec.trial_meta["termination_reason"] == EXPECTED[strategy][1]


def test_samples_analyse_as_documented():
    df = analyze_paths(SAMPLES, workers=1)
    assert df["status"].to_list() == ["ok"] * len(SAMPLES)
    assert set(df["strategy"].to_list()) == set(EXPECTED)
    for strategy, outcome in zip(df["strategy"].to_list(), df["outcome"].to_list()):
        assert outcome == EXPECTED[strategy][0], strategy


def _as_recorded_today(meta: dict):
    """The config `climb record --strategy S --y0 Y --seed N` resolves today for the
    sample's trial (the same code path as the command, no physics)."""
    import argparse

    from climb.record.cli import resolve_config

    args = argparse.Namespace(config=None, set=[], strategy=meta["strategy"],
                              y0=float(meta["y0_m"]), x0=None, seed=int(meta["seed"]),
                              duration=None)
    return resolve_config(args)


@pytest.mark.parametrize("path", SAMPLES, ids=lambda p: p.name)
def test_sample_matches_what_climb_record_writes_today(path):
    """A shipped sample is what `climb record` writes for the same trial today: the same
    schema version, the same fully resolved config (so the same trial id and file name).
    When this fails, the model or the format moved on: re-record the samples (docs/
    development.md, "Sample recordings") and update the names that refer to them."""
    from climb.schemas.messages import SCHEMA_VERSION

    meta = read_trial(path, topics=set()).trial_meta
    assert meta["schema_version"] == SCHEMA_VERSION, (
        f"{path.name}: schema version {meta['schema_version']}, climb record writes {SCHEMA_VERSION}")
    today = _as_recorded_today(meta)
    assert json.loads(meta["config"]) == today.canonical_dict(), (
        f"{path.name}: its config differs from today's for the same trial")
    assert path.name == today.file_stem + ".mcap"


def test_docs_name_only_shipped_samples():
    """README and docs/ name the sample files that exist (and no stale one)."""
    import re

    root = SAMPLES[0].parents[2]
    texts = [root / "README.md", *sorted((root / "docs").glob("*.md"))]
    trial = r"[A-Za-z0-9_.]+_y[-+][0-9.]+_s[0-9]+_[0-9a-f]{12}"
    for doc in texts:
        for name in re.findall(rf"data/samples/((?:ros2/)?{trial}(?:\.mcap)?)", doc.read_text()):
            assert (root / "data" / "samples" / name).exists(), \
                f"{doc.name} names data/samples/{name}, which is not shipped"
