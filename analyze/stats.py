"""Small statistics for success rates: the Wilson score interval."""

from __future__ import annotations

import math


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
