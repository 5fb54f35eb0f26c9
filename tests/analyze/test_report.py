"""The report: files written, HTML self-contained and escaped, paper comparison logic."""

import re

import polars as pl
import pytest

from climb.analyze.batch import analyze_paths, rows_to_frame
from climb.analyze.metrics import empty_row
from climb.analyze.paper import agreement_rows
from climb.analyze.document import Figure, Paragraph, Section
from climb.analyze.report import write_report
from climb.analyze.tables import counts_table
from climb.config import PAPER_Y0_M, TrialConfig
from climb.testing import scenario, write_trial


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("report")
    runs = tmp_path / "runs"
    for seed in range(2):
        cfg = TrialConfig(seed=seed)
        write_trial(runs / f"fa_{seed}.mcap", scenario("climbed", config=cfg))
    cfg = TrialConfig().with_overrides({"control.strategy": "baseline"})
    write_trial(runs / "base.mcap", scenario("riding_sphere", config=cfg))
    evil = runs / "<img src=x onerror=alert(1)>.mcap"
    evil.write_bytes(b"<img src=x onerror=alert(2)>")
    trials = analyze_paths([runs], workers=1)
    out = tmp_path / "report"
    sec = Section("Sensitivity <b>", (Paragraph("a heat map <script>"),
                                      Figure("heat_friction", _tiny_png(), "heat_friction")))
    path = write_report(trials, out, title="t & <t>", extra_sections=[sec])
    return out, path, trials


def _tiny_png():
    from climb.analyze.figures import _png
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(1, 1))
    return _png(fig)


def test_writes_every_output(report_dir):
    out, path, trials = report_dir
    assert path == out / "report.html"
    for name in ("trials.parquet", "trials.csv", "summary.md", "report.html",
                 "figures/fig9_climbed_per_offset.png", "figures/fig11_trial1.png",
                 "figures/fig11_trial2.png", "figures/heat_friction.png"):
        assert (out / name).stat().st_size > 0, name
    back = pl.read_parquet(out / "trials.parquet")
    assert back.height == 4
    assert {"robot.sprocket_radius_m", "control.strategy", "start.y0_m", "seed"} <= set(back.columns)
    assert back.filter(pl.col("control.strategy") == "baseline").height == 1
    csv = pl.read_csv(out / "trials.csv")
    assert csv.height == 4 and "t_enter_d2_s" in csv.columns
    assert {"s_undefined_share", "m1_dy_mm_s", "m1_icr_x_m", "m1_sphere_load_share"} <= set(back.columns)
    mot = pl.read_csv(out / "motions.csv")
    assert {"strategy", "motion", "n_steps", "share", "dx_mm_s", "dy_mm_s", "dx_ci_low", "dy_ci_high",
            "agrees_with_fig6"} <= set(mot.columns) and mot.height > 0
    assert "What each motion does" in (out / "summary.md").read_text()


def test_html_is_self_contained_and_escaped(report_dir):
    out, path, _ = report_dir
    text = path.read_text()
    assert "<img src=x" not in text and "&lt;img src=x onerror=alert(1)&gt;" in text
    assert "Sensitivity &lt;b&gt;" in text and "t &amp; &lt;t&gt;" in text
    assert "<script>" not in text and "a heat map &lt;script&gt;" in text
    srcs = re.findall(r'src="([^"]*)"', text)
    assert srcs and all(s.startswith("data:image/png;base64,") for s in srcs)
    assert "http://" not in text and "https://" not in text
    assert text.count("<img") == 4  # fig 9, two fig 11, the extra section's figure


def test_summary_md_has_counts_and_comparison(report_dir):
    out, _, _ = report_dir
    md = (out / "summary.md").read_text()
    assert "| fa | -0.1425 | 2 | 2 | 0 | 0 | 0 | 0 | 0 | 0 | 1.00 (0.34-1.00) |" in md
    assert "Agreement with the paper" in md and "near t = 4.5 s" in md
    assert "![heat_friction](figures/heat_friction.png)" in md


