"""How well the data pins each field down: intervals, profiles, identifiability (pure).

From the candidates a search evaluated (their values and every recording's sum of squares):

- `bootstrap_intervals`: the candidates the data cannot tell from the best, by a paired
  bootstrap over recordings (with at least `MIN_BOOTSTRAP` recordings): for each candidate
  the mean over recordings of its mean-square error minus the best's, resampled over
  recordings 2000 times; a candidate whose one-sided 95 % lower bound is <= 0 is kept, and
  each field's interval is its range over the kept candidates. The recordings are the
  independent units (a recording's residuals are a correlated time series, so resampling
  samples would be far too optimistic); only evaluated candidates can be kept (no new
  simulations), so the interval is as wide as the search saw and no finer.
- `near_optimal_ranges`: with fewer recordings, the range of each field over the
  candidates within `NEAR` of the best RMS: not a confidence interval (named so).
- `gauss_newton_intervals` (the least-squares search): the linearised 95 % interval from
  the Jacobian at the optimum, t quantile times sqrt(s^2 (J^T J)^-1), as
  `mujoco.sysid.calculate_intervals` computes it; it treats every residual as independent,
  which a time series is not, so it is optimistic.
- `profile`: the lower envelope of the RMS over a field's range (the best candidate in
  each bin): the residual landscape of each field.
- `identifiability`: a field the data cannot pin down has an interval wider than half of
  its range, or a profile that rises less than `FLAT` (a share of its highest value) over
  the whole range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from statistics import NormalDist
from typing import Any

import numpy as np

from climb.calibrate.space import CalibrationSpace, FittedField

MIN_BOOTSTRAP = 3
NEAR = 0.10
FLAT = 0.05
BOOTSTRAP_DRAWS = 2000


@dataclass(frozen=True)
class Candidate:
    """One evaluated candidate: its values, RMS, and each recording's (sum of squares, n)."""

    number: int
    values: dict[str, Any]
    rms_m: float
    sse: tuple[float, ...] = ()
    n: tuple[int, ...] = ()


def candidates_of(study: Any) -> list[Candidate]:
    from climb.calibrate.study import completed

    out = []
    for t in completed(study):
        sse = tuple(float(v) for v in t.user_attrs.get("sse", ()))
        n = tuple(int(v) for v in t.user_attrs.get("n", ()))
        out.append(Candidate(t.number, dict(t.params), float(t.value), sse, n))
    return out


def bootstrap_intervals(cands: list[Candidate], space: CalibrationSpace, *, draws: int = BOOTSTRAP_DRAWS,
                        seed: int = 0) -> dict[str, tuple[Any, Any]] | None:
    """Per field the range over the candidates the recordings cannot tell from the best
    (module docstring): a candidate is kept when the one-sided 95 % bootstrap bound (over
    recordings) of its mean per-recording MSE excess over the best is <= 0. None when
    fewer than `MIN_BOOTSTRAP` recordings or two candidates."""
    usable = [c for c in cands if c.sse and len(c.sse) == len(cands[0].sse)] if cands else []
    if not usable or len(usable[0].sse) < MIN_BOOTSTRAP or len(usable) < 2:
        return None
    mse = np.array([[s / n for s, n in zip(c.sse, c.n)] for c in usable])   # candidates x recordings
    best = int(np.argmin([c.rms_m for c in usable]))
    excess = mse - mse[best]
    rng = np.random.default_rng(seed)
    r = mse.shape[1]
    counts = np.stack([np.bincount(rng.integers(0, r, size=r), minlength=r) for _ in range(draws)])
    means = excess @ counts.T / r                                               # candidates x draws
    keep = np.percentile(means, 5.0, axis=1) <= 0.0
    keep[best] = True
    kept = [c for c, k in zip(usable, keep) if k]
    return field_ranges(kept, space)


def field_ranges(cands: list[Candidate], space: CalibrationSpace) -> dict[str, tuple[Any, Any]]:
    """Per field of `space`, the (low, high) of its values over `cands`: min and max of a
    continuous field, the first and last value present in a choice field's order."""
    out: dict[str, tuple[Any, Any]] = {}
    for f in space.fields:
        vals = [c.values[f.path] for c in cands]
        if f.continuous:
            out[f.path] = (float(min(vals)), float(max(vals)))
        else:
            order = sorted(set(vals), key=lambda v: list(f.values).index(v))
            out[f.path] = (order[0], order[-1])
    return out


