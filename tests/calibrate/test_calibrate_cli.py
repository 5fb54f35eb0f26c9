"""`climb calibrate` end to end on a tiny budget: two fields, two short recordings made with
hidden values (conftest.py), the real engine, in this process (--workers 1)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from climb.cli import main
from climb.config import load_config

pytestmark = pytest.mark.slow
REPO = Path(__file__).resolve().parents[2]


def run(*args: object) -> int:
    return main(["calibrate", *map(str, args)])


def test_calibrate_fits_resumes_and_reports(hidden_recordings, space_file, tmp_path, capsys):
    out = tmp_path / "out"
    assert run(*hidden_recordings, "--space", space_file, "--trials", 3, "--workers", 1, "--out", out) == 0
    result = json.loads((out / "result.json").read_text())
    assert set(result["best"]) == {"ground.friction", "robot.lateral_friction_ratio"}
    assert result["base"] == {"ground.friction": 1.0, "robot.lateral_friction_ratio": 0.5}
    before, after = result["error"]["before"]["rms_m"], result["error"]["after"]["rms_m"]
    assert before > 0 and after <= before  # the base model is candidate 0: never worse
    assert set(result["error"]["before"]["per_recording_m"]) == {p.stem for p in hidden_recordings}
    assert result["interval_method"].startswith("near-optimal range")  # two recordings: no bootstrap
    assert all(lo <= result["best"][k] <= hi for k, (lo, hi) in result["interval"].items())
    assert set(result["identifiability"]) == set(result["best"])
    cfg = load_config(out / "calibrated.toml")  # a config file, usable as --config
    assert cfg.ground.friction == pytest.approx(result["best"]["ground.friction"], rel=1e-5)
    report = (out / "report.md").read_text()
    for needle in ("## Best values", "## Trajectories", "## Residual landscape", "## Identifiability"):
        assert needle in report
    assert (out / "report.html").read_text().startswith("<!DOCTYPE html>")
    assert (out / "study.db").is_file() and (out / "figures" / "landscape_ground_friction.png").is_file()
    kept = sorted((out / "runs").glob("*.mcap"))
    assert 2 <= len(kept) <= 4  # the base model's and the best candidate's re-simulations only
    assert all(p.name.startswith("replay.") for p in kept)
    text = capsys.readouterr().out
    assert "error: RMS" in text and "report:" in text
    # a second run into the same folder refuses; --resume continues to a larger budget
    assert run(*hidden_recordings, "--space", space_file, "--trials", 4, "--workers", 1, "--out", out) == 2
    assert "holds a calibration already" in capsys.readouterr().err
    assert run(*hidden_recordings, "--space", space_file, "--trials", 4, "--workers", 1, "--out", out,
               "--resume") == 0
    assert json.loads((out / "result.json").read_text())["candidates"] == 4
    # another space is another calibration: refused on resume
    space_file.write_text(space_file.read_text().replace("[0.3, 0.6]", "[0.3, 0.7]"))
    assert run(*hidden_recordings, "--space", space_file, "--trials", 5, "--workers", 1, "--out", out,
               "--resume") == 2
    assert "fingerprint differs" in capsys.readouterr().err


def test_least_squares_with_mujoco_minimize(hidden_recordings, space_file, tmp_path):
    out = tmp_path / "lsq"
    assert run(*hidden_recordings, "--space", space_file, "--method", "lsq", "--trials", 1,
               "--workers", 1, "--out", out) == 0
    result = json.loads((out / "result.json").read_text())
    assert result["method"] == "lsq" and result["interval_method"].startswith("gauss_newton")
    assert result["candidates"] >= 3  # the start and a finite-difference column per field
    assert result["error"]["after"]["rms_m"] <= result["error"]["before"]["rms_m"] + 1e-12


def test_dry_run_lists_the_fields_and_data(hidden_recordings, space_file, capsys, tmp_path):
    assert run(*hidden_recordings, "--space", space_file, "--dry-run", "--out", tmp_path / "o") == 0
    text = capsys.readouterr().out
    assert "ground.friction: uniform [0.6, 1.2] (base model: 1.0)" in text
    assert "re-simulated for 2 s" in text
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("make, needle", [
    (lambda d: [d / "none"], "no such file or folder"),
    (lambda d: [d], "a folder without recordings"),
    (lambda d: [(d / "x.txt").write_text("x") and d / "x.txt"], "not a recording"),
])
def test_bad_data_is_one_line(make, needle, space_file, tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert run(*make(empty), "--space", space_file, "--out", tmp_path / "o") == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1 and err.startswith("climb calibrate: error:")


def test_a_bag_needs_its_map(space_file, tmp_path, capsys):
    bag = next((REPO / "data" / "samples" / "ros2").glob("*/*.mcap"))
    assert run(bag, "--space", space_file, "--out", tmp_path / "o") == 2
    assert "a ROS 2 bag; give its map with --ros2-map" in capsys.readouterr().err


def test_a_ros2_bag_is_calibrated_from_its_first_poses(space_file, tmp_path):
    folder = next((REPO / "data" / "samples" / "ros2").glob("*/"))
    out = tmp_path / "bag"
    assert run(folder, "--ros2-map", folder / "climb_map.toml", "--space", space_file, "--trials", 2,
               "--workers", 1, "--out", out) == 0
    result = json.loads((out / "result.json").read_text())
    assert [d["kind"] for d in result["data"]] == ["ros2"]
    assert (out / "data").is_dir() and list((out / "data").glob("*.commands.mcap"))
    assert result["error"]["before"]["rms_m"] < 0.05  # the bag is a pybullet run of the default model


def test_the_command_is_registered():
    r = subprocess.run([sys.executable, "-m", "climb.cli", "calibrate", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "--target-outcomes" in r.stdout and "examples:" in r.stdout
