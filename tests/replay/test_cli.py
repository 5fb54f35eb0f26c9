"""`climb replay`: --save, --serve (127.0.0.1 only, stopped cleanly), and bad input."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from climb.cli import main
from climb.replay.serve import free_port

CLIMB = [sys.executable, "-m", "climb.cli"]


def test_save_writes_the_rrd_and_prints_its_path(trial_path, tmp_path, capsys):
    out = tmp_path / "one.rrd"
    assert main(["replay", str(trial_path), "--save", str(out)]) == 0
    stdout = capsys.readouterr().out.strip().splitlines()
    assert stdout[-1] == str(out) and out.stat().st_size > 0


def test_not_mcap_is_one_line_error_without_traceback(tmp_path):
    bad = tmp_path / "bad.mcap"
    bad.write_text("this is not a recording\n")
    proc = subprocess.run(CLIMB + ["replay", str(bad), "--save", str(tmp_path / "x.rrd")],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"climb replay: error: {bad}: not an MCAP file (bad magic bytes)"]
    assert not (tmp_path / "x.rrd").exists()


def test_missing_file_and_bad_save_name(tmp_path, trial_path, capsys):
    assert main(["replay", str(tmp_path / "none.mcap"), "--save", str(tmp_path / "x.rrd")]) == 2
    assert main(["replay", str(trial_path), "--save", str(tmp_path / "x.txt")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"climb replay: error: {tmp_path / 'none.mcap'}: no such file",
                   f"climb replay: error: --save {tmp_path / 'x.txt'}: the file name must end in .rrd"]


def test_truncated_file_says_partial_on_stderr(truncated_path, tmp_path, capsys):
    out = tmp_path / "partial.rrd"
    assert main(["replay", str(truncated_path), "--save", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"climb replay: {truncated_path}: partial recording:" in err
    assert out.exists()


def _listening(port: int) -> set[str]:
    """Local addresses (hex, as in /proc/net/tcp*) listening on `port`."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not os.path.exists(table):
            continue
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            addr, p = fields[1].rsplit(":", 1)
            if int(p, 16) == port and fields[3] == "0A":  # 0A = LISTEN
                found.add(addr)
    return found


@pytest.mark.skipif(not os.path.exists("/proc/net/tcp"), reason="needs Linux /proc/net/tcp")
def test_serve_binds_loopback_only_and_stops_on_sigterm(trial_path):
    web, grpc = free_port(), free_port()
    proc = subprocess.Popen(CLIMB + ["replay", str(trial_path), "--serve", "--web-port", str(web),
                                     "--grpc-port", str(grpc)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = ""
        deadline = time.monotonic() + 600  # polls; the limit only bounds a broken run
        while time.monotonic() < deadline and not line.startswith("http://"):
            line = proc.stdout.readline().strip()
            if proc.poll() is not None:
                break
        assert line.startswith(f"http://127.0.0.1:{web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}"), (
            line, proc.stderr.read() if proc.poll() is not None else "")
        loopback = {"0100007F"}  # 127.0.0.1, little-endian hex
        assert _listening(web) == loopback and _listening(grpc) == loopback
    finally:
        proc.send_signal(signal.SIGTERM)
        code = proc.wait(timeout=300)
    assert code == 0
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and (_listening(web) or _listening(grpc)):
        time.sleep(0.1)
    assert not _listening(web) and not _listening(grpc), "the rerun server outlived climb replay"


def test_serve_on_a_busy_port_is_a_one_line_error(trial_path):
    import socket

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        proc = subprocess.run(CLIMB + ["replay", str(trial_path), "--serve", "--web-port", str(port),
                                       "--grpc-port", str(free_port())],
                              capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines()[-1].startswith(
        "climb replay: error: rerun --serve-web exited with code")
    assert "Traceback" not in proc.stderr
