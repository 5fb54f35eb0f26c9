"""The engine seam (record/engines.py): config, the MJCF model, and MuJoCo recordings under
the same contract as pybullet's (analyze, doctor, replay read them unchanged)."""

from __future__ import annotations

import io
import json
import math
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from climb.config import TrialConfig
from climb.errors import ConfigError
from climb.trialfile import read_trial
from climb.record.mjcf import world_mjcf

MJ = {"physics.engine": "mujoco"}


# ------------------------------------------------------------------------ config
def test_engine_is_a_validated_field_defaulting_to_pybullet():
    assert TrialConfig().physics.engine == "pybullet"
    assert TrialConfig().with_overrides(MJ).physics.engine == "mujoco"
    assert TrialConfig().with_overrides({"physics.engine": "ode"}).physics.engine == "ode"
    with pytest.raises(ConfigError, match=r"physics.engine = 'bullet3'.*pybullet, mujoco, ode"):
        TrialConfig().with_overrides({"physics.engine": "bullet3"})


def test_mujoco_only_models_the_belt_track():
    with pytest.raises(ConfigError, match="robot.track_model"):
        TrialConfig().with_overrides({**MJ, "robot.track_model": "wheels"})


def test_mujoco_contacts_must_be_slower_than_two_steps():
    with pytest.raises(ConfigError, match="mujoco.contact_timeconst_s"):
        TrialConfig().with_overrides({**MJ, "mujoco.contact_timeconst_s": 0.005})


