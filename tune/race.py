"""Racing candidates (a tuning file's ``[stop]``): a candidate stops being evaluated as soon
as the stopping rule of analyze/sequential.py decides it worse than the incumbent on the
worlds evaluated so far.

The incumbent is the best candidate evaluated on every world when the candidate starts
(optuna's best trial). Both ran the same worlds (the tuning file's, in order), so they
pair world by world: d_i = the candidate's climb rate on world i minus the incumbent's
(the mean over the world's trials, one per engine and other [grid] point, paired point by
point), in [−1, 1], i.i.d. over the worlds. After every ``batch`` worlds the anytime-valid
interval for E[d] (the betting confidence sequence, valid under every look) is computed;
the candidate is stopped when its upper end is below ``margin`` (0: decided worse). The
chance that a candidate truly at least as good as the incumbent is stopped is at most
alpha/2 per race (one side of the interval), whatever the number of looks.
Pure: rows in, a `Race` out; tune/study.py runs it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from climb.tune.spec import RaceSpec


@dataclass(frozen=True)
class Race:
    """A candidate against the incumbent after `worlds` worlds."""

    worlds: int
    """Worlds both have trials of (paired)."""
    estimate: float
    low: float
    high: float
    stop: bool
    """The interval's upper end is below the margin: stop the candidate."""

    def text(self, incumbent: int, margin: float) -> str:
        what = "decided worse" if margin == 0 else f"not better by {100 * margin:g} points"
        return (f"{what} than #{incumbent} on {self.worlds} paired worlds: candidate − "
                f"incumbent {100 * self.estimate:+.1f} points, anytime-valid "
                f"[{100 * self.low:+.1f}, {100 * self.high:+.1f}]")

    def to_dict(self, incumbent: int) -> dict[str, Any]:
        return {"incumbent": incumbent, "worlds": self.worlds, "estimate": self.estimate,
                "low": self.low, "high": self.high}


def _key(row: Mapping[str, Any], with_slot: bool) -> tuple[Any, ...] | None:
    w = row.get("world")
    if w is None:
        return None
    return (int(w), row.get("slot")) if with_slot else (int(w), row.get("physics.engine"))


def world_differences(candidate: Iterable[Mapping[str, Any]],
                      incumbent: Iterable[Mapping[str, Any]], before: int) -> list[float]:
    """Per world < `before`, in world order: the mean over the world's paired trials of
    (candidate climbed) − (incumbent climbed). Trials pair by (world, slot: the trial's
    place in its world), or by (world, engine) for results written before slots; a trial
    without an outcome counts as not climbed, as in the objective (`score_rows`)."""
    cand, inc = list(candidate), list(incumbent)
    with_slot = all(r.get("slot") is not None for r in cand + inc)
    a = {k: r.get("outcome") == "climbed" for r in cand if (k := _key(r, with_slot)) is not None}
    b = {k: r.get("outcome") == "climbed" for r in inc if (k := _key(r, with_slot)) is not None}
    per: dict[int, list[int]] = {}
    for k in sorted(set(a) & set(b), key=repr):
        if k[0] < before:
            per.setdefault(k[0], []).append(int(a[k]) - int(b[k]))
    return [sum(v) / len(v) for _, v in sorted(per.items())]


def race(candidate: Iterable[Mapping[str, Any]], incumbent: Iterable[Mapping[str, Any]],
         spec: RaceSpec, before: int) -> Race:
    """The candidate against the incumbent on the worlds < `before` (module docstring)."""
    from climb.analyze.sequential import confidence_sequence

    d = world_differences(candidate, incumbent, before)
    if not d:
        return Race(0, 0.0, -1.0, 1.0, False)
    low, high = confidence_sequence(d, spec.alpha, [len(d)])
    return Race(len(d), sum(d) / len(d), float(low[0]), float(high[0]),
                bool(high[0] < spec.margin))
