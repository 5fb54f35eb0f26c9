"""TrialWriter / read_trial: naming (.part until closed), chunk timing, round trips, damage."""

from __future__ import annotations

import json
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

_ROOT = str(Path(__file__).resolve().parents[2])
if _ROOT not in sys.path:
    sys.path.insert(0, _ROOT)

from climb.errors import TrialFileError  # noqa: E402
from climb.mcapscan import scan_mcap  # noqa: E402
from climb.trialfile import TrialWriter, read_trial  # noqa: E402
from tests.hostile.mcapbytes import chunk_offsets, flip_byte, small_trial  # noqa: E402


def _log(i: int) -> dict:
    return {"timestamp": {"sec": 0, "nsec": i}, "level": 2, "message": f"m{i}",
            "name": "t", "file": "", "line": i}


def test_part_name_until_closed_and_folder_scan_sees_only_finished(tmp_path: Path) -> None:
    w = TrialWriter(tmp_path / "a.mcap")
    w.add_metadata("trial_config", {"trial_id": "a"})
    for i in range(100):
        w.write("/events", i, _log(i))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.mcap.part"]
    assert list(tmp_path.glob("*.mcap")) == []
    assert w.close() == tmp_path / "a.mcap"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.mcap"]
    rec = read_trial(tmp_path / "a.mcap")
    assert rec.complete and rec.status == "ok" and rec.error is None
    assert len(rec.topic("/events")) == 100


def test_exception_inside_with_keeps_part_name(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError):
        with TrialWriter(tmp_path / "b.mcap") as w:
            w.write("/events", 0, _log(0))
            raise RuntimeError("simulator died")
    assert list(tmp_path.glob("*.mcap")) == []
    assert (tmp_path / "b.mcap.part").exists()
    assert len(read_trial(tmp_path / "b.mcap.part").topic("/events")) == 1


def test_round_trip_keeps_bytes_metadata_attachment(tmp_path: Path) -> None:
    path = small_trial(tmp_path / "c.mcap")
    rec = read_trial(path)
    assert rec.complete and rec.status == "ok"
    assert set(rec.metadata) == {"trial_config", "trial"}
    assert rec.trial_meta["termination_reason"] == "duration"
    assert rec.attachments["robot.urdf"].startswith(b"<robot")
    tf = rec.topic("/tf")
    assert len(tf) == 481 and tf.schema_name == "foxglove.FrameTransform"
    assert tf.log_time_ns == sorted(tf.log_time_ns)
    assert json.loads(tf.data[0])["child_frame_id"] == "robot"
    only = read_trial(path, topics={"/command"})
    assert set(only.topics) == {"/command"} and only.topic("/command").data == \
        rec.topic("/command").data


def test_unknown_topic_is_a_trial_file_error(tmp_path: Path) -> None:
    with TrialWriter(tmp_path / "d.mcap") as w:
        with pytest.raises(TrialFileError, match="unknown topic '/nope'"):
            w.write("/nope", 0, {})


def _on_disk(part: Path) -> int:
    """Messages a reader finds in the .part file right now (what a crash would keep)."""
    return scan_mcap(part, keep_topic=lambda _t: False).message_count


class FakeMonotonic:
    """The writer's clock (`time.monotonic`), moved by the test: the flush rule is about
    wall time, and a loaded machine must not decide whether the test passes."""

    def __init__(self) -> None:
        self.now_s = 50.0

    def monotonic(self) -> float:
        return self.now_s


@pytest.fixture
def clock(monkeypatch) -> FakeMonotonic:
    from climb import trialfile

    fake = FakeMonotonic()
    monkeypatch.setattr(trialfile, "time", SimpleNamespace(monotonic=fake.monotonic))
    return fake


def _poll(cond, limit_s: float = 120.0) -> bool:
    """Wait (real time, polling) until `cond()` holds or `limit_s` passed; its last value."""
    give_up = time.monotonic() + limit_s
    while not cond() and time.monotonic() < give_up:
        time.sleep(0.01)
    return cond()


