"""Every report names where it comes from; every strategy has one colour."""

from __future__ import annotations

from datetime import datetime, timezone

import pytest

from climb import __version__
from climb.palette import BUILTIN_COLOURS, rgb255, strategy_colour, strategy_colours
from climb.provenance import command_line, provenance, provenance_lines


def test_provenance_names_version_commit_date_command_and_engines():
    p = provenance(engines=["pybullet", "pybullet", "mujoco"], recorded_with=[__version__],
                   argv=["/x/.venv/bin/climb", "paper", "--out", "data/my paper"],
                   now=datetime(2026, 12, 18, 13, 5, tzinfo=timezone.utc))
    assert p.climb_version == __version__ and p.date_utc == "2026-12-18 13:05 UTC"
    assert p.command == "climb paper --out 'data/my paper'"
    assert set(p.engines) == {"pybullet", "mujoco"} and p.engines["pybullet"][0].isdigit()
    text = "\n".join(provenance_lines(p))
    assert f"climb {__version__}" in text and "pybullet " in text and "mujoco " in text
    assert ("git commit" in text) == (p.git_commit is not None)


def test_command_line_keeps_arguments():
    assert command_line(["climb", "sweep", "a b.toml"]) == "climb sweep 'a b.toml'"


def test_one_colour_per_strategy_whatever_its_spelling():
    assert strategy_colour("fa") == BUILTIN_COLOURS["fa"]
    assert strategy_colour("/abs/path/my_strategies.py:SideBias") == strategy_colour("my_strategies.SideBias")
    many = strategy_colours(["baseline", "fa", "a.py:X", "b.py:Y", "c.py:Z"])
    assert len(set(many.values())) == 5
    assert rgb255("#0072B2") == (0, 114, 178)


def test_model_sha256_cache_on_disk_follows_the_files(tmp_path, monkeypatch) -> None:
    """The on-disk cache returns the hash without reading the code, and any write to a
    model file (new times) makes it compute the hash again."""
    from climb.record import model_hash

    src = tmp_path / "src"
    src.mkdir()
    files = [src / "a.py", src / "b.py"]
    files[0].write_text("x = 1\n")
    files[1].write_text("def f():\n    return 2\n")
    monkeypatch.setattr(model_hash, "model_files", lambda: list(files))
    monkeypatch.setenv(model_hash.CACHE_ENV, str(tmp_path / "cache"))
    model_hash.model_sha256.cache_clear()
    first = model_hash.model_sha256()
    assert first == model_hash.compute_model_sha256(files)
    assert (tmp_path / "cache" / "model_sha256.json").is_file()

    real = model_hash.compute_model_sha256
    monkeypatch.setattr(model_hash, "compute_model_sha256", lambda *a: pytest.fail("not cached"))
    model_hash.model_sha256.cache_clear()
    assert model_hash.model_sha256() == first

    monkeypatch.setattr(model_hash, "compute_model_sha256", real)
    files[0].write_text("x = 3\n")
    model_hash.model_sha256.cache_clear()
    changed = model_hash.model_sha256()
    assert changed != first and changed == real(files)

    monkeypatch.setenv(model_hash.CACHE_ENV, "")  # switched off: computed every time
    model_hash.model_sha256.cache_clear()
    assert model_hash.cache_path() is None and model_hash.model_sha256() == changed
    model_hash.model_sha256.cache_clear()


def test_ode_version_comes_from_the_debian_library_not_pip():
    import pytest

    from climb.provenance import engine_version
    from climb.record import ode_binding

    if not ode_binding.available():
        pytest.skip("libode8 is not installed (apt-get install -y libode8)")
    assert engine_version("ode") == ode_binding.version() and engine_version("ode").startswith("0.16")
