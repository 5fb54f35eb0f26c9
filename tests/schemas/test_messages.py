"""The contract: dataclasses <-> schemas/*.json, and real messages valid against them."""

import dataclasses
import json
import typing

import jsonschema
import pytest

from climb.trialfile import read_trial
from climb.schemas import schema_json, schema_path
from climb.schemas.generate import render
from climb.schemas.messages import MESSAGES, TOPICS
from tests.conftest import as_schema_v2


@pytest.mark.parametrize("name", sorted(MESSAGES))
def test_committed_schema_equals_the_dataclass(name):
    assert schema_path(name).read_text() == render(name), "run: python -m climb.schemas.generate"


@pytest.mark.parametrize("name", sorted(MESSAGES))
def test_schema_properties_are_the_dataclass_fields(name):
    cls = MESSAGES[name]
    schema = schema_json(name)
    assert list(schema["properties"]) == [f.name for f in dataclasses.fields(cls)]
    assert schema["additionalProperties"] is False
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        nullable = type(None) in typing.get_args(hints[f.name])
        assert ("anyOf" in schema["properties"][f.name]) == nullable, f.name


def test_every_topic_has_a_schema_file():
    for topic, name in TOPICS.items():
        assert schema_path(name).exists(), topic
        jsonschema.Draft202012Validator.check_schema(schema_json(name)) if name.startswith("climb.") else None


def test_real_recording_validates_against_its_schemas(short_fa_recording):
    rec = read_trial(short_fa_recording)
    assert rec.complete and rec.error is None
    assert set(rec.topics) == set(TOPICS)
    validators = {}
    for topic, td in rec.topics.items():
        schema = schema_json(td.schema_name)
        v = validators.setdefault(td.schema_name, jsonschema.validators.validator_for(schema)(schema))
        msgs = td.decoded()
        for m in msgs[:: max(1, len(msgs) // 20)]:
            v.validate(m)
        assert td.schema_name == TOPICS[topic]


def test_tf_and_scene_are_foxglove_messages(short_fa_recording):
    rec = read_trial(short_fa_recording, topics={"/tf", "/scene"})
    frames = {m["child_frame_id"] for m in rec.topic("/tf").decoded()}
    assert frames == {"robot", "sphere"}
    scene = rec.topic("/scene").decoded()
    assert len(scene) == 1
    ids = {e["id"] for e in scene[0]["entities"]}
    assert {"ground", "robot", "sphere", "region_d2"} <= ids
    robot = next(e for e in scene[0]["entities"] if e["id"] == "robot")
    assert robot["frame_id"] == "robot" and robot["frame_locked"] and len(robot["cubes"]) > 20
    assert json.loads(rec.trial_meta["config"])["control"]["strategy"] == "fa"


def test_a_schema_v2_recording_still_analyses_replays_and_passes_doctor(short_fa_recording, tmp_path):
    """Recordings from before /contacts/window (v2) stay first-class: doctor says ok,
    analysis gives the same row, replay loads."""
    from climb.analyze.metrics import analyze_file
    from climb.doctor import diagnose
    from climb.replay.load import load_replay

    old = as_schema_v2(short_fa_recording, tmp_path / short_fa_recording.name)
    rec = read_trial(old)
    assert rec.trial_meta["schema_version"] == "2" and "/contacts/window" not in rec.topics
    assert diagnose(old, validate=True).status == "ok"
    row, new = analyze_file(old), analyze_file(short_fa_recording)
    assert row["status"] == "ok" and row["schema_version"] == "2"
    same = ("outcome", "t_outcome_s", "t_enter_d2_s", "t_enter_d1_d2_s", "t_s_negative_s", "min_s_rad",
            "motion_switches", "n_steps")
    assert {k: row[k] for k in same} == {k: new[k] for k in same}
    data = load_replay(old)
    assert len(data.stability.t_ns) == len(rec.topic("/stability"))