def test_slow_writes_are_on_disk_within_the_flush_interval(tmp_path: Path, clock) -> None:
    """Every message written more than flush_interval_s ago is in a closed chunk: a write
    closes the chunk once its oldest message is 0.8 intervals old (here checked on the
    writing thread alone, one write every 0.04 s of the writer's clock)."""
    interval_s = 0.3
    w = TrialWriter(tmp_path / "e.mcap", flush_interval_s=interval_s)
    written_at: list[float] = []
    worst_lag = 0
    for i in range(40):  # 1.6 s of writer time
        w.write("/events", i, _log(i))
        written_at.append(clock.now_s)
        clock.now_s += 0.04
        must = sum(1 for t in written_at if clock.now_s - t > interval_s)
        worst_lag = max(worst_lag, must - _on_disk(w.part_path))
    assert worst_lag <= 0, f"{worst_lag} messages older than {interval_s} s were not on disk"
    assert len(w.flush_times) >= 3  # chunks closed by the time rule, not by size
    gaps = [b - a for a, b in zip(w.flush_times, w.flush_times[1:])]
    assert max(gaps) < interval_s + 0.1
    w.close()


def test_idle_writer_still_flushes(tmp_path: Path, clock) -> None:
    """No writes after a burst: the background flusher closes the chunk once the writer's
    clock says an interval passed, and not before."""
    w = TrialWriter(tmp_path / "f.mcap", flush_interval_s=0.2)
    for i in range(5):
        w.write("/events", i, _log(i))
    time.sleep(0.1)  # five of the flusher's ticks (0.02 s) in real time: the clock stands
    assert _on_disk(w.part_path) == 0  # still in the open chunk
    clock.now_s += 0.2
    assert _poll(lambda: _on_disk(w.part_path) == 5), "the idle chunk was never flushed"
    w.close()
    assert not any(t.name == "trialwriter-flush" for t in threading.enumerate())


def test_writes_from_two_threads_are_all_kept(tmp_path: Path) -> None:
    w = TrialWriter(tmp_path / "g.mcap", flush_interval_s=0.05)

    def burst(topic: str) -> None:
        for i in range(2000):
            w.write(topic, i, _log(i))

    ts = [threading.Thread(target=burst, args=(t,)) for t in ("/events", "/scene")]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    rec = read_trial(w.close())
    assert rec.complete and len(rec.topic("/events")) == 2000 and len(rec.topic("/scene")) == 2000


@pytest.mark.parametrize("fraction", [0.05, 0.3, 0.6, 0.9, 0.999])
def test_truncated_file_reads_a_prefix(tmp_path: Path, fraction: float) -> None:
    path = small_trial(tmp_path / "h.mcap")
    full = read_trial(path)
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * fraction)])
    rec = read_trial(cut)
    assert not rec.complete and rec.status == "incomplete"
    assert "no footer" in rec.error
    for topic, td in rec.topics.items():
        assert td.data == full.topic(topic).data[: len(td)]  # a prefix, nothing invented
    assert "trial_config" in rec.metadata  # written first: even a crashed file says what it was


def test_damaged_middle_chunk_is_skipped_and_named(tmp_path: Path) -> None:
    path = small_trial(tmp_path / "i.mcap", duration_s=20.0)
    data = path.read_bytes()
    chunks = chunk_offsets(data)
    assert len(chunks) >= 3, "need several chunks for this test"
    off, length = chunks[1]
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(flip_byte(data, off + length - 20))  # inside the compressed payload
    rec = read_trial(bad)
    full = read_trial(path)
    assert rec.status == "corrupt" and not rec.complete
    assert f"Chunk at byte {off}" in rec.error
    n_full, n_bad = len(full.topic("/tf")), len(rec.topic("/tf"))
    assert 0 < n_bad < n_full
    assert "trial" in rec.metadata  # reading went on past the bad chunk to the end


