"""Shared fixtures: one short real recording per session (physics, ~1 s)."""

from __future__ import annotations

import pytest

from climb.config import TrialConfig


def _ode_available() -> bool:
    from climb.record.ode_binding import available

    return available()


#: ODE needs Debian's libode8 (.ci/install-ode.sh); without it its cases skip with that message.
ODE = pytest.param("ode", marks=pytest.mark.skipif(not _ode_available(),
                                                   reason="libode.so.8 missing: apt-get install -y libode8"))
ENGINES = ("pybullet", "mujoco", ODE)


@pytest.fixture(scope="session", params=ENGINES)
def short_fa_recording(request, tmp_path_factory):
    """A 1.5 s `fa` trial at the paper's y0 = -0.1425 (real physics, real MCAP), once per
    engine: every test using it checks both engines' recordings the same way."""
    from climb.record.runner import run_trial

    cfg = TrialConfig().with_overrides({"control.strategy": "fa", "start.y0_m": -0.1425, "duration_s": 1.5,
                                        "physics.engine": request.param})
    return run_trial(cfg, tmp_path_factory.mktemp(f"short_fa_{request.param}"))
