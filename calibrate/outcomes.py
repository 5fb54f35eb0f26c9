"""Outcome data as the target: which offsets climbed, per strategy (``--target-outcomes``).

The paper gives no trajectories, only Fig. 9: with its strategy (``fa``, Fig. 7) the robot
climbed at all nine offsets, without it (``baseline``) at three. ``--target-outcomes
paper`` is that table; ``--target-outcomes FILE.toml`` another one::

    offsets = [-0.1425, -0.0825, 0.0]   # start.y0_m (default: the paper's nine)
    seeds = [0, 1, 2]                   # trials per offset (default [0])
    [fa]
    climbed_offsets = 3                 # how many of the offsets climb
    [baseline]
    offsets = { "-0.1425" = true, "-0.0825" = false, "0.0" = false }   # or which

A candidate model runs every strategy at every offset and seed (closed loop: the real
strategies, ``duration_s`` and end conditions of [base]) through the sweep's backends;
`climb analyze` classifies each trial. An offset counts as climbed when most of its trials
climbed (all of them with one seed). The value to minimise is the number of offsets whose
outcome misses the target, summed over strategies (for a count target: |climbed offsets
- target|), plus a quarter of the summed distance of each strategy's climb rate from its
target share (< 0.5 in all, so it only orders candidates that miss equally often).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from climb.calibrate.space import CalibrationSpace
from climb.calibrate.study import RUNS, ObjectiveResult
from climb.config import PAPER_Y0_M, TrialConfig, load_toml
from climb.config.catalog import did_you_mean
from climb.errors import CalibrateError, ConfigError, StrategyError, SweepError

TOP_KEYS = ("offsets", "seeds")
STRATEGY_KEYS = ("climbed_offsets", "offsets")


@dataclass(frozen=True)
class StrategyTarget:
    strategy: str
    climbed_offsets: int | None = None
    """How many of the offsets climb (a count target), or"""
    per_offset: tuple[bool, ...] | None = None
    """which (one per offset, in `OutcomeTarget.offsets` order)."""


@dataclass(frozen=True)
class OutcomeTarget:
    source: str
    offsets: tuple[float, ...]
    seeds: tuple[int, ...]
    strategies: tuple[StrategyTarget, ...]

    @property
    def trials_per_candidate(self) -> int:
        return len(self.offsets) * len(self.seeds) * len(self.strategies)

    def text(self) -> str:
        parts = []
        for s in self.strategies:
            k = s.climbed_offsets if s.climbed_offsets is not None else sum(s.per_offset or ())
            parts.append(f"{s.strategy} climbs at {k}/{len(self.offsets)} offsets")
        return "; ".join(parts)


def paper_target() -> OutcomeTarget:
    """The paper's Fig. 9: fa at 9/9 offsets, baseline at 3/9 (which three it does not say)."""
    from climb.analyze.paper_numbers import OFFSETS_CLIMBED

    return OutcomeTarget("paper (Fig. 9)", tuple(PAPER_Y0_M), (0,),
                         tuple(StrategyTarget(s, OFFSETS_CLIMBED[s]) for s in ("fa", "baseline")))


def load_target(spec: str) -> OutcomeTarget:
    """``paper`` or a TOML file (module docstring); one line for anything wrong."""
    if spec == "paper":
        return paper_target()
    p = Path(spec)
    if not p.is_file():
        raise CalibrateError(f"--target-outcomes {spec}: neither 'paper' nor a file")
    try:
        data = load_toml(p)
    except ConfigError as exc:
        raise CalibrateError(str(exc)) from None
    offsets = data.get("offsets", list(PAPER_Y0_M))
    seeds = data.get("seeds", [0])
    if (not isinstance(offsets, list) or not offsets
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in offsets)):
        raise CalibrateError(f"{p}: offsets = {offsets!r}: give a list of start.y0_m values (m)")
    if (not isinstance(seeds, list) or not seeds
            or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in seeds)):
        raise CalibrateError(f"{p}: seeds = {seeds!r}: give a list of trial seeds (integers >= 0)")
    targets = []
    for key, table in data.items():
        if key in TOP_KEYS:
            continue
        if not isinstance(table, dict):
            hint = did_you_mean(str(key), TOP_KEYS)
            raise CalibrateError(f"{p}: {key} = {table!r}: a strategy's target is a table "
                                 f"([{key}] climbed_offsets = N){'; ' + hint if hint else ''}")
        try:
            from climb.strategies.registry import check_name

            check_name(key)
        except StrategyError as exc:
            raise CalibrateError(f"{p}: [{key}]: {exc}") from None
        for k in table:
            if k not in STRATEGY_KEYS:
                hint = did_you_mean(str(k), STRATEGY_KEYS)
                raise CalibrateError(f"{p}: [{key}] unknown key {k!r}; {hint + ' ' if hint else ''}"
                                     f"(known: {', '.join(STRATEGY_KEYS)})")
        if ("climbed_offsets" in table) == ("offsets" in table):
            raise CalibrateError(f"{p}: [{key}]: give climbed_offsets = N or offsets = {{ \"y0\" = true, ... }}")
        if "climbed_offsets" in table:
            k = table["climbed_offsets"]
            if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k <= len(offsets):
                raise CalibrateError(f"{p}: [{key}] climbed_offsets = {k!r}: an integer in 0..{len(offsets)}")
            targets.append(StrategyTarget(key, climbed_offsets=k))
            continue
        per = table["offsets"]
        given = {}
        for y, v in (per.items() if isinstance(per, dict) else ()):
            try:
                given[round(float(y), 6)] = v
            except ValueError:
                raise CalibrateError(f"{p}: [{key}] offsets: {y!r} is not an offset (m)") from None
        want = [round(float(v), 6) for v in offsets]
        if not isinstance(per, dict) or set(given) != set(want) or not all(isinstance(v, bool) for v in given.values()):
            raise CalibrateError(f"{p}: [{key}] offsets: give true/false for each of the offsets "
                                 f"{', '.join(f'{v:g}' for v in want)}")
        targets.append(StrategyTarget(key, per_offset=tuple(given[v] for v in want)))
    if not targets:
        raise CalibrateError(f"{p}: no strategy targets ([fa] climbed_offsets = 9, ...)")
    return OutcomeTarget(str(p), tuple(float(v) for v in offsets), tuple(seeds), tuple(targets))



