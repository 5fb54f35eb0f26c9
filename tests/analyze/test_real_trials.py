"""Real short trials (pybullet via record.runner.run_trial): our label against an
independent criterion computed straight from the raw /robot/state, /sphere/state and
/contacts JSON of the file (json.loads + climb.geometry, no analyze code)."""

import json
import math

import pytest

from climb.config import TrialConfig
from climb.geometry import RobotFrame, tilt_rad
from climb.trialfile import read_trial

from climb.record import runner

pytestmark = pytest.mark.slow


def _independent(path):
    rec = read_trial(path)
    robot = json.loads(rec.topics["/robot/state"].data[-1])["pose"]
    sphere = json.loads(rec.topics["/sphere/state"].data[-1])["pose"]["position"]
    contacts = json.loads(rec.topics["/contacts"].data[-1])["contacts"]
    o = robot["position"]
    q = robot["orientation"]
    quat = (q["x"], q["y"], q["z"], q["w"])
    s = RobotFrame((o["x"], o["y"], o["z"]), quat).to_robot((sphere["x"], sphere["y"], sphere["z"]))
    touching = any({c["body_a"], c["body_b"]} == {"robot", "sphere"} for c in contacts)
    return s, math.degrees(tilt_rad(quat)), touching


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    out = tmp_path_factory.mktemp("real")
    base = TrialConfig()
    cfgs = [  # measured: baseline at -0.1425 climbs over by ~5 s; fa seed 0 rides the sphere
        base.with_overrides({"control.strategy": "baseline", "start.y0_m": -0.1425,
                             "duration_s": 8.0}),
        base.with_overrides({"control.strategy": "fa", "start.y0_m": -0.1425,
                             "duration_s": 2.0}),
    ]
    return [runner.run_trial(c, out).path for c in cfgs]


def test_labels_match_an_independent_criterion(recordings):
    from climb.analyze.metrics import analyze_file

    L, W = TrialConfig().robot.length_m, TrialConfig().robot.width_m
    for path in recordings:
        row = analyze_file(path)
        assert row["status"] == "ok", row["error"]
        s, tilt_deg, touching = _independent(path)
        if row["outcome"] == "climbed":
            assert s[0] < -L / 2 and tilt_deg < 10 and not touching, (path, s, tilt_deg)
        elif row["outcome"] == "slid" and row["failure_mode"] == "riding_sphere":
            assert abs(s[0]) <= L / 2 and abs(s[1]) <= W / 2 and touching, (path, s)
        else:
            assert row["outcome"] in ("slid", "tipped"), row
        assert row["flag_disagreements"] == 0  # the recorder's D2 flags match our geometry
        assert row["recorded_duration_s"] > 1.0


def test_at_least_one_of_each_kind(recordings):
    from climb.analyze.metrics import analyze_file

    rows = [analyze_file(p) for p in recordings]
    assert {r["outcome"] for r in rows} == {"climbed", "slid"}, [r["outcome_reason"] for r in rows]
    climbed = next(r for r in rows if r["outcome"] == "climbed")
    assert climbed["recorder_disagrees"] is False
