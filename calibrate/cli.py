"""``climb calibrate DATA... --space SPACE.toml``: fit the model's unknowns to recordings
(docs/calibration.md), or, with ``--target-outcomes``, search for a model that gives an
outcome table (the paper's Fig. 9).

Output folder (``--out``, default ``data/calibrate/NAME``)::

    OUT/study.db          the optuna study (resumable: --resume; optuna-dashboard sqlite:///OUT/study.db)
    OUT/result.json       best (field -> value), interval (field -> [lo, hi]) and its method,
                          error (RMS before/after, per recording), holdout, identifiability
    OUT/calibrated.toml   the base model with the best values: a config file (--config)
    OUT/report.md, report.html, figures/   the report
    OUT/runs/*.mcap       the re-simulations of the base model and of the best candidate
    OUT/data/             a ROS 2 bag's commands, as the playback strategy reads them
"""

from __future__ import annotations

import argparse
import hashlib
import json
import time
from pathlib import Path
from typing import Any

from climb.cliargs import HelpFormatter, add_config_option, add_set_option, examples, parse_set
from climb.errors import CalibrateError, ClimbError

METHODS = ("optuna", "lsq")


def add_parser(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "calibrate", help="fit the model's unknowns to recordings (or to an outcome table)",
        formatter_class=HelpFormatter,
        description="Re-simulate each recording from its recorded start with its recorded track "
                    "commands replayed open loop (the strategy replay:FILE.mcap) under candidate "
                    "values of the space file's fields, and search for the values whose robot and "
                    "sphere trajectories match the recordings best (optuna TPE or CMA-ES, or "
                    "mujoco.minimize's least squares). With --target-outcomes, search instead for a "
                    "model in which the strategies climb at the offsets an outcome table gives. "
                    "Writes OUT/result.json, OUT/calibrated.toml (a --config file), OUT/report.md "
                    "and report.html; the study is OUT/study.db (--resume continues it).",
        epilog=examples(
            "climb calibrate data/runs --space data/experiments/calibrate-recovery-space.toml --engine mujoco",
            "climb calibrate data/runs --space SPACE.toml --method lsq --trials 8 --workers 1",
            "climb calibrate data/samples/ros2 --ros2-map data/samples/ros2/fa_y-0.1425_s1_c3cb9fd32d1f/climb_map.toml --space SPACE.toml",
            "climb calibrate --target-outcomes paper --space data/experiments/calibrate-paper-outcomes-pybullet.toml",
            "climb calibrate data/runs --space SPACE.toml --resume --trials 80   # continue, a larger budget"))
    p.add_argument("data", nargs="*", type=Path, metavar="DATA",
                   help="recordings (.mcap), folders of them, or ROS 2 bags (with --ros2-map)")
    p.add_argument("--space", type=Path, required=True, metavar="SPACE.toml",
                   help="the space file: [base] (fixed fields), [space] (fitted fields and ranges), "
                        "[objective] (docs/calibration.md)")
    p.add_argument("--engine", default=None, help="the model's engine: pybullet, mujoco or ode "
                                                  "(default: [base] physics.engine, else pybullet)")
    p.add_argument("--method", choices=METHODS, default="optuna",
                   help="optuna (TPE or CMA-ES, every engine) or lsq (mujoco.minimize's least squares "
                        "on the residual vector; continuous fields only)")
    p.add_argument("--sampler", choices=("tpe", "cmaes"), default="tpe", help="optuna's sampler")
    p.add_argument("--trials", type=int, default=None, metavar="N",
                   help="optuna: candidates in the study in all (default 40; --resume: raise it to go "
                        "on); lsq: iterations (default 10)")
    p.add_argument("--batch", type=int, default=None, metavar="N",
                   help="candidates evaluated together, their re-simulations in one sweep "
                        "(default: the number of workers)")
    p.add_argument("--seed", type=int, default=0, help="the sampler's seed")
    p.add_argument("--fd-step", type=float, default=0.02, metavar="U",
                   help="lsq: finite-difference step, as a share of each field's range")
    p.add_argument("--start-from", type=Path, default=None, metavar="RESULT.json",
                   help="lsq: start from another calibration's best values (an optuna search's "
                        "result.json: a global search polished by least squares; default: the base model)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local worker processes (default: one per CPU; 1 runs in this process)")
    p.add_argument("--ray", metavar="ADDRESS", default=None,
                   help="run the re-simulations on a Ray cluster: 'auto' or HOST:PORT")
    p.add_argument("--ros2-map", type=Path, default=None, metavar="MAP",
                   help="the bag map (docs/ros2.md): DATA may then hold ROS 2 bags")
    p.add_argument("--holdout", type=Path, nargs="+", default=[], metavar="PATH",
                   help="recordings to predict, not fit: their error before and after is reported")
    p.add_argument("--target-outcomes", default=None, metavar="paper|FILE.toml",
                   help="fit an outcome table instead of trajectories: 'paper' (Fig. 9: fa at 9/9 "
                        "offsets, baseline at 3/9) or a TOML table (docs/calibration.md)")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: data/calibrate/NAME)")
    p.add_argument("--resume", action="store_true", help="continue the study in --out")
    p.add_argument("--keep-runs", action="store_true",
                   help="keep every candidate's re-simulations (default: the base model's and the best's)")
    p.add_argument("--dry-run", action="store_true",
                   help="validate the space file and the data, print what would run, run nothing")
    add_config_option(p)
    add_set_option(p)
    p.set_defaults(func=cmd_calibrate)


