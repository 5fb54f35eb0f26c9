"""Shared fixtures: one short real recording per session (physics, ~1 s)."""

from __future__ import annotations

import pytest

from climb.config import TrialConfig


@pytest.fixture(scope="session")
def short_fa_recording(tmp_path_factory):
    """A 1.5 s `fa` trial at the paper's y0 = -0.1425 (real pybullet, real MCAP)."""
    from record.runner import run_trial

    cfg = TrialConfig().with_overrides({"control.strategy": "fa", "start.y0_m": -0.1425, "duration_s": 1.5})
    return run_trial(cfg, tmp_path_factory.mktemp("short_fa"))
