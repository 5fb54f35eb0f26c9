"""Issue 21 items 8 and 9: a full disk, a read-only folder or a name too long is one line
from every command, and leaves no empty file that looks finished."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import pytest

from climb.cli import main
from climb.errors import ClimbError
from climb.outfiles import write_output

FAKE = "tests.sweep.sweep_fakes:fake_trial"


def _enospc(*_a, **_k):
    raise OSError(errno.ENOSPC, "No space left on device")


def _run(argv, capsys):
    code = main(argv)
    err = capsys.readouterr().err
    return code, err


def _one_error_line(err: str, command: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.startswith(f"climb {command}: error:")]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def test_write_output_leaves_nothing_when_the_disk_is_full(tmp_path):
    def half(p: Path):
        p.write_bytes(b"")  # an empty file, then the disk is full
        _enospc()

    with pytest.raises(ClimbError, match="the disk is full"):
        write_output(tmp_path / "trials.parquet", half, what="the trials table")
    assert list(tmp_path.iterdir()) == []


def test_sweep_manifest_on_a_full_disk(tmp_path, capsys, monkeypatch):
    exp = tmp_path / "e.toml"
    exp.write_text('name = "x"\n[grid]\nseed = [0]\n')
    out = tmp_path / "out"
    monkeypatch.setattr(Path, "write_text", _enospc)
    code, err = _run(["sweep", str(exp), "--out", str(out), "--no-analyze", "--trial-fn", FAKE],
                     capsys)
    assert code == 2 and "sweep.json" in _one_error_line(err, "sweep")
    assert "the disk is full" in err
    assert [p.name for p in out.rglob("*") if p.is_file()] == []  # no sweep.json, no .part


def test_analyze_out_on_a_full_disk(tmp_path, capsys, monkeypatch, short_fa_recording):
    import polars as pl

    def full(self, path, *a, **k):
        Path(path).write_bytes(b"")
        raise pl.exceptions.ComputeError("failed to write: No space left on device (os error 28)")

    monkeypatch.setattr(pl.DataFrame, "write_parquet", full)
    out = tmp_path / "report"
    code, err = _run(["analyze", str(short_fa_recording), "--out", str(out)], capsys)
    line = _one_error_line(err, "analyze")
    assert code == 2 and "trials.parquet" in line and "No space left" in line
    assert not (out / "trials.parquet").exists()
    assert not [p for p in out.rglob("*") if p.is_file() and p.stat().st_size == 0]


def test_read_only_out_for_sweep(tmp_path, capsys, monkeypatch):
    exp = tmp_path / "e.toml"
    exp.write_text('name = "x"\n[grid]\nseed = [0]\n')
    real_mkdir = Path.mkdir

    def ro_mkdir(self, *a, **k):
        if str(self).startswith(str(tmp_path / "ro")):
            raise OSError(errno.EROFS, "Read-only file system", str(self))
        return real_mkdir(self, *a, **k)

    monkeypatch.setattr(Path, "mkdir", ro_mkdir)
    code, err = _run(["sweep", str(exp), "--out", str(tmp_path / "ro" / "out"), "--no-analyze",
                      "--trial-fn", FAKE], capsys)
    assert code == 2 and "read-only" in _one_error_line(err, "sweep")


@pytest.mark.parametrize("argv", [
    ["record", "--out", "{long}"],
    ["sweep", "{long}.toml", "--out", "x"],
    ["analyze", "{long}"],
    ["replay", "{long}.mcap", "--save", "x.rrd"],
    ["doctor", "{long}.mcap"],
])
def test_a_name_over_255_characters_is_one_line(tmp_path, capsys, argv):
    long = str(tmp_path / ("n" * 300))
    code, err = _run([a.format(long=long) for a in argv], capsys)
    line = _one_error_line(err, argv[0])
    assert code == 2 and "at most 255" in line


def test_replay_save_takes_a_250_character_name(tmp_path, capsys, short_fa_recording):
    out = tmp_path / ("r" * 246 + ".rrd")
    code = main(["replay", str(short_fa_recording), "--save", str(out)])
    assert code == 0 and out.stat().st_size > 0
    assert [p.name for p in tmp_path.iterdir()] == [out.name]


def test_doctor_recover_out_with_a_slash_is_a_folder(tmp_path, capsys, short_fa_recording):
    cut = tmp_path / "x.mcap.part"
    cut.write_bytes(short_fa_recording.read_bytes()[:100_000])
    folder = tmp_path / "nodir"
    main(["doctor", str(cut), "--recover", "--out", str(folder) + os.sep])
    assert folder.is_dir() and (folder / "x.recovered.mcap").is_file()


def test_a_set_value_a_flag_overrides_is_still_checked(tmp_path, capsys):
    code, err = _run(["record", "--duration", "1", "--set", "duration_s=nan", "--out",
                      str(tmp_path)], capsys)
    assert code == 2 and "duration_s" in _one_error_line(err, "record")
    assert not list(tmp_path.iterdir())


def test_an_escape_byte_in_a_path_is_not_printed_raw(tmp_path, capsys):
    code, err = _run(["analyze", str(tmp_path / "evil\x1b[31m.mcap")], capsys)
    assert code == 2 and "\x1b" not in err and "\\x1b" in err
