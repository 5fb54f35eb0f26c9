"""`make bench` runs every benchmark: each `benchmarks/*_bench.py` (and the end rules'
validation) is in the recipe of the `bench` target or of a target it calls."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def _recipes(makefile: str) -> dict[str, list[str]]:
    """target -> its recipe lines (tab-indented lines after ``target:``)."""
    out: dict[str, list[str]] = {}
    current = None
    for line in makefile.splitlines():
        m = re.match(r"^([A-Za-z0-9_.-]+):", line)
        if m:
            current = m.group(1)
            out[current] = []
        elif line.startswith("\t") and current:
            out[current].append(line.strip())
        elif line.strip() and not line.startswith("#"):
            current = None
    return out


def _bench_lines(recipes: dict[str, list[str]], target: str = "bench") -> list[str]:
    lines = []
    for line in recipes.get(target, []):
        lines.append(line)
        m = re.match(r"\$\(MAKE\)\s+([A-Za-z0-9_.-]+)", line)
        if m:
            lines += _bench_lines(recipes, m.group(1))
    return lines


def test_make_bench_runs_every_benchmark():
    lines = _bench_lines(_recipes((REPO / "Makefile").read_text()))
    assert lines, "Makefile has no bench target"
    ran = {Path(tok).name for line in lines for tok in line.split() if tok.startswith("benchmarks/")}
    wanted = {p.name for p in (REPO / "benchmarks").glob("*_bench.py")} | {"end_rules.py"}
    assert wanted - ran == set(), f"benchmarks not in `make bench`: {sorted(wanted - ran)}"


def test_recipe_parser_sees_a_missing_benchmark():
    recipes = _recipes("bench: install\n\t$(PY) benchmarks/a_bench.py\n\t$(MAKE) more\n\n"
                       "more:\n\t$(PY) benchmarks/b_bench.py\nclean:\n\trm -rf x\n")
    lines = _bench_lines(recipes)
    assert [ln.split()[1] for ln in lines if "benchmarks/" in ln] == ["benchmarks/a_bench.py",
                                                                      "benchmarks/b_bench.py"]
