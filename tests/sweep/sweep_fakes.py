"""Stand-in trial functions for the sweep tests (never used by the real CLI).

`fake_trial(cfg, out_dir)` writes a small but real trial file with `TrialWriter`: its
messages are a deterministic function of the config, its metadata carries the trial id
and a termination reason, like the recorder's. CLIMB_FAKE_HOLD_AFTER=N: a trial that starts
when N finished recordings are in its folder writes its first message and then waits (up
to ten minutes, until the sweep stops it), so an interrupt test knows how many trials
finished whatever the machine's speed. CLIMB_FAKE_REASON forces the termination reason,
CLIMB_FAKE_PROVENANCE writes the strategy and model hashes as the recorder does; seed 13
raises. `outcome_trial` writes a synthetic trial (climb.testing) whose analysed outcome is
a known function of the config, with the config's trial id and today's provenance.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from climb.config import TrialConfig
from climb.trialfile import TrialWriter


def fake_outcome(cfg: TrialConfig) -> str:
    if cfg.control.strategy == "fa" or cfg.start.y0_m < -0.1:
        return "climbed_over"
    return "duration"


def fake_trial(cfg: TrialConfig, out_dir: Path) -> Path:
    if cfg.seed == 13:
        raise RuntimeError("seed 13 is unlucky")
    hold_after = os.environ.get("CLIMB_FAKE_HOLD_AFTER")
    hold = hold_after is not None and sum(
        p.suffix == ".mcap" for p in Path(out_dir).iterdir()) >= int(hold_after)
    path = Path(out_dir) / (cfg.file_stem + ".mcap")
    meta = {"config": cfg.canonical_json(), "trial_id": cfg.trial_id, "seed": cfg.seed,
            "strategy": cfg.control.strategy, "y0_m": cfg.start.y0_m}
    if os.environ.get("CLIMB_FAKE_PROVENANCE"):  # as the recorder: strategy and model hashes
        from climb.sweep.jobs import current_provenance

        meta.update(current_provenance(cfg), climb_version="fake")
    with TrialWriter(path, flush_interval_s=0.05) as w:
        w.add_metadata("trial_config", meta)
        steps = 10
        for i in range(steps):
            t_ns = i * 16_666_667
            w.write("/command", t_ns, {
                "timestamp": {"sec": 0, "nsec": t_ns}, "strategy": cfg.control.strategy,
                "motion": 3 if i > 5 else 1, "c_left_rad_s": cfg.start.y0_m * i,
                "c_right_rad_s": float(cfg.seed), "reason": "fake"})
            w.flush()
            if hold:  # mid-write (a .part) until the sweep stops this worker
                give_up = time.monotonic() + 600
                while time.monotonic() < give_up:
                    time.sleep(0.05)
        reason = os.environ.get("CLIMB_FAKE_REASON") or fake_outcome(cfg)
        w.add_metadata("trial", {**meta, "termination_reason": reason,
                                 "sim_duration_s": 0.15, "start_pose": json.dumps([0, 0, 0])})
    return path


def env_trial(cfg: TrialConfig, out_dir: Path) -> Path:
    """Raise with the worker's thread settings in the message (read back by a test)."""
    raise RuntimeError("env " + ",".join(f"{k}={os.environ.get(k)}" for k in
                                        ("OPENBLAS_NUM_THREADS", "POLARS_MAX_THREADS")))


#: `outcome_trial`: a strategy climbs a world when its sphere is smaller than this radius
#: (m); [random] "sphere.radius_m" = { uniform = [0.04, 0.07] } makes the climb rates known
#: (robust 5/6, edge_steer 1/2, baseline 1/3, fa 1/6); MuJoCo's fa climbs below 0.05 (1/3).
CLIMB_BELOW_M = {"robust": 0.065, "edge_steer": 0.055, "baseline": 0.05, "fa": 0.045}


def climbs(cfg: TrialConfig) -> bool:
    limit = CLIMB_BELOW_M[cfg.control.strategy]
    if cfg.control.strategy == "fa" and cfg.physics.engine == "mujoco":
        limit = 0.05
    return cfg.sphere.radius_m < limit


def outcome_trial(cfg: TrialConfig, out_dir: Path) -> Path:
    """A synthetic recording (climb.testing) that analyze classifies as climbed when
    `climbs(cfg)`, else as riding the sphere: the outcome is a known function of the
    strategy, the engine and the world (for the [stop] tests)."""
    return write_scenario_trial(cfg, "climbed" if climbs(cfg) else "riding_sphere", out_dir)


def write_scenario_trial(cfg: TrialConfig, kind: str, out_dir: Path) -> Path:
    """A synthetic recording of `kind` (climb.testing's scenarios) for `cfg`, carrying its
    trial id and today's provenance as the recorder's does (so a resume keeps it)."""
    from climb.testing import scenario, write_trial

    from climb.sweep.jobs import current_provenance

    trial = scenario(kind, duration_s=cfg.duration_s, rate_hz=cfg.control.rate_hz, config=cfg)
    if cfg.control.strategy not in _PROVENANCE:
        _PROVENANCE[cfg.control.strategy] = {k: v for k, v in current_provenance(cfg).items()
                                             if k != "strategy_unseen"}
    return write_trial(Path(out_dir) / (cfg.file_stem + ".mcap"), trial,
                       metadata_over={"trial_id": cfg.trial_id, **_PROVENANCE[cfg.control.strategy]})


_PROVENANCE: dict[str, dict[str, str]] = {}  # strategy -> its hashes (one load per process)
