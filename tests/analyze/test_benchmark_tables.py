"""The benchmark section's paired tables (analyze/benchmark_tables.py)."""

from __future__ import annotations

import polars as pl
import pytest

from climb.analyze.benchmark_tables import (benchmark_blocks, binned_success, pair_results,
                                            per_strategy, versus_any_of_the_others)
from climb.analyze.document import Figure
from climb.analyze.render import blocks_html, blocks_markdown


def benchmark_section(trials, sampled, n_worlds, **kw):
    """(markdown, html, figures, summary lines) of the benchmark's blocks."""
    blocks, lines = benchmark_blocks(trials, sampled, n_worlds, **kw)
    figs = {b.name: b.png for b in blocks if isinstance(b, Figure)}
    return blocks_markdown(blocks, 3), blocks_html(blocks, 3), figs, lines


def _trials():
    # world w: A climbs on every world, B on even worlds, C never (times 2 s / 3 s)
    rows = []
    for w in range(10):
        rows.append({"control.strategy": "A", "world": w, "outcome": "climbed", "t_outcome_s": 2.0,
                     "failure_mode": None, "start.y0_m": -0.1 + 0.02 * w})
        ok = w % 2 == 0
        rows.append({"control.strategy": "B", "world": w, "outcome": "climbed" if ok else "slid",
                     "t_outcome_s": 3.0 if ok else 20.0, "failure_mode": None if ok else "riding_sphere",
                     "start.y0_m": -0.1 + 0.02 * w})
        rows.append({"control.strategy": "C", "world": w, "outcome": "tipped", "t_outcome_s": 1.0,
                     "failure_mode": None, "start.y0_m": -0.1 + 0.02 * w})
    return pl.DataFrame(rows)


def test_pairs_count_each_world_once():
    pairs = {(p.a, p.b): p for p in pair_results(_trials())}
    ab = pairs[("A", "B")]
    assert (ab.both, ab.only_a, ab.only_b, ab.neither) == (5, 5, 0, 0)
    assert ab.diff == 0.5 and ab.ci_low > 0 and ab.p_mcnemar == pytest.approx(2 / 32)
    assert ab.median_dt_s == -1.0 and ab.n_both_timed == 5
    bc = pairs[("B", "C")]
    assert (bc.only_a, bc.only_b) == (5, 0) and bc.median_dt_s is None


def test_each_strategy_against_the_per_world_best_of_the_others():
    t = _trials()
    # D climbs the odd worlds only (1 s): with B (the even ones) the others cover every world
    d = [{"control.strategy": "D", "world": w, "outcome": "climbed" if w % 2 else "slid",
          "t_outcome_s": 1.0 if w % 2 else 20.0, "failure_mode": None, "start.y0_m": 0.0}
         for w in range(10)]
    res = {p.a: p for p in versus_any_of_the_others(pl.concat([t, pl.DataFrame(d)], how="diagonal"))}
    a = res["A"]
    assert a.b == "any of B, C, D" and (a.both, a.only_a, a.only_b, a.neither) == (10, 0, 0, 0)
    assert a.diff == 0 and a.p_mcnemar == 1
    assert a.median_dt_s == pytest.approx(0.0)           # 2 s vs 3 s (B) and 1 s (D): -1 and +1
    b = res["B"]                                          # A climbs what B misses
    assert (b.both, b.only_a, b.only_b, b.neither) == (5, 0, 5, 0) and b.diff == -0.5
    assert res["C"].only_b == 10
    assert versus_any_of_the_others(t.filter(pl.col("control.strategy") != "C")) == []
    md = benchmark_section(t, [], 10)[0]
    assert "| B vs any of A, C |" in md


def test_per_strategy_rates_times_and_failures():
    rows = {r["strategy"]: r for r in per_strategy(_trials())}
    assert (rows["B"]["k"], rows["B"]["n"], rows["B"]["median_t_climb_s"]) == (5, 10, 3.0)
    assert rows["B"]["failure_modes"] == {"slid: riding_sphere": 5}
    assert rows["C"]["failure_modes"] == {"tipped": 10} and rows["C"]["median_t_climb_s"] is None


def test_binned_success_and_section():
    t = binned_success(_trials(), "start.y0_m", n_bins=5)
    a = t.filter(pl.col("control.strategy") == "A")
    assert a["n"].sum() == 10 and a["rate"].to_list() == [1.0] * 5
    md, html, figs, lines = benchmark_section(_trials(), ["start.y0_m"], 10)
    assert "A vs B" in md and "5 / 5 / 0 / 0" in md and "+50.0" in md
    assert figs["benchmark-binned"].startswith(b"\x89PNG") and 'alt="success by sampled factor"' in html
    assert any(ln.strip().startswith("A - B: +50.0 points") for ln in lines)


def _two_engine_trials():
    """10 worlds x {pybullet, mujoco} x {A, B}: in pybullet A climbs everywhere and B on
    worlds 0-5; in MuJoCo A climbs on worlds 0-3 and B never."""
    rows = []
    for w in range(10):
        for e in ("pybullet", "mujoco"):
            for s in ("A", "B"):
                ok = {("pybullet", "A"): True, ("pybullet", "B"): w < 6,
                      ("mujoco", "A"): w < 4, ("mujoco", "B"): False}[(e, s)]
                rows.append({"control.strategy": s, "world": w, "physics.engine": e,
                             "outcome": "climbed" if ok else "slid", "t_outcome_s": 2.0,
                             "failure_mode": None, "start.y0_m": -0.1 + 0.02 * w})
    return pl.DataFrame(rows)


def test_a_grid_over_engines_pairs_within_each_engine_and_keeps_every_trial():
    t = _two_engine_trials()
    (ab,) = pair_results(t, ["A", "B"], pair_fields=["physics.engine"])
    # 20 pairs (10 worlds in each engine), not 10 with one engine's trials kept
    assert ab.n == 20 and (ab.both, ab.only_a, ab.only_b, ab.neither) == (6, 8, 0, 6)
    md, html, _, lines = benchmark_section(t, [], 10, group_fields=["physics.engine"])
    assert "10 sampled worlds × 2 combinations of physics.engine" in md
    assert "20 trials per strategy" in md
    py, mj = md.index("### physics.engine = pybullet"), md.index("### physics.engine = mujoco")
    assert py < mj
    # each engine's own table: pybullet A 10/10, B 6/10; MuJoCo A 4/10, B 0/10
    assert "6 / 4 / 0 / 0" in md[py:mj] and "0 / 4 / 0 / 6" in md[mj:]
    assert "| A vs B | 10 |" in md[py:mj] and "| A vs B | 10 |" in md[mj:]
    # the engines on the same worlds: A agrees on 4 of 10, B on 4 of 10 (worlds 6-9)
    assert "The engines on the same worlds" in md
    assert "| A | pybullet vs mujoco | 10 | 4 / 6 / 0 / 0 | 4/10 (40 %" in md
    assert "| B | pybullet vs mujoco | 10 | 0 / 6 / 0 / 4 | 4/10 (40 %" in md
    assert "Not paired" not in md


def test_unpairable_trials_are_counted_not_dropped_silently():
    t = _two_engine_trials()
    extra = pl.concat([t.head(1), t.head(1).with_columns(pl.lit(None, pl.Int64).alias("world"))])
    md, _, _, _ = benchmark_section(pl.concat([t, extra]), [], 10, group_fields=["physics.engine"])
    assert "1 trials without a world index, 1 trials repeating a pairing key" in md
