"""Scenarios (docs/scenarios.md): the config's obstacle list and slope, back-compat of the
trial ids, sensing on several obstacles and on a slope, the /obstacles/state and /scene
messages, and the physical validations (slow): a lying cylinder rolls under a running belt
at the no-slip rate, a box does not roll, the braked robot holds on a slope below the
friction angle atan(mu) and slides above it."""

import json
import math
from pathlib import Path

import jsonschema
import pytest

from climb.config import ObstacleConfig, TrialConfig, load_config
from climb.errors import ConfigError
from climb.geometry import ground_quat, quat_rotate
from climb.stability import force_angle
from climb.record import messages_out as mo
from climb.record.sense import RawContact, observe
from climb.schemas import schema_json
from climb.schemas.messages import ObstacleState, ObstacleStates, Pose, Quaternion, Time, Vector3, encode

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = sorted((ROOT / "data" / "scenarios").glob("*.toml"))


# ------------------------------------------------------------------ config
def test_default_trial_ids_are_those_from_before_scenarios():
    """Ids (hence file names) of the paper's default configs, computed on the branch
    before scenarios existed (cc05520): the new fields stay out of the hash at default."""
    assert TrialConfig().trial_id == "859e204747c1"
    assert TrialConfig().with_overrides({"control.strategy": "baseline"}).trial_id == "08f899ab2311"
    assert TrialConfig().with_overrides({"start.y0_m": -0.0425}).trial_id == "c848de6f36d3"
    assert "obstacles" not in TrialConfig().canonical_json()
    assert "slope_deg" not in TrialConfig().canonical_json()


def test_obstacle_list_from_toml(tmp_path):
    f = tmp_path / "log.toml"
    f.write_text('scenario = "log"\n[[obstacles]]\nshape = "cylinder"\nradius_m = 0.05\nlength_m = 0.3\n'
                 'yaw_deg = 30\n[[obstacles]]\nshape = "box"\nlength_m = 0.1\nwidth_m = 0.1\nheight_m = 0.1\n'
                 'x_m = 0.3\n[ground]\nslope_deg = 5\n')
    cfg = load_config(f)
    log, box = cfg.obstacle_list
    assert log.shape == "cylinder" and log.yaw_deg == 30.0 and log.size_m == (0.1, 0.1, 0.3)
    assert log.mass_kg == pytest.approx(3000 * math.pi * 0.05 ** 2 * 0.3)
    assert box.x_m == 0.3 and box.rest_height_m == 0.05
    assert cfg.ground.slope_deg == 5.0
    assert cfg.trial_id != TrialConfig().trial_id
    # the round trip the sweep workers do
    assert TrialConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg
    assert cfg.with_overrides({"obstacles.0.radius_m": 0.06}).obstacle_list[0].radius_m == 0.06


def test_default_world_is_the_paper_sphere():
    (ob,) = TrialConfig().obstacle_list
    assert ob.shape == "sphere" and ob.radius_m == 0.05 and ob.mass_kg == TrialConfig().sphere.mass_kg


@pytest.mark.parametrize("text, fragment", [
    ('[sphere]\nradius_m = 0.06\n[[obstacles]]\nshape = "sphere"\nradius_m = 0.05\n', "both [sphere] and [[obstacles]]"),
    ('[[obstacles]]\nshape = "sphere"\n', "obstacles.0.radius_m: missing"),
    ('[[obstacles]]\nshape = "box"\nradius_m = 0.05\nlength_m = 0.1\nwidth_m = 0.1\nheight_m = 0.1\n',
     "obstacles.0.radius_m = 0.05: a box takes only"),
    ('[[obstacles]]\nshape = "cone"\nradius_m = 0.05\n', "obstacles.0.shape = 'cone'"),
    ('[[obstacles]]\nshape = "sphere"\nradius_m = -1\n', "must be a finite number > 0"),
    ('[[obstacles]]\nshape = "sphere"\nradius_m = 0.05\ncolour = 1\n', "unknown key 'obstacles.0.colour'"),
    ('[ground]\nslope_deg = 60\n', "ground.slope_deg = 60.0"),
    ('obstacles = 3\n', "obstacles must be a list"),
])
def test_bad_scenarios_are_one_line_errors(tmp_path, text, fragment):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ConfigError) as exc:
        load_config(f)
    assert fragment in str(exc.value) and "\n" not in str(exc.value)


def test_sphere_override_on_an_obstacle_list_is_an_error():
    cfg = TrialConfig(obstacles=(ObstacleConfig(shape="sphere", radius_m=0.05),))
    with pytest.raises(ConfigError, match="obstacles list"):
        cfg.with_overrides({"sphere.radius_m": 0.06})


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_every_scenario_file_loads(path):
    cfg = load_config(path)
    assert cfg.scenario == path.stem


