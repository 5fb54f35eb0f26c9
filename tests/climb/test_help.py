"""Help that helps: closest-name suggestions for a typo (--set, TOML, experiment files,
--strategy), one error prefix and exit-status rule for every command, examples and
defaults in every --help, one --set spelling, `climb config`, and the hint that opens a
saved .rrd."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

from climb.cli import build_parser, main
from climb.cliargs import SET_HELP, opens_with
from climb.config import field_paths
from climb.config.catalog import closest, field_infos, unit_of

ROOT = Path(__file__).resolve().parents[2]
COMMANDS = ("record", "analyze", "replay", "sweep", "paper", "tune", "doctor", "export", "config")


def _one_error_line(capsys, command: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(f"climb {command}: error: "), err[0]
    return err[0]


@pytest.mark.parametrize("typed, expected", [
    ("robot.lateral_frictoin_ratio", ["robot.lateral_friction_ratio"]),
    ("lateral_friction_ratio", ["robot.lateral_friction_ratio"]),  # section left out
    ("start.y0", ["start.y0_m"]),
    ("robto.mass_kg", ["robot.mass_kg"]),
    ("seeds", ["seed"]),
])
def test_closest_names(typed, expected):
    assert closest(typed, field_paths()) == expected


def test_nothing_close_suggests_nothing():
    assert closest("sphere.colour", field_paths()) == []
    assert closest("zzz", ["baseline", "fa"]) == []


def test_unknown_set_key_suggests_and_does_not_list_every_field(tmp_path, capsys):
    assert main(["record", "--set", "robot.lateral_frictoin_ratio=0.7", "--out", str(tmp_path)]) == 2
    line = _one_error_line(capsys, "record")
    assert "did you mean robot.lateral_friction_ratio?" in line
    assert "mujoco.impratio" not in line and len(line) < 250, line  # not the field list
    assert "climb config" in line
    assert not any(tmp_path.iterdir())


def test_unknown_key_in_a_toml_config_suggests(tmp_path, capsys):
    f = tmp_path / "c.toml"
    f.write_text("[robot]\nlateral_frictoin_ratio = 0.7\n")
    assert main(["record", "--config", str(f), "--out", str(tmp_path / "o")]) == 2
    line = _one_error_line(capsys, "record")
    assert str(f) in line and "did you mean robot.lateral_friction_ratio?" in line


@pytest.mark.parametrize("table", ["[grid]\n", "[random]\nsamples = 2\nseed = 0\n"])
def test_same_typo_in_an_experiment_file_suggests(tmp_path, capsys, table):
    exp = tmp_path / "e.toml"
    value = "[0.5]" if "grid" in table else "{ uniform = [0.4, 0.6] }"
    exp.write_text(f'name = "x"\n{table}"robot.lateral_frictoin_ratio" = {value}\n')
    assert main(["sweep", str(exp), "--out", str(tmp_path / "o"), "--dry-run"]) == 2
    line = _one_error_line(capsys, "sweep")
    assert "did you mean robot.lateral_friction_ratio?" in line
    assert "field_paths" not in line and "climb config" in line


def test_strategy_typo_names_the_flag_and_suggests(tmp_path, capsys):
    assert main(["record", "--strategy", "edgesteer", "--out", str(tmp_path)]) == 2
    line = _one_error_line(capsys, "record")
    assert line.startswith("climb record: error: --strategy 'edgesteer' (control.strategy): "), line
    assert "did you mean edge_steer?" in line and "override" not in line


def test_shorthand_flag_error_names_the_flag(tmp_path, capsys):
    assert main(["record", "--y0", "0.5", "--out", str(tmp_path)]) == 2
    line = _one_error_line(capsys, "record")
    assert line.startswith("climb record: error: --y0 0.5 (start.y0_m): outside"), line


def test_analyze_on_an_empty_folder_is_a_prefixed_usage_error(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["analyze", str(empty)]) == 2
    assert str(empty) in _one_error_line(capsys, "analyze")


def _help(command: str | None) -> str:
    parser = build_parser()
    if command is None:
        return parser.format_help()
    sub = next(a for a in parser._actions if a.dest == "command")
    return sub.choices[command].format_help()


@pytest.mark.parametrize("command", COMMANDS)
def test_every_subcommand_help_has_examples(command):
    text = _help(command)
    examples = text.split("examples:\n", 1)[1].splitlines()
    runnable = [e for e in examples if e.strip().startswith(f"climb {command}")]
    assert 2 <= len(runnable) <= 4, examples


def test_record_help_shows_its_defaults():
    text = " ".join(_help("record").split())
    assert "(default: -0.1425)" in text and "(default: 0)" in text  # --y0, --seed
    assert "(default: fa)" in text and "(default: data/runs)" in text


@pytest.mark.parametrize("command", ["record", "sweep", "paper", "config"])
def test_set_is_spelled_the_same_everywhere(command):
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    opt = next(a for a in sub._actions if "--set" in a.option_strings)
    assert (opt.dest, opt.metavar, opt.help) == ("set", "FIELD=VALUE", SET_HELP)


def test_top_level_help_names_both_engines_and_the_exit_rule():
    text = _help(None)
    assert "pybullet" in text and "MuJoCo" in text
    assert "exit status" in text and "130" in text


def test_config_lists_every_field_with_default_and_unit(capsys):
    assert main(["config"]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line for line in out.splitlines()[1:] if line and not line.startswith(" ")}
    assert set(rows) == set(field_paths())
    assert re.search(r"^start\.y0_m\s+-0\.1425\s+m\s+Sphere offset", rows["start.y0_m"])
    assert re.search(r"^control\.omega_rad_s\s+3\.0\s+rad/s\s", rows["control.omega_rad_s"])


def test_config_shows_resolved_values_and_filters(capsys):
    assert main(["config", "start.y0", "--set", "start.y0_m=-0.1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:2] == ["field", "value"]
    assert [ln.split()[:3] for ln in lines[1:] if not ln.startswith(" ")] == [["start.y0_m", "-0.1", "m"]]


def test_every_config_field_is_documented():
    """`climb config` reads the field docstrings: a field without one shows no description."""
    assert [i.path for i in field_infos() if not i.doc] == []


def test_units_come_from_the_names():
    assert [unit_of(n) for n in ("radius_m", "omega_rad_s", "density_kg_m3", "slope_deg",
                                 "max_track_force_n", "rate_hz", "seed", "contact_stiffness_n_m",
                                 "contact_max_correcting_vel_m_s", "contact_kd_n_s_m")] == \
        ["m", "rad/s", "kg/m^3", "deg", "N", "Hz", "", "N/m", "m/s", "N s/m"]


def test_every_field_shows_the_whole_unit_its_name_ends_in():
    """The unit of every field of `climb config` covers all the unit tokens its name ends
    in: ``contact_kp_n_m`` is N/m, not m (a compound unit missing from UNIT_SUFFIXES)."""
    from climb.config.catalog import UNIT_SUFFIXES, UNIT_TOKENS

    units = dict(UNIT_SUFFIXES)
    wrong = []
    for info in field_infos():
        tokens = info.path.rsplit(".", 1)[-1].split("_")
        k = len(tokens)
        while k > 1 and tokens[k - 1] in UNIT_TOKENS:
            k -= 1
        suffix = "_" + "_".join(tokens[k:]) if k < len(tokens) else ""
        if info.unit != units.get(suffix, ""):
            wrong.append((info.path, info.unit, suffix))
    assert wrong == []
    shown = {i.path: i.unit for i in field_infos()}
    assert (shown["pybullet.contact_stiffness_n_m"], shown["ode.contact_max_correcting_vel_m_s"],
            shown["ode.contact_kp_n_m"], shown["ode.contact_kd_n_s_m"]) == ("N/m", "m/s", "N/m", "N s/m")


def test_replay_save_prints_how_to_open_the_file(tmp_path, capsys):
    sample = next((ROOT / "data" / "samples").glob("fa_*.mcap"))
    out = tmp_path / "one.rrd"
    assert main(["replay", str(sample), "--save", str(out), "--no-analysis"]) == 0
    captured = capsys.readouterr()
    assert captured.out.strip().splitlines()[-1] == str(out)
    assert opens_with(out) in captured.err and str(out) in opens_with(out)


def test_record_view_save_prints_how_to_open_the_file(tmp_path, capsys):
    rrd = tmp_path / "live.rrd"
    assert main(["record", "--strategy", "baseline", "--duration", "0.05", "--out",
                 str(tmp_path / "runs"), "--view-save", str(rrd)]) == 0
    captured = capsys.readouterr()
    assert rrd.exists() and opens_with(rrd) in captured.err
    assert captured.out.strip().splitlines()[-1].endswith(".mcap")


def _readme_outputs() -> list[str]:
    text = (ROOT / "README.md").read_text()
    outs = []
    commands = re.findall(r"`(climb [^`]+)`", text)  # inline
    commands += re.findall(r"^(climb .+)$", text, re.M)  # in code blocks
    for cmd in commands:
        outs += re.findall(r"--(?:out|save|view-save|ros2)\s+(\S+)", cmd)
    return outs


def test_readme_examples_write_only_into_git_ignored_places():
    outs = _readme_outputs()
    assert outs, "the README shows no example with --out / --save"
    if subprocess.run(["git", "-C", str(ROOT), "rev-parse"], capture_output=True).returncode:
        pytest.skip("not a git checkout")
    for out in outs:
        if Path(out).is_absolute():
            assert not Path(out).resolve().is_relative_to(ROOT), out
            continue
        probe = out if Path(out).suffix else f"{out.rstrip('/')}/probe.mcap"  # file or folder
        res = subprocess.run(["git", "-C", str(ROOT), "check-ignore", "-q", probe])
        assert res.returncode == 0, f"README example writes {out}, which git does not ignore"
