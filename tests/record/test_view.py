"""`climb record --view`: the trial streamed to rerun while it is simulated (headless:
into a .rrd via --view-save, read back), the MCAP the same with and without it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

from climb.trialfile import read_trial

CLIMB = str(Path(sys.executable).with_name("climb"))
ARGS = ["record", "--strategy", "fa", "--y0", "-0.1425", "--seed", "1", "--duration", "6"]


def _rows(rrd: Path) -> Counter:
    """Temporal rows per entity of a .rrd, read back headless."""
    from rerun.chunk import RrdReader

    rows: Counter = Counter()
    for chunk in RrdReader(rrd).stream().to_chunks():
        if chunk.timeline_names:
            rows[chunk.entity_path] += chunk.num_rows
    return rows


def _record(out: Path, *extra: str) -> Path:
    res = subprocess.run([CLIMB, *ARGS, "--out", str(out), *extra], capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0 and "Traceback" not in res.stderr, res.stderr
    return Path(res.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_view_streams_the_replay_entities_and_leaves_the_mcap_unchanged(tmp_path: Path) -> None:
    live = tmp_path / "live.rrd"
    plain = _record(tmp_path / "plain")
    viewed = _record(tmp_path / "viewed", "--view-save", str(live))
    assert live.exists() and not list(tmp_path.glob(".*.part"))

    # The MCAP: same messages (bytes, log times, order), metadata and attachments; only
    # the wall time the trial took differs.
    a, b = read_trial(plain), read_trial(viewed)
    assert a.complete and b.complete
    assert set(a.topics) == set(b.topics)
    for t in a.topics:
        assert a.topics[t].data == b.topics[t].data, t
        assert a.topics[t].log_time_ns == b.topics[t].log_time_ns, t
    strip = lambda m: {k: v for k, v in m.items() if k != "wall_time_s"}  # noqa: E731
    assert {k: strip(v) for k, v in a.metadata.items()} == {k: strip(v) for k, v in b.metadata.items()}
    assert a.attachments == b.attachments

    # The live stream: every entity `climb replay` writes for this file, one row per step.
    replayed = tmp_path / "replay.rrd"
    res = subprocess.run([CLIMB, "replay", str(viewed), "--save", str(replayed)],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    live_rows = _rows(live)
    replay_rows = _rows(replayed)
    assert set(live_rows) == set(replay_rows)
    n = len(b.topic("/stability"))
    for entity in ("/world/robot", "/world/sphere", "/world/support/p2", "/world/contacts/points",
                   "/plots/s/s", "/plots/tracks/c_left"):
        assert live_rows[entity] >= n and replay_rows[entity] >= n, entity
        assert live_rows[entity] - replay_rows[entity] <= 10, entity  # style rows per batch


@pytest.mark.parametrize("extra, words", [
    (["--view-save", "live.txt"], "must end in .rrd"),
    (["--view-url", "http://example.org"], "expected rerun+http://"),
    (["--view", "--view-save", "a.rrd"], "choose one of"),
])
def test_bad_view_options_are_one_line_errors(tmp_path: Path, extra: list[str], words: str) -> None:
    res = subprocess.run([CLIMB, *ARGS, "--out", str(tmp_path), *extra], capture_output=True,
                         text=True, timeout=300, cwd=tmp_path)
    assert res.returncode == 2
    assert "Traceback" not in res.stderr and words in res.stderr
    assert not list(tmp_path.glob("*.mcap*"))


@pytest.mark.slow
def test_inline_writer_writes_the_same_file(tmp_path: Path) -> None:
    """CLIMB_RECORD_WRITER=inline (sweep workers on full cores) and the default writer
    process give the same messages and metadata."""
    import os

    env = dict(os.environ, CLIMB_RECORD_WRITER="inline")
    res = subprocess.run([CLIMB, *ARGS, "--out", str(tmp_path / "inline")], capture_output=True,
                         text=True, timeout=300, env=env)
    assert res.returncode == 0, res.stderr
    a = read_trial(Path(res.stdout.strip().splitlines()[-1]))
    b = read_trial(_record(tmp_path / "process"))
    for t in a.topics:
        assert a.topics[t].data == b.topics[t].data, t
    strip = lambda m: {k: v for k, v in m.items() if k != "wall_time_s"}  # noqa: E731
    assert {k: strip(v) for k, v in a.metadata.items()} == {k: strip(v) for k, v in b.metadata.items()}


def _server_pids(web_port: int) -> list[int]:
    """Live processes serving rerun's web viewer on `web_port` (by command line)."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            argv = (d / "cmdline").read_bytes().split(b"\0")
            state = (d / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z" and b"--serve-web" in argv and str(web_port).encode() in argv:
            out.append(int(d.name))
    return out


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_a_signal_to_climb_record_view_leaves_no_rerun_server(tmp_path: Path, sig) -> None:
    """Issue 21 item 3: the web server `climb record --view` started dies with it."""
    from climb.replay.serve import free_port

    web, grpc = free_port(), free_port()
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.Popen([sys.executable, "-m", "climb.cli", "record", "--view", "--web-port",
                             str(web), "--grpc-port", str(grpc), "--duration", "0.2", "--set",
                             "start.settle_s=0.1", "--out", str(tmp_path)],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        for line in proc.stderr:  # the line comes, or stderr closes (the process ended)
            if "until Ctrl-C" in line:
                break
        assert _server_pids(web), "the server did not start"
        proc.send_signal(sig)
        proc.wait(timeout=300)
        t0 = time.monotonic()  # polls; the limit only bounds a broken run
        while _server_pids(web) and time.monotonic() - t0 < 300:
            time.sleep(0.05)
        assert not _server_pids(web)
    finally:
        for pid in _server_pids(web):
            os.kill(pid, signal.SIGKILL)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=60)
    if sig == signal.SIGTERM:
        assert proc.returncode == 143
