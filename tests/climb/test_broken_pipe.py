"""`climb COMMAND | head`: a reader that goes away ends any command quietly (issue 33 item 8).

stdout is a pipe whose reading end is closed before the command starts, so every write
meets EPIPE at once (deterministic, unlike a real `| head`, which closes when it likes).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from climb.cli import EXIT_BROKEN_PIPE

REPO = Path(__file__).resolve().parents[2]
SAMPLE = REPO / "data/samples/fa_pybullet_y-0.1425_s1_c3cb9fd32d1f.mcap"


def _run_into_a_closed_pipe(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    r, w = os.pipe()
    os.close(r)
    try:
        return subprocess.run([sys.executable, "-m", "climb.cli", *args], stdout=w,
                              stderr=subprocess.PIPE, text=True, cwd=cwd, timeout=600,
                              env=dict(os.environ, PYTHONPATH=str(REPO)))
    finally:
        os.close(w)


@pytest.mark.parametrize("args", [
    ["config"],
    ["config", "robot"],
    ["sweep", str(REPO / "data/experiments/smoke.toml"), "--dry-run", "--out", "unused"],
    ["analyze", str(SAMPLE), "--out", "report"],
    ["replay", str(SAMPLE), "--save", "fa.rrd"],
], ids=["config", "config-robot", "sweep-dry-run", "analyze", "replay-save"])
def test_a_closed_pipe_ends_the_command_quietly(tmp_path, args):
    res = _run_into_a_closed_pipe(args, tmp_path)
    assert "Broken pipe" not in res.stderr and "Traceback" not in res.stderr, res.stderr
    assert "Exception ignored" not in res.stderr, res.stderr
    assert res.returncode == EXIT_BROKEN_PIPE, res.stderr


def test_help_into_a_closed_pipe_is_quiet(tmp_path):
    res = _run_into_a_closed_pipe(["record", "--help"], tmp_path)
    assert res.stderr == "" and res.returncode in (0, EXIT_BROKEN_PIPE)
