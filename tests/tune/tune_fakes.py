"""A stand-in trial function for the tuner's fast tests (never used by the real CLI).

`fake_tune_trial(cfg, out_dir)` builds the candidate's strategy (its parameters) and
writes a synthetic recording (climb.testing) that `climb analyze` classifies as climbed
when ``steer_inner > 10 y0`` and as riding the sphere otherwise, so the climb rate is a
known function of the candidate's parameters and the worlds; ``steer_inner < -0.9`` raises.
The recording carries the config's trial id and today's provenance, as the recorder's
does (so its world is known and a resume keeps it).
"""

from __future__ import annotations

from pathlib import Path

from climb.config import TrialConfig
from climb.strategy import load_strategy
from tests.sweep.sweep_fakes import write_scenario_trial


def fake_climbs(steer_inner: float, y0_m: float) -> bool:
    return steer_inner > 10 * y0_m


def fake_tune_trial(cfg: TrialConfig, out_dir: Path) -> Path:
    s = load_strategy(cfg.control.strategy).build(cfg)
    inner = s.p.steer_inner
    if inner < -0.9:
        raise RuntimeError("steer_inner < -0.9 breaks the fake")
    kind = "climbed" if fake_climbs(inner, cfg.start.y0_m) else "riding_sphere"
    return write_scenario_trial(cfg, kind, out_dir)
