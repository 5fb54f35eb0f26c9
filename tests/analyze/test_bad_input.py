"""A folder may hold anything: every file gets a row, readable trials are analysed,
nothing raises, the CLI exits 1 and names the files that were not analysed."""

import json

import pytest

from climb.analyze.batch import analyze_paths, find_trials
from climb.cli import main
from climb.testing import scenario, truncate_file, write_trial


@pytest.fixture(scope="module")
def messy(tmp_path_factory):
    d = tmp_path_factory.mktemp("messy") / "runs"
    (d / "deep" / "er").mkdir(parents=True)
    write_trial(d / "good_climbed.mcap", scenario("climbed"))
    write_trial(d / "deep" / "er" / "good_slid.mcap", scenario("slid_sideways"))
    (d / "notes.mcap").write_text("this is not a recording\n")
    (d / "empty.mcap").write_bytes(b"")
    truncate_file(write_trial(d / "truncated.mcap", scenario("tipped", duration_s=30),
                              ground_points_per_side=9), 0.7)
    write_trial(d / "no_command.mcap", scenario("climbed"), omit_topics=["/command"])
    write_trial(d / "no_contacts.mcap", scenario("riding_sphere"), omit_topics=["/contacts"])
    write_trial(d / "no_robot.mcap", scenario("climbed"), omit_topics=["/robot/state"])
    bad = json.dumps({"timestamp": {"sec": 9, "nsec": 0}, "motion": "fast"}).encode()
    write_trial(d / "bad_schema.mcap", scenario("climbed"),
                extra_messages=[("/command", 9_000_000_000, bad)])
    nan = (b'{"timestamp":{"sec":9,"nsec":0},"body":"robot","frame_id":"world","pose":'
           b'{"position":{"x":NaN,"y":0,"z":0},"orientation":{"x":0,"y":0,"z":0,"w":1}}}')
    write_trial(d / "nan.mcap", scenario("climbed"),
                extra_messages=[("/robot/state", 9_000_000_000, nan)])
    write_trial(d / "no_metadata.mcap", scenario("stalled"), metadata=False)
    write_trial(d / "in_progress.mcap", scenario("climbed")).rename(d / "in_progress.mcap.part")
    return d


def _rows(d):
    df = analyze_paths([d], workers=1)
    return {p.split("/")[-1]: r for p, r in zip(df.get_column("file").to_list(), df.to_dicts())}


def test_every_file_gets_a_row_with_status_and_reason(messy):
    rows = _rows(messy)
    assert "in_progress.mcap.part" not in rows
    assert set(rows) == {"good_climbed.mcap", "good_slid.mcap", "notes.mcap", "empty.mcap",
                         "truncated.mcap", "no_command.mcap", "no_robot.mcap", "no_contacts.mcap",
                         "bad_schema.mcap", "nan.mcap", "no_metadata.mcap"}
    assert rows["good_climbed.mcap"]["status"] == "ok"
    assert rows["good_climbed.mcap"]["outcome"] == "climbed"
    assert rows["good_slid.mcap"]["outcome"] == "slid"
    # no trial metadata: another tool's file (issue 21: not counted as a recording)
    assert rows["no_metadata.mcap"]["status"] == "not a trial"
    assert rows["no_metadata.mcap"]["strategy"] is None and rows["no_metadata.mcap"]["outcome"] is None
    for name, status, words in [
        ("notes.mcap", "not mcap", "not an MCAP"),
        ("empty.mcap", "not mcap", "empty"),
        ("truncated.mcap", "incomplete", ""),
        ("no_command.mcap", "error", "/command missing"),
        ("no_robot.mcap", "error", "/robot/state missing"),
        ("no_contacts.mcap", "error", "/contacts missing"),
        ("bad_schema.mcap", "error", "/command"),
        ("nan.mcap", "error", "non-finite"),
    ]:
        r = rows[name]
        assert r["status"] == status, (name, r["error"])
        assert r["error"] and "\n" not in r["error"] and words in r["error"], (name, r["error"])
    assert "Traceback" not in "".join(r["error"] or "" for r in rows.values())


def test_truncated_file_is_analysed_as_far_as_it_goes(messy):
    r = _rows(messy)["truncated.mcap"]
    assert r["complete"] is False
    assert r["n_steps"] and r["n_steps"] > 60          # the chunks before the cut were read
    assert r["outcome"] == "tipped"                      # the tip-over happened before the cut
    assert r["strategy"] == "fa"                         # from trial_config, written first


