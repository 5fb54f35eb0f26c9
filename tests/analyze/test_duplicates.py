"""Issue 34 item 4: a trial found twice in an analysed tree (a backup copy in a subfolder)
is counted once, and the copies skipped are named; two different recordings under one
trial id are an error in one line (16d7abf counted the copy: n_files 2, climbed 2)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from climb.analyze.batch import analyze_paths
from climb.cli import main
from climb.errors import AnalyzeError
from tests.hostile.mcapbytes import rewrite, small_trial


@pytest.fixture
def tree(tmp_path: Path) -> Path:
    small_trial(tmp_path / "a.mcap", kind="climbed", duration_s=4.0)
    (tmp_path / "backup").mkdir()
    shutil.copyfile(tmp_path / "a.mcap", tmp_path / "backup" / "a.mcap")
    return tmp_path


def test_a_copy_is_counted_once_and_named(tree: Path, capsys) -> None:
    trials = analyze_paths([tree], workers=1)
    assert trials.get_column("file").to_list() == [str(tree / "a.mcap")]
    from climb.analyze.batch import analyze_tree

    res = analyze_tree([tree], workers=1)
    assert [(d.kept, d.skipped) for d in res.duplicates] == [
        (str(tree / "a.mcap"), str(tree / "backup" / "a.mcap"))]
    code = main(["analyze", str(tree)])
    out, err = capsys.readouterr()
    assert code == 0
    table = [[c.strip() for c in line.split("|")[1:-1]] for line in out.splitlines()
             if line.startswith("| ")]
    assert table[-1][table[0].index("n_files")] == "1"
    assert "found 2 times" in err and str(tree / "backup" / "a.mcap") in err


def test_different_recordings_under_one_id_are_an_error(tree: Path, capsys) -> None:
    other = tree / "backup" / "a.mcap"

    def edit(topic: str, data: bytes) -> bytes:  # the same trial id, other poses
        return data.replace(b'"x":0.', b'"x":1.', 1) if topic == "/robot/state" else data

    rewrite(tree / "a.mcap", other.with_suffix(".tmp"), message=edit)
    other.with_suffix(".tmp").replace(other)
    code = main(["analyze", str(tree)])
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("climb analyze: error:")]
    assert code == 2 and len(lines) == 1 and "Traceback" not in err
    assert str(tree / "a.mcap") in lines[0] and str(other) in lines[0]
    assert "two different recordings" in lines[0]
    with pytest.raises(AnalyzeError, match="two different recordings"):
        analyze_paths([tree], workers=1)