def _backend(args: argparse.Namespace) -> Any:
    if args.workers == 1 and not args.ray:
        from climb.calibrate.simulate import InlineBackend

        return InlineBackend()
    from climb.errors import SweepError
    from climb.sweep.cli import make_backend

    try:
        return make_backend(args)
    except SweepError as exc:
        raise CalibrateError(str(exc)) from None


def _space(args: argparse.Namespace) -> Any:
    from climb.calibrate.space import load_space
    from climb.config import load_config

    config = None
    if args.config is not None:
        try:
            config = load_config(args.config)
        except ClimbError as exc:
            raise CalibrateError(str(exc)) from None
    try:
        sets = parse_set(args.set)
    except ClimbError as exc:
        raise CalibrateError(str(exc)) from None
    return load_space(args.space, overrides=sets, config=config, engine=args.engine)


def _fingerprint(space: Any, data: list[Any], extra: str) -> str:
    from climb.strategies.replay import read_track

    parts = [space.fingerprint(), extra]
    for rec in data:
        parts.append(f"{rec.label}:{read_track(rec.replay_file).sha256}:{json.dumps(rec.start, sort_keys=True)}")
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16]


def _start_from(args: argparse.Namespace, space: Any) -> dict[str, Any] | None:
    """--start-from RESULT.json: its ``best`` values of this space's fields."""
    if args.start_from is None:
        return None
    try:
        best = json.loads(args.start_from.read_text())["best"]
    except (OSError, ValueError, KeyError, TypeError):
        raise CalibrateError(f"--start-from {args.start_from}: not a calibration's result.json "
                             "(it holds no \"best\" values)") from None
    missing = [f.path for f in space.fields if f.path not in best]
    if missing:
        raise CalibrateError(f"--start-from {args.start_from}: has no value for {', '.join(missing)}")
    return {f.path: best[f.path] for f in space.fields}


def cmd_calibrate(args: argparse.Namespace) -> int:
    t0 = time.monotonic()
    if args.trials is not None and args.trials < 1:
        raise CalibrateError(f"--trials {args.trials}: must be >= 1")
    if args.batch is not None and args.batch < 1:
        raise CalibrateError(f"--batch {args.batch}: must be >= 1")
    if not 0 < args.fd_step < 0.5:
        raise CalibrateError(f"--fd-step {args.fd_step}: give a share of the range in (0, 0.5)")
    space = _space(args)
    out = args.out or Path("data/calibrate") / space.name
    if args.start_from is not None and args.method != "lsq":
        raise CalibrateError("--start-from is for --method lsq (optuna starts from the base model)")
    if args.target_outcomes is not None:
        if args.data:
            raise CalibrateError("--target-outcomes fits an outcome table: give no DATA (the trials are "
                                 "the table's strategies and offsets)")
        if args.method != "optuna":
            raise CalibrateError("--target-outcomes: the outcomes are counts, not smooth: use --method optuna")
        return _outcomes(args, space, out, t0)
    if not args.data:
        raise CalibrateError("give DATA: recordings, folders of them, or ROS 2 bags with --ros2-map "
                             "(or --target-outcomes)")
    return _trajectories(args, space, out, t0)


