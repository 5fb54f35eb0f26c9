"""The CLI layer: one-line errors, dry run, --set parsing, progress formatting."""

from __future__ import annotations

from pathlib import Path

import pytest

from climb.cli import main
from climb.errors import ClimbError
from climb.sweep.cli import parse_set
from climb.sweep.jobs import TrialResult
from climb.sweep.progress import ProgressState, format_duration, format_line

REPO = Path(__file__).resolve().parents[2]


def test_parse_set_reads_toml_values():
    assert parse_set(["start.y0_m=-0.1", "control.strategy=fa", "stop_early=false",
                      "seed = 3"]) == {"start.y0_m": -0.1, "control.strategy": "fa",
                                       "stop_early": False, "seed": 3}
    with pytest.raises(ClimbError, match="expected FIELD=VALUE"):
        parse_set(["novalue"])


def test_bad_experiment_file_exits_2_with_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[grid]\n"start.y0" = [0.0]\n')
    assert main(["sweep", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "start.y0" in err and str(bad) in err
    assert not (tmp_path / "o").exists()  # nothing written before validation passed


def test_bad_set_value_names_the_field(tmp_path, capsys):
    code = main(["sweep", str(REPO / "data/experiments/smoke.toml"), "--out", str(tmp_path),
                 "--set", "robot.mass_kg=-1", "--dry-run"])
    assert code == 2 and "robot.mass_kg" in capsys.readouterr().err


def test_dry_run_lists_the_trials(capsys):
    assert main(["sweep", str(REPO / "data/experiments/smoke.toml"), "--out", "/nonexistent",
                 "--dry-run"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "4 trials" in out[0] and len(out) == 5 and out[1].startswith("baseline_pybullet_y-0.1425_s0_")


def test_set_on_a_swept_field_warns_naming_it(capsys):
    """Issue 33 item 7: the grid's values win; the --set that changes nothing says so."""
    smoke = REPO / "data/experiments/smoke.toml"
    code = main(["sweep", str(smoke), "--out", "/nonexistent", "--dry-run",
                 "--set", "seed=3", "--set", "stop_early=false"])
    err = capsys.readouterr().err.splitlines()
    assert code == 0
    assert err == [f"climb sweep: warning: --set seed=3 is ignored: seed is swept by {smoke}, "
                   "whose values are used"]


def test_paper_warns_for_the_fields_of_its_grid(capsys):
    from climb.sweep.cli import warn_swept_overrides
    from climb.sweep.experiment import paper_experiment

    exp = paper_experiment({"start.y0_m": 0.0, "robot.lateral_friction_ratio": 0.7})
    assert warn_swept_overrides(exp, ["start.y0_m=0.0", "robot.lateral_friction_ratio=0.7"],
                                "paper") == ["start.y0_m"]
    assert capsys.readouterr().err.strip() == ("climb paper: warning: --set start.y0_m=0.0 is "
                                               "ignored: start.y0_m is swept by its grid, whose "
                                               "values are used")


def test_workers_and_ray_exclude_each_other(tmp_path, capsys):
    assert main(["sweep", str(REPO / "data/experiments/smoke.toml"), "--out", str(tmp_path),
                 "--ray", "auto", "--workers", "2"]) == 2
    assert "exclude" in capsys.readouterr().err


def test_progress_line_and_eta():
    st = ProgressState(total=10, workers=2, started_s=100.0, skipped=3)
    assert "ETA ?" in format_line(st, 100.0)
    for i in range(4):
        st.add(TrialResult(f"id{i}", f"f{i}.mcap", "climbed_over" if i else "duration", 2.0))
    st.add(TrialResult("idx", "", "failed", 0.1, "RuntimeError: boom"))
    line = format_line(st, 110.0)
    assert line.startswith("[ 5/10] running 2 failed 1")
    assert "climbed_over 3, duration 1" in line and "3 already done" in line
    assert st.eta_s(110.0) == pytest.approx(10.0)
    assert "ETA 10s" in line
    assert format_duration(3725) == "1h02m" and format_duration(75) == "1m15s"
