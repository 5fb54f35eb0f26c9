"""Two short recordings with a hidden model (ground friction 0.8, lateral ratio 0.4), made
once per test session by the real recorder (pybullet, 2.5 s each)."""

from __future__ import annotations

from pathlib import Path

import pytest

from climb.config import TrialConfig

HIDDEN = {"ground.friction": 0.8, "robot.lateral_friction_ratio": 0.4}
SPACE = """
name = "tiny"
[base]
physics.engine = "pybullet"
[space]
"ground.friction" = { uniform = [0.6, 1.2] }
"robot.lateral_friction_ratio" = { uniform = [0.3, 0.6] }
[objective]
horizon_s = 2.0
sample_dt_s = 0.1
"""


@pytest.fixture(scope="session")
def hidden_recordings(tmp_path_factory) -> list[Path]:
    from climb.record.runner import run_trial

    out = tmp_path_factory.mktemp("hidden")
    paths = []
    for strategy, y0 in (("fa", -0.1425), ("baseline", 0.0)):
        cfg = TrialConfig().with_overrides({**HIDDEN, "control.strategy": strategy, "start.y0_m": y0,
                                            "duration_s": 2.5})
        paths.append(run_trial(cfg, out).path)
    return paths


@pytest.fixture()
def space_file(tmp_path) -> Path:
    p = tmp_path / "space.toml"
    p.write_text(SPACE)
    return p