def _trajectories(args: argparse.Namespace, space: Any, out: Path, t0: float) -> int:
    from climb.calibrate.data import load_data

    width, length = space.base.robot.width_m, space.base.robot.length_m
    with_contacts = space.objective.contact_weight_m > 0
    data = load_data(args.data, ros2_map=args.ros2_map, out_dir=out, width_m=width, length_m=length,
                     with_contacts=with_contacts)
    holdout = (load_data(args.holdout, ros2_map=args.ros2_map, out_dir=out, width_m=width, length_m=length,
                         with_contacts=with_contacts) if args.holdout else [])
    from climb.calibrate.simulate import sim_config

    base_values = space.base_values()
    for rec in data + holdout:
        sim_config(space, rec, base_values)  # a start or command the model refuses: one line now
        from climb.strategies.replay import read_track

        track = read_track(rec.replay_file)
        limit = space.base.control.omega_rad_s
        if track.max_abs_rad_s > limit * (1 + 1e-9):
            raise CalibrateError(f"{rec.source}: its commands reach {track.max_abs_rad_s:g} rad/s, more than "
                                 f"the model's control.omega_rad_s = {limit:g}: set it in [base]")
    budget = args.trials or (10 if args.method == "lsq" else 40)
    if args.dry_run:
        print(f"{space.source}: calibration {space.name!r} in {space.engine}, {args.method}"
              f"{' (' + args.sampler + ')' if args.method == 'optuna' else ''}, "
              f"{budget} {'iterations' if args.method == 'lsq' else 'candidates'}")
        for f in space.fields:
            print(f"  {f.path}: {f.text()} (base model: {base_values[f.path]!r})")
        for rec in data:
            print(f"  data {rec.label} ({rec.kind}, {rec.duration_s:.2f} s): re-simulated for "
                  f"{min(space.objective.horizon_s, rec.duration_s):g} s" + "".join(f"; {n}" for n in rec.notes))
        for rec in holdout:
            print(f"  held out {rec.label} ({rec.kind}, {rec.duration_s:.2f} s)")
        return 0
    from climb.calibrate.fit import error_doc, evaluate_one, trajectory_objective, write_calibrated
    from climb.calibrate.intervals import (bootstrap_intervals, candidates_of, gauss_newton_intervals,
                                           identifiability, near_optimal_ranges)
    from climb.calibrate.study import RUNS, run_search, write_json
    from climb.locks import FolderLock

    backend = _backend(args)
    fingerprint = _fingerprint(space, data, args.method)
    attrs = {"source": space.source, "engine": space.engine, "data": [r.label for r in data],
             "method": args.method}
    try:
        with FolderLock(out, what="climb calibrate"):
            for note in (n for rec in data + holdout for n in rec.notes):
                print(f"note: {note}", flush=True)
            reference = evaluate_one(space, data, base_values, out / RUNS, backend)
            if reference.error:
                raise CalibrateError(f"the base model's re-simulation failed: {reference.error}")
            keep = list(reference.paths)
            failed: list[str] = []
            lsq = None
            if args.method == "lsq":
                from climb.calibrate.lsq import run_lsq

                lsq = run_lsq(space, data, out, backend, max_iter=budget, fingerprint=fingerprint, attrs=attrs,
                              resume=args.resume, fd_step=args.fd_step, x0=_start_from(args, space))
                study, best_values = lsq.study, lsq.x
            else:
                batch = args.batch or max(1, backend.workers)
                res = run_search(space, trajectory_objective(space, data, out, backend), out, budget=budget,
                                 fingerprint=fingerprint, attrs=attrs, sampler=args.sampler, seed=args.seed,
                                 batch=batch, resume=args.resume, first=base_values, keep_runs=args.keep_runs,
                                 keep_always=keep, per_candidate=len(data))
                study, failed = res.study, res.failed
                try:
                    best_values = dict(study.best_trial.params)
                except ValueError:
                    raise CalibrateError("no candidate could be evaluated: " + "; ".join(failed[:3])) from None
            best = evaluate_one(space, data, best_values, out / RUNS, backend)
            cands = candidates_of(study)
            if lsq is not None and lsq.jacobian is not None and lsq.residual is not None:
                intervals = gauss_newton_intervals(lsq.jacobian, lsq.residual, lsq.x_unit, list(space.fields))
                method = ("gauss_newton: the linearised 95 % interval from the Jacobian at the optimum "
                          "(as mujoco.sysid.calculate_intervals; optimistic for correlated residuals)")
            else:
                boot = bootstrap_intervals(cands, space, seed=args.seed)
                if boot is not None:
                    intervals = boot
                    method = (f"paired bootstrap over the {len(data)} recordings: the range of the candidates "
                              f"(of {len(cands)} evaluated) whose mean-square excess over the best has a "
                              "one-sided 95 % lower bound <= 0 (2000 resamples)")
                else:
                    intervals = near_optimal_ranges(cands, space)
                    method = ("near-optimal range: the candidates within 10 % of the best RMS (not a "
                              "confidence interval: a bootstrap over recordings needs at least 3)")
            ident = identifiability(space, cands, intervals)
            result: dict[str, Any] = {
                "best": best_values, "base": base_values,
                "interval": {k: list(v) for k, v in intervals.items()}, "interval_method": method,
                "error": {"before": error_doc(reference, data), "after": error_doc(best, data)},
                "identifiability": {i.path: {"identifiable": i.identifiable, "width_fraction": i.width_fraction,
                                             "rise": i.rise, "note": i.note} for i in ident},
                "method": args.method + (f" ({args.sampler})" if args.method == "optuna" else ""),
                "candidates": len(cands), "engine": space.engine, "space": space.source,
                "data": [{"label": r.label, "source": str(r.source), "kind": r.kind, "engine": r.engine,
                          "duration_s": r.duration_s} for r in data],
                "objective": {k: getattr(space.objective, k) for k in type(space.objective).__dataclass_fields__},
                "study": str(out / "study.db")}
            if holdout:
                hb = evaluate_one(space, holdout, base_values, out / "holdout" / RUNS, backend)
                ha = evaluate_one(space, holdout, best_values, out / "holdout" / RUNS, backend)
                result["holdout"] = {"before": error_doc(hb, holdout), "after": error_doc(ha, holdout)}
            result["wall_s"] = time.monotonic() - t0
            write_json(out / "result.json", result)
            header = (f"climb calibrate: {space.name} ({space.source}), {space.engine}, {result['method']}\n"
                      f"fitted to {', '.join(r.label for r in data)}; RMS {result['error']['before']['rms_m']:.5g} m "
                      f"-> {result['error']['after']['rms_m']:.5g} m")
            write_calibrated(out, space, best_values, header)
            from climb.calibrate.data import track_of_file
            from climb.calibrate.report import build_trajectory_report, write_report

            tracks = {}
            for i, rec in enumerate(data):
                b = track_of_file(reference.paths[i]) if i < len(reference.paths) else None
                a = track_of_file(best.paths[i]) if i < len(best.paths) else None
                tracks[rec.label] = (rec.track, b, a)
            report = write_report(build_trajectory_report(space, result, cands, tracks), out)
    finally:
        close = getattr(backend, "close", None)
        if close:
            close()
    before, after = result["error"]["before"]["rms_m"], result["error"]["after"]["rms_m"]
    print("best: " + ", ".join(f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}"
                               for k, v in best_values.items()))
    print(f"error: RMS {before:.5g} m (base model) -> {after:.5g} m (calibrated)")
    if holdout:
        print(f"held out: RMS {result['holdout']['before']['rms_m']:.5g} m -> {result['holdout']['after']['rms_m']:.5g} m")
    print(f"report: {report}")
    print(f"climb calibrate: {len(cands)} candidates, {time.monotonic() - t0:.1f} s wall time; "
          f"{out / 'result.json'}, {out / 'calibrated.toml'}")
    return 1 if failed else 0


