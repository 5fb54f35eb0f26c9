"""Small statistics for the reports: the Wilson score interval (once, at one z), the
paired 2x2 counts (`PairedCounts`: Newcombe's interval of the difference, the exact
McNemar test, the share with the same outcome), medians and cluster-bootstrap means.

Pure functions on counts and arrays, tested against published and hand values."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

#: The two-sided 95 % normal quantile (1.959964, as the textbooks round it): the z of
#: every interval of the reports (the reports' numbers were computed with it).
Z_95 = 1.96


def wilson_score(p: float, n: float, z: float = Z_95) -> tuple[float, float]:
    """Wilson's score interval (low, high) of a proportion p observed on n observations;
    n need not be an integer (an effective sample size, analyze.uncertainty). n <= 0 ->
    (0.0, 1.0): nothing is known. p = 0 gives low 0, p = 1 high 1 exactly."""
    if n <= 0:
        return 0.0, 1.0
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z * math.sqrt(max(0.0, p * (1 - p) / n + z2 / (4 * n * n))) / denom
    low = 0.0 if p <= 0 else max(0.0, centre - half)
    high = 1.0 if p >= 1 else min(1.0, centre + half)
    return low, high


def wilson_interval(k: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion k / n, as (low, high) in [0, 1].

    Wilson (1927); unlike the normal approximation it stays inside [0, 1] and is sensible
    at k = 0 or k = n and small n (3 trials: 3/3 -> (0.44, 1.0)). n = 0 -> (0.0, 1.0):
    nothing is known.
    """
    if n < 0 or k < 0 or k > n:
        raise ValueError(f"wilson_interval: need 0 <= k <= n, got k={k}, n={n}")
    return wilson_score(k / n if n else 0.0, n, z)


def pooled_mean_interval(sums, weights, n_boot: int = 2000, seed: int = 0,
                         level: float = 0.95) -> tuple[float | None, float | None, float | None]:
    """Pooled mean sum(sums) / sum(weights) over clusters (trials) and its percentile
    bootstrap interval, resampling whole clusters (steps within a trial are correlated,
    so the trial is the unit). Clusters with weight 0 are dropped. Returns
    (mean, low, high); (None, None, None) without data; low = high = mean for one cluster.
    Deterministic (seeded generator)."""
    import numpy as np

    s = np.asarray(sums, dtype=float)
    w = np.asarray(weights, dtype=float)
    keep = (w > 0) & np.isfinite(s) & np.isfinite(w)
    s, w = s[keep], w[keep]
    if not len(w):
        return None, None, None
    mean = float(s.sum() / w.sum())
    if len(w) == 1:
        return mean, mean, mean
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(w), size=(n_boot, len(w)))
    boot = s[idx].sum(axis=1) / w[idx].sum(axis=1)
    a = (1 - level) / 2
    return mean, float(np.quantile(boot, a)), float(np.quantile(boot, 1 - a))


def median(values: Iterable[float | None]) -> float | None:
    """Median of the finite values (None and NaN dropped); None without any."""
    v = sorted(x for x in values if x is not None and math.isfinite(x))
    if not v:
        return None
    m = len(v) // 2
    return v[m] if len(v) % 2 else 0.5 * (v[m - 1] + v[m])


def mcnemar_exact(b: int, c: int) -> float:
    """Two-sided exact McNemar p-value for `b` and `c` discordant pairs: the binomial test
    of min(b, c) successes out of b + c at p = 1/2, doubled and capped at 1. b = c = 0 ->
    1.0 (no evidence either way)."""
    if b < 0 or c < 0:
        raise ValueError(f"mcnemar_exact: counts must be >= 0, got b={b}, c={c}")
    n = b + c
    if n == 0:
        return 1.0
    k = min(b, c)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2 ** n
    return min(1.0, 2.0 * tail)


def paired_difference_ci(both: int, only_a: int, only_b: int, neither: int,
                         z: float = Z_95) -> tuple[float, float, float]:
    """Difference of paired success rates p_A - p_B = (only_a - only_b) / n with Newcombe's
    square-and-add (hybrid score) interval for paired data (Newcombe 1998, Stat. Med. 17,
    2635; method 10, with its continuity-corrected correlation estimate), built on the
    Wilson intervals at `z`. Returns (estimate, low, high), fractions; n = 0 -> (0, -1, 1)."""
    for v in (both, only_a, only_b, neither):
        if v < 0:
            raise ValueError("paired_difference_ci: counts must be >= 0")
    n = both + only_a + only_b + neither
    if n == 0:
        return 0.0, -1.0, 1.0
    k_a, k_b = both + only_a, both + only_b
    p_a, p_b = k_a / n, k_b / n
    est = p_a - p_b
    l_a, u_a = wilson_interval(k_a, n, z)
    l_b, u_b = wilson_interval(k_b, n, z)
    fail_a, fail_b = n - k_a, n - k_b
    if 0 in (k_a, fail_a, k_b, fail_b):
        phi = 0.0
    else:
        prod = k_a * fail_a * k_b * fail_b
        cross = both * neither - only_a * only_b
        if cross > n / 2:
            phi = (cross - n / 2) / math.sqrt(prod)
        elif cross >= 0:
            phi = 0.0
        else:
            phi = cross / math.sqrt(prod)
    da, db = p_a - l_a, u_b - p_b
    low = est - math.sqrt(max(0.0, da * da + db * db - 2 * phi * da * db))
    ua, lb = u_a - p_a, p_b - l_b
    high = est + math.sqrt(max(0.0, lb * lb + ua * ua - 2 * phi * lb * ua))
    return est, max(-1.0, low), min(1.0, high)


@dataclass(frozen=True)
class PairedCounts:
    """The paired 2x2 table of two methods A and B on the same units (worlds, trials):
    both succeeded, only A, only B, neither. Every paired comparison of the reports
    (strategies on the same worlds, engines on the same worlds) is one of these."""

    both: int = 0
    only_a: int = 0
    only_b: int = 0
    neither: int = 0

    @classmethod
    def of(cls, pairs: Iterable[tuple[bool, bool]]) -> "PairedCounts":
        """Tally (A succeeded, B succeeded) pairs."""
        c = [0, 0, 0, 0]
        for a, b in pairs:
            c[0 if a and b else 1 if a else 2 if b else 3] += 1
        return cls(*c)

    @property
    def n(self) -> int:
        return self.both + self.only_a + self.only_b + self.neither

    @property
    def same(self) -> int:
        """Pairs with the same outcome (both or neither)."""
        return self.both + self.neither

    def difference(self, z: float = Z_95) -> tuple[float, float, float]:
        """p_A - p_B with Newcombe's paired interval (`paired_difference_ci`)."""
        return paired_difference_ci(self.both, self.only_a, self.only_b, self.neither, z)

    def agreement(self) -> tuple[float, float]:
        """Wilson interval of the share of pairs with the same outcome."""
        return wilson_interval(self.same, self.n)

    def mcnemar(self) -> float:
        """Exact McNemar p on the discordant pairs."""
        return mcnemar_exact(self.only_a, self.only_b)

    def cells(self) -> str:
        """``both / only A / only B / neither``."""
        return f"{self.both} / {self.only_a} / {self.only_b} / {self.neither}"
