"""Issue 34 item 12: `climb sweep --dry-run` of ``[random] samples = 100000`` took minutes
(3 ms a world, most of it rebuilding the whole config from dicts and evaluating type hints
for every world). A world now costs a `dataclasses.replace` of the sections it changes;
every world stays what it was: world i keeps its own generator, and the trial ids of the
first worlds are 16d7abf's (listed here). The time itself is measured by
benchmarks/dry_run.py, not here (tests do not time the machine)."""

from __future__ import annotations

import dataclasses
import hashlib
from pathlib import Path

import pytest

import climb.config.fields as fields_mod
from climb.config import TrialConfig
from climb.errors import ConfigError
from climb.sweep.experiment import experiment_from_dict

REPO = Path(__file__).resolve().parents[2]

#: The trial ids 16d7abf gives the first worlds (``--samples 3``): the first four and the
#: last two trials, and a digest of all of them, in order.
IDS_16D7ABF = {
    "uncertainty.toml": (324, ["19a9a2dc3afe", "6969d1dc95ae", "4d45a611d84d", "29e0a0a58ed8"],
                         ["4cef444f6874", "58d724fa7d07"], "01db54fb84529d77"),
    "benchmark.toml": (45, ["05e30844521f", "e52e8b539991", "fe6035f26cc1", "fdd47d7277b9"],
                       ["60b2162b6950", "61d79fbe99a0"], "c866c7a28041c1c5"),
}


#: Fields added to a shipped experiment after 16d7abf (each in its own `stream`, so the
#: other draws stay): without them the first worlds are 16d7abf's.
ADDED_SINCE = {"uncertainty.toml": ("sphere.rolling_friction",)}


@pytest.mark.parametrize("name", list(IDS_16D7ABF))
def test_the_first_worlds_keep_their_trial_ids(name):
    from climb.config import load_toml

    n, first, last, digest = IDS_16D7ABF[name]
    path = REPO / "data" / "experiments" / name
    data = load_toml(path)
    data["random"] = {k: v for k, v in data["random"].items() if k not in ADDED_SINCE.get(name, ())}
    data["random"]["samples"] = 3
    data.pop("stop", None)  # a run control, in no trial id (its max would exceed 3 samples)
    ids = experiment_from_dict(data, str(path)).trial_ids
    assert (len(ids), ids[:4], ids[-2:]) == (n, first, last)
    assert hashlib.sha256("\n".join(ids).encode()).hexdigest()[:16] == digest


def test_a_world_does_not_rebuild_the_config(monkeypatch):
    calls = {"n": 0}
    real = fields_mod.build

    def counting(*a, **k):
        calls["n"] += 1
        return real(*a, **k)

    monkeypatch.setattr(fields_mod, "build", counting)
    import climb.config.sections as sections

    monkeypatch.setattr(sections, "build", counting)
    exp = experiment_from_dict({"name": "r", "random": {
        "samples": 500, "seed": 1, "sphere.radius_m": {"uniform": [0.04, 0.07]},
        "robot.lateral_friction_ratio": {"uniform": [0.3, 0.7]},
        "control.rate_hz": {"choice": [10.0, 60.0]}}}, "test")
    assert len(exp) == 500
    assert calls["n"] < 50  # 16d7abf: 11 builds (one per section) for every world


OVERRIDES = [
    {"start.y0_m": -0.1}, {"robot.mass_kg": 20}, {"seed": 7, "duration_s": 5},
    {"physics.engine": "mujoco", "mujoco.contact_timeconst_s": 0.02},
    {"control.strategy": "baseline", "control.rate_hz": 30.0},
    {"ground.slope_deg": 10.0, "ground.yaw_deg": 90.0},
    {"pybullet.contact_stiffness_n_m": 1e5}, {"wall_limit_s": 5.0},
]


def _general(cfg: TrialConfig, ov: dict) -> TrialConfig:
    data = cfg.to_dict()
    data["obstacles"] = [dict(o) for o in data["obstacles"]]
    for path, value in ov.items():
        node = data
        *head, leaf = path.split(".")
        for part in head:
            node = node[part]
        node[leaf] = value
    return TrialConfig.from_dict(data, source="override")


@pytest.mark.parametrize("ov", OVERRIDES, ids=lambda o: ",".join(o))
def test_the_fast_path_gives_the_same_config(ov):
    cfg = TrialConfig()
    fast = cfg.with_overrides(ov)
    slow = _general(cfg, ov)
    assert fast == slow and fast.canonical_json() == slow.canonical_json()
    assert fast.trial_id == slow.trial_id and dataclasses.asdict(fast) == fast.to_dict()


@pytest.mark.parametrize("ov, words", [
    ({"robot.mass_kg": -1.0}, "override: robot.mass_kg = -1.0: must be > 0"),
    ({"robot.mass_kg": "heavy"}, "override: robot.mass_kg = 'heavy': expected float"),
    ({"control.rate_hz": 100.0}, "nearest valid rates"),
    ({"robot.nonsense": 1.0}, "unknown config field"),
])
def test_refusals_keep_their_messages(ov, words):
    with pytest.raises(ConfigError, match=words.replace("(", r"\(").replace(")", r"\)")):
        TrialConfig().with_overrides(ov)
