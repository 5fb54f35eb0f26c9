"""ODE, the paper's engine (record/ode_world.py, record/ode_binding.py): the [ode] config
section and the trial id, the missing library, the world as Gazebo sets it up, and ODE
recordings under the same contract as the other engines'."""

from __future__ import annotations

import io
import json

import pytest

from climb.config import OdeConfig, TrialConfig
from climb.errors import ConfigError, RecordError
from climb.record import ode_binding
from climb.trialfile import read_trial

ODE = {"physics.engine": "ode"}
needs_ode = pytest.mark.skipif(not ode_binding.available(), reason=ode_binding.MISSING)


# ------------------------------------------------------------------------ config and trial id
def test_ode_defaults_are_gazebos():
    o = OdeConfig()
    assert (o.max_step_size_s, o.solver, o.iterations, o.sor, o.erp, o.cfm) == (0.001, "quick", 50, 1.3, 0.2, 0.0)
    assert (o.contact_max_correcting_vel_m_s, o.contact_surface_layer_m) == (100.0, 0.001)
    assert (o.contact_kp_n_m, o.contact_kd_n_s_m, o.friction_combination) == (1e12, 1.0, "min")
    assert o.track_model == "surface_motion"


@pytest.mark.parametrize("field, value", [("iterations", 0), ("erp", 1.5), ("sor", 0.0), ("cfm", -1e-5),
                                          ("solver", "dantzig"), ("friction_combination", "max"),
                                          ("track_model", "belt"), ("max_step_size_s", 0.1)])
def test_ode_fields_are_validated_with_their_name(field, value):
    with pytest.raises(ConfigError, match=rf"ode\.{field}"):
        TrialConfig().with_overrides({**ODE, f"ode.{field}": value})


def test_ode_refuses_what_it_does_not_model():
    with pytest.raises(ConfigError, match="robot.track_model"):
        TrialConfig().with_overrides({**ODE, "robot.track_model": "wheels"})
    with pytest.raises(ConfigError, match="physics.friction_model.*pyramid"):
        TrialConfig().with_overrides({**ODE, "physics.friction_model": "cone"})


def test_the_ode_section_leaves_pybullet_and_mujoco_trial_ids_unchanged():
    """Ids measured before the [ode] section existed: the section enters the hash only with
    physics.engine = "ode" or when it differs from its defaults."""
    assert TrialConfig().trial_id == "859e204747c1"
    for engine in ("pybullet", "mujoco"):
        cfg = TrialConfig().with_overrides({"physics.engine": engine})
        assert "ode" not in cfg.canonical_dict()
        changed = cfg.with_overrides({"ode.erp": 0.5})
        assert changed.canonical_dict()["ode"]["erp"] == 0.5 and changed.trial_id != cfg.trial_id
    ode = TrialConfig().with_overrides(ODE)
    assert ode.canonical_dict()["ode"] == OdeConfig().__dict__
    assert ode.trial_id != ode.with_overrides({"ode.contact_surface_layer_m": 0.0}).trial_id


