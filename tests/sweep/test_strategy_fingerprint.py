"""Issue 34 item 5: the strategy fingerprint covers the source a strategy depends on, so
a resumed sweep of a ``package.module:Class`` strategy re-records its trials when a
module it imports changed (16d7abf: helper.py SPEED 1.0 -> 0.3, "1 already done, 0 to
run"); the modules followed are recorded (``strategy_sources``); what the fingerprint
cannot follow is said on resume; the built-in strategies keep meaningful fingerprints."""

from __future__ import annotations

import hashlib
import importlib
import io
import json
import sys
from pathlib import Path

import pytest

from climb.strategy import load_strategy
from climb.sweep.experiment import experiment_from_dict
from climb.sweep.runner import run_sweep
from climb.trialfile import read_trial

FAKE = "tests.sweep.sweep_fakes:fake_trial"

STRATEGY = """
from climb.strategy import Command
from fingerprinted_pkg.helper import SPEED
from . import tables


class Mine:
    def __init__(self, config):
        self.v = SPEED * tables.GAIN * config.control.omega_rad_s

    def step(self, obs):
        import fingerprinted_pkg.late  # imported only when it runs: followed all the same
        return Command(3, self.v, self.v, "forward")
"""


class InProcess:
    """The backend interface, each trial in this process (the package is on sys.path here)."""

    workers = 1
    description = "in process"

    def run(self, jobs, out_dir, trial_fn):
        from climb.sweep.jobs import run_job

        for j in jobs:
            yield run_job(j.cfg_json, str(out_dir), trial_fn)

    def stop(self):
        pass


@pytest.fixture
def package(tmp_path: Path, monkeypatch) -> Path:
    pkg = tmp_path / "fingerprinted_pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "strategy.py").write_text(STRATEGY)
    (pkg / "helper.py").write_text("SPEED = 1.0\n")
    (pkg / "tables.py").write_text("GAIN = 1.0\n")
    (pkg / "late.py").write_text("X = 1\n")
    (pkg / "unused.py").write_text("Y = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("CLIMB_FAKE_PROVENANCE", "1")
    _forget()
    yield pkg
    _forget()


def _forget() -> None:
    for name in [m for m in sys.modules
                 if m == "fingerprinted_pkg" or m.startswith("fingerprinted_pkg.")]:
        del sys.modules[name]
    importlib.invalidate_caches()


def _sweep(runs: Path) -> tuple[object, str]:
    exp = experiment_from_dict({"name": "s", "grid": {"control.strategy": ["fingerprinted_pkg.strategy:Mine"],
                                                     "seed": [0]}}, "test")
    err = io.StringIO()
    out = run_sweep(exp, runs, InProcess(), trial_fn=FAKE, progress_stream=err)
    return out, err.getvalue()


def test_a_changed_helper_module_makes_the_trials_stale(package: Path, tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    first, _ = _sweep(runs)
    assert len(first.results) == 1
    again, err = _sweep(runs)
    assert again.skipped == 1 and not again.results and "stale" not in err
    (package / "helper.py").write_text("SPEED = 0.3\n")
    importlib.invalidate_caches()
    out, err = _sweep(runs)
    assert "1 finished trials are stale (strategy source changed: 1): re-recording" in err
    assert len(out.results) == 1 and out.skipped == 0


def test_the_followed_modules_are_recorded(package: Path, tmp_path: Path) -> None:
    loaded = load_strategy("fingerprinted_pkg.strategy:Mine")
    labels = [label for label, _ in loaded.sources]
    assert labels == ["fingerprinted_pkg/strategy.py", "fingerprinted_pkg/helper.py", "fingerprinted_pkg/late.py", "fingerprinted_pkg/tables.py"]
    assert dict(loaded.sources)["fingerprinted_pkg/helper.py"] == hashlib.sha256(b"SPEED = 1.0\n").hexdigest()
    runs = tmp_path / "runs"
    _sweep(runs)
    meta = read_trial(next(runs.glob("*.mcap")), topics=set()).metadata["trial"]
    assert json.loads(meta["strategy_sources"]) == dict(loaded.sources)
    assert meta["strategy_sha256"] == loaded.source_sha256


def test_what_the_fingerprint_cannot_follow_is_said_on_resume(package: Path, tmp_path: Path) -> None:
    (package / "tables.py").write_text("import importlib\nGAIN = 1.0\n"
                                       "MOD = importlib.import_module('fingerprinted_pkg.' + 'late')\n")
    importlib.invalidate_caches()
    assert load_strategy("fingerprinted_pkg.strategy:Mine").unseen == (
        "fingerprinted_pkg/tables.py:3 imports a module by a name computed at run time",)
    runs = tmp_path / "runs"
    _sweep(runs)
    _, err = _sweep(runs)
    assert ("1 finished trials of strategy fingerprinted_pkg.strategy:Mine kept as done, but its fingerprint "
            "cannot see everything it depends on: fingerprinted_pkg/tables.py:3 imports a module") in err


def test_builtin_fingerprints_stay_meaningful() -> None:
    """fa and baseline import only climb's strategy API (in model_sha256): their
    fingerprint stays their file's SHA-256 (recordings made before keep matching);
    robust builds on climb.strategies.family, so a change there now counts."""
    for name in ("fa", "baseline", "family"):
        loaded = load_strategy(name)
        assert len(loaded.sources) == 1
        assert loaded.source_sha256 == hashlib.sha256(Path(loaded.source_path).read_bytes()).hexdigest()
    robust = load_strategy("robust")
    assert [label for label, _ in robust.sources] == ["climb/strategies/robust.py", "climb/strategies/family.py"]