def test_partial_topic_still_reports_what_it_can(messy):
    rows = _rows(messy)
    r = rows["no_command.mcap"]
    assert r["outcome"] == "climbed" and r["motion_switches"] is None
    r = rows["no_contacts.mcap"]  # riding decided by the raised robot alone
    assert (r["outcome"], r["failure_mode"]) == ("slid", "riding_sphere")
    assert r["final_sphere_load_n"] is None


def test_part_files_are_listed_not_analysed(messy):
    found = find_trials([messy])
    assert [p.name for p in found.partial] == ["in_progress.mcap.part"]
    assert all(not p.name.endswith(".part") for p in found.files)


def test_part_file_named_explicitly_is_incomplete(messy):
    df = analyze_paths([messy / "in_progress.mcap.part"], workers=1)
    r = df.row(0, named=True)
    assert r["status"] == "incomplete" and ".part" in r["error"]
    assert r["outcome"] == "climbed"  # what it shows is still analysed


def test_cli_exit_codes_and_messages(messy, tmp_path, capsys):
    code = main(["analyze", str(messy), "--out", str(tmp_path / "rep"), "--workers", "2"])
    out, err = capsys.readouterr()
    assert code == 1
    assert "Traceback" not in out + err
    for name in ("notes.mcap", "empty.mcap", "truncated.mcap", "bad_schema.mcap", "nan.mcap"):
        assert name in err
    assert "in_progress.mcap.part" in err                # the skip note
    assert (tmp_path / "rep" / "report.html").exists()
    good = tmp_path / "good"
    good.mkdir()
    write_trial(good / "a.mcap", scenario("climbed"))
    assert main(["analyze", str(good)]) == 0
    assert main(["analyze", str(good / "a.mcap")]) == 0
    out, _ = capsys.readouterr()
    assert "outcome" in out and "climbed" in out


def test_missing_path_is_a_one_line_error(tmp_path, capsys):
    assert main(["analyze", str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err
    assert "no such file or folder" in err and len(err.strip().splitlines()) == 1


def test_parallel_and_serial_agree(messy, monkeypatch):
    import climb.analyze.batch as analyze_batch

    monkeypatch.setattr(analyze_batch, "POOL_MIN_FILES", 2)  # force the pool
    a = analyze_paths([messy], workers=1)
    b = analyze_paths([messy], workers=2)
    assert a.equals(b)


@pytest.mark.parametrize("topic", ["/robot/state", "/sphere/state", "/stability", "/command",
                                   "/contacts"])
@pytest.mark.parametrize("raw", [b"[1,2]", b'"text"', b"{}", b"null", b"\xff\xfe", b"1e999",
                                 b'{"pose":{"position":{"x":1,"y":2,"z":"3"}}}'])
def test_hostile_message_is_a_one_line_error_naming_the_topic(tmp_path, topic, raw):
    from climb.analyze.metrics import analyze_file

    p = write_trial(tmp_path / "h.mcap", scenario("climbed", duration_s=1.0),
                    extra_messages=[(topic, 9_000_000_000, raw)])
    r = analyze_file(p)
    assert r["status"] == "error"
    assert r["error"].startswith(topic) and "\n" not in r["error"], r["error"]


def test_early_non_object_contacts_message_is_caught(tmp_path):
    """/contacts is decoded only for the final window; every message is still checked."""
    from climb.analyze.metrics import analyze_file

    p = write_trial(tmp_path / "n.mcap", scenario("climbed"),
                    extra_messages=[("/contacts", 1_000, b"[" * 5000 + b"]" * 5000)])
    r = analyze_file(p)
    assert r["status"] == "error" and r["error"].startswith("/contacts"), r["error"]


def test_unknown_schema_version_is_an_error(tmp_path):
    from climb.analyze.metrics import analyze_recording
    from climb.trialfile import read_trial

    rec = read_trial(write_trial(tmp_path / "v.mcap", scenario("climbed")))
    rec.metadata["trial"]["schema_version"] = "99"
    r = analyze_recording(rec)
    assert r["status"] == "error" and "unknown schema version '99'" in r["error"]


def test_cli_output_has_no_terminal_escapes_from_files(tmp_path, capsys):
    d = tmp_path / "esc"
    d.mkdir()
    (d / "evil\x1b[2J.mcap").write_bytes(b"\x1b[31m not mcap")
    assert main(["analyze", str(d)]) == 1
    out, err = capsys.readouterr()
    assert "\x1b" not in out + err and "evil\\x1b[2J.mcap" in err
