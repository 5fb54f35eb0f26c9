"""A report never pools trials that differ without saying so (analyze/pooling.py), and
every report opens with its verdict line (analyze/verdict.py): what it found, over how
many trials, and when the sample is too small for the claim."""

from __future__ import annotations

import polars as pl
import pytest

from climb.analyze.batch import analyze_paths, rows_to_frame
from climb.analyze.metrics import empty_row
from climb.analyze.report import summary_table_text, write_report
from climb.config import TrialConfig
from climb.testing import scenario, write_trial

ENGINES = ("pybullet", "mujoco", "ode")


@pytest.fixture(scope="module")
def three_engines(tmp_path_factory):
    """fa at y0 = -0.1425 in each engine (synthetic recordings): it climbs in pybullet
    only; two seeds each."""
    runs = tmp_path_factory.mktemp("engines")
    for engine in ENGINES:
        for seed in (0, 1):
            cfg = TrialConfig(seed=seed).with_overrides({"physics.engine": engine})
            kind = "climbed" if engine == "pybullet" else "riding_sphere"
            write_trial(runs / f"{engine}_{seed}.mcap", scenario(kind, config=cfg))
    return analyze_paths([runs], workers=1)


def test_a_folder_of_three_engines_gets_a_row_per_engine(three_engines, tmp_path):
    text = summary_table_text(three_engines)
    rows = [ln for ln in text.splitlines() if ln.startswith("| fa |")]
    assert [r.split(" | ")[1] for r in rows] == list(ENGINES), text
    assert "| fa | pybullet | -0.1425 | 2 | 2 |" in text and "| fa | ode | -0.1425 | 2 | 0 |" in text
    write_report(three_engines, tmp_path / "r")
    md = (tmp_path / "r" / "summary.md").read_text()
    totals = md[md.index("## Outcomes per strategy"):md.index("## Outcomes per strategy and")]
    assert "| strategy | physics.engine | n_files |" in totals
    assert "| fa | mujoco | 2 | 0 |" in totals and "| fa | pybullet | 2 | 2 |" in totals
    verdict = md.splitlines()[2]
    assert "tables split by physics.engine (pybullet, mujoco, ode)" in verdict
    # the agreement with the paper is judged per engine, never over the pooled trials
    assert "| trials | item | paper | ours | verdict |" in md
    assert "| physics.engine = ode | Fig. 11 (fa, y0 = -0.1425): order and result |" in md
    # one Fig. 9 per engine
    assert all((tmp_path / "r" / "figures" / f"fig9_climbed_per_offset_{i}.png").is_file()
               for i in (1, 2, 3))


def test_a_varying_config_field_splits_or_is_named_as_pooled():
    from climb.analyze.pooling import pooling

    rows = []
    for i in range(40):
        for k in (0.3, 0.5):
            r = empty_row(f"t{i}_{k}.mcap")
            r.update({"strategy": "fa", "control.strategy": "fa", "y0_m": 0.0, "start.y0_m": 0.0,
                      "status": "ok", "outcome": "climbed", "physics.engine": "pybullet",
                      "robot.lateral_friction_ratio": k, "sphere.radius_m": 0.04 + 0.0005 * i})
            rows.append(r)
    t = rows_to_frame(rows)
    p = pooling(t)
    assert p.split == ("robot.lateral_friction_ratio",)
    assert p.pooled == (("sphere.radius_m", 40),)
    assert "pool over sphere.radius_m (40 values)" in p.sentence()
    # a sampled field ([random]) is never split, only named
    assert pooling(t, sampled=["robot.lateral_friction_ratio"]).split == ()
    # a field fixed by a split one is not pooled: the radius goes with the ratio here
    t2 = t.with_columns((pl.col("robot.lateral_friction_ratio") / 10).alias("sphere.radius_m"))
    assert pooling(t2).pooled == ()


def test_trials_of_one_kind_pool_nothing(three_engines):
    from climb.analyze.pooling import pooling

    one = three_engines.filter(pl.col("physics.engine") == "mujoco")
    assert pooling(one).split == () and pooling(one).sentence() == ""


def test_the_engine_version_is_the_trials_own_engines():
    from climb.analyze.metrics import engine_version

    assert engine_version({"physics_engine_version": "4.0.1", "pybullet_version": "3.2.7"}, "mujoco") == "4.0.1"
    # older recordings: the engine's own key, never pybullet's for another engine
    assert engine_version({"pybullet_version": "3.2.7", "mujoco_version": "3.3.0"}, "mujoco") == "3.3.0"
    assert engine_version({"pybullet_version": "3.2.7"}, "ode") is None
    assert engine_version({"pybullet_version": "3.2.7"}, None) == "3.2.7"  # before engines: pybullet


def test_synthetic_mujoco_rows_do_not_claim_pybullets_version(three_engines):
    versions = dict(zip(three_engines["physics.engine"], three_engines["engine_version"]))
    assert "pybullet_version" not in three_engines.columns
    assert versions["pybullet"] == "synthetic" and versions["mujoco"] is None and versions["ode"] is None


