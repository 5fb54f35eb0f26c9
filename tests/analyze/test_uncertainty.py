"""The verdict under the model's uncertainty: clustered rates, the claim per model, the section."""

from __future__ import annotations

import numpy as np
import polars as pl
import pytest

from climb.analyze.stats import wilson_interval
from climb.analyze.uncertainty import (by_sampled_field, cluster_rate_ci, model_table,
                                       paired_cluster_difference_ci, uncertainty_blocks,
                                       verdicts)
from climb.analyze.render import blocks_html, blocks_markdown
from climb.analyze.uncertainty import headline_lines

Y0 = (-0.1425, -0.1225, -0.1025, -0.0825, -0.0625, -0.0425, -0.0225, -0.0025, 0.0)


def _section(t, sampled, extra_keys=(), prior=None):
    """(markdown, html, lead lines) of the uncertainty section's blocks."""
    blocks, vs = uncertainty_blocks(t, sampled, extra_keys=extra_keys, prior=prior)
    return blocks_markdown(blocks, 3), blocks_html(blocks, 3), headline_lines(vs)


# ---------------------------------------------------------------- statistics
def test_all_or_nothing_models_count_as_one_observation_each():
    # 10 models, 9 trials each, 7 models climb everywhere, 3 nowhere: n_eff = models.
    k, n = [9] * 7 + [0] * 3, [9] * 10
    r = cluster_rate_ci(k, n)
    assert (r.k, r.n, r.clusters, r.rate) == (63, 90, 10, 0.7)
    # CR1 variance: 10/9 * (7 * 2.7**2 + 3 * 6.3**2) / 90**2 -> n_eff = 0.21 / V = 9.0,
    # clipped to the 10 models
    assert r.n_eff == 10.0
    lo, hi = wilson_interval(7, 10)
    assert (r.low, r.high) == pytest.approx((lo, hi), abs=1e-4)
    naive = wilson_interval(63, 90)
    assert r.high - r.low > 1.8 * (naive[1] - naive[0])


def test_every_model_climbing_is_not_certainty():
    r = cluster_rate_ci([9] * 12, [9] * 12)
    assert r.rate == 1.0 and r.high == 1.0 and r.n_eff == 12
    assert r.low == pytest.approx(wilson_interval(12, 12)[0], abs=1e-4)
    assert r.low < wilson_interval(108, 108)[0]


def test_independent_trials_give_about_the_plain_wilson_interval():
    rng = np.random.default_rng(0)
    k = rng.binomial(1, 0.4, 400)
    r = cluster_rate_ci(k, np.ones(400))
    lo, hi = wilson_interval(int(k.sum()), 400)
    assert r.low == pytest.approx(lo, abs=0.005) and r.high == pytest.approx(hi, abs=0.005)


def test_bad_input_and_empty():
    with pytest.raises(ValueError):
        cluster_rate_ci([3], [2])
    with pytest.raises(ValueError):
        cluster_rate_ci([1, 2], [3])
    r = cluster_rate_ci([], [])
    assert (r.clusters, r.low, r.high) == (0, 0.0, 1.0)
    assert cluster_rate_ci([2, 0], [3, 0]).clusters == 1


@pytest.mark.parametrize("a,b", [(0.5, 0.5), (2.0, 2.0), (0.3, 3.0)])
def test_coverage_of_the_prior_mean(a, b):
    """Models with climb rates from Beta(a, b), 25 models x 9 offsets: the interval covers the
    prior mean a / (a + b) about 95 % of the time; the Wilson interval that treats the 225
    trials as independent does not (it ignores the clustering)."""
    rng = np.random.default_rng(7)
    true, reps, hit, hit_naive = a / (a + b), 300, 0, 0
    for _ in range(reps):
        k = rng.binomial(9, rng.beta(a, b, 25))
        r = cluster_rate_ci(k, np.full(25, 9))
        hit += r.low <= true <= r.high
        lo, hi = wilson_interval(int(k.sum()), 225)
        hit_naive += lo <= true <= hi
    assert hit / reps >= 0.9
    assert hit_naive / reps < 0.86


def test_paired_difference_uses_the_correlation_between_models():
    # B = A in every model but one: the difference is small and its interval narrow.
    ka = [9, 0, 9, 0, 9, 9, 0, 9, 9, 0]
    kb = [9, 0, 9, 0, 9, 9, 0, 9, 9, 1]
    n = [9] * 10
    d = paired_cluster_difference_ci(ka, kb, n, n)
    assert d.diff == pytest.approx(-1 / 90) and d.correlation > 0.99
    assert d.low < d.diff < d.high and d.high - d.low < 0.15
    unpaired = paired_cluster_difference_ci(ka, kb[::-1], n, n)
    assert unpaired.high - unpaired.low > 3 * (d.high - d.low)
    # A climbs everywhere, B nowhere: the interval excludes 0.
    big = paired_cluster_difference_ci([9] * 8, [0] * 8, [9] * 8, [9] * 8)
    assert big.diff == 1.0 and big.low > 0.4 and big.high == 1.0
    assert paired_cluster_difference_ci([], [], [], []).clusters == 0
    with pytest.raises(ValueError):
        paired_cluster_difference_ci([1], [1, 2], [3], [3])


