"""Issue 34 item 1: recovery uses every index that survives (the summary, its chunk
indexes, the message indexes after each chunk) as well as the file-order scan, keeps the
larger, and says how many messages it could not save; `climb doctor` calls a file whose
footer is there corrupt, never "incomplete (no footer ...)"."""

from __future__ import annotations

import io
import struct
from pathlib import Path

import pytest

from climb.doctor import diagnose, run
from climb.recover import recover_file
from climb.trialfile import read_trial
from tests.hostile.mcapbytes import chunk_offsets, small_trial


@pytest.fixture(scope="module")
def good(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return small_trial(tmp_path_factory.mktemp("good") / "good.mcap", duration_s=8.0)


def _total(path: Path) -> int:
    return sum(len(t) for t in read_trial(path).topics.values())


def _mcap_library_count(path: Path) -> int:
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        return sum(1 for _ in make_reader(fh).iter_messages())


def _flip_length_bit(data: bytes, bit: int) -> bytes:
    """One bit of chunk 0's 8-byte record length flipped (the probe's case)."""
    off, _ = chunk_offsets(data)[0]
    out = bytearray(data)
    out[off + 1 + bit // 8] ^= 1 << (bit % 8)
    return bytes(out)


@pytest.mark.parametrize("bit", [0, 5, 20, 24, 40])
def test_a_flipped_bit_in_chunk_0s_length_loses_nothing(good: Path, tmp_path: Path, bit: int) -> None:
    """The summary is intact, so every chunk is found through its chunk index: all
    messages are saved (16d7abf saved 0 or a few hundred), and 0 are reported lost."""
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(_flip_length_bit(good.read_bytes(), bit))
    total = _total(good)
    assert _mcap_library_count(bad) == total  # the mcap library reads them all too
    res = recover_file(bad, tmp_path / "out.mcap")
    assert (res.messages_saved, res.messages_lost) == (total, 0)
    rec = read_trial(tmp_path / "out.mcap")
    want = read_trial(good)
    for topic, td in want.topics.items():
        assert rec.topic(topic).data == td.data
    assert rec.metadata["trial"] == want.metadata["trial"]  # written after the last chunk


@pytest.mark.parametrize("bit", [21, 24])
def test_doctor_calls_a_file_with_its_footer_corrupt_not_incomplete(good: Path, tmp_path: Path,
                                                                    bit: int) -> None:
    """A length claiming more bytes than the file has looked like a cut file; the footer at
    the end says otherwise."""
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(_flip_length_bit(good.read_bytes(), bit))
    d = diagnose(bad)
    assert d.status == "corrupt"
    assert "footer at byte" in d.reason and "not cut short" in d.reason
    assert any("read through the summary's chunk index" in n for n in d.notes)
    out = io.StringIO()
    assert run([str(bad)], recover=True, stdout=out, stderr=io.StringIO()) == 1
    line = [ln for ln in out.getvalue().splitlines() if ln.startswith("recovered")][0]
    assert f"({_total(good)} messages saved, 0 lost;" in line


def test_message_indexes_save_a_chunk_whose_inner_framing_is_damaged(tmp_path: Path) -> None:
    """A chunk without a CRC (another writer's file) whose one message record has a broken
    length: the file-order scan drops the whole chunk, its message indexes give every other
    message of it back."""
    from mcap.writer import CompressionType, Writer

    src = tmp_path / "plain.mcap"
    with open(src, "wb") as fh:
        w = Writer(fh, compression=CompressionType.NONE, chunk_size=2000, enable_crcs=False)
        w.start(profile="", library="test")
        sid = w.register_schema("s", "jsonschema", b"{}")
        cid = w.register_channel("/t", "json", sid)
        for i in range(300):
            w.add_message(cid, log_time=i * 1000, data=b'{"i": %d}' % i, publish_time=i * 1000)
        w.finish()
    data = bytearray(src.read_bytes())
    off, _ = chunk_offsets(bytes(data))[1]
    head = 9 + 8 + 8 + 8 + 4 + 4 + 0 + 8  # record head, times, size, crc, "" compression, data length
    first = off + head  # the first record inside chunk 1 (uncompressed)
    assert data[first] == 0x05
    struct.pack_into("<Q", data, first + 1, 10**9)  # its length now overruns the chunk
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    from climb.mcapscan import scan_mcap

    linear_loses = 300 - scan_mcap(bad).message_count
    res = recover_file(bad, tmp_path / "out.mcap")
    assert res.messages_saved == 299 and res.messages_lost == 1
    assert linear_loses == 1  # it was the index, not the file-order scan, that saved them
    times = read_trial(tmp_path / "out.mcap").topic("/t").log_time_ns
    assert times == sorted(times) and len(times) == 299


def test_an_unknown_loss_is_said_to_be_unknown(good: Path, tmp_path: Path) -> None:
    """A crashed file has no summary: the line says the loss cannot be counted, not nothing."""
    cut = tmp_path / "x.mcap.part"
    cut.write_bytes(good.read_bytes()[: int(good.stat().st_size * 0.6)])
    out = io.StringIO()
    run([str(cut)], recover=True, stdout=out, stderr=io.StringIO())
    line = [ln for ln in out.getvalue().splitlines() if ln.startswith("recovered")][0]
    assert "how many were lost is unknown" in line
