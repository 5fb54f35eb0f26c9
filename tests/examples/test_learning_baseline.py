"""The learning baseline of examples/ (docs/learning.md): the training script runs a
generation in the environment and writes its weights into the policy file, which then
loads as a climb strategy with them."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from climb.strategy import load_strategy

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_one_generation_trains_and_writes_the_weights(tmp_path):
    policy = tmp_path / "linear_policy.py"
    shutil.copy(REPO / "examples" / "linear_policy.py", policy)
    proc = subprocess.run([sys.executable, str(REPO / "examples" / "learn_linear_policy.py"),
                           "--generations", "1", "--popsize", "2", "--batch", "2", "--workers", "1",
                           "--out", str(tmp_path / "out"), "--write", str(policy)],
                          capture_output=True, text=True, cwd=REPO, timeout=1800)
    assert proc.returncode == 0, proc.stderr[-2000:]
    log = [json.loads(line) for line in (tmp_path / "out" / "generations.jsonl").read_text().splitlines()]
    assert [g["generation"] for g in log] == [1] and log[0]["episodes"] == 4
    result = json.loads((tmp_path / "out" / "result.json").read_text())
    loaded = load_strategy(f"{policy}:LinearPolicy")
    from climb.config import TrialConfig

    strategy = loaded.build(TrialConfig())
    assert np.allclose(strategy.params, result["params"], atol=1e-8)
    assert result["meta"]["episodes"] == 4 and result["meta"]["worlds"] == "data/experiments/tune.toml"
