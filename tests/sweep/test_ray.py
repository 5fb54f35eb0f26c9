"""The Ray backend: the same sweep on a local Ray instance (bound to 127.0.0.1) gives the
same trials, ids, outcomes and message payloads as the local process pool."""

from __future__ import annotations

import io
import os
import sys
from pathlib import Path

import pytest

# Ray's node IP on Linux defaults to the machine's outward address even when asked for
# 127.0.0.1 (it "resolves" localhost); with clusters disabled it uses the loopback
# address, and from Ray 2.5x every server binds to the node IP. Must be set before import.
os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")

from climb.errors import SweepError  # noqa: E402
from climb.trialfile import read_trial  # noqa: E402
from climb.sweep.backends import LocalBackend, RayBackend  # noqa: E402
from climb.sweep.experiment import load_experiment  # noqa: E402
from climb.sweep.runner import run_sweep  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
SMOKE = REPO / "data" / "experiments" / "smoke.toml"


def test_without_ray_installed_the_error_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(SweepError, match=r"pip install climb\[ray\]") as err:
        RayBackend("auto")
    assert "\n" not in str(err.value)


def _listening_non_loopback() -> set[tuple[str, int]]:
    import psutil
    loopback = ("127.", "::ffff:127.", "::1")
    return {(c.laddr.ip, c.laddr.port) for c in psutil.net_connections(kind="inet")
            if c.status == psutil.CONN_LISTEN and not c.laddr.ip.startswith(loopback)}


@pytest.fixture
def local_ray():
    ray = pytest.importorskip("ray")
    before = _listening_non_loopback()
    ray.init(num_cpus=2, include_dashboard=False, _node_ip_address="127.0.0.1",
             log_to_driver=False, configure_logging=False)
    try:
        yield ray, before
    finally:
        ray.shutdown()


def _payloads(path: Path) -> dict[str, list[tuple[int, bytes]]]:
    rec = read_trial(path)
    assert rec.complete, rec.error
    return {t: list(zip(td.log_time_ns, td.data)) for t, td in rec.topics.items()}


@pytest.mark.slow
def test_ray_sweep_equals_local_sweep(tmp_path, local_ray):
    ray, before = local_ray
    assert ray.util.get_node_ip_address() == "127.0.0.1"
    assert _listening_non_loopback() <= before, "Ray listens on a non-loopback address"
    exp = load_experiment(SMOKE)
    local = run_sweep(exp, tmp_path / "local", LocalBackend(2), progress_stream=io.StringIO())
    remote = run_sweep(exp, tmp_path / "ray", RayBackend(None), progress_stream=io.StringIO())
    assert not local.failed and not remote.failed
    assert [p.name for p in local.paths] == [p.name for p in remote.paths]
    assert len(local.paths) == len(exp)
    reasons_l = {r.trial_id: r.termination_reason for r in local.results}
    reasons_r = {r.trial_id: r.termination_reason for r in remote.results}
    assert reasons_l == reasons_r and set(reasons_l) == set(exp.trial_ids)
    for a, b in zip(local.paths, remote.paths):
        pa, pb = _payloads(a), _payloads(b)
        assert pa.keys() == pb.keys() and len(pa["/command"]) > 10
        assert pa == pb, f"{a.name}: messages differ between the backends"
        ma, mb = (read_trial(p, topics=set()).metadata["trial"] for p in (a, b))
        ma.pop("wall_time_s", None), mb.pop("wall_time_s", None)
        assert ma == mb
    # resuming on Ray skips everything already there
    again = run_sweep(exp, tmp_path / "ray", RayBackend(None), progress_stream=io.StringIO())
    assert again.skipped == len(exp) and not again.results
