"""Issue 34 item 10: a symbolic link loop or a dangling link named ``*.mcap`` in an
analysed folder is reported and skipped, the same way by `climb analyze` and `climb
doctor` (16d7abf: analyze crashed with ``RuntimeError: Symlink loop`` on the loop and
stopped on the dangling link, while doctor listed it and went on)."""

from __future__ import annotations

import io
import os
from pathlib import Path

import pytest

from climb.cli import main
from climb.doctor import run as doctor_run
from tests.hostile.mcapbytes import small_trial


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    small_trial(tmp_path / "good.mcap", duration_s=4.0)
    os.symlink("loop.mcap", tmp_path / "loop.mcap")
    os.symlink("nowhere.mcap", tmp_path / "dangling.mcap")
    return tmp_path


WORDS = {"loop.mcap": "a symbolic link loop", "dangling.mcap": "a dangling symbolic link"}


def test_analyze_reports_each_link_and_goes_on(folder: Path, capsys) -> None:
    from climb.analyze.batch import analyze_paths

    rows = {Path(r["file"]).name: r for r in analyze_paths([folder], workers=1).to_dicts()}
    assert rows["good.mcap"]["status"] == "ok"
    for name, words in WORDS.items():
        assert rows[name]["status"] == "not mcap" and words in rows[name]["error"]
    code = main(["analyze", str(folder)])
    err = capsys.readouterr().err
    assert code == 1 and "Traceback" not in err
    for name, words in WORDS.items():
        assert any(name in line and words in line for line in err.splitlines())


def test_doctor_says_the_same(folder: Path) -> None:
    out = io.StringIO()
    assert doctor_run([str(folder)], stdout=out, stderr=io.StringIO()) == 1
    heads = {Path(line.split("  ")[1]).name: line for line in out.getvalue().splitlines()
             if not line.startswith(" ")}
    assert heads["good.mcap"].startswith("ok")
    for name, words in WORDS.items():
        assert heads[name].startswith("not mcap") and words in heads[name]
