"""Named hostile files through every reader: read_trial, climb doctor, analyze, replay.

For each case: a one-line error naming the file and the problem, bounded memory and time,
the rest of the batch analysed, no traceback, no HTML injected into the report. "Time" is
this process's CPU time (`time.process_time`): the work a file makes the reader do, which
a loaded machine does not inflate as it does wall time (issue 33 item 1).
"""

from __future__ import annotations

import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import pytest

from climb.doctor import diagnose
from climb.errors import TrialFileError
from climb.trialfile import read_trial
from tests.hostile.cases import CONTENT_CASES, HTML, Case, build_cases
from tests.hostile.mcapbytes import MAGIC, chunk_record, header_record, message_record, small_trial

CLIMB = str(Path(sys.executable).with_name("climb"))
CASE_NAMES = [
    "random_bytes", "zero_length", "magic_only", "header_then_garbage", "truncated_60pct",
    "truncated_in_header", "zero_filled_tail", "zero_filled_tail_in_chunk", "length_claims_gigabytes",
    "chunk_length_claims_terabyte", "chunk_invalid_zstd", "chunk_unknown_compression",
    "chunk_claims_huge_uncompressed", "message_not_json", "message_violates_schema",
    "message_nan", "message_infinity", "message_number_overflow", "message_deeply_nested",
    "unknown_schema_version", "metadata_html_and_control",
]


