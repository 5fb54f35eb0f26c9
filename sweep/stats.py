"""Success rates with 95 % Wilson score intervals.

Uses `analyze.stats.wilson_interval` when the analyze package provides it, so every
report of the project computes intervals the same way; the formula below is the same
one (Wilson 1927) for when it does not.
"""

from __future__ import annotations

import math

Z_95 = 1.959963984540054


def _wilson(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial proportion, (low, high) in [0, 1]."""
    if n <= 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def wilson_interval(successes: int, n: int) -> tuple[float, float]:
    """(low, high) of the 95 % Wilson interval of `successes` out of `n` trials."""
    if not 0 <= successes <= max(n, 0):
        raise ValueError(f"successes = {successes} must be within 0..n = {n}")
    try:
        from climb.analyze.stats import wilson_interval as shared
    except ImportError:
        return _wilson(successes, n)
    lo, hi = shared(successes, n)
    return (float(lo), float(hi))


def format_rate(successes: int, n: int) -> str:
    """``"2/3 = 67 % [21, 94]"`` (95 % Wilson interval, percent)."""
    if n == 0:
        return "0/0"
    lo, hi = wilson_interval(successes, n)
    return f"{successes}/{n} = {100 * successes / n:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}]"