# ---------------------------------------------------------------- tables from trials
def _trials(n_models: int = 6, drop: tuple[int, str, float] | None = None) -> pl.DataFrame:
    """baseline climbs at the three rightmost offsets in every model; `fa` at every offset
    in even models and nowhere in odd ones; `edge_steer` as the baseline plus one offset in
    models 0 and 1. Sampled: engine alternating, k = 0.3 + 0.05 * model."""
    rows = []
    for w in range(n_models):
        for s in ("baseline", "fa", "edge_steer"):
            for i, y in enumerate(Y0):
                if drop == (w, s, y):
                    continue
                climbed = {"baseline": i < 3, "fa": w % 2 == 0,
                           "edge_steer": i < 3 or (w < 2 and i == 3)}[s]
                rows.append({"trial_id": f"{w}-{s}-{i}", "world": w, "control.strategy": s,
                             "start.y0_m": y, "outcome": "climbed" if climbed else "slid",
                             "physics.engine": ("pybullet", "mujoco")[w % 2],
                             "robot.lateral_friction_ratio": round(0.3 + 0.05 * w, 6)})
    return pl.DataFrame(rows)


def test_model_table_counts_offsets():
    m = model_table(_trials(), ["world"])
    row = m.filter((pl.col("world") == 0) & (pl.col("control.strategy") == "edge_steer")).row(0, named=True)
    assert (row["n"], row["k"], row["offsets"], row["offsets_climbed"]) == (9, 4, 9, 4)


def test_verdicts_rate_difference_and_claim():
    vs = {v.strategy: v for v in verdicts(_trials())}
    assert list(vs) == ["baseline", "fa", "edge_steer"]
    base, fa, es = vs["baseline"], vs["fa"], vs["edge_steer"]
    assert (base.rate.k, base.rate.n, base.rate.clusters) == (18, 54, 6)
    assert base.claim is None and base.vs_baseline is None
    assert (fa.rate.k, fa.rate.n) == (27, 54)
    assert fa.vs_baseline.diff == pytest.approx(1 / 6)
    assert fa.vs_baseline.low < 0 < fa.vs_baseline.high  # 3 of 6 models: not settled
    assert (fa.claim.models, fa.claim.holds, fa.claim.all_offsets, fa.claim.fig9) == (6, 3, 3, 3)
    assert (fa.claim.low, fa.claim.high) == pytest.approx(wilson_interval(3, 6))
    assert (es.claim.holds, es.claim.all_offsets, es.claim.incomplete) == (2, 0, 0)


def test_a_missing_trial_is_compared_on_the_common_offsets_and_named():
    t = _trials(drop=(0, "baseline", Y0[0]))
    vs = {v.strategy: v for v in verdicts(t)}
    assert vs["baseline"].rate.n == 53 and vs["fa"].claim.incomplete == 1
    # model 0: fa climbs 8 of the 8 common offsets against the baseline's 2: still holds
    assert vs["fa"].claim.holds == 3
    # fa climbed at every offset of model 0's grid, but the baseline's missing trial makes
    # the model incomplete, not "all offsets" for fa's own row (fa ran all nine there)
    assert vs["fa"].claim.all_offsets == 3
    md, _, _ = _section(t, ["physics.engine"])
    assert "ran different offsets" in md and "fa: 1" in md.replace("`", "")


def test_seeds_per_offset_count_by_majority():
    t = _trials(2)
    extra = t.filter(pl.col("control.strategy") == "fa").with_columns(
        pl.lit("slid").alias("outcome"), (pl.col("trial_id") + "-s1").alias("trial_id"))
    t3 = pl.concat([t, extra, extra.with_columns((pl.col("trial_id") + "b").alias("trial_id"))])
    vs = {v.strategy: v for v in verdicts(t3)}
    # model 0: fa climbed 1 of 3 trials per offset -> no offset climbed; claim fails there
    assert vs["fa"].claim.holds == 0 and vs["fa"].rate.n == 54


def test_by_sampled_field_bins_choices_by_value_and_numbers_by_count():
    t = _trials()
    eng = {e["value"]: e for e in by_sampled_field(t, ["world"], "physics.engine")}
    assert eng["pybullet"]["models"] == 3 and eng["pybullet"]["fa"] == (27, 27)
    assert eng["pybullet"]["fa:claim"] == (3, 3) and eng["mujoco"]["fa:claim"] == (0, 3)
    t10 = _trials(10)
    k = by_sampled_field(t10, ["world"], "robot.lateral_friction_ratio", n_bins=3)
    assert [e["models"] for e in k] == [3, 3, 4] and sum(e["models"] for e in k) == 10


