"""record/msgjson.c writes a control step's messages as exactly the bytes orjson writes for
record/messages_out.py's dicts: on every step of real trials in every engine, on hand-made
steps with the values orjson treats specially, and float by float."""

from __future__ import annotations

import math
import random
import struct

import orjson
import pytest

from climb.config import TrialConfig
from climb.geometry import RobotFrame
from climb.record import messages_out as mo
from climb.record import ode_binding
from climb.record.episode import StepRecord
from climb.record.sense import RawContact
from climb.strategy import Command, Observation

_msgjson = pytest.importorskip("climb.record._msgjson", reason="record/msgjson.c is not built (no C compiler?)")


def _python(rec) -> list[tuple[str, bytes]]:
    return mo.encode_step(rec, fast=False)


class _Collect:
    """A recorder that keeps the step records and drops everything else."""

    def __init__(self):
        self.steps: list[StepRecord] = []

    def step(self, rec):
        self.steps.append(rec)

    def write(self, *args):
        pass

    def add_metadata(self, *args):
        pass

    def add_attachment(self, *args):
        pass


def _records(overrides: dict | TrialConfig) -> list[StepRecord]:
    from climb.record.engines import make_world
    from climb.record.episode import Episode
    from climb.record.runner import record_episode
    from climb.record.scene import draw_perturbation
    from climb.strategy import load_strategy

    cfg = overrides if isinstance(overrides, TrialConfig) else \
        TrialConfig().with_overrides({"duration_s": 2.0, **overrides})
    loaded = load_strategy(cfg.control.strategy)
    pert = draw_perturbation(cfg)
    rec = _Collect()
    with make_world(cfg) as w:
        ep = Episode(w, cfg)
        ep.settle(pert)
        record_episode(ep, rec, loaded, loaded.build(cfg), pert)
    return rec.steps


@pytest.mark.slow
@pytest.mark.parametrize("overrides", [
    {"control.strategy": "fa", "start.y0_m": -0.1425},
    {"physics.engine": "mujoco", "control.strategy": "fa", "start.y0_m": -0.1425},
    {"physics.engine": "ode", "control.strategy": "robust", "start.y0_m": -0.05},
    {"control.strategy": "baseline", "ground.slope_deg": 10.0, "sense.ground_points": "crawler_mean"},
], ids=["pybullet-fa", "mujoco-fa", "ode-robust", "pybullet-slope"])
def test_every_step_of_a_real_trial_is_orjsons_bytes(overrides):
    if overrides.get("physics.engine") == "ode" and not ode_binding.available():
        pytest.skip("libode8 is not installed")
    steps = _records(overrides)
    assert len(steps) > 100 and any(r.window for r in steps) and any(r.contacts for r in steps)
    for rec in steps:
        assert _msgjson.step(rec) == _python(rec)


@pytest.mark.slow
def test_a_scenario_of_several_obstacles_is_orjsons_bytes():
    obstacles = [{"shape": "sphere", "radius_m": 0.05},
                 {"shape": "box", "length_m": 0.1, "width_m": 0.1, "height_m": 0.08, "x_m": -0.3, "y_m": 0.1},
                 {"shape": "cylinder", "radius_m": 0.04, "length_m": 0.3, "x_m": 0.4}]
    steps = _records(TrialConfig.from_dict({"obstacles": obstacles, "duration_s": 1.0}))
    assert all(len(r.states) == 3 for r in steps)
    for rec in steps:
        assert _msgjson.step(rec) == _python(rec)


def _obs(**kw) -> Observation:
    base = dict(t_s=0.5, frame=RobotFrame((0.1, -0.2, 0.03), (0.01, -0.02, 0.3, math.sqrt(1 - 0.0905))),
                com=(0.1, -0.2, 0.1), p1=None, p2=(0.2, 0.0, 0.05), p3=(1e-5, -1.5e-5, 2e-7),
                p1_robot=None, p2_robot=(0.2, 0.0), p3_robot=(-0.0, 1e16), p_robot=(0.0, 0.0),
                s_rad=None, theta_rad=(0.1, float("nan"), -0.3), in_d2=True, in_d1=False, tilt_rad=0.1,
                sphere_robot=(0.2, 0.0, 0.05), sphere_contact=True, p2_body="sphere",
                obstacle_loads_n=(("sphere", 12.5), ("obstacle_1", 3)))
    base.update(kw)
    return Observation(**base)


