"""Intervals and identifiability (calibrate/intervals.py) on known problems."""

from __future__ import annotations

import numpy as np
import pytest

from climb.calibrate.intervals import (Candidate, bootstrap_intervals, gauss_newton_intervals, identifiability,
                                       near_optimal_ranges, t_quantile)
from climb.calibrate.space import space_from_dict

SPACE = space_from_dict({"space": {"ground.friction": {"uniform": [0.5, 1.5]},
                                   "robot.lateral_friction_ratio": {"uniform": [0.3, 0.7]}}}, "s.toml")


def cands(n_rec=5, seed=0):
    """Candidates on a grid: each recording prefers a ground friction near 0.8 (its own,
    spread by 0.03: the recordings disagree a little), none depends on the lateral ratio
    (which the data therefore cannot pin down)."""
    rng = np.random.default_rng(seed)
    shift = 0.03 * rng.standard_normal(n_rec)
    curve = 1.0 + 0.2 * rng.standard_normal(n_rec)
    out = []
    for i, (g, k) in enumerate([(g, k) for g in np.linspace(0.5, 1.5, 101) for k in np.linspace(0.3, 0.7, 5)]):
        per = [c * (g - 0.8 - b) ** 2 + 1e-4 for b, c in zip(shift, curve)]
        out.append(Candidate(i, {"ground.friction": float(g), "robot.lateral_friction_ratio": float(k)},
                             float(np.sqrt(np.mean(per))), tuple(p * 100 for p in per), (100,) * n_rec))
    return out


def test_the_paired_bootstrap_keeps_what_the_recordings_cannot_tell_apart():
    iv = bootstrap_intervals(cands(), SPACE)
    lo, hi = iv["ground.friction"]
    assert lo <= 0.8 <= hi and hi - lo <= 0.2          # pinned down near its true value
    assert iv["robot.lateral_friction_ratio"] == (0.3, 0.7)  # no information: the whole range
    ident = {i.path: i for i in identifiability(SPACE, cands(), iv)}
    assert ident["ground.friction"].identifiable
    assert not ident["robot.lateral_friction_ratio"].identifiable
    assert "changes by 0.0 %" in ident["robot.lateral_friction_ratio"].note


def test_too_few_recordings_for_a_bootstrap():
    assert bootstrap_intervals(cands(n_rec=2), SPACE) is None
    lo, hi = near_optimal_ranges(cands(n_rec=2), SPACE)["ground.friction"]
    assert lo <= 0.8 <= hi


def test_t_quantiles():
    assert t_quantile(0.975, 10) == pytest.approx(2.228, abs=2e-3)
    assert t_quantile(0.975, 30) == pytest.approx(2.042, abs=1e-3)
    assert t_quantile(0.975, 10**6) == pytest.approx(1.960, abs=1e-3)


def test_gauss_newton_on_a_linear_problem():
    """r = J u - y: the interval is the textbook one; a column of zeros (a field the
    residual does not see) gets its whole range."""
    rng = np.random.default_rng(1)
    jac = np.column_stack([rng.standard_normal(200), np.zeros(200)])
    noise = 0.01 * rng.standard_normal(200)
    u = np.array([0.3, 0.5])
    iv = gauss_newton_intervals(jac, noise, u, list(SPACE.fields))
    sigma = np.sqrt(noise @ noise / 198 / (jac[:, 0] @ jac[:, 0]))
    lo, hi = iv["ground.friction"]
    half_unit = (hi - lo) / 2 / 1.0  # ground friction's range is 1.0 wide
    assert half_unit == pytest.approx(t_quantile(0.975, 198) * sigma, rel=1e-6)
    assert iv["robot.lateral_friction_ratio"] == (pytest.approx(0.3), pytest.approx(0.7))
