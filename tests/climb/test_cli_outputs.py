"""Every command's output option refuses the wrong kind of path with one line, exit 2,
before doing any work (no traceback, nothing written)."""

from __future__ import annotations

from pathlib import Path

import pytest

from climb.cli import main

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = next((ROOT / "data" / "samples").glob("fa_*.mcap"))


@pytest.fixture
def a_file(tmp_path: Path) -> Path:
    f = tmp_path / "existing.txt"
    f.write_text("not a folder\n")
    return f


FOLDER_OPTIONS = [
    ["record", "--duration", "0.1", "--out"],
    ["paper", "--out"],
    ["sweep", str(ROOT / "data" / "experiments" / "smoke.toml"), "--out"],
    ["analyze", str(SAMPLE), "--out"],
]


@pytest.mark.parametrize("argv", FOLDER_OPTIONS, ids=lambda a: a[0])
def test_folder_output_that_is_an_existing_file(argv, a_file, capsys):
    assert main([*argv, str(a_file)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(a_file) in err[0] and "not a folder" in err[0], err
    assert a_file.read_text() == "not a folder\n"


@pytest.mark.parametrize("argv", FOLDER_OPTIONS, ids=lambda a: a[0])
def test_folder_output_under_an_existing_file(argv, a_file, capsys):
    assert main([*argv, str(a_file / "sub")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{a_file} is a file" in err[0], err


@pytest.mark.parametrize("argv", [["replay", str(SAMPLE), "--save"],
                                  ["record", "--duration", "0.1", "--view-save"]],
                         ids=["replay --save", "record --view-save"])
def test_file_output_that_is_an_existing_folder(argv, tmp_path, capsys):
    assert main([*argv, str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(tmp_path) in err[0] and "is a folder" in err[0], err


def test_doctor_recover_out_under_a_file(a_file, capsys):
    assert main(["doctor", str(SAMPLE), "--recover", "--out", str(a_file / "x.mcap")]) == 2
    assert f"{a_file} is a file" in capsys.readouterr().err
