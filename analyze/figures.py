"""Figures as PNG bytes, drawn from DataFrames (pure: no files read or written here).

- Fig. 9 has its own module, `analyze.fig9` (one figure for every report).
- `fig11_png(series, ...)`: the paper's Fig. 11 for one trial — x_P2, y_P2 (robot frame)
  with the D2 bound y = -W/2 + b, S (rad, with a degree axis) with its zero line, motion
  phases shaded, our event times and the paper's marked, named in a legend outside.
"""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import polars as pl  # noqa: E402

from climb.analyze.paper_numbers import T_D2_S, T_S_NEGATIVE_S  # noqa: E402


MOTION_COLORS = {0: "#dddddd", 1: "#fde0a0", 2: "#b9e3b0", 3: "#b7cff0"}


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def _shade_motions(ax, t: np.ndarray, motion: np.ndarray) -> None:
    """Shade each run of one motion from its first sample to the next run's first (the
    last to the last sample): one collection per motion, not one patch per run (a trial
    switches motions hundreds of times; 1438 patches took most of the report's time)."""
    if not len(t):
        return
    starts = np.r_[0, np.flatnonzero(np.diff(motion)) + 1]
    ends = np.r_[starts[1:], len(t) - 1]
    kinds = np.where(motion[starts] >= 0, motion[starts], -1)
    for m in np.unique(kinds):
        run = kinds == m
        x0 = t[starts[run]]
        ax.broken_barh(np.c_[x0, t[ends[run]] - x0], (0, 1), transform=ax.get_xaxis_transform(),
                       facecolors=MOTION_COLORS.get(int(m), "white"), alpha=0.6, linewidth=0)


#: Line colour and style of each Fig. 11 event, ours and the paper's (legend, not labels
#: on the lines: events a few tenths of a second apart would overprint each other).
EVENT_STYLES = (("#000000", "--"), ("#E69F00", "-."), ("#CC79A7", (0, (5, 1, 1, 1))),
                ("#009E73", (0, (1, 1))), ("#56B4E9", "--"))
PAPER_EVENT_STYLE = {f"paper: P2 enters D2, ≈ {T_D2_S} s": ("#7F7F7F", (0, (2, 2)), T_D2_S),
                     f"paper: S < 0, ≈ {T_S_NEGATIVE_S} s": ("#7F7F7F", (0, (6, 2)), T_S_NEGATIVE_S)}


def fig11_png(series: pl.DataFrame, *, title: str, width_m: float, b_m: float,
              times: dict[str, float | None]) -> bytes:
    """`series`: `analyze.metrics.trial_series` (t_s, p2_x_m, p2_y_m, s_rad, motion).
    times: label -> t (s) to mark (e.g. {"P2 enters D2": 4.4, "S < 0": 5.1}).

    S is drawn in radians, the unit of the recording, the replay and the CLI, with a
    degree axis on the right; every legend sits outside the plotting area."""
    t = series.get_column("t_s").to_numpy()
    x = series.get_column("p2_x_m").cast(pl.Float64).to_numpy()
    y = series.get_column("p2_y_m").cast(pl.Float64).to_numpy()
    s = series.get_column("s_rad").cast(pl.Float64).to_numpy()
    motion = series.get_column("motion").fill_null(-1).to_numpy()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 5.6), sharex=True)
    events = []
    for (label, tv), (colour, ls) in zip(times.items(), EVENT_STYLES):
        if tv is not None:
            events.append((f"{label}: {tv:.2f} s", colour, ls, tv))
    events += [(label, c, ls, tv) for label, (c, ls, tv) in PAPER_EVENT_STYLE.items()]
    for ax in (a1, a2):
        _shade_motions(ax, t, motion)
        for _, colour, ls, tv in events:
            ax.axvline(tv, color=colour, ls=ls, lw=1.2)
        ax.grid(alpha=0.3)
    a1.plot(t, x, color="#0072B2", label="x_P2")
    a1.plot(t, y, color="#D55E00", label="y_P2")
    bound = -width_m / 2 + b_m
    a1.axhline(bound, color="#D55E00", lw=1, ls=":", label=f"D2 bound y = -W/2 + b = {bound:.4f} m")
    a1.set_ylabel("P2, robot frame (m)")
    a2.plot(t, s, color="#009E73", label="S (Force-Angle)")
    a2.axhline(0.0, color="k", lw=1)
    a2.set_ylabel("S (rad)")
    a2.set_xlabel("t (s)")
    deg = a2.secondary_yaxis("right", functions=(np.degrees, np.radians))
    deg.set_ylabel("S (deg)")
    a1.set_title(title, fontsize=9)
    handles, labels = a1.get_legend_handles_labels()
    handles += a2.get_legend_handles_labels()[0]
    labels += a2.get_legend_handles_labels()[1]
    handles += [plt.Line2D([0], [0], color=c, ls=ls, lw=1.2) for _, c, ls, _ in events]
    labels += [e[0] for e in events]
    names = {0: "no motion (S undefined)", 1: "Motion 1", 2: "Motion 2", 3: "Motion 3"}
    handles += [plt.Rectangle((0, 0), 1, 1, color=c, alpha=0.6) for c in MOTION_COLORS.values()]
    labels += [names[m] for m in MOTION_COLORS]
    fig.legend(handles, labels, loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=7,
               frameon=False)
    fig.tight_layout()
    return _png(fig)
