"""Issue 34 item 8: a damaged study.db (truncated, text, a flipped header byte) is one
line on `climb tune --resume` (16d7abf: an 80-108-line sqlalchemy traceback), and a
zero-byte one is refused, not silently rewritten; the file is never modified."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from climb.cli import main

TUNING = """name = "fake"
family = "family"
[study]
trials = 2
startup_trials = 1
[pruning]
stages = [2]
startup_trials = 1
[params]
steer_inner = { uniform = [-0.8, 1.0] }
[base]
duration_s = 2.0
[random]
samples = 2
seed = 3
"start.y0_m" = { choice = [-0.08, 0.0] }
"""


@pytest.fixture(scope="module")
def study_bytes(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    db = tmp_path_factory.mktemp("study") / "study.db"
    study = optuna.create_study(storage=f"sqlite:///{db}", study_name="fake", direction="maximize")
    for _ in range(3):
        trial = study.ask()
        trial.suggest_float("steer_inner", -0.8, 1.0)
        study.tell(trial, 0.5)
    return db.read_bytes()


def _damaged(data: bytes, kind: str) -> bytes:
    return {"truncated": data[: len(data) // 2],
            "truncated_more": data[: len(data) // 10],
            "text": b"this is not a database\n" * 20,
            "flipped_magic": bytes([data[0] ^ 1]) + data[1:],
            "flipped_page_size": data[:16] + bytes([data[16] ^ 0xFF]) + data[17:],
            "zero_bytes": b""}[kind]


@pytest.mark.parametrize("kind", ["truncated", "truncated_more", "text", "flipped_magic",
                                  "flipped_page_size", "zero_bytes"])
def test_a_damaged_study_db_is_one_line_and_kept(tmp_path: Path, capsys, study_bytes: bytes,
                                                 kind: str) -> None:
    tuning = tmp_path / "fake.toml"
    tuning.write_text(TUNING)
    out = tmp_path / "out"
    out.mkdir()
    db = out / "study.db"
    db.write_bytes(_damaged(study_bytes, kind))
    before = hashlib.sha256(db.read_bytes()).hexdigest()
    code = main(["tune", str(tuning), "--resume", "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 2
    assert captured.err.count("\n") == 1 and captured.err.startswith(f"climb tune: error: {db}: ")
    assert "Traceback" not in captured.err + captured.out
    assert hashlib.sha256(db.read_bytes()).hexdigest() == before  # never rewritten
    if kind == "zero_bytes":
        assert "empty (0 bytes)" in captured.err
