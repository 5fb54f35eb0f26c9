"""Issue 34 item 2: a second stale round never overwrites the `.mcap.stale` the first one
kept: the generations are numbered (NAME.mcap.stale, NAME.mcap.stale.2, ...)."""

from __future__ import annotations

import hashlib
import io

from climb.sweep.backends import LocalBackend
from climb.sweep.experiment import experiment_from_dict
from climb.sweep.runner import run_sweep
from climb.trialfile import read_trial

FAKE = "tests.sweep.sweep_fakes:fake_trial"
STRATEGY = """
from climb.strategy import Command

class Mine:
    def step(self, obs):
        return Command(3, {v}, {v}, "forward")

    def __init__(self, config):
        pass
"""


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def test_each_stale_generation_is_kept(tmp_path, monkeypatch):
    monkeypatch.setenv("CLIMB_FAKE_PROVENANCE", "1")
    src = tmp_path / "mine.py"
    src.write_text(STRATEGY.format(v=0.0))
    exp = experiment_from_dict({"name": "s", "grid": {"control.strategy": [f"{src}:Mine"],
                                                     "seed": [0]}}, "test")
    runs = tmp_path / "runs"
    versions = [STRATEGY.format(v=v) for v in (1.0, 2.0, 3.0)]
    for text in versions:  # record, edit, resume (stale), edit, resume (stale again)
        src.write_text(text)
        run_sweep(exp, runs, LocalBackend(1), trial_fn=FAKE, progress_stream=io.StringIO())
    name = exp.configs[0].file_stem + ".mcap"
    kept = {p.name: read_trial(p, topics=set()).metadata["trial"]["strategy_sha256"]
            for p in runs.glob(name + ".stale*")}
    assert kept == {name + ".stale": _sha(versions[0]), name + ".stale.2": _sha(versions[1])}
    assert read_trial(runs / name, topics=set()).metadata["trial"]["strategy_sha256"] == _sha(versions[2])


def test_keep_aside_takes_the_first_free_number(tmp_path):
    from climb.locks import keep_aside

    for i in range(3):
        (tmp_path / "a.mcap").write_text(str(i))
        keep_aside(tmp_path / "a.mcap", ".stale")
    assert {p.name: p.read_text() for p in tmp_path.iterdir()} == {
        "a.mcap.stale": "0", "a.mcap.stale.2": "1", "a.mcap.stale.3": "2"}
