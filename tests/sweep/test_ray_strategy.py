"""A strategy from a file, swept on Ray (a local instance bound to 127.0.0.1): the workers
load it from the absolute path the experiment resolved, and record its SHA-256."""

from __future__ import annotations

import hashlib
import io
import shutil
from pathlib import Path

import pytest

from tests.sweep.test_ray import local_ray  # noqa: F401  (fixture)

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "my_strategies.py"


@pytest.mark.slow
def test_ray_runs_a_file_strategy(tmp_path, local_ray):  # noqa: F811
    from climb.trialfile import read_trial
    from climb.sweep.backends import RayBackend
    from climb.sweep.experiment import load_experiment
    from climb.sweep.runner import run_sweep

    shutil.copy(EXAMPLE, tmp_path / "mine.py")
    (tmp_path / "e.toml").write_text('name = "ray-mine"\n[base]\nduration_s = 0.3\n[grid]\n'
                                     '"control.strategy" = ["mine.py:Cautious"]\nseed = [0, 1]\n')
    exp = load_experiment(tmp_path / "e.toml")
    out = run_sweep(exp, tmp_path / "runs", RayBackend(None), progress_stream=io.StringIO())
    assert not out.failed and len(out.paths) == 2
    digest = hashlib.sha256((tmp_path / "mine.py").read_bytes()).hexdigest()
    for p in out.paths:
        assert read_trial(p, topics=set()).trial_meta["strategy_sha256"] == digest
