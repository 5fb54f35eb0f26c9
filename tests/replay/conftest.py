"""Shared fixtures: a synthetic trial (climb/testing/replay_trial.py), its .rrd, a truncated copy."""

from __future__ import annotations

from pathlib import Path

import pytest

from climb.testing import replay_trial as trialgen

N_FRAMES = 90


@pytest.fixture(scope="session")
def trial_path(tmp_path_factory) -> Path:
    return trialgen.write_replay_trial(tmp_path_factory.mktemp("trial") / "synthetic.mcap", N_FRAMES)


@pytest.fixture(scope="session")
def truncated_path(trial_path, tmp_path_factory) -> Path:
    """The synthetic trial cut at 30% of its bytes: no footer, the last chunks lost."""
    data = trial_path.read_bytes()
    out = tmp_path_factory.mktemp("trunc") / "truncated.mcap"
    out.write_bytes(data[: int(len(data) * 0.3)])
    return out


@pytest.fixture(scope="session")
def rrd_path(trial_path, tmp_path_factory) -> Path:
    from climb.replay.load import load_replay
    from climb.replay.rerun_io import write_rrd

    return write_rrd(load_replay(trial_path, with_analysis=False),
                     tmp_path_factory.mktemp("rrd") / "synthetic.rrd")
