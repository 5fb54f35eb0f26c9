"""The stopping rule of [stop] (analyze/sequential.py): the betting confidence sequence
against confseq's reference implementation, its decisions, its false-decision rate by
simulation (known success probabilities, 2000 studies per setting, looks every 20 worlds
up to 400), and the replay of the rule over a trials table."""

from __future__ import annotations

import numpy as np
import polars as pl
import pytest

from climb.analyze.sequential import (BEST_OTHER, StopSpec, confidence_sequence, decide,
                                      evaluate_stop, log_capital, naive_z, simulate,
                                      world_pairs)
from climb.analyze.stats import PairedCounts

# 60 paired differences (numpy default_rng(7).choice([-1, 0, 1], p=[.1, .65, .25])) and
# confseq 0.0.11's hedged_cs(x = (1 + d) / 2, alpha=0.05, breaks=2000,
# running_intersection=True) at t = 5, 10, 20, 40, 60, mapped back to 2x - 1
# (confseq: github.com/gostevehoward/confseq, src/confseq/betting.py, run with numpy 2).
D = [0, 1, 1, 0, 0, 1, -1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 1, 1, 0, 1, 0, 0, 0, -1, -1, 0, 0, 1,
     0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 1, 0, 0, 1, 0, 1, 0, 0, -1, 0, 0, 1, 0, 0, -1, 0, 0, 0,
     1, 0, 1, 0]
CONFSEQ = {5: (-0.580, 1.0), 10: (-0.336, 0.873), 20: (-0.098, 0.692), 40: (-0.087, 0.450),
           60: (-0.085, 0.388)}
GRID_STEP = 2 / 2000  # confseq's grid in x = (1 + d)/2, in d


def test_the_interval_is_confseqs_hedged_betting_cs():
    at = sorted(CONFSEQ)
    low, high = confidence_sequence(D, 0.05, at)
    for t, lo, hi in zip(at, low, high):
        ref_lo, ref_hi = CONFSEQ[t]
        # confseq widens by one grid step: its bounds lie within a step outside ours
        assert ref_lo - 1e-9 <= lo <= ref_lo + GRID_STEP + 1e-9, (t, lo, ref_lo)
        assert ref_hi - GRID_STEP - 1e-9 <= hi <= ref_hi + 1e-9, (t, hi, ref_hi)


def test_the_interval_shrinks_never_widens_and_starts_at_everything():
    low, high = confidence_sequence(D, 0.05)
    assert (np.diff(low) >= -1e-12).all() and (np.diff(high) <= 1e-12).all()  # running intersection
    lo0, hi0 = confidence_sequence(D, 0.05, [0])
    assert (lo0[0], hi0[0]) == (-1.0, 1.0)
    # a wider alpha gives a narrower interval
    lo10, hi10 = confidence_sequence(D, 0.10, [60])
    assert lo10[0] > low[-1] and hi10[0] < high[-1]
    with pytest.raises(ValueError):
        confidence_sequence([0.0, 2.0], 0.05)


def test_capital_processes_are_monotone_in_the_candidate_difference():
    """K+ falls and K- rises with the candidate mean: the set not excluded is an interval,
    so deciding by the points 0 and +-margin equals deciding by the interval."""
    rng = np.random.default_rng(3)
    d = rng.choice([-1.0, -0.5, 0.0, 0.5, 1.0], size=(20, 80))
    deltas = np.linspace(-1, 1, 81)
    up, down = log_capital(d, deltas, 0.05)
    assert (np.diff(up, axis=1) <= 1e-12).all()
    assert (np.diff(down, axis=1) >= -1e-12).all()


@pytest.mark.parametrize("low, high, margin, want", [
    (0.01, 0.4, 0.1, "a_better"), (-0.5, -0.02, 0.1, "b_better"),
    (-0.08, 0.09, 0.1, "within_margin"), (-0.08, 0.12, 0.1, "undecided"),
    (-0.08, 0.09, 0.0, "undecided"), (0.02, 0.08, 0.1, "a_better"),
])
def test_decisions(low, high, margin, want):
    assert decide(low, high, margin) == want


