"""Issue 34 item 9: a TOML file that is not UTF-8 (16d7abf: ``UnicodeDecodeError``) or
nests arrays thousands deep (``RecursionError``, 3002 lines) is one line in every command
that reads TOML: sweep, tune, record --config, config --config, --ros2-map (analyze,
doctor); one loader reads them all (`climb.config.load_toml`)."""

from __future__ import annotations

from pathlib import Path

import pytest

from climb.cli import main

REPO = Path(__file__).resolve().parents[2]
BAG = REPO / "data" / "samples" / "ros2" / "fa_y-0.1425_s1_c3cb9fd32d1f"


def _files(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    bad = tmp_path / "latin1.toml"
    bad.write_bytes('name = "caf\u00e9"\n'.encode("latin-1"))
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 3000 + "]" * 3000 + "\n")
    tables = tmp_path / "tables.toml"
    tables.write_text("[" + ".".join(["t"] * 3000) + "]\n")
    return {"latin1": (bad, "not UTF-8 text (byte 0xe9 on line 1)"),
            "deep": (deep, "nested more than 32 levels deep"),
            "tables": (tables, "nested more than 32 levels deep")}


COMMANDS = {
    "sweep": lambda f, out: ["sweep", str(f), "--dry-run", "--out", str(out)],
    "tune": lambda f, out: ["tune", str(f), "--dry-run"],
    "record": lambda f, out: ["record", "--config", str(f), "--out", str(out)],
    "config": lambda f, out: ["config", "--config", str(f)],
    "analyze": lambda f, out: ["analyze", str(BAG), "--ros2-map", str(f)],
    "doctor": lambda f, out: ["doctor", str(BAG), "--ros2-map", str(f)],
}


@pytest.mark.parametrize("kind", ["latin1", "deep", "tables"])
@pytest.mark.parametrize("command", list(COMMANDS))
def test_one_line_in_every_command(tmp_path: Path, capsys, command: str, kind: str) -> None:
    path, words = _files(tmp_path)[kind]
    code = main(COMMANDS[command](path, tmp_path / "out"))
    captured = capsys.readouterr()
    err = captured.err
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith(f"climb {command}: error: {path}: "), err
    assert words in err and "Traceback" not in err + captured.out


def test_set_values_nested_too_deeply(capsys) -> None:
    code = main(["record", "--set", "start.y0_m=" + "[" * 3000])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "nests arrays too deeply" in err
