"""Issue 34 item 11 (full disk): a library that fails for want of space with a message of
its own (polars: "parquet: File out of specification: Invalid thrift: transport error",
what `climb analyze --out` said on a really full disk at 16d7abf) is put down to the full
disk in the one line, with what to do; nothing is left under the final name."""

from __future__ import annotations

import os
from pathlib import Path

from climb.cli import main
from tests.hostile.mcapbytes import small_trial


class _Full:
    f_bavail, f_frsize = 3, 4096  # 12 KiB free


def test_analyze_on_a_full_disk_says_so(tmp_path: Path, capsys, monkeypatch) -> None:
    import polars as pl

    rec = small_trial(tmp_path / "a.mcap", duration_s=4.0)

    def thrift(self, path, *a, **k):
        Path(path).write_bytes(b"PAR1")
        raise pl.exceptions.ComputeError("parquet: File out of specification: Invalid thrift: "
                                         "transport error")

    monkeypatch.setattr(pl.DataFrame, "write_parquet", thrift)
    monkeypatch.setattr(os, "statvfs", lambda _p: _Full())
    out = tmp_path / "report"
    code = main(["analyze", str(rec), "--out", str(out)])
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("climb analyze: error:")]
    assert code == 2 and len(lines) == 1 and "Traceback" not in err
    assert "trials.parquet" in lines[0] and "the disk is full: free some space" in lines[0]
    assert "Invalid thrift" in lines[0]  # the library's own words are kept, after ours
    assert not (out / "trials.parquet").exists()


def test_a_library_error_with_space_left_is_not_called_a_full_disk(tmp_path: Path, capsys,
                                                                    monkeypatch) -> None:
    import polars as pl

    rec = small_trial(tmp_path / "a.mcap", duration_s=4.0)

    def broken(self, path, *a, **k):
        raise pl.exceptions.ComputeError("something else went wrong")

    monkeypatch.setattr(pl.DataFrame, "write_parquet", broken)
    code = main(["analyze", str(rec), "--out", str(tmp_path / "report")])
    err = capsys.readouterr().err
    assert code == 2 and "something else went wrong" in err and "disk is full" not in err
