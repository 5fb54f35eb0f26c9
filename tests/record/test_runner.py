"""A short real trial end to end: file, topics, metadata, determinism, CLI behaviour."""

import json
import subprocess
import sys

import pytest

from climb.config import TrialConfig
from climb.trialfile import read_trial
from climb.record.runner import run_trial
from climb.record.scene import draw_perturbation

PER_STEP = ("/robot/state", "/sphere/state", "/contacts", "/stability", "/command")


def test_recording_layout(short_fa_recording):
    rec = read_trial(short_fa_recording)
    assert short_fa_recording.name.endswith(".mcap") and short_fa_recording.exists()
    assert not short_fa_recording.with_name(short_fa_recording.name + ".part").exists()
    n = len(rec.topic("/stability"))
    assert n == 1 + round(1.5 * 60)  # t = 0 .. 1.5 s at 60 Hz
    for t in PER_STEP:
        assert len(rec.topic(t)) == n, t
    assert len(rec.topic("/tf")) == 2 * n
    # Each control step logs its /stability and the /command computed from it, same timestamp.
    assert rec.topic("/stability").log_time_ns == rec.topic("/command").log_time_ns
    assert rec.topic("/stability").log_time_ns[1] - rec.topic("/stability").log_time_ns[0] == round(1e9 / 60)
    st = rec.topic("/stability").decoded()[0]
    assert st["timestamp"] == {"sec": 0, "nsec": 0}
    meta = rec.metadata["trial"]
    for key in ("config", "trial_id", "seed", "termination_reason", "start_pose", "physics_step_s",
                "control_rate_hz", "log_rate_hz", "pybullet_version", "climb_version", "front_guard_fired"):
        assert key in meta, key
    assert meta["termination_reason"] == "duration"
    assert meta["trial_id"] in short_fa_recording.name
    assert TrialConfig.from_dict(json.loads(meta["config"])).trial_id == meta["trial_id"]
    assert "robot.urdf" in rec.attachments


def test_attached_urdf_loads_in_pybullet(short_fa_recording, tmp_path):
    import pybullet as p

    urdf = tmp_path / "robot.urdf"
    urdf.write_bytes(read_trial(short_fa_recording, topics=set()).attachments["robot.urdf"])
    c = p.connect(p.DIRECT)
    try:
        rid = p.loadURDF(str(urdf), flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c)
        total = sum(p.getDynamicsInfo(rid, i, physicsClientId=c)[0] for i in range(-1, p.getNumJoints(rid, physicsClientId=c)))
        assert total == pytest.approx(19.53)
    finally:
        p.disconnect(c)


def test_same_config_and_seed_give_identical_payloads(tmp_path):
    cfg = TrialConfig().with_overrides({"start.y0_m": -0.0825, "duration_s": 0.5})
    a = read_trial(run_trial(cfg, tmp_path / "a").path)
    b = read_trial(run_trial(cfg, tmp_path / "b").path)
    assert set(a.topics) == set(b.topics)
    for t in a.topics:
        assert a.topics[t].data == b.topics[t].data, t
        assert a.topics[t].log_time_ns == b.topics[t].log_time_ns


def test_seeds_perturb_the_start():
    p0, p1 = draw_perturbation(TrialConfig()), draw_perturbation(TrialConfig().with_overrides({"seed": 1}))
    assert p0 != p1 and p0 == draw_perturbation(TrialConfig())
    assert abs(p0.dx_m) <= 0.005 and abs(p0.dyaw_rad) <= 0.0175


def _climb(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "climb.cli", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=600)


@pytest.mark.parametrize("args, needle", [
    (["--y0", "0.5"], "start.y0_m"),
    (["--set", "sphere.radius_m=-1"], "sphere.radius_m"),
    (["--set", "robot.colour=3"], "robot.colour"),
    (["--duration", "-2"], "duration_s"),
])
def test_cli_bad_values_one_line_no_file(tmp_path, args, needle):
    r = _climb("record", *args, "--out", str(tmp_path))
    assert r.returncode == 2
    assert needle in r.stderr and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_cli_unknown_strategy_is_rejected(tmp_path):
    r = _climb("record", "--strategy", "magic", "--out", str(tmp_path))
    assert r.returncode == 2 and "magic" in r.stderr and "Traceback" not in r.stderr