def test_beyond_experiment_expands_scenarios():
    from climb.sweep.experiment import load_experiment

    exp = load_experiment(ROOT / "data" / "experiments" / "beyond.toml")
    assert len(exp) == 10 * 5 * 3 * 9 * 2
    by = {c.scenario for c in exp.configs}
    assert len(by) == 10
    assert {c.physics.engine for c in exp.configs} == {"pybullet", "mujoco", "ode"}
    assert {c.control.strategy for c in exp.configs} == {"baseline", "fa", "fa_dwell", "edge_steer", "robust"}
    log30 = next(c for c in exp.configs if c.scenario == "log-30deg")
    assert log30.obstacle_list[0].shape == "cylinder" and log30.obstacle_list[0].yaw_deg == 30.0


# ------------------------------------------------------------------ sensing (pure)
def _c(b, pos, f):
    return RawContact("robot", "left_belt", b, "base", pos, (0, 0, 1), 0.0, f, 0.0, (1, 0, 0), 0.0, (0, 1, 0))


def test_p2_comes_from_the_most_loaded_obstacle():
    cs = [_c("ground", (-0.2, 0.1, 0), 50.0), _c("ground", (-0.2, -0.1, 0), 50.0),
          _c("sphere", (0.2, -0.1, 0.1), 10.0), _c("obstacle_1", (0.2, 0.1, 0.1), 30.0),
          _c("obstacle_1", (0.1, 0.1, 0.1), 30.0)]
    o = observe(0.0, cs, (0, 0, 0.0475), (0, 0, 0, 1), (0.2, -0.1, 0.05), com_height_m=0.0475,
                length_m=0.47, width_m=0.33, region_b_m=0.0825)
    assert o.p2_body == "obstacle_1"
    assert o.p2 == pytest.approx((0.15, 0.1, 0.1))
    assert dict(o.obstacle_loads_n) == {"sphere": 10.0, "obstacle_1": 60.0}


@pytest.mark.parametrize("slope_deg", [0.0, 5.0, 10.0, 15.0])
def test_force_angle_on_a_slope_is_what_the_geometry_gives(slope_deg):
    """Robot facing uphill at rest, P2 and P3 on a line across the slope 0.03 m behind the
    centre of mass (h = 0.05 m above the bottom): tipping backwards about that axis has
    margin atan(0.03 / 0.05) on level ground and atan(0.03 / 0.05) - slope on the incline
    (gravity stays world -z, the contact set turns with the ground)."""
    g = ground_quat(slope_deg)
    h = 0.05
    pts = {"p1": (0.2, 0.0, 0.0), "p2": (-0.03, 0.1, 0.0), "p3": (-0.03, -0.15, 0.0)}
    w = {k: quat_rotate(g, v) for k, v in pts.items()}
    com = quat_rotate(g, (0.0, 0.0, h))
    cs = [_c("ground", w["p1"], 50.0), _c("ground", w["p3"], 50.0), _c("sphere", w["p2"], 40.0)]
    o = observe(0.0, cs, com, g, quat_rotate(g, (-0.03, 0.1, 0.05)), com_height_m=h,
                length_m=0.47, width_m=0.33, region_b_m=0.0825)
    expected = math.atan(0.03 / h) - math.radians(slope_deg)
    assert o.s_rad == pytest.approx(expected, abs=1e-9)
    assert o.s_rad == pytest.approx(force_angle(o.p1, o.p2, o.p3, com)[0], abs=1e-12)


# ------------------------------------------------------------------ messages
def test_obstacle_states_message_matches_its_schema_and_dataclass():
    cs = [_c("ground", (-0.2, 0.1, 0), 50.0), _c("ground", (-0.2, -0.1, 0), 50.0), _c("sphere", (0.2, -0.1, 0.1), 10.0)]
    o = observe(0.0, cs, (0, 0, 0.0475), (0, 0, 0, 1), (0.2, -0.1, 0.05), com_height_m=0.0475,
                length_m=0.47, width_m=0.33, region_b_m=0.0825)
    states = [("sphere", "cylinder", (0.1, 0.1, 0.3), (0.2, -0.1, 0.05), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0)),
              ("obstacle_1", "box", (0.1, 0.1, 0.1), (0.5, 0, 0.05), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0))]
    msg = mo.obstacle_states_msg(5, states, o, 10.0)
    jsonschema.validate(msg, schema_json("climb.ObstacleStates"))
    assert msg["obstacles"][0]["supports_p2"] and msg["obstacles"][0]["robot_load_n"] == 10.0
    assert not msg["obstacles"][1]["supports_p2"]
    z = Vector3(0.0, 0.0, 0.0)
    built = ObstacleStates(Time.from_ns(5), [
        ObstacleState("sphere", "cylinder", Vector3(0.1, 0.1, 0.3),
                      Pose(Vector3(0.2, -0.1, 0.05), Quaternion(0, 0, 0, 1)), z, z, 10.0, True),
        ObstacleState("obstacle_1", "box", Vector3(0.1, 0.1, 0.1),
                      Pose(Vector3(0.5, 0, 0.05), Quaternion(0, 0, 0, 1)), z, z, 0.0, False)], 10.0)
    assert encode(built) == msg


