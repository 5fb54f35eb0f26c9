"""`climb doctor`: statuses, the per-topic table, exit codes and --recover."""

from __future__ import annotations

import hashlib
import io
import subprocess
import sys
from pathlib import Path

import pytest

_ROOT = str(Path(__file__).resolve().parents[2])
if _ROOT not in sys.path:
    sys.path.insert(0, _ROOT)

from climb.doctor import diagnose, run  # noqa: E402
from climb.errors import TrialFileError  # noqa: E402
from climb.recover import recover_file  # noqa: E402
from climb.trialfile import read_trial  # noqa: E402
from tests.hostile.mcapbytes import chunk_offsets, flip_byte, small_trial  # noqa: E402

CLIMB = str(Path(sys.executable).with_name("climb"))


def _doctor(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    paths = [a for a in args if not a.startswith("--")]
    code = run(paths, recover="--recover" in args, stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def _sha(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def good(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return small_trial(tmp_path_factory.mktemp("good") / "good.mcap", duration_s=20.0)


def test_ok_file_status_line_and_table(good: Path) -> None:
    code, out, _ = _doctor(str(good))
    lines = out.splitlines()
    assert code == 0
    assert lines[0] == f"ok  {good}"
    row = next(line.split() for line in lines if line.strip().startswith("/robot/state"))
    # topic, schema, messages, start s, end s, rate Hz: 20 s at 60 Hz
    assert row == ["/robot/state", "climb.BodyState", "1201", "0.000", "20.000", "60.0"]
    assert any("ended by duration" in line for line in lines)


def test_truncated_file_is_incomplete(good: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut.mcap.part"
    cut.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    code, out, _ = _doctor(str(cut))
    assert code == 1
    assert out.startswith(f"incomplete  {cut}  (no footer")


def test_corrupt_chunk_names_where_and_why(good: Path, tmp_path: Path) -> None:
    data = good.read_bytes()
    off, length = chunk_offsets(data)[1]
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(flip_byte(data, off + length // 2))
    d = diagnose(bad)
    assert d.status == "corrupt"
    assert d.reason.startswith(f"Chunk at byte {off}: ")
    assert "zstd" in d.reason or "CRC" in d.reason


def test_not_mcap_cases(tmp_path: Path) -> None:
    (tmp_path / "empty.mcap").write_bytes(b"")
    (tmp_path / "text.mcap").write_text("<html>hi</html>")
    code, out, err = _doctor(str(tmp_path / "empty.mcap"), str(tmp_path / "text.mcap"))
    assert code == 1 and err == ""
    assert out.splitlines() == [
        f"not mcap  {tmp_path / 'empty.mcap'}  (empty file (0 bytes), not a recording)",
        f"not mcap  {tmp_path / 'text.mcap'}  (not an MCAP file (bad magic bytes))",
    ]


def test_missing_path_or_empty_folder_is_a_usage_error(tmp_path: Path, capsys) -> None:
    """The exit-status rule of every command: nothing checked, one line, exit 2."""
    from climb.cli import main

    (tmp_path / "text.mcap").write_text("<html>hi</html>")
    empty = tmp_path / "empty"
    empty.mkdir()
    for args in ([str(tmp_path / "text.mcap"), str(tmp_path / "missing.mcap")], [str(empty)]):
        assert main(["doctor", *args]) == 2
        out, err = capsys.readouterr()
        assert out == "" and len(err.strip().splitlines()) == 1
        assert err.startswith("climb doctor: error: ") and args[-1] in err


def test_folder_expands_to_mcap_and_part_files(good: Path, tmp_path: Path) -> None:
    (tmp_path / "a.mcap").write_bytes(good.read_bytes())
    (tmp_path / "b.mcap.part").write_bytes(good.read_bytes()[:5000])
    (tmp_path / "notes.txt").write_text("not a recording")
    code, out, _ = _doctor(str(tmp_path))
    status = [line.split("  ")[0:2] for line in out.splitlines() if not line.startswith(" ")]
    assert status == [["ok", str(tmp_path / "a.mcap")],
                      ["incomplete", str(tmp_path / "b.mcap.part")]]
    assert code == 1


def test_recover_a_crashed_part_file(good: Path, tmp_path: Path) -> None:
    cut = tmp_path / "trial.mcap.part"
    cut.write_bytes(good.read_bytes()[: int(good.stat().st_size * 0.7)])
    before = _sha(cut)
    readable = read_trial(cut)
    n_readable = sum(len(t) for t in readable.topics.values())
    assert n_readable > 0
    code, out, _ = _doctor(str(cut), "--recover")
    assert code == 1  # the input was not ok
    out_path = tmp_path / "trial.recovered.mcap"
    assert f"recovered  {out_path}  ({n_readable} messages saved" in out
    assert _sha(cut) == before  # the original is never modified
    rec = read_trial(out_path)
    assert rec.status == "incomplete" and "recovered by climb doctor" in rec.error
    for topic, td in readable.topics.items():  # every readable message, same bytes, same order
        assert rec.topic(topic).data == td.data
        assert rec.topic(topic).log_time_ns == td.log_time_ns
        assert rec.topic(topic).schema_name == td.schema_name
    assert rec.metadata["trial_config"] == readable.metadata["trial_config"]
    assert rec.attachments == readable.attachments
    assert diagnose(out_path).status == "ok"  # a valid, indexed MCAP
    # a second run never overwrites the first copy
    code2, _, err2 = _doctor(str(cut), "--recover")
    assert code2 == 1 and "already exists" in err2 and err2.count("\n") == 1
    assert read_trial(out_path).status == "incomplete"


def test_recover_skips_only_the_damaged_chunk(good: Path, tmp_path: Path) -> None:
    data = good.read_bytes()
    off, length = chunk_offsets(data)[1]
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(flip_byte(data, off + length - 30))
    res = recover_file(bad, tmp_path / "out.mcap")
    total = sum(len(t) for t in read_trial(good).topics.values())
    assert 0 < res.messages_saved < total
    assert res.messages_saved + res.messages_lost == total  # the summary says what was lost
    rec = read_trial(tmp_path / "out.mcap")
    assert "trial" in rec.metadata and "robot.urdf" in rec.attachments
    with pytest.raises(TrialFileError, match="damaged file itself"):
        recover_file(bad, bad)


def test_control_characters_from_files_are_escaped(good: Path, tmp_path: Path) -> None:
    weird = tmp_path / "evil\x1b[31mred\n.mcap"
    weird.write_bytes(good.read_bytes()[:3000])
    code, out, _ = _doctor(str(weird))
    assert "\x1b" not in out and "\\x1b[31mred\\n.mcap" in out
    assert len([line for line in out.splitlines() if not line.startswith(" ")]) == 1


def test_cli_exit_codes_and_no_traceback(good: Path, tmp_path: Path) -> None:
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"\x89MCAP0\r\n" + bytes(range(256)) * 4)
    ok = subprocess.run([CLIMB, "doctor", str(good)], capture_output=True, text=True, timeout=300)
    assert ok.returncode == 0, ok.stderr
    text = tmp_path / "text.mcap"
    text.write_text("not a recording")
    bad = subprocess.run([CLIMB, "doctor", str(good), str(junk), str(text)],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 1
    assert "Traceback" not in bad.stderr + bad.stdout
    heads = [line for line in bad.stdout.splitlines() if not line.startswith(" ")]
    assert [h.split("  ")[0] for h in heads] == ["ok", "corrupt", "not mcap"]
    missing = subprocess.run([CLIMB, "doctor", str(good), str(tmp_path / "none.mcap")],
                             capture_output=True, text=True, timeout=300)
    assert missing.returncode == 2 and missing.stdout == ""
    assert missing.stderr.startswith("climb doctor: error: ") and "Traceback" not in missing.stderr


def test_validate_catches_wrong_types_the_default_check_lets_through(good: Path,
                                                                     tmp_path: Path) -> None:
    import re

    from tests.hostile.mcapbytes import rewrite

    def edit(topic: str, data: bytes) -> bytes:
        if topic != "/robot/state":
            return data
        return re.sub(rb'"roll_rad":-?[0-9.e+-]+', b'"roll_rad":"level"', data, count=1)

    typed = rewrite(good, tmp_path / "typed.mcap", message=edit)
    assert diagnose(typed).status == "ok"  # every required field is there
    d = diagnose(typed, validate=True)
    assert d.status == "corrupt"
    assert d.reason.startswith("/robot/state: 1201 of 1201 messages bad")
    assert "roll_rad: 'level' is not of type 'number'" in d.reason


def test_recover_to_out_file(good: Path, tmp_path: Path) -> None:
    cut = tmp_path / "x.mcap.part"
    cut.write_bytes(good.read_bytes()[:200_000])
    out = io.StringIO()
    code = run([str(cut)], recover=True, out=str(tmp_path / "sub" / "saved.mcap"),
               stdout=out, stderr=io.StringIO())
    assert code == 1
    assert (tmp_path / "sub" / "saved.mcap").exists()
    assert not (tmp_path / "x.recovered.mcap").exists()
    assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == ["saved.mcap"]


def test_recover_keeps_every_intact_chunk_after_a_damaged_first_chunk(good: Path,
                                                                      tmp_path: Path) -> None:
    """Issue 21 item 6: the channel records of chunk 1 are lost with it, but the summary
    section repeats them: every message of every other chunk is saved, losses counted once."""
    data = good.read_bytes()
    chunks = chunk_offsets(data)
    assert len(chunks) >= 3
    off, length = chunks[0]
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(flip_byte(data, off + length - 30))
    res = recover_file(bad, tmp_path / "out.mcap")
    good_rec = read_trial(good)
    total = sum(len(t) for t in good_rec.topics.values())
    assert res.messages_saved > total * (len(chunks) - 2) / len(chunks)  # all but chunk 1
    assert res.messages_saved + res.messages_lost == total
    rec = read_trial(tmp_path / "out.mcap")
    last = good_rec.topic("/robot/state")
    assert rec.topic("/robot/state").data[-1] == last.data[-1]  # the end of the trial is there
    assert rec.topic("/robot/state").log_time_ns == sorted(rec.topic("/robot/state").log_time_ns)


def test_a_failed_recovery_leaves_nothing_that_blocks_a_retry(good: Path, tmp_path: Path,
                                                              monkeypatch) -> None:
    import errno

    import climb.recover as recover

    cut = tmp_path / "x.mcap.part"
    cut.write_bytes(good.read_bytes()[:200_000])
    out = tmp_path / "x.recovered.mcap"

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    scan = _scan(cut)
    with monkeypatch.context() as m:
        m.setattr(recover, "scan_mcap", full)  # the read-back fails as on a full disk
        with pytest.raises(TrialFileError, match="No space left on device"):
            recover_file(cut, out, scan=scan)
    assert not out.exists() and not (tmp_path / "x.recovered.mcap.part").exists()
    (tmp_path / "x.recovered.mcap.part").write_bytes(b"")  # left by a recovery killed earlier
    assert recover_file(cut, out).messages_saved > 0  # nobody holds it: reused
    assert read_trial(out).status == "incomplete"


def _scan(path: Path):
    from climb.mcapscan import scan_mcap

    return scan_mcap(path, keep_topic=lambda _t: False, keep_order=True)


def test_another_tools_mcap_is_not_a_trial_in_doctor_and_analyze(tmp_path: Path) -> None:
    """Issue 21 item 9: one vocabulary; a foreign MCAP is neither ok nor a recording."""
    from mcap.writer import Writer

    from climb.analyze.batch import analyze_paths
    from climb.analyze.tables import counts_table

    foreign = tmp_path / "other.mcap"
    with open(foreign, "wb") as fh:
        w = Writer(fh)
        w.start(profile="", library="someone else")
        sid = w.register_schema(name="x", encoding="jsonschema", data=b"{}")
        cid = w.register_channel(topic="/x", message_encoding="json", schema_id=sid)
        w.add_message(channel_id=cid, log_time=0, data=b"{}", publish_time=0)
        w.finish()
    (tmp_path / "folder.mcap").mkdir()
    (tmp_path / "dangling.mcap").symlink_to(tmp_path / "gone")
    code, out, _ = _doctor(str(tmp_path))
    heads = {line.split("  ")[1]: line.split("  ")[0] for line in out.splitlines()
             if not line.startswith(" ")}
    assert code == 1
    assert heads[str(foreign)] == "not a trial"
    assert heads[str(tmp_path / "folder.mcap")] == "not mcap"
    assert heads[str(tmp_path / "dangling.mcap")] == "not mcap"
    df = analyze_paths([tmp_path])
    rows = {Path(r["file"]).name: r for r in df.to_dicts()}
    assert rows["other.mcap"]["status"] == "not a trial"
    assert rows["dangling.mcap"]["status"] == rows["folder.mcap"]["status"] == "not mcap"
    assert counts_table(df).height == 0  # nothing here is a trial


def test_doctor_and_analyze_say_corrupt_for_the_same_file(good: Path, tmp_path: Path) -> None:
    from climb.analyze.metrics import analyze_file

    data = good.read_bytes()
    off, length = chunk_offsets(data)[1]
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(flip_byte(data, off + length - 30))
    assert diagnose(bad).status == "corrupt"
    assert analyze_file(bad)["status"] == "corrupt"
