"""Small statistics for the reports: the Wilson score interval, paired comparisons
(Newcombe's interval, the exact McNemar test), medians and cluster-bootstrap means.

Pure functions on counts and arrays, tested against published and hand values."""

from __future__ import annotations

import math
from collections.abc import Iterable


def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % (z = 1.96) Wilson score interval of a proportion k / n, as (low, high) in [0, 1].

    Wilson (1927); unlike the normal approximation it stays inside [0, 1] and is sensible
    at k = 0 or k = n and small n (3 trials: 3/3 -> (0.44, 1.0)). n = 0 -> (0.0, 1.0):
    nothing is known.
    """
    if n < 0 or k < 0 or k > n:
        raise ValueError(f"wilson_interval: need 0 <= k <= n, got k={k}, n={n}")
    if n == 0:
        return 0.0, 1.0
    p = k / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / denom
    low = 0.0 if k == 0 else max(0.0, centre - half)
    high = 1.0 if k == n else min(1.0, centre + half)
    return low, high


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


def paired_cell(a: bool, b: bool) -> str:
    """Which cell of the paired 2x2 table a pair of outcomes falls in: ``both``, ``only_a``,
    ``only_b`` or ``neither`` (the names `paired_difference_ci` takes its counts by)."""
    return "both" if a and b else "only_a" if a else "only_b" if b else "neither"


def paired_difference_ci(both: int, only_a: int, only_b: int, neither: int,
                         z: float = 1.96) -> tuple[float, float, float]:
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