def _contact(**kw) -> RawContact:
    base = dict(body_a="robot", link_a="left_belt", body_b="ground", link_b="base",
                position_on_b=(1e-6, -2.5e-5, 123456789.125), normal_on_b=(0.0, 0.0, 1.0), distance_m=-0.0,
                normal_force_n=float("inf"), friction_1_n=3, friction_1_dir=(1.0, 0.0, 0.0),
                friction_2_n=-1e-300, friction_2_dir=(0.0, 1.0, 0.0))
    base.update(kw)
    return RawContact(**base)


def _rec(**kw) -> StepRecord:
    sphere = ("sphere", "sphere", (0.1, 0.1, 0.1), (0.2, 0.0, 0.05), (0.0, 0.0, 0.0, 1.0), (1e-5, 0.0, 0.0),
              (0.0, -0.0, 5e-324))
    base = dict(t_ns=12_345_678_901, origin=(0.1, -0.2, 0.03), q=(0.01, -0.02, 0.3, math.sqrt(1 - 0.0905)),
                lin=(0.1, 2, None), ang=None, states=[sphere], contacts=[_contact()],
                window=[(12_337_345_567, [_contact(link_a="right_front_sprocket")]), (12_341_512_234, [])],
                obs=_obs(), cmd=Command(2, -3.0, 0.0, 'pivot "left" \\ \n\t\x01 é'), strategy="fa",
                slope_deg=0.0)
    base.update(kw)
    return StepRecord(**base)


def test_values_orjson_writes_its_own_way_are_written_the_same():
    """NaN/inf (null), -0.0, exponents -5 and below, huge and tiny floats, ints among
    floats, None, escapes and UTF-8 in strings, several obstacles and a load of an int."""
    rec = _rec()
    assert _msgjson.step(rec) == _python(rec)
    box = ("obstacle_1", "box", (0.1, 0.2, 0.05), (1, 2, 3), (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    rec = _rec(states=[rec.states[0], box], window=[], obs=_obs(p2_body=None, s_rad=-0.25, theta_rad=()))
    assert _msgjson.step(rec) == _python(rec)


def test_a_value_of_another_type_leaves_the_step_to_the_dicts_path():
    import numpy as np

    rec = _rec(lin=(np.float64(0.1), 0.0, 0.0))
    with pytest.raises(TypeError):
        _msgjson.step(rec)
    with pytest.raises(TypeError):  # orjson refuses it as before: nothing silently written
        mo.encode_step(rec)


def test_floats_are_written_as_orjson_writes_them():
    rng = random.Random(7)
    values = [0.0, -0.0, 1.0, 1e-5, 1.5e-5, 9.99e-6, 1e-6, 1e-7, 1e15, 1e16, 1e22, 5e-324, 1.7976931348623157e308,
              float("nan"), float("inf"), -float("inf"), 2 ** 63 - 1, -2 ** 63, 2 ** 64 - 1, True, False, None, "a"]
    values += [rng.random() * 10 ** rng.randint(-30, 30) * rng.choice((1, -1)) for _ in range(100_000)]
    values += [struct.unpack("d", struct.pack("Q", rng.getrandbits(64)))[0] for _ in range(50_000)]
    for v in values:
        assert _msgjson.dumps(v) == orjson.dumps(v), v


def test_the_recorder_writes_with_the_c_path(monkeypatch, tmp_path):
    """The recorder's messages come from record/msgjson.c when it is built (no silent fallback)."""
    calls = []
    real = _msgjson.step
    monkeypatch.setattr(mo, "_msgjson", type("M", (), {"step": staticmethod(lambda r: calls.append(1) or real(r))}))
    from climb.record.runner import run_trial

    monkeypatch.setenv("CLIMB_RECORD_WRITER", "inline")
    run_trial(TrialConfig().with_overrides({"duration_s": 0.1}), tmp_path)
    assert len(calls) == 7  # t = 0 .. 0.1 s at 60 Hz
