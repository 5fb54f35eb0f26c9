"""--target-outcomes: the outcome table (paper's, or a file) and a tiny search."""

from __future__ import annotations

import json

import pytest

from climb.calibrate.outcomes import load_target, paper_target, score
from climb.cli import main
from climb.errors import CalibrateError


def test_the_papers_table():
    t = paper_target()
    assert [(s.strategy, s.climbed_offsets) for s in t.strategies] == [("fa", 9), ("baseline", 3)]
    assert len(t.offsets) == 9 and t.trials_per_candidate == 18


def test_a_table_file_and_the_score(tmp_path):
    p = tmp_path / "t.toml"
    p.write_text('offsets = [-0.1, 0.0]\nseeds = [0, 1, 2]\n[fa]\nclimbed_offsets = 2\n'
                 '[baseline]\noffsets = { "-0.1" = true, "0.0" = false }\n')
    t = load_target(str(p))
    outcomes = {("fa", -0.1, s): "climbed" for s in range(3)}
    outcomes.update({("fa", 0.0, 0): "climbed", ("fa", 0.0, 1): "not_climbed", ("fa", 0.0, 2): "climbed"})
    outcomes.update({("baseline", -0.1, s): "not_climbed" for s in range(3)})
    value, detail = score(t, outcomes)
    assert detail["fa"]["climbed_offsets"] == 2 and detail["fa"]["misses"] == 0  # 2 of 3 at 0.0: climbed
    assert detail["baseline"]["misses"] == 1
    assert value == pytest.approx(1 + 0.25 * (abs(5 / 6 - 1) + abs(0 - 0.5)))


@pytest.mark.parametrize("text, needle", [
    ("[fa]\nclimbed = 3\n", "unknown key 'climbed'"),
    ("[fa]\nclimbed_offsets = 12\n", "an integer in 0..9"),
    ("[fa]\n", "give climbed_offsets = N or offsets"),
    ("[fx]\nclimbed_offsets = 1\n", "not a registered strategy"),
    ("seeds = [-1]\n[fa]\nclimbed_offsets = 1\n", "seeds = [-1]"),
    ("offsets = [0.0]\n[fa]\noffsets = { \"0.1\" = true }\n", "give true/false for each of the offsets"),
    ("offsets = [0.0]\n", "no strategy targets"),
])
def test_bad_tables_are_one_line(tmp_path, text, needle):
    p = tmp_path / "t.toml"
    p.write_text(text)
    with pytest.raises(CalibrateError) as err:
        load_target(str(p))
    assert needle in str(err.value) and "\n" not in str(err.value)


@pytest.mark.slow
def test_a_tiny_outcome_search(tmp_path, space_file):
    table = tmp_path / "t.toml"
    table.write_text('offsets = [-0.1425]\n[fa]\nclimbed_offsets = 1\n[baseline]\nclimbed_offsets = 0\n')
    space_file.write_text(space_file.read_text().replace('physics.engine = "pybullet"',
                                                         'physics.engine = "pybullet"\nduration_s = 2.0'))
    out = tmp_path / "o"
    assert main(["calibrate", "--target-outcomes", str(table), "--space", str(space_file), "--trials", "2",
                 "--workers", "1", "--out", str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    assert set(result["best_outcomes"]) == {"fa", "baseline"} and result["candidates"] == 2
    assert result["hit"] is False  # 2 s: nothing climbs, so fa misses its offset
    assert "No model of the 2 searched gives the target" in result["verdict"]
    assert "## Outcomes of the best model" in (out / "report.md").read_text()


def test_outcomes_take_no_data(space_file, tmp_path, capsys):
    assert main(["calibrate", str(tmp_path), "--target-outcomes", "paper", "--space", str(space_file)]) == 2
    assert "give no DATA" in capsys.readouterr().err