def _rows(strategy, outcomes_by_offset):
    rows = []
    for y0, outcomes in outcomes_by_offset.items():
        for i, o in enumerate(outcomes):
            r = empty_row(f"{strategy}_{y0}_{i}.mcap")
            r.update(strategy=strategy, y0_m=y0, seed=i, status="ok", outcome=o)
            rows.append(r)
    return rows


def test_agreement_rows_fig9_verdicts():
    fa_all = _rows("fa", {y: ["climbed"] * 3 for y in PAPER_Y0_M})
    six_fail = {y: (["slid"] * 3 if i < 6 else ["climbed"] * 3) for i, y in enumerate(PAPER_Y0_M)}
    five_fail = {y: (["slid"] * 3 if i < 5 else ["climbed"] * 3) for i, y in enumerate(PAPER_Y0_M)}
    comp = agreement_rows(rows_to_frame(fa_all + _rows("baseline", six_fail)))
    assert comp[0]["verdict"] == "agrees" and comp[1]["verdict"] == "agrees"
    comp = agreement_rows(rows_to_frame(fa_all[:-1] + _rows("fa", {0.0: ["slid"]})
                                          + _rows("baseline", five_fail)))
    assert comp[0]["verdict"] == "disagrees" and comp[1]["verdict"] == "disagrees"
    comp = agreement_rows(rows_to_frame(_rows("fa", {-0.1425: ["climbed"]})))
    assert comp[0]["verdict"] == "no data" and comp[1]["verdict"] == "no data"


def test_agreement_rows_fig11_timing():
    r = empty_row("x.mcap")
    r.update(strategy="fa", y0_m=-0.1425, status="ok", outcome="climbed",
             t_enter_d2_s=0.0, t_d2_before_s_negative_s=4.2, t_s_negative_s=6.5)
    comp = {c["item"].split(": ")[-1]: c for c in agreement_rows(rows_to_frame([r]), [r])}
    assert comp["P2 enters D2"]["verdict"] == "agrees"      # 4.2 within 1 s of 4.5
    assert comp["S < 0"]["verdict"] == "disagrees"          # 6.5 vs 5.2
    assert comp["order and result"]["verdict"] == "agrees"


def test_counts_table_rates_carry_wilson_intervals():
    df = rows_to_frame(_rows("fa", {-0.1: ["climbed", "climbed", "slid", None]}))
    c = counts_table(df).row(0, named=True)
    assert (c["n_files"], c["n_analysed"], c["climbed"], c["undecided"]) == (4, 3, 2, 1)
    assert c["rate"] == pytest.approx(2 / 3)
    assert c["ci_low"] < c["rate"] < c["ci_high"]


def test_carried_back_is_its_own_outcome_and_not_a_climb():
    df = rows_to_frame(_rows("baseline", {0.0: ["climbed", "carried_back", "carried_back"]}))
    c = counts_table(df).row(0, named=True)
    assert (c["climbed"], c["carried_back"], c["slid"], c["n_analysed"]) == (1, 2, 0, 3)
    assert c["rate"] == pytest.approx(1 / 3)
    r = empty_row("b.mcap")
    r.update(strategy="baseline", y0_m=0.0, status="ok", outcome="carried_back", t_enter_d1_d2_s=2.0)
    comp = {c["item"]: c for c in agreement_rows(rows_to_frame([r]))}
    assert "1 failed" in comp["Fig. 9, baseline failures"]["ours"]


def test_empty_set_still_writes_a_report(tmp_path):
    path = write_report(rows_to_frame([]), tmp_path / "r")
    text = path.read_text()
    assert path.exists() and "0 recording(s)" in text
    # nothing of the paper's applies to no trials: no verdict, no agreement, no Fig. 11
    assert "Agreement with the paper" not in text and "Fig. 11" not in text


def test_baseline_failures_reaching_d1_d2_disagree_with_the_paper():
    r = empty_row("b.mcap")
    r.update(strategy="baseline", y0_m=0.0, status="ok", outcome="slid", t_enter_d1_d2_s=2.0)
    comp = {c["item"]: c for c in agreement_rows(rows_to_frame([r]))}
    assert comp["Fig. 9, baseline failures"]["verdict"] == "disagrees"