def test_section_leads_with_the_verdict_and_names_unpaired_trials():
    t = pl.concat([_trials(), _trials(1).with_columns(pl.lit(None, pl.Int64).alias("world"),
                                                       (pl.col("trial_id") + "x").alias("trial_id"))])
    md, html, lead = _section(t, ["physics.engine", "robot.lateral_friction_ratio"],
                              prior={"physics.engine": "choice"})
    first = md.split("\n")
    assert first[0].startswith("**The verdict over the prior")
    assert first[2].startswith("- baseline: climbs in 33 %") and "6 models" in first[2]
    assert "holds in 3 of 6 models" in lead[1]
    assert "27 trials carry no model index" in md
    assert "Each sampled model" in md and "The verdict per sampled field" in md
    assert "<li>" in html and "<table>" in html


def test_missing_columns_are_one_line_errors():
    from climb.errors import AnalyzeError

    with pytest.raises(AnalyzeError, match="world"):
        verdicts(_trials().drop("world"))
    with pytest.raises(AnalyzeError, match="outcome"):
        verdicts(_trials().drop("outcome"), ["world"])


def test_engines_in_the_grid_make_two_models_per_draw_clustered_by_draw():
    one = _trials().drop("physics.engine")
    t = pl.concat([one.with_columns(pl.lit(e).alias("physics.engine"),
                                    (pl.col("trial_id") + e).alias("trial_id"))
                   for e in ("pybullet", "mujoco")])
    vs = {v.strategy: v for v in verdicts(t, ["world", "physics.engine"])}
    fa = vs["fa"]
    assert (fa.models, fa.rate.clusters, fa.rate.n) == (12, 6, 108)
    assert (fa.claim.models, fa.claim.holds) == (12, 6)
    # both engines of a draw agree: the 12 models carry the information of 6 draws
    lo, hi = wilson_interval(3, 6)
    assert (fa.claim.low, fa.claim.high) == pytest.approx((lo, hi), abs=1e-3)
    assert fa.claim.high - fa.claim.low > wilson_interval(6, 12)[1] - wilson_interval(6, 12)[0]
    md, _, lead = _section(t, ["robot.lateral_friction_ratio"], extra_keys=["physics.engine"])
    assert "12 models from 6 sampled draws" in lead[1]
    assert "| physics.engine | mujoco | 6 |" in md


def test_engine_pairs_on_the_same_draws():
    from climb.analyze.uncertainty import engine_pairs

    one = _trials().drop("physics.engine")
    # MuJoCo: fa never climbs; everything else as pybullet
    mj = one.with_columns(pl.lit("mujoco").alias("physics.engine"), (pl.col("trial_id") + "m").alias("trial_id"),
                          pl.when(pl.col("control.strategy") == "fa").then(pl.lit("slid"))
                          .otherwise(pl.col("outcome")).alias("outcome"))
    t = pl.concat([one.with_columns(pl.lit("pybullet").alias("physics.engine")), mj])
    pairs = {p.strategy: p for p in engine_pairs(t)}
    assert pairs["baseline"].agreement.rate == 1.0 and pairs["baseline"].agreement.n == 54
    fa = pairs["fa"]
    assert (fa.a, fa.b, fa.agreement.k, fa.agreement.n) == ("pybullet", "mujoco", 27, 54)
    assert fa.difference.diff == pytest.approx(0.5) and fa.agreement.clusters == 6
    md, _, _ = _section(t, [], extra_keys=["physics.engine"])
    assert "The engines on the same draws" in md and "| fa | pybullet vs mujoco | 54 | 27/54 = 50 %" in md


def test_an_engines_own_field_counts_only_that_engines_models():
    t = _trials().with_columns((pl.col("world") * 1e4).alias("pybullet.contact_stiffness_n_m"))
    rows = by_sampled_field(t, ["world"], "pybullet.contact_stiffness_n_m")
    assert sum(e["models"] for e in rows) == 3  # the three pybullet models (even worlds)


def test_few_draws_do_not_give_a_narrow_difference():
    # 3 draws whose strategy and baseline rates happen to move together: the square-and-add
    # width alone (correlation ~1) would be a few points; the t interval with 2 df is not
    ka, kb, n = [7, 5, 7], [3, 0, 1], [9, 9, 9]
    d = paired_cluster_difference_ci(ka, kb, n, n)
    assert d.diff == pytest.approx(15 / 27)
    assert d.high - d.low > 0.3
