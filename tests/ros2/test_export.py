"""`climb export --ros2`: our recordings as rosbag2 folders (MCAP, CDR) with a map, and the
round trip back through `climb analyze --ros2-map`."""

from __future__ import annotations

import shutil

import pytest

from climb.cli import main
from climb.errors import Ros2Error
from climb.ros2.analysis import analyze_bags, bag_replay_data
from climb.ros2.bag import bag_info, read_topics
from climb.ros2.bagmap import load_map, map_from_dict, map_toml
from climb.ros2.export import MAP_NAME, WINDOW_WARNING, export_recording
from tests.ros2.conftest import assert_same_analysis


@pytest.fixture(scope="module")
def exported(trial, tmp_path_factory):
    return export_recording(trial, tmp_path_factory.mktemp("exp") / "bag")


def test_round_trip_same_outcome_times_and_s(exported, original_row):
    result = analyze_bags([exported.bag], load_map(exported.map_path))
    row = result.trials.row(0, named=True)
    assert_same_analysis(row, original_row, 1 / 60)
    for col in ("strategy", "y0_m", "seed", "trial_id", "recorder_outcome", "motion_switches",
                "share_motion_1", "final_sphere_load_n"):
        assert row[col] == pytest.approx(original_row[col]) if isinstance(row[col], float) \
            else row[col] == original_row[col], col
    assert exported.warnings == ()


def test_bag_holds_the_ros2_types(exported, trial):
    info = bag_info(exported.bag)
    assert info.types() == {"/tf": "tf2_msgs/msg/TFMessage", "/robot/odom": "nav_msgs/msg/Odometry",
                            "/sphere/odom": "nav_msgs/msg/Odometry",
                            "/contacts": "gazebo_msgs/msg/ContactsState",
                            "/tracks/command": "std_msgs/msg/Float64MultiArray",
                            "/robot_description": "std_msgs/msg/String"}
    n = info.topics["/robot/odom"].count
    assert n > 100 and info.topics["/tf"].count == n and info.topics["/contacts"].count == n
    desc = read_topics(exported.bag, ["/robot_description"])["/robot_description"]
    assert desc[0][1].data.startswith("<?xml") or "<robot" in desc[0][1].data


def test_mcap_library_reads_the_bag(exported):
    """An independent reader (the mcap library, its ros2 profile) sees a valid MCAP."""
    from mcap.reader import make_reader

    mcap = next(exported.bag.glob("*.mcap"))
    with mcap.open("rb") as fh:
        reader = make_reader(fh)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        encodings = {c.message_encoding for c in summary.channels.values()}
        assert encodings == {"cdr"}
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}


def test_mcap_ros2_support_decodes_every_topic(exported):
    """A second CDR implementation (mcap-ros2-support, from the definitions the bag carries)
    decodes every message, gazebo_msgs included: what ROS 2 tools will see."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    mcap = next(exported.bag.glob("*.mcap"))
    counts: dict[str, int] = {}
    first: dict[str, object] = {}
    with mcap.open("rb") as fh:
        for _, ch, _, msg in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            counts[ch.topic] = counts.get(ch.topic, 0) + 1
            first.setdefault(ch.topic, msg)
    assert counts == {t: s.count for t, s in bag_info(exported.bag).topics.items()}
    assert first["/robot/odom"].child_frame_id == "robot"
    assert first["/contacts"].states[0].collision1_name.split("::")[0] in ("robot", "sphere")
    assert len(first["/tracks/command"].data) == 2


def test_the_written_map_reads_back_equal(exported):
    m = load_map(exported.map_path)
    import tomllib
    again = map_from_dict(tomllib.loads(map_toml(m)), source=m.source)
    assert again == m


def test_replay_of_a_bag(exported):
    data = bag_replay_data(exported.bag, load_map(exported.map_path))
    assert data.shapes_source == "urdf"
    assert len(data.stability.t_ns) == bag_info(exported.bag).topics["/robot/odom"].count
    assert data.analysis is not None and data.analysis["outcome"]


def test_export_refuses_an_existing_folder(exported, trial):
    with pytest.raises(Ros2Error, match="exists already"):
        export_recording(trial, exported.bag)


def test_folder_export_and_window_warning(tmp_path, trial, capsys):
    runs = tmp_path / "runs"
    runs.mkdir()
    shutil.copy(trial, runs / "a.mcap")
    shutil.copy("data/samples/fa_y-0.1425_s1_2cdfb0bbb40b.mcap", runs / "b.mcap")
    assert main(["export", str(runs), "--ros2", str(tmp_path / "out")]) == 0
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["a", "b"]
    assert (tmp_path / "out" / "b" / MAP_NAME).is_file()
    assert not list(tmp_path.glob("out/*.part"))
    capsys.readouterr()
    # a folder scan for climb recordings skips the bags' storage files
    assert main(["analyze", str(tmp_path)]) == 0


def test_control_period_export_warns(tmp_path, monkeypatch):
    from climb.config import load_config
    from climb.record.runner import run_trial

    monkeypatch.setenv("CLIMB_RECORD_WRITER", "inline")
    path = run_trial(load_config(overrides={"duration_s": 0.5}), tmp_path)
    assert export_recording(path, tmp_path / "bag").warnings == (WINDOW_WARNING,)


def test_committed_sample_bag_analyses_like_its_recording():
    """data/samples/ros2/: the export of the fa sample; same outcome and entry times as
    the recording's own analysis (its S is not: docs/ros2.md, it predates sense.*)."""
    from pathlib import Path

    from climb.analyze.metrics import analyze_file

    root = Path(__file__).resolve().parents[2] / "data" / "samples"
    bag = root / "ros2" / "fa_y-0.1425_s1_2cdfb0bbb40b"
    row = analyze_bags([bag], load_map(bag / MAP_NAME)).trials.row(0, named=True)
    orig = analyze_file(root / "fa_y-0.1425_s1_2cdfb0bbb40b.mcap")
    assert row["status"] == "ok" and row["outcome"] == orig["outcome"] == "climbed"
    for col in ("t_outcome_s", "t_enter_d2_s", "t_enter_d1_d2_s", "t_s_negative_s", "share_motion_0"):
        assert row[col] == pytest.approx(orig[col], abs=1e-9), col
    assert sum(p.stat().st_size for p in bag.iterdir()) < 1_000_000