def test_cli_last_line_is_the_path(tmp_path):
    r = _climb("record", "--strategy", "baseline", "--y0", "0", "--duration", "0.3", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    path = r.stdout.strip().splitlines()[-1]
    assert path.endswith(".mcap") and read_trial(path).complete


def _raw(c: dict):
    from climb.record.sense import RawContact

    v = lambda d: (d["x"], d["y"], d["z"])  # noqa: E731
    if "body_a" not in c:  # a /contacts/window point: robot-ground, normal force only
        return RawContact("robot", c["link"], "ground", "base", v(c["position_world"]), v(c["normal_world"]),
                          0.0, c["normal_force_n"], 0.0, (0.0, 0.0, 0.0), 0.0, (0.0, 0.0, 0.0))
    return RawContact(c["body_a"], c["link_a"], c["body_b"], c["link_b"], v(c["position_world"]),
                      v(c["normal_world"]), c["distance_m"], c["normal_force_n"], c["friction_1_n"],
                      v(c["friction_1_dir"]), c["friction_2_n"], v(c["friction_2_dir"]))


def test_contact_window_holds_what_sensing_read(short_fa_recording):
    """Default sensing (sense.contact_window = control_period): /contacts/window holds, for
    every control step but the first, the earlier physics steps of its period (stamped
    strictly between the two control steps, oldest first); sensing /contacts plus that
    window again gives the recorded /stability, in every engine."""
    from climb.geometry import quat_rotate
    from climb.record.runner import control_substeps
    from climb.record.sense import observe
    from climb.record.urdf import RobotGeometry

    rec = read_trial(short_fa_recording)
    cfg = TrialConfig.from_dict(rec.config)
    assert cfg.sense.contact_window == "control_period"
    n_sub = control_substeps(cfg)
    stab, cont = rec.topic("/stability"), rec.topic("/contacts")
    win = rec.topic("/contacts/window")
    assert win.log_time_ns == stab.log_time_ns[1:]
    h = RobotGeometry.from_config(cfg.robot).com_height_m
    windows = dict(zip(win.log_time_ns, win.decoded()))
    robot = rec.topic("/robot/state").decoded()
    n_ground = 0
    for i, (t_ns, st, cm, rb) in enumerate(zip(stab.log_time_ns, stab.decoded(), cont.decoded(), robot)):
        recent = []
        if i:
            steps = windows[t_ns]["steps"]
            times = [s["timestamp"]["sec"] * 10**9 + s["timestamp"]["nsec"] for s in steps]
            assert len(steps) == n_sub - 1
            assert stab.log_time_ns[i - 1] < times[0] and times == sorted(times) and times[-1] < t_ns
            recent = [_raw(c) for s in steps for c in s["contacts"]]
            assert all(c.normal_force_n > 1e-6 for c in recent)
            n_ground += len(recent)
        o = tuple(rb["pose"]["position"][k] for k in "xyz")
        q = tuple(rb["pose"]["orientation"][k] for k in "xyzw")
        com = tuple(a + b for a, b in zip(o, quat_rotate(q, (0.0, 0.0, h))))
        obs = observe(t_ns * 1e-9, [_raw(c) for c in cm["contacts"]], com, q, (0.0, 0.0, 0.0),
                      com_height_m=h, length_m=cfg.robot.length_m, width_m=cfg.robot.width_m,
                      region_b_m=cfg.control.region_b_m, ground_points=cfg.sense.ground_points,
                      recent_contacts=recent)
        assert (obs.s_rad is None) == (st["s_rad"] is None), t_ns
        if obs.s_rad is not None:
            assert obs.s_rad == pytest.approx(st["s_rad"], abs=1e-9), t_ns
        assert (obs.in_d2, obs.in_d1_d2) == (st["in_d2"], st["in_d1_d2"]), t_ns
    assert n_ground > 0


def test_last_step_sensing_writes_no_window(tmp_path):
    cfg = TrialConfig().with_overrides({"duration_s": 0.2, "sense.contact_window": "last_step"})
    rec = read_trial(run_trial(cfg, tmp_path).path)
    assert len(rec.topic("/stability")) > 1 and not len(rec.topic("/contacts/window"))