def test_fig11_d2_time_zero_is_used_not_skipped():
    r = empty_row("x.mcap")
    r.update(strategy="fa", y0_m=-0.1425, status="ok", outcome="climbed",
             t_enter_d2_s=3.0, t_d2_before_s_negative_s=0.0, t_s_negative_s=5.0)
    comp = {c["item"].split(": ")[-1]: c for c in agreement_rows(rows_to_frame([r]), [r])}
    assert comp["P2 enters D2"]["ours"].startswith("0.00 s")
    assert comp["P2 enters D2"]["verdict"] == "disagrees"


def _row(strategy, y0, outcome="slid", **kw):
    r = empty_row(f"{strategy}_{y0}.mcap")
    r.update({"strategy": strategy, "control.strategy": strategy, "y0_m": y0,
              "start.y0_m": y0, "status": "ok", "outcome": outcome, "physics.engine": "pybullet",
              "climb_version": "0.1.0", **kw})
    return r


def test_a_custom_experiment_gets_no_paper_section_and_binned_offsets(tmp_path):
    """My own strategy on 30 random offsets: no verdict, no agreement, no paper panel;
    offsets binned; the strategy under one name; provenance at the top."""
    mine = "/abs/path/my_strategies.py:SideBias"
    rows = [_row(s, round(-0.15 + 0.01 * i, 4), "climbed" if i % 3 else "slid")
            for s in ("baseline", mine) for i in range(30)]
    out = tmp_path / "r"
    write_report(rows_to_frame(rows), out, title="climb sweep: mine")
    md = (out / "summary.md").read_text()
    assert "Agreement with the paper" not in md and "paper findings" not in md
    assert md.splitlines()[2].startswith("**Verdict: climbed (95 % Wilson CI): baseline 20/30")
    assert "beside the paper" not in md and "Fig. 11" not in md
    assert "/abs/path" not in md and "my_strategies.SideBias" in md
    per_offset = [ln for ln in md.splitlines() if ln.startswith("| my_strategies.SideBias | [")]
    assert 2 <= len(per_offset) <= 6, per_offset  # binned, not 30 one-trial rows
    head = md.split("## ", 1)[0]
    assert "climb 0.1.0" in head and "made " in head and "pybullet" in head
    html = (out / "report.html").read_text()
    assert html.index('class="provenance"') < html.index("<h2>")


def test_the_paper_grid_report_says_its_verdict_first(tmp_path):
    rows = [_row(s, y, "climbed" if s == "baseline" else "slid", seed=k)
            for s in ("baseline", "fa") for y in PAPER_Y0_M for k in range(3)]
    out = tmp_path / "p"
    write_report(rows_to_frame(rows), out, title="climb paper")
    md = (out / "summary.md").read_text()
    first = md.index("**Verdict: this run reproduces")
    assert first < md.index("## Agreement with the paper") < md.index("## Fig. 9") \
        < md.index("## Outcomes per strategy")
    verdict = md[first:].splitlines()[0]
    assert "reproduces none of the" in verdict  # both Fig. 9 rows disagree here
    assert md.count("![Fig. 9]") == 1 and "this run beside the paper" in md


def test_summary_and_html_hold_the_same_sections_in_the_same_order(report_dir):
    import html as html_mod

    out, path, _ = report_dir
    md, page = (out / "summary.md").read_text(), path.read_text()
    md_heads = re.findall(r"^#{2,4} (.*)$", md, re.M)
    html_heads = [html_mod.unescape(h) for h in re.findall(r"<h[2-4]>(.*?)</h[2-4]>", page)]
    assert md_heads == html_heads and md_heads[-1] == "Sensitivity <b>"
    assert md.count("\n|---") == page.count("<table>")
    # the verdict line opens both, before where the report comes from
    assert md.splitlines()[2].startswith("**Verdict:") and page.index('class="verdict"') < page.index("<ul")