def test_scene_draws_every_obstacle_and_the_inclined_ground():
    from climb.record.urdf import RobotGeometry

    geom = RobotGeometry.from_config(TrialConfig().robot)
    g = ground_quat(10.0)
    scene = mo.scene_update(0, geom, 0.05, 0.0825, [("sphere", "cylinder", (0.1, 0.1, 0.3)),
                                                    ("obstacle_1", "box", (0.1, 0.2, 0.1)),
                                                    ("obstacle_2", "sphere", (0.1, 0.1, 0.1))], g)
    jsonschema.validate(scene, schema_json("foxglove.SceneUpdate"))
    ents = {e["id"]: e for e in scene["entities"]}
    assert ents["sphere"]["cylinders"][0]["size"] == {"x": 0.1, "y": 0.1, "z": 0.3}
    assert ents["obstacle_1"]["cubes"][0]["size"] == {"x": 0.1, "y": 0.2, "z": 0.1}
    assert ents["obstacle_2"]["spheres"] and ents["obstacle_2"]["frame_id"] == "obstacle_2"
    gq = ents["ground"]["cubes"][0]["pose"]["orientation"]
    assert (gq["x"], gq["y"], gq["z"], gq["w"]) == pytest.approx(g)
    # the default world's /scene is exactly the one recorded before scenarios existed
    assert mo.scene_update(0, geom, 0.05, 0.0825) == mo.scene_update(
        0, geom, 0.05, 0.0825, [("sphere", "sphere", (0.1, 0.1, 0.1))], (0.0, 0.0, 0.0, 1.0))


# ------------------------------------------------------------------ recordings (real physics)
@pytest.fixture(scope="module")
def scenario_recordings(tmp_path_factory):
    from climb.record.runner import run_trial

    out = tmp_path_factory.mktemp("scenarios")
    paths = {}
    for name in ("log-30deg", "spheres-inline", "slope-10", "box"):
        cfg = load_config(ROOT / "data" / "scenarios" / f"{name}.toml", {"duration_s": 1.0})
        paths[name] = run_trial(cfg, out).path
    return paths


def test_scenario_recordings_record_analyse_replay_and_pass_doctor(scenario_recordings):
    from climb.analyze.metrics import analyze_file
    from climb.doctor import diagnose
    from climb.trialfile import read_trial
    from climb.replay.load import load_replay

    for name, path in scenario_recordings.items():
        rec = read_trial(path, topics={"/obstacles/state", "/tf"})
        msgs = rec.topic("/obstacles/state").decoded()
        n = len(load_config(ROOT / "data" / "scenarios" / f"{name}.toml").obstacle_list)
        assert len(msgs) > 50 and all(len(m["obstacles"]) == n for m in msgs)
        assert {m["child_frame_id"] for m in rec.topic("/tf").decoded()} == (
            {"robot", "sphere"} | {f"obstacle_{i}" for i in range(1, n)})
        d = diagnose(path, validate=True)
        assert d.status == "ok", (name, d.reason, d.notes)
        row = analyze_file(path)
        assert row["status"] == "ok" and row["n_obstacles"] == n and row["scenario"] == name
        data = load_replay(path)
        assert {f"obstacle_{i}" for i in range(1, n)} <= set(data.poses)
        assert {s.frame for s in data.shapes} >= {"sphere"}


def test_mujoco_records_scenarios_too(tmp_path):
    from climb.analyze.metrics import analyze_file
    from climb.doctor import diagnose
    from climb.record.runner import run_trial

    for name in ("spheres-inline", "slope-10"):
        cfg = load_config(ROOT / "data" / "scenarios" / f"{name}.toml",
                          {"duration_s": 0.5, "physics.engine": "mujoco"})
        path = run_trial(cfg, tmp_path).path
        assert diagnose(path, validate=True).status == "ok"
        row = analyze_file(path)
        assert row["status"] == "ok" and row["n_obstacles"] == len(cfg.obstacle_list)


def test_default_mjcf_is_unchanged_by_scenarios():
    """The paper's world is written exactly as before (the scenario code path is separate)."""
    from climb.record.mjcf import world_mjcf

    text = world_mjcf(TrialConfig())
    assert text.count("<freejoint") == 2 and 'name="obstacle_' not in text and "quat=" not in text