@pytest.fixture(scope="module")
def good(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return small_trial(tmp_path_factory.mktemp("good") / "good.mcap", duration_s=20.0)


@pytest.fixture(scope="module")
def cases(tmp_path_factory: pytest.TempPathFactory, good: Path) -> dict[str, Case]:
    built = build_cases(tmp_path_factory.mktemp("cases") / "bad", good)
    assert sorted(built) == sorted(CASE_NAMES)
    return built


def _one_line(text: str) -> bool:
    return "\n" not in text and "\r" not in text and text.strip() != ""


@pytest.mark.parametrize("name", CASE_NAMES)
def test_read_trial(cases: dict[str, Case], name: str) -> None:
    case = cases[name]
    t0 = time.process_time()
    try:
        rec = read_trial(case.path)
    except TrialFileError as exc:
        assert case.status == "not mcap"
        assert str(exc).startswith(f"{case.path}: ") and _one_line(str(exc))
        return
    assert time.process_time() - t0 < 2.0  # milliseconds of work: no file makes it spin
    assert case.status != "not mcap"
    if name in CONTENT_CASES:  # valid bytes: the reader hands raw bytes on, never decodes
        assert rec.complete and rec.status == "ok"
    else:  # bytes-level damage: the reader says so
        assert not rec.complete and rec.status == case.status and _one_line(rec.error)


@pytest.mark.parametrize("name", CASE_NAMES)
def test_doctor_status_and_reason(cases: dict[str, Case], name: str) -> None:
    case = cases[name]
    d = diagnose(case.path)
    assert d.status == case.status, d.reason
    if case.reason:
        assert case.reason in (d.reason or ""), d.reason
        assert _one_line(d.reason)


def test_doctor_batch_cli_one_line_per_file(cases: dict[str, Case], good: Path) -> None:
    folder = cases["random_bytes"].path.parent
    proc = subprocess.run([CLIMB, "doctor", str(good), str(folder)], capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 1
    assert "Traceback" not in proc.stdout + proc.stderr
    heads = [line for line in proc.stdout.splitlines() if not line.startswith(" ")]
    assert len(heads) == 1 + len(CASE_NAMES)  # every file reported, the batch went on
    assert heads[0] == f"ok  {good}"
    for line in proc.stdout.splitlines():
        assert line.isprintable(), repr(line)  # no terminal escapes or NULs from a file
    assert HTML in proc.stdout  # shown as text (a terminal does not render HTML) ...
    assert "\\x1b[2J" in proc.stdout  # ... control characters escaped


def test_zip_bomb_chunk_costs_bounded_memory(tmp_path: Path) -> None:
    """A chunk that says 100 bytes but inflates to 256 MiB: the reader stops at 101."""
    import zstandard

    inner = message_record(1, 0, b"{}")
    comp = zstandard.ZstdCompressor(level=1).compressobj()
    payload = b"".join(comp.compress(bytes(1 << 20)) for _ in range(256)) + comp.flush()
    bomb = tmp_path / "bomb.mcap"
    bomb.write_bytes(MAGIC + header_record()
                     + chunk_record(inner, compression="zstd", payload=payload,
                                    uncompressed_size=100) + chunk_record(inner))
    tracemalloc.start()
    try:
        t0 = time.process_time()
        rec = read_trial(bomb)
        elapsed = time.process_time() - t0
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert rec.status == "corrupt" and "decompresses to 101+ bytes, header says 100" in rec.error
    assert peak < 16 * 2**20, f"peak {peak / 2**20:.1f} MiB"
    assert elapsed < 2.0


def test_no_code_is_evaluated_from_files() -> None:
    """The readers never unpickle or eval: none of them imports pickle/marshal or calls eval."""
    root = Path(__file__).resolve().parents[2]
    for rel in ("climb/mcapscan.py", "climb/trialfile.py", "climb/doctor.py", "climb/recover.py"):
        text = (root / rel).read_text()
        for bad in ("import pickle", "pickle.load", "marshal", "eval(", "exec(", "yaml.load"):
            assert bad not in text, f"{rel} contains {bad}"


# ------------------------------------------------------------------ analyze/replay
def _analyze_batch():
    from climb.analyze import batch

    return batch


#: Gaps found in other packages by these tests (reported to their owners); xfail until fixed.
KNOWN_GAPS = {
}


def _gap(kind: str, name: str):
    reason = KNOWN_GAPS.get((kind, name))
    return pytest.param(name, marks=pytest.mark.xfail(reason=reason)) if reason else name


@pytest.fixture(scope="module")
def analyzed(cases: dict[str, Case], good: Path):
    batch = _analyze_batch()
    files = [good] + [cases[n].path for n in CASE_NAMES]
    t0 = time.process_time()  # workers=1: all of it in this process
    df = batch.analyze_paths(files, workers=1)
    elapsed = time.process_time() - t0
    return df, files, elapsed


def test_analyze_paths_gives_a_row_per_file_in_bounded_time(analyzed) -> None:
    df, files, elapsed = analyzed
    assert elapsed < 60
    assert df.height == len(files)  # the batch went on past every bad file
    assert [Path(f).name for f in df.get_column("file")] == [f.name for f in files]
    good = df.row(0, named=True)
    assert good["status"] == "ok", good["error"]


@pytest.mark.parametrize("name", [_gap("analyze", n) for n in CASE_NAMES
                                  if n != "metadata_html_and_control"])
def test_analyze_paths_flags_each_bad_file(analyzed, name: str) -> None:
    df, _, _ = analyzed
    rows = {Path(r["file"]).name: r for r in df.iter_rows(named=True)}
    r = rows[f"{name}.mcap"]
    assert r["status"] != "ok", f"{name}: analysed as ok"
    assert r["error"] and _one_line(r["error"]), f"{name}: {r['error']!r}"
    if name in ("truncated_60pct", "zero_filled_tail", "zero_filled_tail_in_chunk"):
        assert r["status"] == "incomplete"


def test_climb_analyze_cli_exits_1_and_escapes_html(cases: dict[str, Case], good: Path,
                                                    tmp_path: Path) -> None:
    _analyze_batch()
    folder = cases["random_bytes"].path.parent
    (folder / "good.mcap").write_bytes(good.read_bytes())
    out = tmp_path / "report"
    proc = subprocess.run([CLIMB, "analyze", str(folder), "--out", str(out), "--workers", "1"],
                          capture_output=True, text=True, timeout=300)
    (folder / "good.mcap").unlink()
    assert proc.returncode == 1, proc.stderr[-2000:]
    assert "Traceback" not in proc.stdout + proc.stderr
    for name in CASE_NAMES:
        if name != "metadata_html_and_control" and ("analyze", name) not in KNOWN_GAPS:
            hits = [ln for ln in proc.stderr.splitlines() if f"{name}.mcap" in ln]
            assert len(hits) == 1, (name, proc.stderr[-3000:])
    html = next(out.glob("*.html")).read_text()
    assert "<script>alert" not in html and "<img src=x" not in html
    assert "\x1b" not in proc.stdout + proc.stderr  # no terminal escapes from a file


def _replay(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([CLIMB, "replay", *args], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("name", [_gap("replay", n) for n in (
    "random_bytes", "zero_length", "header_then_garbage", "length_claims_gigabytes",
    "message_not_json", "message_deeply_nested")])
def test_climb_replay_bad_file_one_line_error(cases: dict[str, Case], tmp_path: Path,
                                              name: str) -> None:
    path = cases[name].path
    proc = _replay(str(path), "--save", str(tmp_path / "x.rrd"))
    assert "Traceback" not in proc.stdout + proc.stderr
    if proc.returncode == 0:  # readable enough to draw: then a line must name file and problem
        assert any(str(path) in ln for ln in proc.stderr.splitlines()), proc.stderr
        return
    assert proc.returncode == 2
    errors = [ln for ln in proc.stderr.splitlines() if ln.startswith("climb replay: error:")]
    assert len(errors) == 1 and str(path) in errors[0], proc.stderr


def test_climb_replay_truncated_file_replays_what_it_holds(cases: dict[str, Case],
                                                           tmp_path: Path) -> None:
    rrd = tmp_path / "t.rrd"
    proc = _replay(str(cases["truncated_60pct"].path), "--save", str(rrd))
    assert proc.returncode == 0, proc.stderr
    assert rrd.exists() and rrd.stat().st_size > 0
    assert "Traceback" not in proc.stderr
