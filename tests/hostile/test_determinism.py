"""Same config and seed -> identical message payloads: in-process, across processes, in a pool.

Compared: every message's bytes and log time per topic, the attachment, and the metadata
except the keys that hold wall-clock time (``wall_time_s``). Chunk boundaries are not
compared (the writer closes chunks on a wall-time rule), only what the file says.
"""

from __future__ import annotations

import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import pytest

from climb.config import TrialConfig
from climb.trialfile import read_trial

pytestmark = pytest.mark.slow

CLIMB = str(Path(sys.executable).with_name("climb"))
#: Metadata keys that may differ between identical runs (wall-clock time).
VOLATILE_KEYS = frozenset({"wall_time_s"})


def _cfg(seed: int, y0_m: float = -0.1425) -> TrialConfig:
    return TrialConfig().with_overrides({"duration_s": 1.5, "seed": seed, "start.y0_m": y0_m})


def fingerprint(path: Path) -> dict:
    rec = read_trial(path)
    assert rec.complete, rec.error
    return {
        "name": path.name,
        "topics": {t: (td.schema_name, td.log_time_ns, td.data) for t, td in rec.topics.items()},
        "metadata": {n: {k: v for k, v in m.items() if k not in VOLATILE_KEYS}
                     for n, m in rec.metadata.items()},
        "attachments": rec.attachments,
    }


def _assert_same(a: dict, b: dict) -> None:
    assert a["name"] == b["name"]
    assert a["topics"].keys() == b["topics"].keys()
    for topic in a["topics"]:
        sa, ta, da = a["topics"][topic]
        sb, tb, db = b["topics"][topic]
        assert (sa, ta) == (sb, tb), topic
        diff = next((i for i, (x, y) in enumerate(zip(da, db)) if x != y), None)
        assert len(da) == len(db) and diff is None, f"{topic}: first difference at message {diff}"
    assert a["metadata"] == b["metadata"]
    assert a["attachments"] == b["attachments"]


def _record(cfg: TrialConfig, out: str) -> str:
    from climb.record.runner import run_trial
    return str(run_trial(cfg, Path(out)).path)


def test_in_process_twice_and_in_a_subprocess(tmp_path: Path) -> None:
    from climb.record.runner import run_trial

    cfg = _cfg(seed=3)
    a = fingerprint(run_trial(cfg, tmp_path / "a").path)
    b = fingerprint(run_trial(cfg, tmp_path / "b").path)
    assert sum(len(v[2]) for v in a["topics"].values()) > 500
    _assert_same(a, b)
    proc = subprocess.run([CLIMB, "record", "--strategy", cfg.control.strategy, "--y0",
                           repr(cfg.start.y0_m), "--seed", "3", "--duration", "1.5", "--out",
                           str(tmp_path / "c")], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    _assert_same(a, fingerprint(Path(proc.stdout.strip().splitlines()[-1])))


def test_two_process_pool_matches_serial(tmp_path: Path) -> None:
    cfgs = [_cfg(seed=1), _cfg(seed=2, y0_m=-0.10)]
    serial = [fingerprint(Path(_record(c, str(tmp_path / "serial")))) for c in cfgs]
    assert serial[0]["topics"]["/robot/state"][2] != serial[1]["topics"]["/robot/state"][2]
    with ProcessPoolExecutor(max_workers=2, mp_context=get_context("spawn")) as pool:
        paths = list(pool.map(_record, cfgs, [str(tmp_path / "pool")] * len(cfgs)))
    for s, p in zip(serial, paths):
        _assert_same(s, fingerprint(Path(p)))