def near_optimal_ranges(cands: list[Candidate], space: CalibrationSpace, near: float = NEAR) -> dict[str, tuple[Any, Any]]:
    """Per field the range over the candidates within `near` (relative) of the best RMS."""
    if not cands:
        return {}
    best = min(c.rms_m for c in cands)
    close = [c for c in cands if c.rms_m <= best * (1 + near)]
    return field_ranges(close, space)


def t_quantile(p: float, dof: int) -> float:
    """Student's t quantile (Cornish–Fisher expansion about the normal's; within 1e-3 for
    dof >= 10, which every residual here has)."""
    z = NormalDist().inv_cdf(p)
    v = max(int(dof), 1)
    return (z + (z ** 3 + z) / (4 * v) + (5 * z ** 5 + 16 * z ** 3 + 3 * z) / (96 * v * v)
            + (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / (384 * v ** 3))


def gauss_newton_intervals(jac: np.ndarray, residual: np.ndarray, x_unit: np.ndarray,
                           fields: list[FittedField], alpha: float = 0.05) -> dict[str, tuple[float, float]]:
    """The linearised interval of each field (module docstring) from the Jacobian of the
    residual in the search's unit coordinates at the optimum `x_unit`; a direction the
    data does not see gives the whole range."""
    m, p = jac.shape
    dof = max(1, m - p)
    s2 = float(residual @ residual) / dof
    h = jac.T @ jac
    lam, vec = np.linalg.eigh(h)
    tiny = lam.max() * 1e-12 if lam.size and lam.max() > 0 else 1e-300
    t = t_quantile(1 - alpha / 2, dof)
    out = {}
    for j, f in enumerate(fields):
        var = 0.0
        for i in range(p):
            if lam[i] <= tiny:
                if abs(vec[j, i]) > 1e-8:
                    var = math.inf
                continue
            var += vec[j, i] ** 2 / lam[i]
        half = t * math.sqrt(var * s2) if math.isfinite(var) else math.inf
        lo, hi = x_unit[j] - half, x_unit[j] + half
        out[f.path] = (f.from_unit(max(lo, 0.0)), f.from_unit(min(hi, 1.0)))
    return out


def profile(cands: list[Candidate], f: FittedField, bins: int = 12) -> tuple[list[Any], list[float]]:
    """The residual landscape of `f`: per bin of its range (in the unit coordinate; per
    value for a choice) the lowest RMS of the candidates there."""
    if not f.continuous:
        xs = [v for v in f.values if any(c.values.get(f.path) == v for c in cands)]
        return xs, [min(c.rms_m for c in cands if c.values.get(f.path) == v) for v in xs]
    edges = np.linspace(0.0, 1.0, bins + 1)
    xs, ys = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        inside = [c for c in cands if lo <= f.to_unit(c.values[f.path]) <= hi]
        if inside:
            best = min(inside, key=lambda c: c.rms_m)
            xs.append(best.values[f.path])
            ys.append(best.rms_m)
    return xs, ys


@dataclass(frozen=True)
class Identifiability:
    path: str
    identifiable: bool
    width_fraction: float
    """The interval's width as a share of the range (unit coordinates)."""
    rise: float
    """How much the profile rises over the range, as a share of its highest value."""
    note: str


def identifiability(space: CalibrationSpace, cands: list[Candidate],
                    intervals: dict[str, tuple[Any, Any]]) -> list[Identifiability]:
    """Per field: pinned down by the data or not (module docstring), with a one-line note."""
    out = []
    for f in space.fields:
        lo, hi = intervals.get(f.path, (None, None))
        if f.continuous and lo is not None:
            width = abs(f.to_unit(hi) - f.to_unit(lo))
        elif lo is not None:
            width = (list(f.values).index(hi) - list(f.values).index(lo) + 1) / len(f.values)
        else:
            width = 1.0
        _, ys = profile(cands, f)
        rise = (max(ys) - min(ys)) / max(ys) if ys and max(ys) > 0 else 0.0
        ok = width <= 0.5 and rise >= FLAT
        if lo is not None and lo == hi and f.continuous:
            ok = False
            note = ("unresolved: no other evaluated candidate is as good as the best on these "
                    "recordings (the search is too coarse near it); evaluate more candidates "
                    "(--resume with a larger --trials, or --method lsq --start-from)")
        elif ok:
            note = f"pinned down: interval {100 * width:.0f} % of its range, the profile rises {100 * rise:.0f} %"
        elif rise < FLAT:
            note = (f"not identifiable from this data: the profile changes by {100 * rise:.1f} % "
                    "over its whole range")
        else:
            note = f"weakly identified: its interval covers {100 * width:.0f} % of the range"
        out.append(Identifiability(f.path, ok, width, rise, note))
    return out