def test_on_a_slope_the_robot_starts_on_the_incline(scenario_recordings):
    from climb.geometry import tilt_from_rad, ground_normal, tilt_rad
    from climb.trialfile import read_trial

    rec = read_trial(scenario_recordings["slope-10"], topics={"/robot/state"})
    q0 = rec.topic("/robot/state").decoded()[0]["pose"]["orientation"]
    q = (q0["x"], q0["y"], q0["z"], q0["w"])
    on_ground = math.degrees(tilt_from_rad(q, ground_normal(10.0)))
    assert 5.0 < on_ground < 20.0  # nose up on the sphere, as on level ground
    assert math.degrees(tilt_rad(q)) == pytest.approx(on_ground + 10.0, abs=1.0)  # facing uphill


# ------------------------------------------------------------------ validation (slow)
from tests.conftest import ENGINES, ODE  # noqa: E402


#: Measured after issue 16 made the belt isotropic against obstacles in pybullet (it had
#: the belt's lateral ratio k = 0.5 there, which these two set-ups passed with). With the
#: isotropic belt, pybullet's solver (50 iterations, 240 Hz) lets the lying cylinder slip
#: under the left belt (spin 0.89 of the no-slip rate; 0.90 at 200 iterations, 0.95 at
#: 960 Hz; under the right belt it passes, so that case is not strict) and the cube
#: tumble (turned 50 deg; 0.1 deg at 200 iterations, 0.7 at 960 Hz): a convergence
#: artefact of the engine, not the model (MuJoCo passes both; docs/engines.md).
_PYBULLET_ISOTROPIC = "pybullet's solver with the isotropic belt-obstacle friction (issue 16): see comment"


def _engines_with_known_failure(which: str, strict: bool = True):
    return [pytest.param("pybullet", marks=pytest.mark.xfail(strict=strict, reason=_PYBULLET_ISOTROPIC + f" ({which})")),
            "mujoco", ODE]


@pytest.mark.slow
@pytest.mark.parametrize("engine", _engines_with_known_failure("cylinder slips under the left belt", strict=False))
@pytest.mark.parametrize("side", ["left", "right"])
def test_cylinder_under_running_belt_rolls_without_slip(side, engine):
    from tests.record.validation import belt_roll

    cyl = TrialConfig(obstacles=(ObstacleConfig(shape="cylinder", radius_m=0.05, length_m=0.06,
                                                density_kg_m3=700.0),)).with_overrides({"physics.engine": engine})
    roll = belt_roll(cyl, 3.0, side=side)
    assert roll.center_speed_m_s == pytest.approx(roll.predicted_center_m_s, rel=0.03)
    assert roll.spin_rad_s == pytest.approx(roll.predicted_spin_rad_s, rel=0.03)


@pytest.mark.slow
@pytest.mark.parametrize("engine", _engines_with_known_failure("cube tumbles"))
def test_box_under_running_belt_does_not_roll(engine):
    """Its spin stays ~0 and it barely turns (a rolling body would spin at v r / (2R) =
    1.125 rad/s); pybullet holds it nearly still, MuJoCo's soft friction lets the belt drag
    it along at about half the rolling body's speed (docs/scenarios.md)."""
    from tests.record.validation import belt_roll

    box = TrialConfig(obstacles=(ObstacleConfig(shape="box", length_m=0.1, width_m=0.06, height_m=0.1,
                                                density_kg_m3=2000.0),)).with_overrides({"physics.engine": engine})
    roll = belt_roll(box, 3.0)
    assert abs(roll.spin_rad_s) < 0.02 * abs(roll.predicted_spin_rad_s)
    assert roll.turned_deg < 10.0


@pytest.mark.slow
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("yaw_deg", [0.0, 90.0])
def test_braked_robot_holds_below_the_friction_angle_and_slides_above(yaw_deg, engine):
    """Ground friction 0.3: mu = 0.85 x 0.3 = 0.255 along the tracks (atan = 14.3 deg),
    x k = 0.5 across them (7.3 deg)."""
    from tests.record.validation import slope_hold

    low = TrialConfig().with_overrides({"ground.friction": 0.3, "physics.engine": engine})
    if engine == "ode":  # Bullet's rule (the product), which this test's coefficients assume
        low = low.with_overrides({"ode.friction_combination": "product"})
    angle = math.degrees(math.atan(0.255 * (0.5 if yaw_deg else 1.0)))
    assert slope_hold(low, 0.9 * angle, yaw_deg).displacement_m < 0.01
    assert slope_hold(low, 1.1 * angle, yaw_deg).displacement_m > 0.05
