"""Region entry times from the recorded points (paper Fig. 5 / Fig. 11).

Recomputes, per /stability sample, whether P2 is in D2 and in D1 ∩ D2 with
`climb.geometry.in_d2` / `in_d1` from the recorded ``p1_robot``, ``p2_robot``,
``p3_robot`` and ``p_robot`` (not from the recorder's ``in_d2`` / ``in_d1_d2`` flags),
then counts the samples where the recorder's flags say otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import polars as pl

from climb.geometry import in_d1, in_d2


@dataclass(frozen=True)
class RegionTimes:
    """First times (s) P2 entered D2, D1 ∩ D2, and S < 0; None = never."""

    t_enter_d2_s: float | None
    t_enter_d1_d2_s: float | None
    t_s_negative_s: float | None
    min_s_rad: float | None
    flag_disagreements: int
    """Samples where the recorder's in_d2 / in_d1_d2 flag differs from our recomputation."""
    t_d2_before_s_negative_s: float | None = None
    """Start of the last stay of P2 in D2 that began at or before the first S < 0 (the
    entry that led to Motion 2 and tilting, paper Fig. 11's ~4.5 s); None if S never < 0."""


def region_masks(stab: pl.DataFrame, *, length_m: float, width_m: float,
                 b_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(in_d2, in_d1_d2) per row of a `frames.stability_frame`; False where a point is missing."""
    cols = ["p1_x_m", "p1_y_m", "p2_x_m", "p2_y_m", "p3_x_m", "p3_y_m", "p_x_m", "p_y_m"]
    arr = stab.select(cols).to_numpy().astype(float)  # null -> NaN
    n = len(arr)
    d2 = np.zeros(n, dtype=bool)
    d12 = np.zeros(n, dtype=bool)
    ok_p2 = np.isfinite(arr[:, 2]) & np.isfinite(arr[:, 3])
    ok_all = np.isfinite(arr).all(axis=1)
    for i in np.flatnonzero(ok_p2):
        x1, y1, x2, y2, x3, y3, xp, yp = arr[i].tolist()
        if in_d2(x2, y2, length_m, width_m, b_m):
            d2[i] = True
            if ok_all[i] and in_d1((x2, y2), (x1, y1), (xp, yp), (x3, y3), width_m):
                d12[i] = True
    return d2, d12


def _first(t: np.ndarray, mask: np.ndarray) -> float | None:
    return float(t[int(np.argmax(mask))]) if mask.any() else None


def region_times(stab: pl.DataFrame, *, length_m: float, width_m: float,
                 b_m: float) -> RegionTimes:
    """Entry times and flag check for one trial's /stability frame."""
    if stab.height == 0:
        return RegionTimes(None, None, None, None, 0)
    t = stab.get_column("t_s").to_numpy()
    d2, d12 = region_masks(stab, length_m=length_m, width_m=width_m, b_m=b_m)
    s = stab.get_column("s_rad").cast(pl.Float64).to_numpy()  # null -> NaN
    finite = np.isfinite(s)
    neg = finite & (s < 0)
    min_s = float(s[finite].min()) if finite.any() else None
    f_d2 = stab.get_column("flag_in_d2").to_numpy().astype(bool)
    f_d12 = stab.get_column("flag_in_d1_d2").to_numpy().astype(bool)
    disagree = int(((f_d2 != d2) | (f_d12 != d12)).sum())
    t_neg = _first(t, neg)
    t_last_d2 = None
    if t_neg is not None:
        upto = d2 & (t <= t_neg)
        if upto.any():
            j = int(np.flatnonzero(upto)[-1])
            while j > 0 and d2[j - 1]:
                j -= 1
            t_last_d2 = float(t[j])
    return RegionTimes(_first(t, d2), _first(t, d12), t_neg,
                       None if min_s is None or not math.isfinite(min_s) else min_s, disagree,
                       t_last_d2)
