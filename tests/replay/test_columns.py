"""The pure part of the replay: recording -> columns, scene shapes, the log."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from climb.geometry import d1_triangle
from climb.trialfile import read_trial
from climb.replay import load
from climb.replay.columns import (CommandColumns, LogEntry, analysis_entries, motion_switches,
                            replay_data)
from climb.replay.shapes import config_shapes, rpy_to_quat, scene_shapes, urdf_shapes
from climb.testing import replay_trial as trialgen
from .conftest import N_FRAMES


@pytest.fixture(scope="module")
def rec(trial_path):
    return read_trial(trial_path)


@pytest.fixture(scope="module")
def data(rec):
    return replay_data(rec)


def test_one_row_per_recorded_step_on_every_topic(data):
    assert len(data.stability.t_ns) == N_FRAMES
    assert len(data.command.t_ns) == N_FRAMES
    assert len(data.contacts.t_ns) == N_FRAMES
    assert set(data.poses) == {"robot", "sphere"}
    assert all(len(p.t_ns) == N_FRAMES for p in data.poses.values())
    assert np.all(np.diff(data.stability.t_ns) > 0)


def test_s_equals_the_recorded_values_and_null_is_nan(rec, data):
    msgs = rec.topic("/stability").decoded()
    for i, m in enumerate(msgs):
        if m["s_rad"] is None:
            assert math.isnan(data.stability.s_rad[i])
            assert np.isnan(data.stability.p2_m[i]).all()
        else:
            assert data.stability.s_rad[i] == m["s_rad"]
    assert {i for i, m in enumerate(msgs) if m["s_rad"] is None} == set(trialgen.NO_P2_FRAMES)


def test_contacts_are_variable_length_rows(rec, data):
    msgs = rec.topic("/contacts").decoded()
    lengths = [len(m["contacts"]) for m in msgs]
    assert data.contacts.lengths.tolist() == lengths
    assert len(set(lengths)) > 1, "the fixture must vary the number of contacts"
    assert data.contacts.position_m.shape == (sum(lengths), 3)
    # kinds follow the body names: the first two of each frame are robot-ground (kind 0)
    first = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    assert (data.contacts.kind[first] == 0).all()
    assert 1 in data.contacts.kind and 2 in data.contacts.kind


def test_d1_is_the_geometry_triangle(rec, data):
    m = rec.topic("/stability").decoded()[10]
    xy = lambda v: (v["x"], v["y"])  # noqa: E731
    expected = d1_triangle(xy(m["p1_robot"]), xy(m["p_robot"]), xy(m["p3_robot"]), data.dims.width_m)
    assert expected is not None
    assert np.allclose(data.stability.d1_robot_m[10], expected)


def test_log_has_switches_events_and_trial_line(data):
    texts = [e.text for e in data.log]
    assert texts[0].startswith("trial ")
    assert sum(t.startswith("command:") for t in texts) == 3  # start->1, 1->2, 2->3
    assert any(t == "event: end: duration" for t in texts)
    assert [e.t_ns for e in data.log] == sorted(e.t_ns for e in data.log)
    assert data.complete and not data.notes


def test_motion_switches_only_on_change():
    cmd = CommandColumns(np.array([0, 10, 20, 30, 40]), np.array([1, 1, 2, 2, 1]),
                         np.zeros(5), np.zeros(5), ["a", "b", "c", "d", "e"])
    entries = motion_switches(cmd)
    assert [e.t_ns for e in entries] == [0, 20, 40]
    assert "motion 2 -> motion 1" in entries[-1].text


def test_analysis_entries_at_their_times_and_missing_ones_skipped():
    entries = analysis_entries({"outcome": "climbed_over", "t_enter_d2_s": 4.5,
                                "t_enter_d1_d2_s": None, "t_s_negative_s": 5.2,
                                "t_outcome_s": float("nan")})
    assert entries[0] == LogEntry(0, "INFO", entries[0].text)
    assert "climbed_over" in entries[0].text and "t_enter_d1_d2_s = none" in entries[0].text
    assert [(e.t_ns, e.text.split(":")[1].split(" at")[0].strip()) for e in entries[1:]] == [
        (4_500_000_000, "P2 enters D2"), (5_200_000_000, "S < 0")]


def test_analysis_failure_degrades_to_a_log_note(rec, monkeypatch):
    def boom(_rec):
        raise RuntimeError("broken\nanalysis")

    monkeypatch.setattr(load, "analyze_recording", boom)
    analysis, note = load.analyze(rec)
    assert analysis is None and note == "analyze_recording failed: RuntimeError: broken analysis"
    data = replay_data(rec, analysis=None, analysis_note=note)
    assert any(e.text == f"analysis unavailable: {note}" for e in data.log)


def test_analysis_when_present_is_logged(rec, monkeypatch):
    monkeypatch.setattr(load, "analyze_recording",
                        lambda r: {"status": "ok", "outcome": "climbed_over", "t_enter_d2_s": 0.5,
                                   "t_enter_d1_d2_s": 0.75, "t_s_negative_s": 1.0, "t_outcome_s": 1.2})
    analysis, note = load.analyze(rec)
    data = replay_data(rec, analysis=analysis, analysis_note=note)
    outcome = [e for e in data.log if e.text.startswith("analysis: outcome (climbed_over)")]
    assert len(outcome) == 1 and outcome[0].t_ns == 1_200_000_000


def test_truncated_file_replays_as_far_as_it_goes_with_a_note(truncated_path):
    data = replay_data(read_trial(truncated_path))
    assert not data.complete
    assert 0 < len(data.stability.t_ns) < N_FRAMES
    assert len(data.notes) == 1 and data.notes[0].startswith("partial recording:")
    last = data.log[-1]
    assert last.level == "WARN" and last.text == data.notes[0]
    assert last.t_ns == data.end_t_ns


def test_scene_shapes_keep_frames_and_kinds(rec):
    shapes = scene_shapes(json.loads(rec.topic("/scene").data[0]))
    kinds = {(s.frame, s.kind) for s in shapes}
    assert kinds == {("world", "box"), ("robot", "box"), ("robot", "cylinder"), ("sphere", "ellipsoid")}
    sphere = next(s for s in shapes if s.frame == "sphere")
    assert sphere.size_m == (0.1, 0.1, 0.1) and sphere.rgba[3] == 255


def test_urdf_shapes_compose_joint_and_visual_origins():
    shapes = urdf_shapes(trialgen.URDF)
    box, cyl = shapes
    assert box.kind == "box" and box.center_m == pytest.approx((0, 0, 0.05))
    assert cyl.kind == "cylinder" and cyl.center_m == pytest.approx((0, 0.0825, 0.04))
    assert cyl.size_m == pytest.approx((0.08, 0.08, 0.165))
    assert cyl.rotation_xyzw == pytest.approx(rpy_to_quat(1.5708, 0, 0))
    assert urdf_shapes(b"not xml <") == []


def test_without_scene_the_urdf_then_the_config_draw_the_robot(rec):
    no_scene = type(rec)(rec.path, {k: v for k, v in rec.topics.items() if k != "/scene"},
                         rec.metadata, rec.attachments, rec.complete, rec.error)
    data = replay_data(no_scene)
    assert data.shapes_source == "urdf"
    assert {s.frame for s in data.shapes} == {"robot", "world", "sphere"}
    bare = type(rec)(rec.path, no_scene.topics, rec.metadata, {}, rec.complete, rec.error)
    data = replay_data(bare)
    assert data.shapes_source == "config"
    assert len(data.shapes) == len(config_shapes(None)) == 3


def test_an_undecodable_message_is_skipped_and_noted(rec):
    from climb.trialfile import TopicData

    stab = rec.topic("/stability")
    broken = TopicData(stab.schema_name, list(stab.log_time_ns),
                       [b'{"s_rad": 1,' if i == 5 else d for i, d in enumerate(stab.data)])
    odd = type(rec)(rec.path, {**rec.topics, "/stability": broken}, rec.metadata,
                    rec.attachments, rec.complete, rec.error)
    data = replay_data(odd)
    assert data.skipped_messages == 1
    assert len(data.stability.t_ns) == N_FRAMES - 1
    assert stab.log_time_ns[5] not in data.stability.t_ns.tolist()
    assert data.notes == ["1 undecodable message(s) skipped"]


def test_a_damaged_middle_chunk_is_named_as_a_gap(tmp_path):
    """Issue 21 item 9: the replay says where data is missing, not only where it ends."""
    from climb.replay.columns import replay_data, time_gaps
    from climb.trialfile import read_trial
    from tests.hostile.mcapbytes import chunk_offsets, flip_byte, small_trial

    good = small_trial(tmp_path / "good.mcap", duration_s=20.0)
    data = good.read_bytes()
    chunks = chunk_offsets(data)
    off, length = chunks[len(chunks) // 2]
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(flip_byte(data, off + length - 30))
    notes = replay_data(read_trial(bad)).notes
    assert len(notes) == 1 and "no data from t = " in notes[0] and "damaged chunk" in notes[0]
    assert time_gaps([0, 10, 20, 30, 100, 110]) == [(30, 100)]
    assert time_gaps([0, 10, 20, 30]) == []