def test_point_tests_equal_the_interval_decisions():
    """`simulate` decides by the capital processes at 0 and +-margin: the same as
    `decide` on `confidence_sequence`'s interval, look by look."""
    rng = np.random.default_rng(11)
    thr = np.log(2 / 0.05)
    looks = [10, 20, 30, 40, 60, 80]
    for _ in range(30):
        q, delta = rng.uniform(0.05, 0.6), rng.uniform(-0.3, 0.3)
        pa, pb = max(0.0, (q + delta) / 2), max(0.0, (q - delta) / 2)
        u = rng.random(80)
        d = np.where(u < pa, 1.0, np.where(u < pa + pb, -1.0, 0.0))
        low, high = confidence_sequence(d, 0.05, looks)
        up, down = log_capital(d, [0.0, -0.1, 0.1], 0.05)
        for k, t in enumerate(looks):
            a = up[0, 0, t - 1] >= thr
            b = down[0, 0, t - 1] >= thr
            w = up[0, 1, t - 1] >= thr and down[0, 2, t - 1] >= thr
            want = "a_better" if a else "b_better" if b else "within_margin" if w else "undecided"
            assert decide(low[k], high[k], 0.1) == want


# (Delta, discordance): Delta 0 (no difference), inside the margin (0.05), at it (0.10),
# outside it (0.18, -0.10, 0.30), each at discordance rates from 10 to 60 %.
SETTINGS = [(0.0, 0.1), (0.0, 0.3), (0.0, 0.6), (0.05, 0.1), (0.05, 0.3), (0.10, 0.1),
            (0.10, 0.3), (0.10, 0.6), (0.18, 0.3), (-0.10, 0.3), (0.30, 0.4)]


@pytest.mark.parametrize("margin", [0.10, 0.0])
@pytest.mark.parametrize("delta, q", SETTINGS)
def test_the_false_decision_rate_is_at_most_alpha(delta, q, margin):
    """2000 simulated studies per setting, a look every 20 worlds up to 400: a decision
    false for the true Delta (A better with Delta <= 0, B better with Delta >= 0, within
    the margin with |Delta| >= margin) in at most alpha of them, at the stop and over
    every look of a study that goes on to max."""
    sim = simulate((q + delta) / 2, (q - delta) / 2, studies=2000, batch=20, max_worlds=400,
                   alpha=0.05, margin=margin, seed=20261224)
    assert sim.false_at_stop <= 0.05
    assert sim.false_ever <= 0.05
    assert sim.false_at_stop <= sim.false_ever


def test_the_rule_decides_clear_differences_early():
    """Power where it should have it: a large effect is decided well before max, a tie
    with few discordant worlds becomes "within the margin"."""
    big = simulate(0.35, 0.05, studies=2000, seed=1)           # Delta +0.30, 40 % discordant
    assert big.decided["a_better"] > 0.99 and big.mean_worlds < 100
    tie = simulate(0.05, 0.05, studies=2000, seed=2, margin=0.10)  # Delta 0, 10 % discordant
    assert tie.decided["within_margin"] > 0.95
    none = simulate(0.15, 0.15, studies=2000, seed=3, margin=0.0)
    assert none.decided["undecided"] > 0.9 and none.median_worlds == 400


def test_the_naive_interval_under_the_same_looks_errs_more_than_alpha():
    """Why the rule exists: stopping at the first look where Newcombe's fixed-n interval
    excludes 0, at Delta = 0, is wrong far more often than 5 %."""
    rng = np.random.default_rng(5)
    z = naive_z(0.05)
    wrong = 0
    studies = 400
    for _ in range(studies):
        u = rng.random(400)
        d = np.where(u < 0.15, 1, np.where(u < 0.30, -1, 0))
        for n in range(20, 401, 20):
            a, b = int((d[:n] == 1).sum()), int((d[:n] == -1).sum())
            _, lo, hi = PairedCounts(0, a, b, n - a - b).difference(z)
            if lo > 0 or hi < 0:
                wrong += 1
                break
    assert wrong / studies > 0.10
    assert simulate(0.15, 0.15, studies=2000, seed=5).false_at_stop <= 0.05


def test_world_pairs_against_the_best_of_the_others():
    by = {"robust": {(0,): True, (1,): False, (2,): True, (3,): True},
          "fa": {(0,): False, (1,): True, (2,): False},
          "baseline": {(0,): True, (1,): False, (2,): False, (3,): False}}
    p = world_pairs(by, "robust", BEST_OTHER, ["robust", "fa", "baseline"])
    assert p.worlds == (0, 1, 2)                 # world 3 lacks fa: not paired
    assert p.d == (0.0, -1.0, 1.0)
    assert p.counts() == PairedCounts(both=1, only_a=1, only_b=1, neither=0)
    q = world_pairs(by, "robust", "baseline", ["robust", "fa", "baseline"])
    assert q.worlds == (0, 1, 2, 3) and q.d == (0.0, 0.0, 1.0, 1.0)
    assert q.counts(2) == PairedCounts(both=1, only_a=0, only_b=0, neither=1)


