"""Bags climb did not write: analysed through a map with the same classifier, regions and
metrics as our own recordings (tests/ros2/conftest.py writes them with rosbags)."""

from __future__ import annotations

import shutil

import pytest

from climb.cli import main
from climb.errors import Ros2Error
from climb.ros2.analysis import NO_CONTACTS_NOTE, analyze_bags, load_bag
from climb.ros2.bag import find_bags, is_bag
from climb.ros2.bagmap import load_map
from tests.ros2.conftest import assert_same_analysis, write_foreign_bag, write_map

STEP_S = 1 / 60


def test_foreign_names_and_frames_with_contacts(foreign_bag, original_row, tmp_path):
    result = analyze_bags([foreign_bag], load_map(write_map(tmp_path / "m.toml")))
    row = result.trials.row(0, named=True)
    assert_same_analysis(row, original_row, STEP_S)
    assert row["strategy"] == "fa" and row["y0_m"] == -0.1425
    assert row["m1_n_steps"] == original_row["m1_n_steps"]  # fa: Fig. 7's case == its motion


def test_poses_only_gives_outcome_and_says_why_once(foreign_bag, original_row, tmp_path):
    result = analyze_bags([foreign_bag], load_map(write_map(tmp_path / "m.toml", contacts=False)))
    row = result.trials.row(0, named=True)
    assert_same_analysis(row, original_row, STEP_S, contacts=False)
    assert row["error"] is None
    notes = result.notes()
    assert sum(NO_CONTACTS_NOTE in n for n in notes) == 1


def test_bag_without_a_contacts_topic(trial, original_row, tmp_path):
    bag = write_foreign_bag(trial, tmp_path / "nocontacts", contacts=False)
    result = analyze_bags([bag], load_map(write_map(tmp_path / "m.toml", contacts=False)))
    assert_same_analysis(result.trials.row(0, named=True), original_row, STEP_S, contacts=False)


def test_bare_mcap_bag(trial, original_row, tmp_path):
    bare = write_foreign_bag(trial, tmp_path / "b", bare=True)
    loose = shutil.copy(bare, tmp_path / "loose.mcap")
    assert is_bag(loose)
    result = analyze_bags([loose], load_map(write_map(tmp_path / "m.toml")))
    assert_same_analysis(result.trials.row(0, named=True), original_row, STEP_S)


def test_folder_of_bags(foreign_bag, tmp_path):
    shutil.copytree(foreign_bag, tmp_path / "runs" / "a")
    shutil.copytree(foreign_bag, tmp_path / "runs" / "b")
    assert [p.name for p in find_bags([tmp_path / "runs"])] == ["a", "b"]


def test_missing_topic_is_one_line_before_any_work(foreign_bag, tmp_path):
    m = write_map(tmp_path / "m.toml", extra="").read_text().replace(
        "/tracked_bot/bumper_states", "/bumper")
    (tmp_path / "m.toml").write_text(m)
    with pytest.raises(Ros2Error, match=r"topic '/bumper' \(.*contacts.topic\) is not in the bag"):
        analyze_bags([foreign_bag], load_map(tmp_path / "m.toml"))


def test_unsupported_type_is_one_line(foreign_bag, tmp_path):
    m = write_map(tmp_path / "m.toml").read_text().replace(
        'topic = "/tracked_bot/odometry"', 'topic = "/tracked_bot/cmd_vel"')
    (tmp_path / "m.toml").write_text(m)
    with pytest.raises(Ros2Error, match="geometry_msgs/msg/Twist, which climb cannot use there"):
        analyze_bags([foreign_bag], load_map(tmp_path / "m.toml"))


def test_unsupported_contacts_type(trial, tmp_path):
    bag = write_foreign_bag(trial, tmp_path / "x", contacts=False,
                            extra_topics={"/tracked_bot/bumper_states": "std_msgs/msg/Float64MultiArray"})
    with pytest.raises(Ros2Error, match="Float64MultiArray.*supported: gazebo_msgs/msg/ContactsState"):
        analyze_bags([bag], load_map(write_map(tmp_path / "m.toml")))


def test_absent_frame_is_one_line(foreign_bag, tmp_path):
    m = write_map(tmp_path / "m.toml").read_text().replace('child = "rock_link"', 'child = "boulder"')
    (tmp_path / "m.toml").write_text(m)
    with pytest.raises(Ros2Error, match=r"no transform odom -> boulder on /tf \(frames seen: "
                                        r"odom -> base_link, odom -> rock_link\)"):
        load_bag(foreign_bag, load_map(tmp_path / "m.toml"))


def test_wrong_world_frame_is_one_line(foreign_bag, tmp_path):
    m = write_map(tmp_path / "m.toml").read_text().replace('world_frame = "odom"', 'world_frame = "map"')
    (tmp_path / "m.toml").write_text(m)
    with pytest.raises(Ros2Error, match="is not the map's world_frame 'map'|in frame 'odom'"):
        load_bag(foreign_bag, load_map(tmp_path / "m.toml"))