def test_missing_and_not_mcap_raise_trial_file_error(tmp_path: Path) -> None:
    with pytest.raises(TrialFileError, match="no such file"):
        read_trial(tmp_path / "nope.mcap")
    (tmp_path / "empty.mcap").write_bytes(b"")
    with pytest.raises(TrialFileError, match="empty file"):
        read_trial(tmp_path / "empty.mcap")
    (tmp_path / "text.mcap").write_text("hello")
    with pytest.raises(TrialFileError, match="not an MCAP file"):
        read_trial(tmp_path / "text.mcap")
    with pytest.raises(TrialFileError, match="directory"):
        read_trial(tmp_path)


def test_fast_message_path_writes_the_same_bytes_as_mcaps_writer(tmp_path: Path) -> None:
    """`add_message_fast` (the hot path of TrialWriter.write) against mcap's own
    ``add_message``: same calls, byte-identical files (chunks closed by size and by hand,
    several channels, out-of-order log times)."""
    import io

    from mcap.writer import CompressionType, Writer

    from climb.trialfile import _writer_class

    def write(fast: bool, level: int = 3) -> bytes:
        out = io.BytesIO()
        w = (_writer_class() if fast else Writer)(out, chunk_size=4096, compression=CompressionType.ZSTD,
                                                  enable_data_crcs=True)
        if fast:
            w.zstd_level = level
        w.start(profile="", library="climb")
        sid = w.register_schema(name="s", encoding="jsonschema", data=b"{}")
        chans = [w.register_channel(topic=f"/t{i}", message_encoding="json", schema_id=sid) for i in range(3)]
        for k in range(600):
            t = 1000 * k + (500 if k % 7 == 3 else 0) - (1500 if k % 11 == 5 else 0)
            data = json.dumps({"k": k, "pad": "x" * (k % 97)}).encode()
            if fast:
                w.add_message_fast(chans[k % 3], t, data, k)
            else:
                w.add_message(channel_id=chans[k % 3], log_time=t, data=data, publish_time=t, sequence=k)
            if k % 150 == 149:
                w.flush()
        w.add_metadata("m", {"a": "b"})
        w.finish()
        return out.getvalue()

    slow = write(False)
    assert write(True) == slow
    assert slow.count(b"zstd") > 5  # chunks were closed by size too
    other = write(True, level=1)  # the chunk compression is the writer's own (TrialWriter: level 1)
    assert other != slow
    from mcap.reader import make_reader

    def messages(data: bytes) -> list:
        return [(c.topic, m.log_time, m.sequence, m.data) for _, c, m in make_reader(io.BytesIO(data)).iter_messages()]

    assert messages(other) == messages(slow)


def test_one_call_per_step_writes_the_same_bytes_as_one_call_per_message(tmp_path: Path) -> None:
    """`add_messages_fast` (one control step's messages at once, TrialWriter.write_encoded)
    against `add_message_fast` message by message: byte-identical files, chunks closed by
    size in the middle of a step included."""
    import io

    from mcap.writer import CompressionType

    from climb.trialfile import _writer_class

    def write(batched: bool) -> bytes:
        out = io.BytesIO()
        w = _writer_class()(out, chunk_size=4096, compression=CompressionType.ZSTD, enable_data_crcs=True)
        w.start(profile="", library="climb")
        sid = w.register_schema(name="s", encoding="jsonschema", data=b"{}")
        chans = [w.register_channel(topic=f"/t{i}", message_encoding="json", schema_id=sid) for i in range(3)]
        seq = 0
        for step in range(200):
            t = 1000 * step - (2500 if step % 13 == 4 else 0)
            msgs = [(chans[(step + j) % 3], json.dumps({"s": step, "j": j, "pad": "y" * ((step * 7 + j) % 300)}).encode())
                    for j in range(1 + step % 9)]
            if batched:
                w.add_messages_fast(t, msgs, seq)
            else:
                for j, (c, data) in enumerate(msgs):
                    w.add_message_fast(c, t, data, seq + j)
            seq += len(msgs)
            if step % 61 == 60:
                w.flush()
        w.finish()
        return out.getvalue()

    one_by_one = write(False)
    assert write(True) == one_by_one
    assert one_by_one.count(b"zstd") > 10