def grid_configs(space: CalibrationSpace, target: OutcomeTarget, values: dict[str, Any]) -> list[TrialConfig]:
    """The trials of one candidate: every strategy x offset x seed on the candidate model."""
    model = space.model(values)
    out = []
    for s in target.strategies:
        for y0 in target.offsets:
            for seed in target.seeds:
                try:
                    out.append(model.with_overrides({"control.strategy": s.strategy, "start.y0_m": y0, "seed": seed}))
                except ConfigError as exc:
                    raise CalibrateError(f"{target.source}: {s.strategy} at y0 = {y0}: {exc}") from None
    return out


def score(target: OutcomeTarget, outcomes: dict[tuple[str, float, int], str]) -> tuple[float, dict[str, Any]]:
    """The value (module docstring) and what each strategy did, from (strategy, y0, seed)
    -> analyze's outcome."""
    value, detail = 0.0, {}
    n = len(target.offsets)
    for s in target.strategies:
        climbed_at = []
        trials = 0
        wins = 0
        for y0 in target.offsets:
            results = [outcomes.get((s.strategy, round(y0, 6), seed), "none") for seed in target.seeds]
            k = sum(r == "climbed" for r in results)
            wins += k
            trials += len(results)
            climbed_at.append(k > len(results) / 2)
        rate = wins / trials if trials else 0.0
        if s.climbed_offsets is not None:
            miss = abs(sum(climbed_at) - s.climbed_offsets)
            share = s.climbed_offsets / n
        else:
            miss = sum(a != b for a, b in zip(climbed_at, s.per_offset or ()))
            share = sum(s.per_offset or ()) / n
        value += miss + 0.25 * abs(rate - share)
        detail[s.strategy] = {"climbed_offsets": sum(climbed_at), "of": n, "climbed_at": climbed_at,
                              "climb_rate": rate, "misses": miss}
    return value, detail


def outcome_objective(space: CalibrationSpace, target: OutcomeTarget, out: Path, backend: Any
                      ) -> Callable[[list[dict[str, Any]], Callable[[Any], None]], list[ObjectiveResult]]:
    """The batch objective of an outcome search (`climb.calibrate.study.run_search`)."""
    from climb.analyze.batch import analyze_paths
    from climb.sweep.experiment import Experiment
    from climb.sweep.jobs import finished_trial_file
    from climb.sweep.runner import run_sweep

    runs = out / RUNS

    def objective(cands: list[dict[str, Any]], on_trial: Callable[[Any], None]) -> list[ObjectiveResult]:
        import io

        per = [grid_configs(space, target, c) for c in cands]
        configs = tuple({cfg.trial_id: cfg for row in per for cfg in row}.values())
        exp = Experiment(name=f"calibrate {space.name}", source=space.source, base=space.base, grids=(),
                         configs=configs)
        try:
            outcome = run_sweep(exp, runs, backend, progress_stream=io.StringIO(), tty=False, on_result=on_trial)
        except SweepError as exc:
            raise CalibrateError(str(exc)) from None
        failed = {r.trial_id: r.error for r in outcome.failed}
        results = []
        for cand, row in zip(cands, per):
            bad = [c for c in row if c.trial_id in failed]
            if bad:
                results.append(ObjectiveResult(math.inf, error=f"{bad[0].file_stem}: {failed[bad[0].trial_id]}"))
                continue
            paths = [finished_trial_file(c, runs) for c in row]
            if any(p is None for p in paths):
                results.append(ObjectiveResult(math.inf, error="a trial was not recorded"))
                continue
            frame = analyze_paths([p for p in paths if p is not None], workers=1)
            by_id = {r["trial_id"]: r for r in frame.iter_rows(named=True)}
            outcomes: dict[tuple[str, float, int], str] = {}
            modes: Counter[str] = Counter()
            for c in row:
                r = by_id.get(c.trial_id, {})
                outcomes[(c.control.strategy, round(c.start.y0_m, 6), c.seed)] = r.get("outcome") or "none"
                modes[f"{c.control.strategy}: {r.get('outcome') or 'none'}"
                      + (f" ({r['failure_mode']})" if r.get("failure_mode") else "")] += 1
            value, detail = score(target, outcomes)
            results.append(ObjectiveResult(value, {"outcomes": detail, "modes": dict(modes)},
                                           keep=[p for p in paths if p is not None]))
        return results
    return objective
