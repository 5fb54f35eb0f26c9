"""Fuzzing the readers: `read_trial` and `climb doctor` on bytes nobody should trust.

Invariants for every input: `read_trial` returns or raises `TrialFileError` (nothing else),
quickly; what it returns is never invented (each topic is a subset of the original, in
order); `diagnose` never raises and always gives one of the four statuses; a finished file
with any byte changed is never reported ``ok``. "Quickly" is counted in this process's CPU
time, and hypothesis' per-example deadline (wall time) is off: a loaded machine must not
fail these (issue 33 item 1).
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from climb.doctor import diagnose
from climb.errors import TrialFileError
from climb.trialfile import TrialRecording, read_trial
from tests.hostile.mcapbytes import MAGIC, header_record, small_trial

FUZZ = settings(max_examples=60, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])
STATUSES = {"ok", "incomplete", "corrupt", "not mcap"}


class _Original(tuple):
    def __repr__(self) -> str:  # keep hypothesis' failure reports short
        return f"<original trial, {len(self[0])} bytes>"


@pytest.fixture(scope="module")
def original(tmp_path_factory: pytest.TempPathFactory) -> tuple[bytes, TrialRecording]:
    path = small_trial(tmp_path_factory.mktemp("orig") / "orig.mcap", duration_s=10.0)
    return _Original((path.read_bytes(), read_trial(path)))


def _read(path: Path) -> TrialRecording | None:
    t0 = time.process_time()
    try:
        rec = read_trial(path)
    except TrialFileError as exc:
        assert str(exc).startswith(str(path)), "the error names the file"
        assert "\n" not in str(exc)
        rec = None
    assert time.process_time() - t0 < 2.0  # CPU time: no input makes the reader spin
    d = diagnose(path)
    assert d.status in STATUSES
    assert d.reason is None or "\n" not in d.reason
    return rec


def _is_ordered_subset(part: list[bytes], whole: list[bytes]) -> bool:
    it = iter(whole)
    return all(any(x == y for y in it) for x in part)


@FUZZ
@given(data=st.binary(max_size=2048))
def test_random_bytes(tmp_path: Path, data: bytes) -> None:
    p = tmp_path / "random.mcap"
    p.write_bytes(data)
    rec = _read(p)
    if not data.startswith(MAGIC):
        assert rec is None


@FUZZ
@given(garbage=st.binary(max_size=4096))
def test_valid_header_then_garbage(tmp_path: Path, garbage: bytes) -> None:
    p = tmp_path / "garbage.mcap"
    p.write_bytes(MAGIC + header_record() + garbage)
    rec = _read(p)
    assert rec is not None and not rec.complete and rec.error


@FUZZ
@given(fraction=st.floats(0.0, 1.0, exclude_max=True))
def test_truncated_anywhere(tmp_path: Path, original, fraction: float) -> None:
    data, full = original
    cut = data[: int(len(data) * fraction)]
    p = tmp_path / "cut.mcap"
    p.write_bytes(cut)
    rec = _read(p)
    if len(cut) < len(MAGIC):
        assert rec is None
        return
    assert rec is not None and not rec.complete
    assert rec.status == "incomplete", rec.error  # truncation is never called damage
    for topic, td in rec.topics.items():
        assert td.data == full.topic(topic).data[: len(td)]


@FUZZ
@given(edits=st.lists(st.tuples(st.floats(0.0, 1.0, exclude_max=True),
                                st.integers(1, 255)), min_size=1, max_size=4))
def test_changed_bytes_never_pass_as_ok(tmp_path: Path, original, edits) -> None:
    data, full = original
    buf = bytearray(data)
    changes = {int(where * len(buf)): xor for where, xor in edits}  # distinct offsets
    for offset, xor in changes.items():
        buf[offset] ^= xor
    p = tmp_path / "edited.mcap"
    p.write_bytes(bytes(buf))
    rec = _read(p)
    if rec is None:  # the magic was hit
        return
    assert not rec.complete and rec.status != "ok"
    if len(changes) == 1:
        for topic, td in rec.topics.items():  # messages of intact chunks only, never altered
            if full.topic(topic).data:
                assert _is_ordered_subset(td.data, full.topic(topic).data), topic


def _damaged(data: bytes, fraction: float, edits: list[tuple[float, int]]) -> bytes:
    buf = bytearray(data[: max(len(MAGIC), int(len(data) * fraction))])
    for where, xor in edits:
        buf[int(where * len(buf))] ^= xor
    return bytes(buf)


DAMAGE = dict(fraction=st.floats(0.0, 1.0), edits=st.lists(
    st.tuples(st.floats(0.0, 1.0, exclude_max=True), st.integers(1, 255)), max_size=3))


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(**DAMAGE)
def test_analyze_file_survives_damage(tmp_path: Path, original, fraction: float, edits) -> None:
    from climb.analyze import metrics

    p = tmp_path / "damaged.mcap"
    p.write_bytes(_damaged(original[0], fraction, edits))
    row = metrics.analyze_file(p)  # never raises for a bad recording
    # doctor's words for a damaged or unreadable file (issue 21), and the recorder's
    # stopped statuses when damage lands in the termination reason
    assert row["status"] in {"ok", "incomplete", "corrupt", "error", "not a trial", "not mcap",
                             "interrupted", "timeout", "failed"}
    if row["status"] != "ok":
        assert row["error"] and "\n" not in row["error"]
    if edits or fraction < 1.0:
        assert row["status"] != "ok" or p.read_bytes() == original[0]


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(**DAMAGE)
def test_load_replay_survives_damage(tmp_path: Path, original, fraction: float, edits) -> None:
    from climb.replay import load
    from climb.errors import ClimbError

    p = tmp_path / "damaged.mcap"
    p.write_bytes(_damaged(original[0], fraction, edits))
    try:
        load.load_replay(p, with_analysis=False)
    except ClimbError as exc:  # the only error a bad file may cause: one line, names it
        assert str(p) in str(exc) and "\n" not in str(exc)
