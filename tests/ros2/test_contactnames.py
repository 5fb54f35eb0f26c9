"""Issue 33 item 4: a map whose [contacts] patterns match no contact in the bag is a
`climb doctor` problem (exit 1, one line naming the pattern), and `climb doctor BAG` lists
the collision names it sees, so a map can be written from them."""

from __future__ import annotations

import shutil
from collections import Counter
from pathlib import Path

from climb.cli import main
from climb.ros2.bagmap import ContactsSource
from climb.ros2.contactnames import unmatched_patterns

ROOT = Path(__file__).resolve().parents[2]
BAG = ROOT / "data/samples/ros2/fa_y-0.1425_s1_c3cb9fd32d1f"
NAMES = ["ground::base", "robot::left_belt", "robot::right_belt", "sphere::base",
         "robot::left_rear_idler"]


def test_doctor_lists_the_collision_names_of_a_bag(capsys):
    assert main(["doctor", str(BAG)]) == 0
    out = capsys.readouterr().out.splitlines()
    head = out.index(next(ln for ln in out if ln.startswith("  collision names on /contacts")))
    listed = [ln.split()[0] for ln in out[head + 1:head + 1 + len(NAMES)]]
    assert sorted(listed) == sorted(NAMES)
    assert out[head + 1].split() == ["ground::base", "7859"]  # most frequent first, with counts


def _bag_with_map(tmp_path: Path, robot: str, obstacle: str) -> tuple[Path, Path]:
    bag = tmp_path / "bag"
    shutil.copytree(BAG, bag)
    text = (bag / "climb_map.toml").read_text()
    text = text.replace('robot = ["robot::*"]', f"robot = [{robot}]")
    text = text.replace('obstacle = ["sphere::*"]', f"obstacle = [{obstacle}]")
    (bag / "climb_map.toml").write_text(text)
    return bag, bag / "climb_map.toml"


def test_a_pattern_that_matches_nothing_is_a_problem_naming_it(tmp_path, capsys):
    bag, map_path = _bag_with_map(tmp_path, '"my_robot::*"', '"sphere::*", "rock_*::*"')
    assert main(["doctor", str(bag), "--ros2-map", str(map_path)]) == 1
    out = capsys.readouterr().out
    problems = [ln for ln in out.splitlines() if ln.startswith("  problem: ")]
    assert len(problems) == 2, out
    assert "contacts.robot pattern 'my_robot::*' matches no collision name on /contacts" in problems[0]
    assert "contacts.obstacle pattern 'rock_*::*'" in problems[1]
    assert "robot::left_belt" in problems[0] and str(map_path) in problems[0]
    assert "the map's topics and frames are all present" not in out


def test_a_map_whose_patterns_all_match_is_ok(tmp_path, capsys):
    bag, map_path = _bag_with_map(tmp_path, '"robot::*_belt", "robot::left_rear_idler"',
                                  '"sphere::*"')
    assert main(["doctor", str(bag), "--ros2-map", str(map_path)]) == 0
    assert "the map's topics and frames are all present" in capsys.readouterr().out


def test_unmatched_patterns_names_role_and_pattern():
    c = ContactsSource("/c", ("robot::*", "bot::*"), ("ground::*",), ("sphere::*",))
    assert unmatched_patterns(c, Counter(NAMES)) == [("robot", "bot::*")]
    assert unmatched_patterns(c, []) == [("robot", "robot::*"), ("robot", "bot::*"),
                                         ("ground", "ground::*"), ("obstacle", "sphere::*")]


def test_an_export_maps_only_the_obstacles_its_contacts_name(tmp_path):
    from climb.ros2.bagmap import load_map

    assert main(["export", str(ROOT / "data/samples/fa_pybullet_y-0.1425_s1_c3cb9fd32d1f.mcap"),
                 "--ros2", str(tmp_path / "bag")]) == 0
    m = load_map(tmp_path / "bag" / "climb_map.toml")
    assert m.contacts.obstacle == ("sphere::*",)
    assert main(["doctor", str(tmp_path / "bag"), "--ros2-map",
                 str(tmp_path / "bag" / "climb_map.toml")]) == 0