# ------------------------------------------------------------------ the verdict line
def _rows(strategy, n, climbed):
    out = []
    for i in range(n):
        r = empty_row(f"{strategy}_{i}.mcap")
        r.update({"strategy": strategy, "control.strategy": strategy, "y0_m": 0.0, "start.y0_m": 0.0,
                  "seed": i, "status": "ok", "outcome": "climbed" if i < climbed else "slid",
                  "physics.engine": "pybullet"})
        out.append(r)
    return out


def _verdict(tmp_path, rows):
    write_report(rows_to_frame(rows), tmp_path / "r")
    md = (tmp_path / "r" / "summary.md").read_text()
    html = (tmp_path / "r" / "report.html").read_text()
    return md.splitlines()[2], md, html


def test_a_plain_report_opens_with_its_verdict_and_warns_on_few_trials(tmp_path):
    from climb.analyze.verdict import MAX_WIDTH

    line, md, html = _verdict(tmp_path, _rows("baseline", 3, 1) + _rows("fa", 3, 3))
    assert line.startswith("**Verdict: climbed (95 % Wilson CI): baseline 1/3 (6–79 %), fa 3/3")
    assert "6 trial(s) (baseline 3, fa 3)" in line
    assert "Too few trials for this verdict" in line and "baseline (1/3)" in line
    assert f"at most {100 * MAX_WIDTH:.0f} points wide" in line  # the rule, stated
    assert html.index('class="verdict"') < html.index('class="provenance"')


def test_enough_trials_give_no_warning(tmp_path):
    line, _, _ = _verdict(tmp_path, _rows("baseline", 40, 10) + _rows("fa", 40, 36))
    assert "baseline 10/40" in line and "80 trial(s)" in line and "Too few" not in line


def test_p2_starting_in_d2_is_said_not_timed(tmp_path):
    r = empty_row("fa.mcap")
    r.update(strategy="fa", y0_m=-0.1425, seed=0, status="ok", outcome="slid", t_enter_d2_s=0.0,
             t_d2_before_s_negative_s=0.0, t_s_negative_s=0.25, **{"physics.engine": "pybullet"})
    line, md, _ = _verdict(tmp_path, [r])
    row = next(ln for ln in md.splitlines() if "P2 enters D2 |" in ln)
    assert "0.00 s" in row and "P2 starts in D2 in 1 of 1 trial(s): no entry to time" in row
    assert "P2 starts in D2" in line and "no D2 entry to compare with the paper's 4.5 s" in line
    r2 = dict(r, t_enter_d2_s=4.4, t_d2_before_s_negative_s=4.4, t_s_negative_s=5.0, file="fa2.mcap")
    _, md2, _ = _verdict(tmp_path / "b", [r2])
    assert "starts in D2" not in md2 and "4.40 s (first time in D2: 4.40 s), median of 1 trial(s) | agrees" in md2


@pytest.mark.slow
def test_real_trials_of_three_engines_carry_their_own_engine_version(tmp_path):
    """Short real trials (1 s) in each engine: the engine_version column is each engine's
    own version (the recording's physics_engine_version), shown in the report's header."""
    import mujoco

    from climb.provenance import engine_version as installed
    from climb.record.runner import run_trial

    paths = [run_trial(TrialConfig().with_overrides({"physics.engine": e, "duration_s": 1.0}),
                       tmp_path / "runs") for e in ENGINES]
    t = analyze_paths(paths, workers=1)
    got = dict(zip(t["physics.engine"], t["engine_version"]))
    assert got == {"pybullet": installed("pybullet"), "mujoco": mujoco.__version__, "ode": installed("ode")}
    write_report(t, tmp_path / "r")
    head = (tmp_path / "r" / "summary.md").read_text().split("## ", 1)[0]
    assert (f"engines of the recordings: pybullet {got['pybullet']} (1 trial), mujoco {got['mujoco']} "
            f"(1 trial), ode {got['ode']} (1 trial)") in head


def test_fig9_of_binned_offsets_with_the_paper_grid_among_them_is_drawn():
    """A group whose trials cover the paper's grid but whose offsets the report binned
    (sampled worlds pooled with the grid, e.g. a folder of a benchmark and an engines sweep)
    is drawn without the paper's bars, not a KeyError (found on 6000 recordings)."""
    from climb.analyze.fig9 import fig9_png

    counts = pl.DataFrame({
        "strategy": ["baseline", "baseline", "fa", "fa"],
        "y0_m": ["[-0.165, -0.05)", "[-0.05, 0.165]", "[-0.165, -0.05)", "[-0.05, 0.165]"],
        "n_analysed": [10, 12, 10, 12], "climbed": [3, 4, 1, 2],
        "rate": [0.3, 0.33, 0.1, 0.17], "ci_low": [0.1, 0.1, 0.02, 0.05],
        "ci_high": [0.6, 0.6, 0.4, 0.45]})
    png = fig9_png(counts, paper=True)
    assert png.startswith(b"\x89PNG")