def test_a_world_with_several_trials_gives_their_mean_difference():
    by = {"a": {(0, "x"): True, (0, "y"): True, (1, "x"): False, (1, "y"): True},
          "b": {(0, "x"): False, (0, "y"): True, (1, "x"): True, (1, "y"): True}}
    p = world_pairs(by, "a", "b", ["a", "b"])
    assert p.d == (0.5, -0.5) and p.counts().n == 4


def table(rows):
    return pl.DataFrame(rows, schema={"control.strategy": pl.String, "world": pl.Int64,
                                      "physics.engine": pl.String, "outcome": pl.String,
                                      "status": pl.String}, orient="row")


def benchmark_rows(n_worlds, climbs, engines=("pybullet",)):
    """One trial per strategy, engine and world; climbs(strategy, engine, world) -> bool."""
    return table([(s, w, e, "climbed" if climbs(s, e, w) else "riding_sphere", "ok")
                  for w in range(n_worlds) for e in engines for s in ("robust", "fa", "baseline")])


def test_evaluate_stop_stops_at_the_first_look_where_every_engine_decided():
    # robust climbs every world, the others every third: Delta = +2/3 in pybullet; in
    # mujoco robust climbs only the even worlds (Delta +1/6 against the best other)
    def climbs(s, e, w):
        if s == "robust":
            return e == "pybullet" or w % 2 == 0
        return w % 3 == 0
    trials = benchmark_rows(200, climbs, engines=("pybullet", "mujoco"))
    spec = StopSpec((("robust", BEST_OTHER),), margin=0.10, alpha=0.05, batch=10, max_worlds=200)
    r = evaluate_stop(trials, spec, group_fields=["physics.engine"],
                      pair_fields=["physics.engine"])
    by = {c.group: c for c in r.comparisons}
    py, mj = by[(("physics.engine", "pybullet"),)], by[(("physics.engine", "mujoco"),)]
    assert r.reason == "decided" and r.stopped_at == max(py.decided_at, mj.decided_at)
    assert py.decided_at < mj.decided_at <= 200     # the clear engine first
    assert r.looks == tuple(range(10, r.stopped_at + 1, 10))
    assert py.decision == mj.decision == "a_better"
    assert mj.worlds == r.stopped_at and mj.counts.n == r.stopped_at
    assert mj.low > 0 and mj.naive[0] > mj.low        # the naive interval is narrower
    assert "every comparison decided" in r.summary()
    # the same trials cut at an earlier look: not stopped yet; at max with a tie: "max"
    early = evaluate_stop(trials.filter(pl.col("world") < py.decided_at), spec,
                          group_fields=["physics.engine"], pair_fields=["physics.engine"])
    assert early.reason == "running" and early.stopped_at is None
    tie = benchmark_rows(60, lambda s, e, w: w % 2 == 0 if s == "robust" else w % 2 == 1)
    r2 = evaluate_stop(tie, StopSpec((("robust", "fa"),), 0.0, 0.05, 20, 60))
    assert r2.reason == "max" and r2.stopped_at == 60 and r2.comparisons[0].decision in (
        "undecided", "b_better")


def test_stopped_trials_are_left_out_and_labels_map():
    rows = [("robust", w, "pybullet", "climbed", "ok") for w in range(40)]
    rows += [("fa", w, "pybullet", None if w == 3 else "riding_sphere",
              "timeout" if w == 3 else "ok") for w in range(40)]
    r = evaluate_stop(table(rows).with_columns(pl.col("control.strategy").replace({"fa": "my.Fa"})),
                      StopSpec((("robust", "/x/my.py:Fa"),), 0.0, 0.05, 20, 40),
                      names={"/x/my.py:Fa": "my.Fa"})
    c = r.comparisons[0]
    assert c.b == "my.Fa" and r.stopped_at == 20
    assert c.worlds == 19 and c.decision == "a_better"   # world 3 (a timeout) is not paired