@pytest.mark.parametrize("text, expected", [
    ('[robot_pose]\ntopic = "/a"\n', r"\[obstacle_pose\] missing"),
    ('colour = 1\n', "unknown key 'colour'"),
    ('[robot_pose]\ntopic = "/a"\n[obstacle_pose]\ntopic = "/tf"\nparent = "odom"\n', "both parent and child"),
    ('[robot_pose]\ntopic = "/a"\n[obstacle_pose]\ntopic = "/b"\n[robot]\nlength_m = -1\n', "robot.length_m"),
    ('[robot_pose]\ntopic = "/a"\n[obstacle_pose]\ntopic = "/b"\n[contacts]\ntopic = "/c"\n', "contacts.robot"),
])
def test_bad_map_is_one_line(tmp_path, text, expected):
    (tmp_path / "m.toml").write_text(text)
    with pytest.raises(Ros2Error, match=expected) as err:
        load_map(tmp_path / "m.toml")
    assert "\n" not in str(err.value) and str(tmp_path / "m.toml") in str(err.value)


def test_cli_analyze_report_and_doctor(foreign_bag, tmp_path, capsys):
    m = write_map(tmp_path / "m.toml", contacts=False)
    assert main(["analyze", str(foreign_bag), "--ros2-map", str(m), "--out", str(tmp_path / "rep")]) == 0
    summary = (tmp_path / "rep" / "summary.md").read_text()
    assert summary.count(NO_CONTACTS_NOTE) == 1
    assert main(["doctor", str(foreign_bag), "--ros2-map", str(m)]) == 0
    out = capsys.readouterr().out
    assert "/tracked_bot/odometry" in out and "nav_msgs/msg/Odometry" in out and "60.0 Hz" in out
    bad = tmp_path / "bad.toml"
    bad.write_text(m.read_text().replace("/tracked_bot/odometry", "/odom"))
    assert main(["doctor", str(foreign_bag), "--ros2-map", str(bad)]) == 1
    assert "/odom: MISSING" in capsys.readouterr().out
    assert main(["analyze", str(foreign_bag), "--ros2-map", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "'/odom'" in err and err.count("\n") == 1


def test_cli_with_contacts_draws_fig11_and_replays(foreign_bag, tmp_path, capsys):
    m = write_map(tmp_path / "m.toml")
    assert main(["analyze", str(foreign_bag), "--ros2-map", str(m), "--out", str(tmp_path / "rep")]) == 0
    assert (tmp_path / "rep" / "figures" / "fig11_trial1.png").stat().st_size > 1000  # fa at y0 = -0.1425
    assert "no Fig. 11" not in (tmp_path / "rep" / "summary.md").read_text()
    assert NO_CONTACTS_NOTE not in (tmp_path / "rep" / "summary.md").read_text()
    rrd = tmp_path / "run.rrd"
    assert main(["replay", str(foreign_bag), "--ros2-map", str(m), "--save", str(rrd)]) == 0
    assert rrd.stat().st_size > 10_000


def test_cli_bag_without_a_map_says_what_to_do(foreign_bag, tmp_path, capsys):
    assert main(["analyze", str(foreign_bag)]) == 2
    assert "--ros2-map MAP.toml" in capsys.readouterr().err
    assert main(["replay", str(foreign_bag), "--save", str(tmp_path / "x.rrd")]) == 2
    assert "give --ros2-map" in capsys.readouterr().err
    # doctor needs no map, and finds bag folders inside a folder
    shutil.copytree(foreign_bag, tmp_path / "runs" / "one")
    assert main(["doctor", str(tmp_path / "runs")]) == 0
    out = capsys.readouterr().out
    assert "ROS 2 bag (rosbag2 folder)" in out and "tf2_msgs/msg/TFMessage" in out


def test_replay_puts_a_bags_urdf_on_the_pose_frame(foreign_bag, tmp_path):
    from climb.ros2.analysis import POSE_CHILD_FRAME, _urdf_in_pose_frame
    from climb.replay.shapes import Shape
    from types import SimpleNamespace

    data = SimpleNamespace(poses={}, shapes=[Shape("robot", "chassis", "box", (0, 0, 0), (0, 0, 0, 1),
                                                  (1, 1, 1), (1, 1, 1, 1))])
    _urdf_in_pose_frame(data, load_map(write_map(tmp_path / "m.toml")))
    assert data.shapes[0].frame == POSE_CHILD_FRAME
    pose = data.poses[POSE_CHILD_FRAME]
    assert pose.parent == "robot" and pose.translation_m[0].tolist() == pytest.approx([0.0, 0.0, 0.05])


def test_report_draws_p2_and_s_for_other_bags(foreign_bag, tmp_path):
    from climb.ros2.analysis import write_bag_report

    m = tmp_path / "m.toml"
    m.write_text(write_map(m).read_text().replace('strategy = "fa"', 'strategy = "real"'))
    result = analyze_bags([foreign_bag], load_map(m))
    write_bag_report(result, tmp_path / "rep", "bags")
    assert (tmp_path / "rep" / "figures" / "fig11_bag1.png").is_file()
    assert not (tmp_path / "rep" / "figures" / "fig11_trial1.png").exists()
