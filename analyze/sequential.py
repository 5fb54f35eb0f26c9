"""Sequential designs: paired comparisons that may be looked at after every batch of worlds
and stop as soon as their answer is decided (the ``[stop]`` table of experiment and tuning
files, docs/sweeps.md "Studies that stop when decided").

**The rule.** For a comparison of A and B on the same worlds, world i gives the paired
difference d_i = a_i − b_i in [−1, 1] (a_i = 1 when A climbed; with several trials of a
world in one comparison, e.g. the engines of a tuning study, the world's mean); the worlds
are i.i.d. draws of `[random]`, so the d_i are i.i.d. with mean Delta = p_A − p_B. The
interval for Delta is the **hedged-capital betting confidence sequence** of Waudby-Smith &
Ramdas, "Estimating means of bounded random variables by betting", JRSS-B 86(1), 2024,
Sec. 4 (Theorem 3 with predictable plug-in bets, eq. 26-27), on x_i = (1 + d_i) / 2 in
[0, 1]: for a candidate mean m the two capital processes

    K+_t(m) = prod_{i<=t} (1 + min(lambda_i, c/m) (x_i − m)),
    K−_t(m) = prod_{i<=t} (1 − min(lambda_i, c/(1−m)) (x_i − m)),

with c = 1/2 and the predictable plug-in bets lambda_i = sqrt(2 log(2/alpha) /
(sigma²_{i−1} i log(1+i))), sigma²_t = (1/4 + sum_{j<=t} (x_j − mu_j)²) / (t + 1),
mu_t = (1/2 + sum_{j<=t} x_j) / (t + 1) (confseq's ``hedged_cs``, Howard's reference
implementation, betting.py and betting_strategies.py ``lambda_predmix_eb``, reproduced
here in numpy: confseq itself is not a dependency). m is excluded at t when
max(K+/2, K−/2) >= 1/alpha, i.e. K+ >= 2/alpha (Delta is above m) or K− >= 2/alpha (below);
Ville's inequality makes the set of m not excluded a 1 − alpha confidence sequence: the
true Delta lies in it at *every* number of worlds at once, with probability >= 1 − alpha,
so it may be looked at after every batch and stopped at any look, whatever made it stop.
K+ falls and K− rises with m, so the set is an interval; the running intersection over
every world so far is `confidence_sequence`'s (low, high), found by bisection.

**Decisions** (`decide`, at a look; `margin` >= 0 in climb rate):

- ``a_better``: low > 0 (A climbs more often than B);
- ``b_better``: high < 0;
- ``within_margin``: −margin < low and high < margin (neither is better by `margin` or
  more; only with margin > 0);
- else ``undecided``.

Each is a statement the interval implies, so a false decision needs the true Delta outside
the confidence sequence at that look: over every look and every later look of a study
that goes on (another comparison not decided yet, a resume that raises ``max``), the
chance of any false decision of one comparison is at most alpha (`simulate` measures it;
tests/analyze/test_sequential.py: <= alpha over 2000 simulated studies per setting). The
rule treats A and B alike (swapping them swaps a_better and b_better). alpha is per
comparison and per engine (each is its own sequence): C comparisons in E engines make at
most C·E·alpha familywise; give alpha / (C·E) for a familywise bound. Beside it the reports
give the naive interval (Newcombe's, at the same level, `PairedCounts.difference`), valid
only for a number of worlds fixed in advance: it is narrower, and under repeated looks its
error rate grows with the number of looks.

**The stop** (`evaluate_stop`): looks after every `batch` worlds (and at ``max``); the
study stops at the first look at which every comparison in every engine is decided, or
at ``max``. A comparison against ``best_other`` pairs A with the per-world best of the
others (b_i = 1 when any other strategy climbed). Pure functions on arrays and the trials
table; the sweep (climb/sweep/sequential.py) and the tuner (climb/tune/study.py) run the
batches.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from statistics import NormalDist
from typing import Any, cast

import numpy as np
import polars as pl

from climb.analyze.stats import PairedCounts

#: The second name of a comparison against the per-world best of every other strategy.
BEST_OTHER = "best_other"
DECISIONS = ("a_better", "b_better", "within_margin", "undecided")
#: The bet cap c of the capital processes (lambda <= c/m, c/(1-m)): confseq's trunc_scale.
TRUNCATION = 0.5
METHOD = ("hedged-capital betting confidence sequence (Waudby-Smith & Ramdas, \"Estimating "
          "means of bounded random variables by betting\", JRSS-B 2024; predictable plug-in "
          "bets, running intersection)")


@dataclass(frozen=True)
class StopSpec:
    """The ``[stop]`` table of an experiment file: which comparisons decide, how, and when
    to look."""

    compare: tuple[tuple[str, str], ...]
    """(A, B) pairs: strategy names of the grid; B may be ``best_other``."""
    margin: float = 0.0
    """The difference in climb rate that matters (0.10 = 10 points): "within_margin" is
    decided when the interval lies inside (−margin, margin); 0: only a direction decides."""
    alpha: float = 0.05
    """Error rate of each comparison (per engine), under any number of looks."""
    batch: int = 20
    """Worlds per look (every strategy and engine of each world)."""
    max_worlds: int = 400
    """Worlds at most (``max``): the study stops there, decided or not."""

    def looks(self, available: int | None = None) -> list[int]:
        """The numbers of worlds the rule looks at: batch, 2·batch, ... and max; only
        those <= `available` when given."""
        out = list(range(self.batch, self.max_worlds, self.batch)) + [self.max_worlds]
        return [n for n in out if available is None or n <= available]

    def describe(self) -> str:
        pairs = ", ".join(f"{a} vs {b}" for a, b in self.compare)
        return (f"{pairs}; alpha {self.alpha:g}, margin {self.margin:g}, a look every "
                f"{self.batch} worlds, at most {self.max_worlds}")


# ---------------------------------------------------------------- the confidence sequence
def _plug_in_bets(x: np.ndarray, alpha: float) -> np.ndarray:
    """Predictable plug-in bets lambda_t (WSR 2024 eq. 26; confseq's lambda_predmix_eb with
    prior mean 1/2, prior variance 1/4, one fake observation) for x of shape (..., T) in
    [0, 1], each side at alpha/2 (the hedged process's theta = 1/2)."""
    t = np.arange(1, x.shape[-1] + 1, dtype=float)
    mu = np.minimum((0.5 + np.cumsum(x, axis=-1)) / (t + 1), 1.0)
    sigma2 = (0.25 + np.cumsum((x - mu) ** 2, axis=-1)) / (t + 1)
    prev = np.concatenate([np.full(x.shape[:-1] + (1,), 0.25), sigma2[..., :-1]], axis=-1)
    return np.sqrt(2 * math.log(2 / alpha) / (t * np.log1p(t) * prev))


def log_capital(d: Any, deltas: Any, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """The running maxima over worlds of log K+ and log K− (module docstring) for paired
    differences `d` (shape (T,) or (S, T), values in [−1, 1]) at candidate differences
    `deltas` (shape (G,)): two arrays of shape (S, G, T) (S = 1 for 1-D d). Delta = δ is
    excluded at world t by K+ (Delta > δ) when up[..., t] >= log(2/alpha), by K− when
    down[..., t] >= log(2/alpha)."""
    d = np.atleast_2d(np.asarray(d, dtype=float))
    if d.size and (np.nanmin(d) < -1 or np.nanmax(d) > 1):
        raise ValueError("log_capital: paired differences must lie in [-1, 1]")
    x = (1.0 + d) / 2.0
    lam = _plug_in_bets(x, alpha)[:, None, :]
    m = ((1.0 + np.asarray(deltas, dtype=float).reshape(-1)) / 2.0)[None, :, None]
    with np.errstate(divide="ignore"):
        lam_up = np.minimum(lam, TRUNCATION / m)
        lam_down = np.minimum(lam, TRUNCATION / (1.0 - m))
    xm = x[:, None, :] - m
    up = np.maximum.accumulate(np.cumsum(np.log1p(lam_up * xm), axis=-1), axis=-1)
    down = np.maximum.accumulate(np.cumsum(np.log1p(-lam_down * xm), axis=-1), axis=-1)
    return up, down


def confidence_sequence(d: Sequence[float] | np.ndarray, alpha: float = 0.05,
                        at: Sequence[int] | None = None, tol: float = 1e-9
                        ) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of the anytime-valid interval for Delta = E[d] after each number of
    worlds in `at` (default: 1, 2, ..., len(d)), the running intersection over every world
    up to it (module docstring). A count of 0 gives (−1, 1). Exact to `tol` (bisection on
    the monotone capital processes)."""
    arr = np.asarray(d, dtype=float).reshape(-1)
    times = np.arange(1, len(arr) + 1) if at is None else np.asarray(list(at), dtype=int)
    if len(times) and (times.min() < 0 or times.max() > len(arr)):
        raise ValueError(f"confidence_sequence: counts must lie in 0..{len(arr)}")
    low, high = np.full(len(times), -1.0), np.full(len(times), 1.0)
    have = times > 0
    if not have.any():
        return low, high
    idx = times[have] - 1
    thr = math.log(2 / alpha)
    rows = np.arange(len(idx))
    for side in ("up", "down"):
        lo, hi = np.full(len(idx), -1.0), np.full(len(idx), 1.0)  # up: lo excluded-or-edge
        while np.max(hi - lo) > tol:
            mid = (lo + hi) / 2
            up, down = log_capital(arr, mid, alpha)
            cap = (up if side == "up" else down)[0][rows, idx]
            excluded = cap >= thr
            if side == "up":           # K+ falls with m: excluded below the bound
                lo, hi = np.where(excluded, mid, lo), np.where(excluded, hi, mid)
            else:                      # K- rises with m: excluded above the bound
                lo, hi = np.where(excluded, lo, mid), np.where(excluded, mid, hi)
        if side == "up":
            low[have] = lo
        else:
            high[have] = hi
    return low, high


def decide(low: float, high: float, margin: float = 0.0) -> str:
    """The decision an interval (low, high) for Delta = p_A − p_B makes (module docstring):
    ``a_better``, ``b_better``, ``within_margin`` or ``undecided``."""
    if low > 0:
        return "a_better"
    if high < 0:
        return "b_better"
    if margin > 0 and -margin < low and high < margin:
        return "within_margin"
    return "undecided"


def decision_text(decision: str, a: str, b: str, margin: float) -> str:
    return {"a_better": f"{a} better", "b_better": f"{b} better",
            "within_margin": f"within ±{100 * margin:g} points",
            "undecided": "undecided"}[decision]


def naive_z(alpha: float) -> float:
    """The normal quantile of a two-sided fixed-n interval at level 1 − alpha."""
    return NormalDist().inv_cdf(1 - alpha / 2)


# ---------------------------------------------------------------- operating characteristics
@dataclass(frozen=True)
class Simulation:
    """`simulate`'s result: studies of one comparison with known success probabilities."""

    delta: float
    discordance: float
    studies: int
    decided: dict[str, float]
    """decision -> share of studies that stopped with it (``undecided``: reached max)."""
    false_at_stop: float
    """Share of studies whose decision at their stop is false for the true Delta."""
    false_ever: float
    """Share of studies that, looking at every look up to max and never stopping, make a
    false decision at some look (what a study that goes on for other comparisons risks)."""
    mean_worlds: float
    """Mean number of worlds at the stop (max for the undecided)."""
    median_worlds: float


def simulate(p_only_a: float, p_only_b: float, *, studies: int = 2000, batch: int = 20,
             max_worlds: int = 400, alpha: float = 0.05, margin: float = 0.0,
             seed: int = 0) -> Simulation:
    """Run the rule on `studies` simulated studies at once (numpy, vectorised over
    studies): world i gives d_i = +1 with probability `p_only_a` (only A climbed), −1 with
    `p_only_b`, else 0; the rule looks after every `batch` worlds up to `max_worlds`.
    Decisions are tested at the points 0 and ±margin, which equals `decide` on
    `confidence_sequence`'s interval (K± are monotone in the candidate mean)."""
    if not (0 <= p_only_a and 0 <= p_only_b and p_only_a + p_only_b <= 1):
        raise ValueError("simulate: need p_only_a, p_only_b >= 0 with sum <= 1")
    rng = np.random.default_rng(seed)
    u = rng.random((studies, max_worlds))
    d = np.where(u < p_only_a, 1.0, np.where(u < p_only_a + p_only_b, -1.0, 0.0))
    delta = p_only_a - p_only_b
    points = [0.0] + ([-margin, margin] if margin > 0 else [])
    up, down = log_capital(d, points, alpha)
    thr = math.log(2 / alpha)
    looks = np.array(StopSpec((), margin, alpha, batch, max_worlds).looks()) - 1
    a_better = up[:, 0, looks] >= thr
    b_better = down[:, 0, looks] >= thr
    within = (up[:, 1, looks] >= thr) & (down[:, 2, looks] >= thr) if margin > 0 else np.zeros_like(a_better)
    decided = a_better | b_better | within
    false = ((a_better & (delta <= 0)) | (b_better & (delta >= 0))
             | (within & (abs(delta) >= margin)))
    any_decided = decided.any(axis=1)
    first = np.where(any_decided, decided.argmax(axis=1), len(looks) - 1)
    rows = np.arange(studies)
    worlds = np.where(any_decided, looks[first] + 1, max_worlds)
    label = np.where(~any_decided, "undecided",
                     np.where(a_better[rows, first], "a_better",
                              np.where(b_better[rows, first], "b_better", "within_margin")))
    shares = {k: float(np.mean(label == k)) for k in DECISIONS}
    return Simulation(delta=delta, discordance=p_only_a + p_only_b, studies=studies,
                      decided=shares, false_at_stop=float(np.mean(false[rows, first] & any_decided)),
                      false_ever=float(np.mean(false.any(axis=1))),
                      mean_worlds=float(worlds.mean()), median_worlds=float(np.median(worlds)))


# ---------------------------------------------------------------- paired worlds of a trials table
@dataclass(frozen=True)
class WorldPairs:
    """A comparison's paired worlds, in world order: d per world and each world's paired
    trials (A climbed, B climbed), one per pairing key."""

    worlds: tuple[int, ...]
    d: tuple[float, ...]
    trials: tuple[tuple[tuple[bool, bool], ...], ...]

    def before(self, n: int) -> int:
        """How many of the paired worlds have an index < n."""
        return int(np.searchsorted(np.asarray(self.worlds, dtype=int), n))

    def counts(self, n_paired: int | None = None) -> PairedCounts:
        """The 2x2 counts of the paired trials of the first `n_paired` worlds (all)."""
        return PairedCounts.of(p for w in self.trials[:n_paired] for p in w)


def world_pairs(by: dict[str, dict[tuple[Any, ...], bool]], a: str, b: str,
                strategies: Sequence[str], before: int | None = None) -> WorldPairs:
    """Pair `a` with `b` (or with the per-key best of the other `strategies` for
    ``best_other``) on the pairing keys (world, *fields) both ran; `by`: strategy -> key ->
    climbed (key[0] is the world). d of a world is the mean over its keys; worlds >=
    `before` are left out."""
    if b == BEST_OTHER:
        others = [s for s in strategies if s != a]
        keys = set(by.get(a, {}))
        for o in others:
            keys &= set(by.get(o, {}))
        if not others:
            keys = set()
    else:
        keys = set(by.get(a, {})) & set(by.get(b, {}))
    if before is not None:
        keys = {k for k in keys if int(k[0]) < before}
    per_world: dict[int, list[tuple[bool, bool]]] = {}
    for k in sorted(keys, key=repr):
        sa = by[a][k]
        sb = any(by[o][k] for o in strategies if o != a) if b == BEST_OTHER else by[b][k]
        per_world.setdefault(int(k[0]), []).append((sa, sb))
    worlds = sorted(per_world)
    d = tuple(sum(int(x) - int(y) for x, y in per_world[w]) / len(per_world[w]) for w in worlds)
    return WorldPairs(tuple(worlds), d, tuple(tuple(per_world[w]) for w in worlds))


def climbed_by_key(trials: pl.DataFrame, pair_fields: Sequence[str] = (), *,
                   strategy: str = "control.strategy", world: str = "world"
                   ) -> dict[str, dict[tuple[Any, ...], bool]]:
    """strategy -> (world, *pair_fields) -> climbed (analyze's outcome ``climbed``; trials
    the recorder stopped are left out, `analyze.tables.with_success`); a repeated key
    keeps its first trial."""
    from climb.analyze.tables import with_success

    df = with_success(trials).filter(pl.col(world).is_not_null())
    fields = [f for f in pair_fields if f in df.columns]
    out: dict[str, dict[tuple[Any, ...], bool]] = {}
    cols = [df[f].to_list() for f in fields]
    for i, (s, w, ok) in enumerate(zip(df[strategy].to_list(), df[world].to_list(),
                                       df["success"].to_list())):
        out.setdefault(s, {}).setdefault((int(w), *(c[i] for c in cols)), bool(ok))
    return out


# ---------------------------------------------------------------- the stop of a study
@dataclass(frozen=True)
class Comparison:
    """One comparison in one group (engine) at the look the study stopped at (or its last)."""

    group: tuple[tuple[str, Any], ...]
    """(field, value) of the group, e.g. (("physics.engine", "mujoco"),); () for none."""
    a: str
    b: str
    worlds: int
    counts: PairedCounts
    estimate: float
    low: float
    high: float
    """The anytime-valid interval (valid under the stopping rule)."""
    naive: tuple[float, float]
    """Newcombe's fixed-n interval at the same level (not valid under repeated looks)."""
    decision: str
    decided_at: int | None
    """Worlds at the first look at which it was decided (None: not decided)."""

    @property
    def group_text(self) -> str:
        return ", ".join(f"{v}" for _, v in self.group) or "all"


@dataclass(frozen=True)
class StopReport:
    """Where the rule stands after the worlds recorded: the looks, the stop, and each
    comparison at the stop."""

    spec: StopSpec
    looks: tuple[int, ...]
    """The looks made (numbers of worlds)."""
    stopped_at: int | None
    """Worlds when the study stopped (every comparison decided, or max); None: not yet."""
    reason: str
    """``decided`` | ``max`` (reached, some undecided) | ``running`` (neither yet)."""
    comparisons: tuple[Comparison, ...] = field(default_factory=tuple)
    worlds_recorded: int = 0
    """Worlds with at least one trial in the table."""

    @property
    def stopped(self) -> bool:
        return self.stopped_at is not None

    @property
    def undecided(self) -> list[Comparison]:
        return [c for c in self.comparisons if c.decision == "undecided"]

    def summary(self) -> str:
        """One line: when and why it stopped."""
        last = self.looks[-1] if self.looks else 0
        if self.reason == "decided":
            return (f"stopped after {self.stopped_at} worlds (look {len(self.looks)}): every "
                    "comparison decided")
        if self.reason == "max":
            return (f"stopped at max = {self.spec.max_worlds} worlds: {len(self.undecided)} of "
                    f"{len(self.comparisons)} comparisons undecided")
        return (f"not stopped yet: {last} worlds looked at, {len(self.undecided)} of "
                f"{len(self.comparisons)} comparisons undecided")

    def to_dict(self) -> dict[str, Any]:
        return {"spec": {"compare": [list(p) for p in self.spec.compare], "margin": self.spec.margin,
                         "alpha": self.spec.alpha, "batch": self.spec.batch,
                         "max": self.spec.max_worlds},
                "method": METHOD, "looks": list(self.looks), "stopped_at": self.stopped_at,
                "reason": self.reason, "summary": self.summary(),
                "comparisons": [{"group": dict(c.group), "a": c.a, "b": c.b, "worlds": c.worlds,
                                 "cells": c.counts.cells(), "estimate": c.estimate,
                                 "anytime_valid": [c.low, c.high], "naive": list(c.naive),
                                 "decision": c.decision, "decided_at": c.decided_at}
                                for c in self.comparisons]}


def stop_fields(grid_fields: Sequence[str]) -> tuple[list[str], list[str]]:
    """(group fields, pair fields) for the grid's fields, as the benchmark's tables
    (analyze.benchmark_tables.benchmark): a group per combination of the fields other than
    strategy, offset and seed (the engines); trials pair on the world and every grid field
    but the strategy."""
    from climb.analyze.tables import INDEX_FIELDS, STRATEGY

    return ([f for f in grid_fields if f not in INDEX_FIELDS],
            [f for f in grid_fields if f != STRATEGY])


def _groups(trials: pl.DataFrame, group_fields: Sequence[str]) -> list[dict[str, Any]]:
    fields = [f for f in group_fields if f in trials.columns]
    if not fields or not trials.height:
        return [{}]
    return trials.select(fields).unique(maintain_order=True).to_dicts()


def evaluate_stop(trials: pl.DataFrame, spec: StopSpec, *, group_fields: Sequence[str] = (),
                  pair_fields: Sequence[str] = (), available: int | None = None,
                  strategy: str = "control.strategy", world: str = "world",
                  names: dict[str, str] | None = None) -> StopReport:
    """Replay the rule over `trials` (analyze/'s rows with `strategy`, `world` and
    ``outcome``): every look up to `available` worlds (default: the highest world index
    + 1), each comparison in each group (a combination of `group_fields`, e.g. the
    engine), paired on (world, *pair_fields). Stops at the first look at which every
    comparison of every group is decided. `names`: how a [stop] name is spelled in
    `trials` (the report's short labels)."""
    recorded = trials.filter(pl.col(world).is_not_null())[world] if world in trials.columns else pl.Series([])
    n_recorded = int(cast(int, recorded.max())) + 1 if len(recorded) else 0
    avail = n_recorded if available is None else available
    looks = spec.looks(avail)
    rename = names or {}
    compare = [(rename.get(a, a), rename.get(b, b) if b != BEST_OTHER else b) for a, b in spec.compare]
    z = naive_z(spec.alpha)
    seqs = []
    for combo in _groups(trials, group_fields):
        sub = trials
        for f, v in combo.items():
            sub = sub.filter(pl.col(f) == v) if v is not None else sub.filter(pl.col(f).is_null())
        by = climbed_by_key(sub, pair_fields, strategy=strategy, world=world)
        strategies = list(dict.fromkeys(sub[strategy].to_list())) if sub.height else []
        for a, b in compare:
            pairs = world_pairs(by, a, b, strategies, before=looks[-1] if looks else 0)
            counts_at = [pairs.before(n) for n in looks]
            lows, highs = confidence_sequence(pairs.d, spec.alpha, counts_at)
            decisions = [decide(lo, hi, spec.margin) for lo, hi in zip(lows, highs)]
            seqs.append((tuple(combo.items()), a, b, pairs, counts_at, lows, highs, decisions))
    stop_k = None
    for k in range(len(looks)):
        if all(s[7][k] != "undecided" for s in seqs):
            stop_k = k
            break
    if stop_k is not None:
        reason, at_k = "decided", stop_k
    elif looks and looks[-1] == spec.max_worlds:
        reason, at_k = "max", len(looks) - 1
    else:
        reason, at_k = "running", len(looks) - 1
    comparisons = []
    for group, a, b, pairs, counts_at, lows, highs, decisions in seqs:
        if at_k < 0:
            n, lo, hi, dec, first = 0, -1.0, 1.0, "undecided", None
        else:
            n, lo, hi, dec = counts_at[at_k], float(lows[at_k]), float(highs[at_k]), decisions[at_k]
            first = next((looks[k] for k in range(at_k + 1) if decisions[k] != "undecided"), None)
        counts = pairs.counts(n)
        _, nlo, nhi = counts.difference(z) if counts.n else (0.0, -1.0, 1.0)
        mean_d = float(np.mean(pairs.d[:n])) if n else 0.0
        comparisons.append(Comparison(group, a, b, n, counts, mean_d, lo, hi, (nlo, nhi), dec, first))
    stopped_at = looks[at_k] if reason in ("decided", "max") else None
    return StopReport(spec, tuple(looks[:at_k + 1]) if stopped_at is not None else tuple(looks),
                      stopped_at, reason, tuple(comparisons), n_recorded)
