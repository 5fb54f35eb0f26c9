"""Fig. 11's motion shading: each run of one motion shaded from its first sample to the
next run's, one collection per motion."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402

from climb.analyze.figures import MOTION_COLORS, _shade_motions  # noqa: E402


def spans(collection) -> list[tuple[float, float]]:
    return sorted((float(p.vertices[:, 0].min()), float(p.vertices[:, 0].max()))
                  for p in collection.get_paths())


def test_each_motion_run_is_shaded_to_the_next_runs_start():
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    motion = np.array([-1, 1, 1, 2, 2, 1])
    fig, ax = plt.subplots()
    ax.plot(t, t * 0.01)
    ylim = ax.get_ylim()
    _shade_motions(ax, t, motion)
    by_colour = {tuple(np.round(c.get_facecolor()[0][:3], 3)): c for c in ax.collections}
    assert len(ax.collections) == 3  # one per motion present (-1, 1, 2)
    one = by_colour[tuple(np.round(to_rgba(MOTION_COLORS[1])[:3], 3))]
    two = by_colour[tuple(np.round(to_rgba(MOTION_COLORS[2])[:3], 3))]
    assert spans(one) == [(1.0, 3.0), (5.0, 5.0)] and spans(two) == [(3.0, 5.0)]
    assert ax.get_ylim() == ylim  # shading spans the axes' height, not the data's
    plt.close(fig)


def test_no_samples_no_shading():
    fig, ax = plt.subplots()
    _shade_motions(ax, np.array([]), np.array([]))
    assert not ax.collections
    plt.close(fig)
