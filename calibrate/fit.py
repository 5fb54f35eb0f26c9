"""Fitting trajectories: the objective a search minimises, the base model's error, held-out
recordings, and the files a calibration leaves (calibrated.toml, result.json).

The value of a candidate is the residual's RMS over every recording
(`climb.calibrate.residual`); each recording is re-simulated under it
(`climb.calibrate.simulate`). ``OUT/result.json`` holds ``best`` (field -> value),
``interval`` (field -> [lo, hi]) with ``interval_method``, ``error`` (the RMS before, with
the base model, and after, with the best; per recording too), ``holdout`` (the same for the
held-out recordings, when given), ``identifiability`` and what was run. ``OUT/calibrated.toml``
is a config file (``--config``) of the base model with the best values.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Callable

from climb.calibrate.data import Recording
from climb.calibrate.simulate import Evaluation, evaluate
from climb.calibrate.space import CalibrationSpace
from climb.calibrate.study import RUNS, ObjectiveResult
from climb.config import TrialConfig
from climb.config.catalog import format_value
from climb.errors import CalibrateError
from climb.outfiles import write_text


def trajectory_objective(space: CalibrationSpace, data: list[Recording], out: Path, backend: Any
                         ) -> Callable[[list[dict[str, Any]], Callable[[Any], None]], list[ObjectiveResult]]:
    """The batch objective of a trajectory calibration (`climb.calibrate.study.run_search`)."""
    runs = out / RUNS

    def objective(cands: list[dict[str, Any]], on_trial: Callable[[Any], None]) -> list[ObjectiveResult]:
        return [result_of(ev) for ev in evaluate(space, data, cands, runs, backend, on_result=on_trial)]
    return objective


def result_of(ev: Evaluation) -> ObjectiveResult:
    if ev.error:
        return ObjectiveResult(math.inf, error=ev.error, keep=ev.paths)
    pairs = ev.sse()
    return ObjectiveResult(ev.rms_m, {"rms_m": ev.per_recording_rms_m, "sse": [s for s, _ in pairs],
                                      "n": [n for _, n in pairs]}, keep=list(ev.paths))


def error_doc(ev: Evaluation, data: list[Recording]) -> dict[str, Any]:
    """The RMS of one evaluation, in all and per recording (result.json's ``error``)."""
    if ev.error:
        return {"rms_m": None, "error": ev.error}
    return {"rms_m": ev.rms_m, "per_recording_m": dict(zip((r.label for r in data), ev.per_recording_rms_m)),
            "resimulations": [str(p) for p in ev.paths]}


def calibrated_toml(space: CalibrationSpace, best: dict[str, Any], header: str) -> str:
    """A config file of the base model with `best` set: every fitted field and every field
    that differs from climb's defaults, section by section (usable as ``--config``; the
    start, seed and strategy are left out: they are the trial's, not the model's)."""
    model = space.model(best)
    d, default = model.to_dict(), TrialConfig().to_dict()
    top = [f"{k} = {format_value(v)}" for k, v in d.items()
           if not isinstance(v, (dict, list)) and v != default.get(k) and k not in ("seed",)]
    lines = [f"# {line}" for line in header.splitlines()] + [""]
    lines += top + ([""] if top else [])
    fitted = set(best)
    for section, values in d.items():
        if not isinstance(values, dict):
            continue
        changed = {k: v for k, v in values.items() if (v != default[section].get(k) or f"{section}.{k}" in fitted)
                   and not (section == "control" and k == "strategy")}
        if section == "start":
            changed = {}
        if changed:
            lines.append(f"[{section}]")
            lines += [f"{k} = {format_value(v)}" for k, v in changed.items()]
            lines.append("")
    for ob in d.get("obstacles") or []:
        lines.append("[[obstacles]]")
        lines += [f"{k} = {format_value(v)}" for k, v in ob.items() if v is not None]
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def write_calibrated(out: Path, space: CalibrationSpace, best: dict[str, Any], header: str) -> Path:
    path = out / "calibrated.toml"
    text = calibrated_toml(space, best, header)
    try:  # it must load as a config: one line otherwise, never a file that does not
        from climb.config import load_config

        tmp = out / ".calibrated-check.toml"
        tmp.write_text(text)
        try:
            load_config(tmp)
        finally:
            tmp.unlink()
    except Exception as exc:  # pragma: no cover - guards the writer
        raise CalibrateError(f"{path}: the calibrated config does not load ({exc})") from None
    write_text(path, text, what="the calibrated config", error=CalibrateError)
    return path


def evaluate_one(space: CalibrationSpace, data: list[Recording], values: dict[str, Any], runs: Path,
                 backend: Any) -> Evaluation:
    return evaluate(space, data, [values], runs, backend)[0]