def _outcomes(args: argparse.Namespace, space: Any, out: Path, t0: float) -> int:
    from climb.calibrate.outcomes import grid_configs, load_target, outcome_objective

    target = load_target(args.target_outcomes)
    base_values = space.base_values()
    grid_configs(space, target, base_values)
    budget = args.trials or 40
    if args.dry_run:
        print(f"{space.source}: outcome search {space.name!r} in {space.engine}, {args.sampler}, {budget} "
              f"candidates x {target.trials_per_candidate} trials ({target.text()})")
        for f in space.fields:
            print(f"  {f.path}: {f.text()} (base model: {base_values[f.path]!r})")
        return 0
    from climb.calibrate.fit import write_calibrated
    from climb.calibrate.intervals import candidates_of
    from climb.calibrate.report import build_outcome_report, write_report
    from climb.calibrate.study import run_search, write_json
    from climb.locks import FolderLock

    backend = _backend(args)
    fingerprint = hashlib.sha256(f"{space.fingerprint()}\n{target}".encode()).hexdigest()[:16]
    try:
        with FolderLock(out, what="climb calibrate"):
            batch = args.batch or max(1, backend.workers // 2)
            res = run_search(space, outcome_objective(space, target, out, backend), out, budget=budget,
                             fingerprint=fingerprint, attrs={"source": space.source, "target": target.source,
                                                             "engine": space.engine},
                             sampler=args.sampler, seed=args.seed, batch=batch, resume=args.resume,
                             first=base_values, keep_runs=args.keep_runs,
                             per_candidate=target.trials_per_candidate, what="trials")
            study = res.study
            try:
                bt = study.best_trial
            except ValueError:
                raise CalibrateError("no candidate could be evaluated: " + "; ".join(res.failed[:3])) from None
            cands = candidates_of(study)
            base_trial = next((t for t in study.get_trials(deepcopy=False)
                               if t.user_attrs.get("note") == "the base model" and t.value is not None), None)
            best_out = bt.user_attrs.get("outcomes", {})
            hit = bt.value < 0.25 + 1e-9 and all(d["misses"] == 0 for d in best_out.values())
            parts = [f"{s} {d['climbed_offsets']}/{d['of']}" for s, d in best_out.items()]
            verdict = ((f"Found a model that gives the target ({target.text()}): " if hit else
                        f"No model of the {len(cands)} searched gives the target ({target.text()}); the "
                        "closest: ") + ", ".join(parts) + f" offsets climbed (value {bt.value:.3f}).")
            result: dict[str, Any] = {
                "best": dict(bt.params), "base": base_values, "best_outcomes": best_out,
                "best_modes": bt.user_attrs.get("modes", {}), "value": bt.value, "hit": hit,
                "base_outcomes": base_trial.user_attrs.get("outcomes") if base_trial else None,
                "verdict": verdict, "method": f"optuna ({args.sampler})", "candidates": len(cands),
                "trials_per_candidate": target.trials_per_candidate, "engine": space.engine,
                "target": {"source": target.source, "text": target.text(), "offsets": list(target.offsets),
                           "seeds": list(target.seeds)},
                "interval": {}, "interval_method": "none (an outcome table has no error model)",
                "study": str(out / "study.db"), "wall_s": time.monotonic() - t0,
                "runs": bt.user_attrs.get("runs", [])}
            write_json(out / "result.json", result)
            write_calibrated(out, space, dict(bt.params), f"climb calibrate --target-outcomes {args.target_outcomes}: "
                             f"{space.name}\n{verdict}")
            report = write_report(build_outcome_report(space, result, cands), out)
    finally:
        close = getattr(backend, "close", None)
        if close:
            close()
    print(verdict)
    print(f"report: {report}")
    print(f"climb calibrate: {len(cands)} candidates, {time.monotonic() - t0:.1f} s wall time")
    return 1 if res.failed else 0


__all__ = ["add_parser", "cmd_calibrate"]