# ------------------------------------------------------------------------ without the library
def test_missing_library_is_one_line_naming_the_package(monkeypatch, tmp_path, capsys):
    from climb.cli import main
    from climb.record.engines import make_world

    monkeypatch.setattr(ode_binding, "_lib", None)
    monkeypatch.setattr(ode_binding, "LIBRARY", "libode-not-installed.so.99")
    with pytest.raises(RecordError, match=r"apt-get install -y libode8"):
        make_world(TrialConfig().with_overrides(ODE))
    assert not ode_binding.available()
    assert main(["record", "--set", "physics.engine=ode", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if "error" in line]
    assert len(errors) == 1 and "apt-get install -y libode8" in errors[0] and "Traceback" not in err
    assert [p for p in tmp_path.iterdir() if p.suffix == ".mcap"] == []


# ------------------------------------------------------------------------ the world
@needs_ode
@pytest.mark.parametrize("rule, expect", [("min", (0.6, 0.425)), ("product", (0.85 * 0.6, 0.425 * 0.6))])
def test_contacts_combine_friction_as_gazebo(rule, expect):
    """Gazebo's ODE takes the minimum of the two surfaces' mu (and of their mu2); the belts
    are anisotropic (mu2 = k mu), the chassis and sprockets are not."""
    from climb.record.ode_world import OdeWorld

    cfg = TrialConfig().with_overrides({**ODE, "ground.friction": 0.6, "ode.friction_combination": rule})
    with OdeWorld(cfg) as w:
        belt = {(p[10], p[11]) for p in w._pairs if p[5] == "left_belt" and p[6] == "ground"}
        chassis = {(p[10], p[11]) for p in w._pairs if p[5] == "chassis" and p[6] == "ground"}
    assert len(belt) == 1 and belt.pop() == pytest.approx(expect)
    mu = 0.6 if rule == "min" else 0.85 * 0.6
    assert len(chassis) == 1 and chassis.pop() == pytest.approx((mu, mu))


@needs_ode
def test_ode_steps_split_the_physics_step_and_contacts_are_hard():
    from climb.record.ode_world import OdeWorld

    with OdeWorld(TrialConfig().with_overrides(ODE)) as w:
        assert w._n_sub == 5 and w._h == pytest.approx(1 / 1200)  # 1/240 s in steps <= 1 ms
        assert w._soft_erp == pytest.approx(1.0, abs=1e-8) and 0 < w._soft_cfm < 1e-8


@needs_ode
def test_resting_robot_carries_its_weight_on_the_lugs_with_belt_frames():
    import math

    from climb.record.ode_world import OdeWorld

    yaw = math.radians(30)
    with OdeWorld(TrialConfig().with_overrides(ODE)) as w:
        w.place_obstacle(0, 50.0, 50.0, 0.0)
        w.place_robot(0, 0, yaw, 0.0)
        for _ in range(120):
            w.step()
        ground = w.ground_contacts()
        assert len(ground) >= 40 and {c.link_a for c in ground} == {"left_belt", "right_belt"}
        assert sum(c.normal_force_n for c in ground) == pytest.approx(19.53 * 9.81, rel=0.02)
        for c in ground:  # fdir1 is the robot's x axis at any heading
            assert abs(c.friction_1_dir[0] * math.cos(yaw) + c.friction_1_dir[1] * math.sin(yaw)) == \
                pytest.approx(1.0, abs=1e-6)


# ------------------------------------------------------------------------ recordings
@pytest.fixture(scope="module")
def ode_recording(tmp_path_factory):
    if not ode_binding.available():
        pytest.skip(ode_binding.MISSING)
    from climb.record.runner import run_trial

    cfg = TrialConfig().with_overrides({**ODE, "control.strategy": "fa", "start.y0_m": -0.1425, "duration_s": 1.5})
    return run_trial(cfg, tmp_path_factory.mktemp("ode_trial")).path


@pytest.mark.slow
def test_ode_recording_names_its_engine(ode_recording):
    meta = read_trial(ode_recording).metadata["trial"]
    assert meta["physics_engine"] == "ode" and meta["physics_engine_version"].startswith("0.16")
    config = json.loads(meta["config"])
    assert config["physics"]["engine"] == "ode" and config["ode"]["solver"] == "quick"


@pytest.mark.slow
def test_ode_recording_passes_analyze_doctor_and_replay(ode_recording, tmp_path):
    from climb.analyze.batch import analyze_paths
    from climb.doctor import run as doctor
    from climb.replay.load import load_replay
    from climb.replay.rerun_io import write_rrd

    df = analyze_paths([ode_recording], workers=1)
    assert df["status"].to_list() == ["ok"] and df["physics.engine"].to_list() == ["ode"]
    assert df["flag_disagreements"].to_list() == [0]
    out, err = io.StringIO(), io.StringIO()
    assert doctor([str(ode_recording)], recover=False, stdout=out, stderr=err) == 0
    assert out.getvalue().startswith("ok  ")
    data = load_replay(ode_recording)
    assert data.complete and data.shapes_source == "scene"
    assert write_rrd(data, tmp_path / "ode.rrd").stat().st_size > 0


@needs_ode
@pytest.mark.slow
def test_ode_same_config_and_seed_give_identical_payloads(tmp_path):
    from climb.record.runner import run_trial

    cfg = TrialConfig().with_overrides({**ODE, "start.y0_m": -0.0825, "duration_s": 1.0})
    a = read_trial(run_trial(cfg, tmp_path / "a").path)
    b = read_trial(run_trial(cfg, tmp_path / "b").path)
    assert set(a.topics) == set(b.topics)
    for t in a.topics:
        assert a.topics[t].data == b.topics[t].data, t
