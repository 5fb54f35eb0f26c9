"""A short real trial (record.runner, pybullet) replayed end to end, and odd inputs."""

from __future__ import annotations

import json
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from climb.cli import main
from climb.config import TrialConfig
from climb.errors import ReplayError
from climb.trialfile import TrialWriter, read_trial
from climb.replay import layout as L
from climb.replay import rerun_io
from climb.replay.load import load_replay
from climb.replay.rerun_io import rerun_executable, write_rrd
from climb.record.runner import run_trial


@pytest.mark.slow
def test_recorded_trial_replays_one_row_per_step(tmp_path):
    cfg = TrialConfig().with_overrides({"duration_s": 1.5, "start.y0_m": -0.1425})
    mcap = run_trial(cfg, tmp_path).path
    rec = read_trial(mcap)
    n = len(rec.topic("/stability"))
    assert n > 60
    data = load_replay(mcap)
    assert data.shapes_source == "scene" and data.complete
    rrd = write_rrd(data, tmp_path / "real.rrd")
    assert subprocess.run([rerun_executable(), "rrd", "verify", str(rrd)], capture_output=True,
                          timeout=300).returncode == 0
    rows: dict[str, int] = {}
    for chunk in RrdReader(rrd).stream().to_chunks():
        if chunk.timeline_names:
            rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    for entity in (f"{L.PLOT_S}/s", f"{L.PLOT_MOTION}/motion", L.CONTACT_POINTS, L.ROBOT, L.SPHERE):
        assert rows[entity] == n, entity


def test_mcap_without_trial_topics_is_a_one_line_error(tmp_path):
    path = tmp_path / "empty.mcap"
    with TrialWriter(path) as w:
        w.add_metadata("trial_config", {"trial_id": "x"})
    with pytest.raises(ReplayError, match=r"no trial messages in this MCAP.*climb record"):
        load_replay(path)


def test_messages_breaking_the_schema_are_a_one_line_error(tmp_path):
    path = tmp_path / "odd.mcap"
    with TrialWriter(path) as w:
        w.write("/contacts", 0, {"timestamp": {"sec": 0, "nsec": 0}, "contacts": [{"oops": 1}]})
    with pytest.raises(ReplayError, match=r"odd.mcap: messages do not match the climb schemas"):
        load_replay(path)


def test_viewer_gets_a_finished_rrd_and_the_temp_file_is_removed(trial_path, tmp_path,
                                                                 monkeypatch, capsys):
    """The default (no --save/--serve) opens the native viewer on a complete .rrd."""
    seen = tmp_path / "seen.json"
    fake = tmp_path / "rerun"
    fake.write_text(textwrap.dedent(f"""\
        #!{sys.executable}
        import json, sys, pathlib
        rrd = pathlib.Path(sys.argv[1])
        json.dump({{"argv": sys.argv[1:], "size": rrd.stat().st_size}}, open({str(seen)!r}, "w"))
        """))
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setattr(rerun_io, "rerun_executable", lambda: str(fake))
    monkeypatch.setenv("DISPLAY", ":0")
    assert main(["replay", str(trial_path)]) == 0
    got = json.loads(seen.read_text())
    assert got["size"] > 0 and got["argv"][1:] == ["--bind", "127.0.0.1"]
    assert not Path(got["argv"][0]).exists()  # the temporary .rrd is gone


def test_no_display_says_what_to_use_instead(trial_path, monkeypatch, capsys):
    if not sys.platform.startswith("linux"):
        pytest.skip("display detection is Linux-only")
    for var in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"):
        monkeypatch.delenv(var, raising=False)
    assert main(["replay", str(trial_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "use --serve" in err[0] and "--save OUT.rrd" in err[0]
