"""The least-squares search: `mujoco.minimize.least_squares` on the residual vector.

``climb calibrate ... --method lsq``: MuJoCo's Gauss–Newton / Levenberg–Marquardt solver
with box bounds (the optimiser `mujoco.sysid` runs) on the same residual as the optuna
search (`climb.calibrate.residual`), the fields in unit coordinates ([low, high] -> [0, 1],
the logarithm for loguniform ones), the Jacobian by finite differences of ``--fd-step``
(default 0.02 of each range). The columns of a finite-difference Jacobian are evaluated
together: one sweep of (fields + 1) x recordings re-simulations on the backend. Every
evaluation is also a trial of ``OUT/study.db`` (the landscape of the report, and a resume:
a point already evaluated is read back, so a resumed search replays its path for free).
The 95 % intervals are Gauss–Newton's (`climb.calibrate.intervals.gauss_newton_intervals`).

Why not `mujoco.sysid` itself: its rollout (``sysid_rollout``) steps a compiled MjModel
with recorded control signals and changes the model through an MjSpec, while our model is
generated as MJCF from the config (each fitted field changes that text, e.g. the friction
of 60 contact pairs at once) and our belts are driven from Python every physics step (the
drive targets, the lug teleport and taper: record/mujoco_world.py). Its ``CustomRolloutFn``
hook would take our own rollout, i.e. this episode, and what is left of sysid is this
optimiser and the interval formula, used here directly (sysid also needs its extra,
absl-py and scipy, which climb does not install). It works in every engine, because only
the residual touches the engine. docs/calibration.md says where it converges and where
the residual is too rough for it.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from climb.calibrate.data import Recording
from climb.calibrate.fit import result_of
from climb.calibrate.simulate import evaluate
from climb.calibrate.space import CalibrationSpace
from climb.calibrate.study import RUNS, distributions, open_study, quiet_optuna
from climb.errors import CalibrateError


@dataclass
class LsqOutcome:
    study: Any
    x: dict[str, Any]
    jacobian: np.ndarray | None
    residual: np.ndarray | None
    x_unit: np.ndarray
    iterations: int
    evaluations: int = 0
    new: int = 0
    log: list[str] = field(default_factory=list)


def run_lsq(space: CalibrationSpace, data: list[Recording], out: Path, backend: Any, *, max_iter: int,
            fingerprint: str, attrs: dict[str, Any], resume: bool = False, fd_step: float = 0.02,
            x0: dict[str, Any] | None = None, progress_stream: TextIO | None = None) -> LsqOutcome:
    """Minimise the residual's sum of squares from `x0` (default: the base model, clipped
    into the ranges); see the module docstring."""
    import sys

    import mujoco.minimize as mm

    if any(not f.continuous for f in space.fields):
        bad = next(f.path for f in space.fields if not f.continuous)
        raise CalibrateError(f"--method lsq: {bad} is a choice field; least squares needs continuous "
                             "fields (use --method optuna, or give it a range)")
    optuna = quiet_optuna()
    stream = progress_stream or sys.stderr
    study = open_study(space.name, out, fingerprint, resume, optuna.samplers.RandomSampler(seed=0),
                       {**attrs, "method": "lsq"})
    dists = distributions(space)
    fields = list(space.fields)
    cache: dict[tuple[float, ...], tuple[np.ndarray, float]] = {}
    n_res = None
    for t in study.get_trials(deepcopy=False):
        if t.value is not None and "residual" in t.user_attrs:
            key = tuple(round(f.to_unit(t.params[f.path]), 12) for f in fields)
            cache[key] = (np.array(t.user_attrs["residual"], dtype=float), float(t.value))
    out_doc = LsqOutcome(study, {}, None, None, np.zeros(len(fields)), 0)

    def values_of(u: np.ndarray) -> dict[str, Any]:
        return {f.path: f.from_unit(float(u[j])) for j, f in enumerate(fields)}

    def residual(x: np.ndarray) -> np.ndarray:
        nonlocal n_res
        cols = x.reshape(len(fields), -1)
        keys = [tuple(round(float(v), 12) for v in cols[:, k]) for k in range(cols.shape[1])]
        todo = [k for k, key in enumerate(keys) if key not in cache]
        if todo:
            cands = [values_of(cols[:, k]) for k in todo]
            evs = evaluate(space, data, cands, out / RUNS, backend)
            for k, cand, ev in zip(todo, cands, evs):
                res = result_of(ev)
                if res.error:
                    raise CalibrateError(f"--method lsq: a re-simulation failed ({res.error})")
                vec = np.concatenate(ev.residuals)
                trial = optuna.trial.create_trial(params=cand, distributions=dists, value=res.value,
                                                  user_attrs={**res.attrs, "residual": vec.tolist(),
                                                              "runs": [str(p) for p in res.keep]})
                study.add_trial(trial)
                cache[keys[k]] = (vec, res.value)
                out_doc.new += 1
        out_doc.evaluations += cols.shape[1]
        vecs = [cache[key][0] for key in keys]
        m = {v.size for v in vecs}
        if len(m) != 1:
            raise CalibrateError("--method lsq: the residual changed length between candidates")
        if n_res is None:
            n_res = m.pop()
        return np.stack(vecs, axis=1)

    start = x0 or space.base_values()
    u0 = np.array([f.to_unit(min(max(float(start[f.path]), f.low), f.high)) for f in fields])
    lo, hi = np.zeros(len(fields)), np.ones(len(fields))
    buf = io.StringIO()
    x, trace = mm.least_squares(u0, residual, bounds=[lo, hi], eps=fd_step, max_iter=max_iter,
                                verbose=mm.Verbosity.ITER, output=buf)
    out_doc.log = [line for line in buf.getvalue().splitlines() if line.strip()]
    for line in out_doc.log:
        stream.write(f"[lsq] {line}\n")
    xu = np.asarray(x, dtype=float).reshape(-1)
    out_doc.x_unit = xu
    out_doc.x = values_of(xu)
    out_doc.iterations = len(trace)
    jac = getattr(trace[-1], "jacobian", None) if trace else None
    out_doc.jacobian = None if jac is None else np.asarray(jac, dtype=float)
    out_doc.residual = residual(xu.reshape(-1, 1))[:, 0]
    if out_doc.jacobian is None or out_doc.jacobian.shape != (out_doc.residual.size, len(fields)):
        from mujoco.minimize import jacobian_fd

        out_doc.jacobian, _ = jacobian_fd(residual, xu.reshape(-1, 1), out_doc.residual.reshape(-1, 1),
                                          fd_step, 0, [lo.reshape(-1, 1), hi.reshape(-1, 1)])
    if not math.isfinite(float(out_doc.residual @ out_doc.residual)):
        raise CalibrateError("--method lsq: the residual at the optimum is not finite")
    return out_doc
