"""Issue 34 items 3 and 11 (ROS 2): a bag whose MCAP is cut short is read and recovered as
climb's own recordings are (16d7abf: "File end magic is invalid", and at 8 bytes
``ord() expected a character``); a broken metadata.yaml is one line naming the key (not
``'NoneType' object is not subscriptable``); `climb doctor FOLDER` says of a loose ROS 2
file what `climb doctor FILE` says (not ``corrupt``); two `climb export`s to one new
folder: the loser refuses in one line (the lock the other writers have)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from climb.cli import main

REPO = Path(__file__).resolve().parents[2]
SAMPLE_BAG = REPO / "data" / "samples" / "ros2" / "fa_y-0.1425_s1_c3cb9fd32d1f"
MAP = SAMPLE_BAG / "climb_map.toml"
STORAGE = "fa_y-0.1425_s1_c3cb9fd32d1f.mcap"
SAMPLE = REPO / "data" / "samples" / "fa_pybullet_y-0.1425_s1_c3cb9fd32d1f.mcap"


def _cut(tmp_path: Path, keep: float | int, name: str = "bag") -> Path:
    bag = tmp_path / name
    shutil.copytree(SAMPLE_BAG, bag)
    f = bag / STORAGE
    size = f.stat().st_size
    os.truncate(f, keep if isinstance(keep, int) else int(size * keep))
    return bag


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def test_a_bag_cut_to_90_percent_is_analysed_as_far_as_it_goes(tmp_path: Path, capsys) -> None:
    bag = _cut(tmp_path, 0.9)
    code, out, err = _run(capsys, "analyze", str(bag), "--ros2-map", str(MAP))
    assert code == 1 and "File end magic" not in err
    assert re.search(rf"{re.escape(str(bag))}: incomplete: {STORAGE}: no footer", err)
    from climb.ros2.bag import bag_info

    info = bag_info(bag)
    assert info.status == "incomplete" and info.topics["/robot/odom"].count == 1201


def test_doctor_recover_writes_a_valid_bag_of_what_survived(tmp_path: Path, capsys) -> None:
    from rosbags.rosbag2 import Reader

    bag = _cut(tmp_path, 0.9)
    code, out, _ = _run(capsys, "doctor", str(bag), "--recover")
    assert code == 1 and "incomplete" in out.splitlines()[0]
    saved = int(re.search(r"recovered  .*\((\d+) messages saved, (\d+) lost", out).group(1))
    lost = int(re.search(r"messages saved, (\d+) lost", out).group(1))
    assert saved + lost == 9606  # the source's metadata.yaml says what it held
    copy = tmp_path / "bag.recovered"
    with Reader(copy) as r:  # rosbags itself reads the copy
        assert sum(1 for _ in r.messages()) == saved
    code, out, err = _run(capsys, "analyze", str(copy), "--ros2-map", str(MAP))
    assert code == 1 and "incomplete: recovered by climb doctor --recover" in err
    code, out, err = _run(capsys, "doctor", str(bag), "--recover")
    assert "already exists" in err  # never overwritten


def test_eight_bytes_give_one_line_not_ord(tmp_path: Path, capsys) -> None:
    bag = _cut(tmp_path, 8, "bag8")
    code, out, err = _run(capsys, "doctor", str(bag))
    assert code == 1 and "ord()" not in out + err
    assert out.splitlines()[0].startswith(f"{bag}: ROS 2 bag (rosbag2 folder), 6 topic(s); incomplete")
    code, out, err = _run(capsys, "analyze", str(bag), "--ros2-map", str(MAP))
    assert code == 2 and err.count("\n") == 1 and "ord()" not in err


BROKEN = {
    "empty": (lambda t: "", "empty, not a rosbag2 metadata file"),
    "no info": (lambda t: "foo: 1\n", "rosbag2_bagfile_information: missing"),
    "null info": (lambda t: "rosbag2_bagfile_information:\n", "rosbag2_bagfile_information: null"),
    "topics null": (lambda t: re.sub(r"  topics_with_message_count:\n(  [ -].*\n)*",
                                     "  topics_with_message_count:\n", t),
                    "rosbag2_bagfile_information.topics_with_message_count: null, expected a list"),
    "version text": (lambda t: re.sub(r"  version: \d+", "  version: nine", t),
                     "rosbag2_bagfile_information.version: a string, expected an integer"),
    "start null": (lambda t: t.replace("  starting_time:\n    nanoseconds_since_epoch: 0\n  storage",
                                       "  starting_time:\n  storage"),
                   "rosbag2_bagfile_information.starting_time: null"),
    "bad yaml": (lambda t: "rosbag2_bagfile_information: [\n", "not valid YAML on line 2"),
}


@pytest.mark.parametrize("case", list(BROKEN))
def test_a_broken_metadata_yaml_names_the_key(tmp_path: Path, capsys, case: str) -> None:
    edit, words = BROKEN[case]
    bag = tmp_path / "bag"
    shutil.copytree(SAMPLE_BAG, bag)
    meta = bag / "metadata.yaml"
    meta.write_text(edit(meta.read_text()))
    for argv in (("doctor", str(bag)), ("analyze", str(bag), "--ros2-map", str(MAP))):
        code, out, err = _run(capsys, *argv)
        text = (out + err).strip()
        assert code in (1, 2) and text.count("\n") == 0, text
        assert f"{meta}: {words}" in text and "NoneType" not in text and "subscriptable" not in text


def test_doctor_folder_says_of_a_loose_ros2_file_what_doctor_file_says(tmp_path: Path,
                                                                       capsys) -> None:
    loose = tmp_path / "bags"
    loose.mkdir()
    shutil.copy(SAMPLE_BAG / STORAGE, loose / STORAGE)
    shutil.copy(SAMPLE, loose / "ours.mcap")
    code_file, out_file, _ = _run(capsys, "doctor", str(loose / STORAGE))
    code_dir, out_dir, _ = _run(capsys, "doctor", str(loose))
    assert code_file == code_dir == 0
    assert out_file in out_dir  # the same report on the bag
    assert f"corrupt  {loose / STORAGE}" not in out_dir
    assert f"ok  {loose / 'ours.mcap'}" in out_dir


def test_a_second_export_into_the_same_folder_refuses_in_one_line(tmp_path: Path, capsys) -> None:
    from climb.locks import FolderLock

    out = tmp_path / "bag"
    with FolderLock(tmp_path, what="climb export", name=".bag.climb-export.lock"):
        code, _, err = _run(capsys, "export", str(SAMPLE), "--ros2", str(out))
    assert code == 2 and err.count("\n") == 1
    assert "another climb export is writing this bag folder now" in err
    assert not out.exists()
    code, _, _ = _run(capsys, "export", str(SAMPLE), "--ros2", str(out))
    assert code == 0 and (out / "metadata.yaml").is_file()


def test_two_concurrent_exports_leave_one_good_bag(tmp_path: Path) -> None:
    out = tmp_path / "bag"
    cmd = [sys.executable, "-m", "climb.cli", "export", str(SAMPLE), "--ros2", str(out)]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    assert sorted(code for code, _ in results) == [0, 2]
    loser = next(err for code, err in results if code == 2)
    assert loser.count("\n") == 1 and ("another climb export" in loser or "exists already" in loser)
    assert "RecordLength" not in loser and "No such file" not in loser
    from rosbags.rosbag2 import Reader

    with Reader(out) as r:
        assert sum(1 for _ in r.messages()) == 9606
