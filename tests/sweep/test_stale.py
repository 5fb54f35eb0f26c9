"""Issue 21 item 3: a resume keeps a finished trial only if today's strategy source and
model code would have made it (strategy_sha256, model_sha256); else it says how many are
stale and why and re-records them, or keeps them with --keep-stale."""

from __future__ import annotations

import io

import pytest

from climb.sweep.backends import LocalBackend
from climb.sweep.experiment import experiment_from_dict
from climb.sweep.runner import run_sweep

FAKE = "tests.sweep.sweep_fakes:fake_trial"

STRATEGY = """
from climb.strategy import Command

class Mine:
    def __init__(self, config):
        self.v = {factor} * config.control.omega_rad_s

    def step(self, obs):
        return Command(3, self.v, self.v, "forward")
"""


@pytest.fixture
def setup(tmp_path, monkeypatch):
    monkeypatch.setenv("CLIMB_FAKE_PROVENANCE", "1")
    src = tmp_path / "mine.py"
    src.write_text(STRATEGY.format(factor=0.6))
    exp = experiment_from_dict({"name": "s", "grid": {
        "control.strategy": [f"{src}:Mine"], "start.y0_m": [-0.1, 0.0], "seed": [0, 1]}}, "test")
    runs = tmp_path / "runs"
    first = run_sweep(exp, runs, LocalBackend(1), trial_fn=FAKE, progress_stream=io.StringIO())
    assert len(first.results) == 4
    return exp, runs, src


def _again(exp, runs, **kw):
    err = io.StringIO()
    out = run_sweep(exp, runs, LocalBackend(1), trial_fn=FAKE, progress_stream=err, **kw)
    return out, err.getvalue()


def test_unchanged_code_resumes_with_nothing_to_do(setup):
    out, err = _again(*setup[:2])
    assert out.skipped == 4 and not out.results and "stale" not in err


def test_an_edited_strategy_makes_its_trials_stale_and_they_are_re_recorded(setup):
    exp, runs, src = setup
    src.write_text(STRATEGY.format(factor=0.1))
    out, err = _again(exp, runs)
    assert "4 finished trials are stale (strategy source changed: 4): re-recording" in err
    assert len(out.results) == 4 and out.skipped == 0
    assert len(list(runs.glob("*.mcap.stale"))) == 4  # the old results are kept aside
    again, err2 = _again(exp, runs)
    assert again.skipped == 4 and "stale" not in err2


def test_keep_stale_keeps_them_and_says_so(setup):
    exp, runs, src = setup
    src.write_text(STRATEGY.format(factor=0.1))
    out, err = _again(exp, runs, keep_stale=True)
    assert not out.results and out.skipped == 4
    assert "4 finished trials are stale (strategy source changed: 4); kept as results (--keep-stale)" in err


def test_a_change_of_climb_model_code_makes_trials_stale(setup, monkeypatch):
    exp, runs, _ = setup
    import climb.record.model_hash as model_hash

    monkeypatch.setattr(model_hash, "model_sha256", lambda: "0" * 64)
    out, err = _again(exp, runs)
    assert "4 finished trials are stale (climb's model code changed: 4)" in err
    assert len(out.results) == 4


def test_model_hash_ignores_docstrings_and_comments_not_code():
    from climb.record.model_hash import code_digest

    a = 'def f(x):\n    """Doc."""\n    return x + 1  # one\n'
    b = 'def f(x):\n    """Other doc."""\n    # a comment\n    return x + 1\n'
    c = 'def f(x):\n    """Doc."""\n    return x + 2\n'
    assert code_digest(a) == code_digest(b) != code_digest(c)


def test_a_real_recording_carries_the_model_hash(short_fa_recording):
    from climb.record.model_hash import model_sha256
    from climb.trialfile import read_trial

    meta = read_trial(short_fa_recording, topics=set()).metadata["trial"]
    assert meta["model_sha256"] == model_sha256() and len(meta["strategy_sha256"]) == 64
