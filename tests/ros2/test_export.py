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
from tests.ros2.conftest import assert_same_analysis, assert_same_sensing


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
    shutil.copy("data/samples/fa_pybullet_y-0.1425_s1_c3cb9fd32d1f.mcap", runs / "b.mcap")
    assert main(["export", str(runs), "--ros2", str(tmp_path / "out")]) == 0
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["a", "b"]
    assert (tmp_path / "out" / "b" / MAP_NAME).is_file()
    assert not list(tmp_path.glob("out/*.part"))
    capsys.readouterr()
    # a folder scan for climb recordings skips the bags' storage files
    assert main(["analyze", str(tmp_path)]) == 0


def test_default_sensing_round_trips_exactly(window_trial, tmp_path):
    """A recording with the default sense.contact_window = control_period (schema 3): its
    /contacts/window steps become ContactsState messages stamped at their physics steps,
    and the bag's sensing rebuilds each step's window from them: the issue's acceptance
    (same outcome, entry times within one control step, S within 1e-6) at every step."""
    from climb.analyze.metrics import analyze_file
    from climb.trialfile import read_trial

    exp = export_recording(window_trial, tmp_path / "bag")
    assert exp.warnings == ()
    rec = read_trial(window_trial)
    n = len(rec.topic("/stability"))
    steps = sum(len(m["steps"]) for m in rec.topic("/contacts/window").decoded())
    assert steps == 3 * (n - 1)
    counts = {t: s.count for t, s in bag_info(exp.bag).topics.items()}
    assert counts["/contacts"] == n + steps and counts["/robot/odom"] == n
    result = analyze_bags([exp.bag], load_map(exp.map_path))
    row = result.trials.row(0, named=True)
    assert_same_analysis(row, analyze_file(window_trial), 1 / 60)
    assert_same_sensing(result.conversions[str(exp.bag)].recording, rec)


def test_a_pre_window_control_period_recording_exports_with_a_warning(window_trial, tmp_path):
    """A control_period recording from before schema 3 has no /contacts/window: the bag
    cannot rebuild the window, and the export says so."""
    from tests.conftest import as_schema_v2

    old = as_schema_v2(window_trial, tmp_path / window_trial.name)
    assert export_recording(old, tmp_path / "bag").warnings == (WINDOW_WARNING,)


def test_committed_sample_bag_analyses_like_its_recording():
    """data/samples/ros2/: the export of the fa sample (20 s, the default sensing,
    sense.contact_window = control_period, schema 3) analyses as the recording does: the
    same outcome, every entry time within one control step, S within 1e-6 rad at every
    control step (and the same region flags), the issue's round-trip acceptance."""
    from pathlib import Path

    from climb.analyze.metrics import analyze_file
    from climb.trialfile import read_trial

    root = Path(__file__).resolve().parents[2] / "data" / "samples"
    bag = root / "ros2" / "fa_y-0.1425_s1_c3cb9fd32d1f"
    result = analyze_bags([bag], load_map(bag / MAP_NAME))
    row = result.trials.row(0, named=True)
    rec = read_trial(root / "fa_pybullet_y-0.1425_s1_c3cb9fd32d1f.mcap")
    assert rec.config["sense"]["contact_window"] == "control_period" and len(rec.topic("/contacts/window"))
    orig = analyze_file(rec.path)
    assert_same_analysis(row, orig, 1 / 60)
    assert row["t_d2_before_s_negative_s"] == pytest.approx(orig["t_d2_before_s_negative_s"], abs=1 / 60)
    assert_same_sensing(next(iter(result.conversions.values())).recording, rec)
    assert sum(p.stat().st_size for p in bag.iterdir()) < 2_000_000