def test_cli_bad_engine_is_one_line_and_writes_nothing(tmp_path):
    r = subprocess.run([sys.executable, "-m", "climb.cli", "record", "--set", "physics.engine=bullet3",
                        "--out", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "physics.engine" in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and list(tmp_path.iterdir()) == []


def test_engine_is_part_of_the_trial_id():
    assert TrialConfig().trial_id != TrialConfig().with_overrides(MJ).trial_id


# ------------------------------------------------------------------------ the MJCF model
def _pairs(cfg: TrialConfig) -> list[dict[str, str]]:
    root = ET.fromstring(world_mjcf(cfg))
    return [p.attrib for p in root.find("contact").iter("pair")]


def test_mjcf_loads_with_the_papers_mass_and_no_implicit_collisions():
    mujoco = pytest.importorskip("mujoco")
    cfg = TrialConfig().with_overrides(MJ)
    m = mujoco.MjModel.from_xml_string(world_mjcf(cfg))
    sphere = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "sphere")
    robot_mass = sum(m.body_mass) - m.body_mass[sphere]
    assert robot_mass == pytest.approx(19.53)
    assert m.body_mass[sphere] == pytest.approx(cfg.sphere.mass_kg)
    assert not m.geom_contype.any() and not m.geom_conaffinity.any()  # only explicit pairs collide


def test_every_pair_carries_the_product_of_the_two_coefficients():
    cfg = TrialConfig().with_overrides({**MJ, "ground.friction": 0.9, "sphere.friction": 0.8,
                                        "robot.lateral_friction_ratio": 0.4})
    mu_g, mu_s, mu_sg, k = 0.85 * 0.9, 0.85 * 0.8, 0.8 * 0.9, 0.4
    for p in _pairs(cfg):
        f = [float(x) for x in p["friction"].split()]
        if p["geom2"] == "ground" and p["geom1"] == "sphere":
            assert f[:2] == pytest.approx([mu_sg, mu_sg])
        elif p["geom2"] == "sphere":
            assert f[:2] == pytest.approx([mu_s, mu_s])  # isotropic against the sphere
        elif p["geom1"].endswith("_foot"):  # capsule along y: first tangent lateral
            assert f[:2] == pytest.approx([k * mu_g, mu_g])
        elif "_edge_" in p["geom1"]:  # capsule along x: first tangent longitudinal
            assert f[:2] == pytest.approx([mu_g, k * mu_g])
        else:  # sprockets, chassis
            assert f[:2] == pytest.approx([mu_g, mu_g])


def test_sphere_rolling_resistance_is_the_worlds_couple_not_condim_6():
    """MuJoCo's condim-6 rolling friction creeps under the soft pyramid (record/rolling.py):
    the MJCF is the same with and without rolling resistance, which the world applies."""
    plain = world_mjcf(TrialConfig().with_overrides(MJ))
    rolling = world_mjcf(TrialConfig().with_overrides({**MJ, "sphere.rolling_friction": 0.001}))
    assert rolling == plain and 'condim="6"' not in rolling


def test_mjcf_follows_the_robot_geometry():
    small = ET.fromstring(world_mjcf(TrialConfig().with_overrides({**MJ, "robot.sprocket_radius_m": 0.03})))
    sprocket = next(g for g in small.iter("geom") if g.get("name") == "left_front_sprocket")
    assert float(sprocket.get("size").split()[0]) == pytest.approx(0.03)
    lugs = [g for g in small.iter("geom") if g.get("name", "").startswith("left_belt_lug") and g.get("type") == "box"]
    assert len(lugs) == 11  # the URDF's lugs: pitch 0.04 m within L = 0.47 m


@pytest.mark.slow
def test_belt_contact_frames_turn_with_the_robot():
    """Why the belts touch the ground through capsules: their contact frame's first tangent is
    the capsule axis, so the anisotropic friction is in the robot's axes at any heading."""
    from climb.record.mujoco_world import MujocoWorld

    cfg = TrialConfig().with_overrides(MJ)
    yaw = math.radians(30)
    with MujocoWorld(cfg) as w:
        w.place_obstacle(0, 50, 50, 0.0)
        w.place_robot(0, 0, yaw, 0.0)
        for _ in range(60):
            w.step()
        x_axis, y_axis = (math.cos(yaw), math.sin(yaw)), (-math.sin(yaw), math.cos(yaw))
        belt = [c for c in w.contacts() if c.body_a == "robot" and c.body_b == "ground"]
        assert len(belt) > 20
        for c in belt:
            t = c.friction_1_dir
            along = max(abs(t[0] * a[0] + t[1] * a[1]) for a in (x_axis, y_axis))
            assert along == pytest.approx(1.0, abs=1e-3), c


# ------------------------------------------------------------------------ the seam
@pytest.mark.slow
def test_both_engines_report_the_same_names_on_the_sphere():
    from climb.record.engines import make_world
    from climb.record.scene import draw_perturbation, settle

    seen = {}
    for engine in ("pybullet", "mujoco"):
        cfg = TrialConfig().with_overrides({"physics.engine": engine})
        with make_world(cfg) as w:
            settle(w, cfg, draw_perturbation(cfg))
            contacts = w.contacts()
            seen[engine] = {(c.body_a, c.body_b) for c in contacts if c.normal_force_n > 1e-6}
            links = {c.link_a for c in contacts if c.body_a == "robot"}
            assert links <= {"chassis", "left_belt", "right_belt", "left_front_sprocket", "left_rear_idler",
                             "right_front_sprocket", "right_rear_idler"}, links
            # the robot rests on the sphere (Fig. 1 (1)): its weight is carried by ground and sphere
            load = sum(c.normal_force_n for c in contacts if c.body_a == "robot")
            assert load == pytest.approx(19.53 * 9.81, rel=0.1)
    assert seen["pybullet"] == seen["mujoco"] == {("robot", "ground"), ("robot", "sphere"), ("sphere", "ground")}


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["pybullet", "mujoco"])
def test_ground_contacts_are_the_force_carrying_robot_ground_part_of_contacts(engine):
    from climb.record.engines import make_world
    from climb.record.scene import draw_perturbation, settle

    cfg = TrialConfig().with_overrides({"physics.engine": engine})
    with make_world(cfg) as w:
        settle(w, cfg, draw_perturbation(cfg))
        w.set_tracks(3.0, 3.0)
        seen = 0
        for _ in range(60):
            w.step()
            want = [c for c in w.contacts()
                    if c.body_a == "robot" and c.body_b == "ground" and c.normal_force_n > 1e-6]
            assert w.ground_contacts() == want
            # what sensing reads of them (the contact window): the same pairs, in order
            assert w.ground_points() == [(c.position_on_b, c.normal_force_n) for c in want]
            seen += len(want)
        assert seen > 0


# ------------------------------------------------------------------------ recordings
@pytest.fixture(scope="module")
def mujoco_recording(tmp_path_factory):
    from climb.record.runner import run_trial

    cfg = TrialConfig().with_overrides({**MJ, "control.strategy": "fa", "start.y0_m": -0.1425, "duration_s": 1.5})
    return run_trial(cfg, tmp_path_factory.mktemp("mujoco_trial")).path


@pytest.mark.slow
def test_mujoco_recording_names_its_engine_and_attaches_its_model(mujoco_recording):
    mujoco = pytest.importorskip("mujoco")
    rec = read_trial(mujoco_recording)
    meta = rec.metadata["trial"]
    assert meta["physics_engine"] == "mujoco" and meta["physics_engine_version"] == mujoco.__version__
    assert json.loads(meta["config"])["physics"]["engine"] == "mujoco"
    m = mujoco.MjModel.from_xml_string(rec.attachments["robot.xml"].decode())
    names = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, i) for i in range(1, m.nbody)}
    assert {"chassis", "left_belt", "right_belt", "right_front_sprocket", "sphere"} <= names
    assert "robot.urdf" in rec.attachments


@pytest.mark.slow
def test_mujoco_recording_passes_analyze_doctor_and_replay(mujoco_recording, tmp_path):
    from climb.analyze.batch import analyze_paths
    from climb.doctor import run as doctor
    from climb.replay.load import load_replay
    from climb.replay.rerun_io import write_rrd

    df = analyze_paths([mujoco_recording], workers=1)
    assert df["status"].to_list() == ["ok"] and df["physics.engine"].to_list() == ["mujoco"]
    assert df["flag_disagreements"].to_list() == [0]
    out, err = io.StringIO(), io.StringIO()
    assert doctor([str(mujoco_recording)], recover=False, stdout=out, stderr=err) == 0
    assert out.getvalue().startswith("ok  ")
    data = load_replay(mujoco_recording)
    assert data.complete and data.shapes_source == "scene"
    assert write_rrd(data, tmp_path / "mj.rrd").stat().st_size > 0


@pytest.mark.slow
def test_mujoco_same_config_and_seed_give_identical_payloads(tmp_path):
    from climb.record.runner import run_trial

    cfg = TrialConfig().with_overrides({**MJ, "start.y0_m": -0.0825, "duration_s": 1.0})
    a = read_trial(run_trial(cfg, tmp_path / "a").path)
    b = read_trial(run_trial(cfg, tmp_path / "b").path)
    assert set(a.topics) == set(b.topics)
    for t in a.topics:
        assert a.topics[t].data == b.topics[t].data, t


@pytest.mark.slow
@pytest.mark.parametrize("friction_model", ["pyramid", "cone"])
def test_mujoco_contact_forces_are_mj_contact_force_bit_for_bit(friction_model):
    """`MujocoWorld._forces` reads every row's force from efc_force at once; it must give
    exactly `mujoco.mj_contactForce`'s values (a MuJoCo upgrade that changes them fails here)."""
    import mujoco
    import numpy as np

    from climb.record.engines import make_world
    from climb.record.scene import draw_perturbation, settle

    cfg = TrialConfig().with_overrides({"physics.engine": "mujoco", "physics.friction_model": friction_model})
    with make_world(cfg) as w:
        settle(w, cfg, draw_perturbation(cfg))
        w.set_tracks(3.0, 2.0)
        f = np.zeros(6)
        seen = 0
        for _ in range(600):
            w.step()
            n = w.data.ncon
            got = w._forces(list(range(n)))
            for i in range(n):
                mujoco.mj_contactForce(w.model, w.data, i, f)
                assert (got[0][i], got[1][i], got[2][i]) == (f[0], f[1], f[2])
                seen += 1
        assert seen > 1000


@pytest.mark.slow
def test_a_pybullet_world_on_a_reused_client_steps_as_on_a_new_one(tmp_path):
    """Closed worlds leave their DIRECT client to the next world of the process
    (record/pybullet_world.py); a trial after another is the same trial message by message."""
    from climb.record import pybullet_world
    from climb.record.runner import run_trial

    cfg = TrialConfig().with_overrides({"duration_s": 1.0, "control.strategy": "fa", "start.y0_m": -0.1})
    other = cfg.with_overrides({"start.y0_m": 0.05, "seed": 3})
    pybullet_world._IDLE_CLIENTS.clear()
    first = read_trial(run_trial(cfg, tmp_path / "fresh"))
    assert pybullet_world._IDLE_CLIENTS  # the client was kept
    run_trial(other, tmp_path / "between")
    again = read_trial(run_trial(cfg, tmp_path / "reused"))
    for topic in ("/tf", "/contacts", "/contacts/window", "/stability", "/command"):
        assert again.topic(topic).data == first.topic(topic).data, topic
