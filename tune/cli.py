"""``climb tune TUNING.toml``: search a strategy family on randomized worlds (docs/tuning.md).

Output folder layout (``--out DIR``, default ``data/tune/NAME``)::

    DIR/study.db                     the optuna study (RDB storage, SQLite): resumable,
                                     optuna-dashboard sqlite:///DIR/study.db
    DIR/tune.json                    what was asked: the tuning file, its fingerprint, stages
    DIR/candidates/NNNN/strategy.py  candidate NNNN (optuna's trial number): the family with
                                     its parameters fixed, an ordinary strategy file
    DIR/candidates/NNNN/runs/*.mcap  its recordings (kept: analyse and replay any of them)
    DIR/candidates/NNNN/result.json  its parameters, score and every trial's outcome
    DIR/report.md, DIR/figures/      the report: best parameters, history, importances,
                                     the best candidate's failure modes
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from climb.cliargs import HelpFormatter, examples
from climb.errors import SweepError, TuneError


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "tune", help="search a strategy family with optuna on randomized worlds",
        formatter_class=HelpFormatter,
        description="Search the strategy family of a tuning file (its parameters' ranges, its "
                    "worlds in every engine, its objective: the climb rate, ties broken by the "
                    "time to climb) with optuna (TPE, or CMA-ES), every candidate evaluated on "
                    "the worlds by the sweep's backends, the first worlds first and pruned when "
                    "clearly worse. The study is one SQLite file in the output folder: "
                    "--resume continues it after Ctrl-C or a crash, and `optuna-dashboard "
                    "sqlite:///OUT/study.db` shows it. Writes OUT/report.md at the end.",
        epilog=examples(
            "climb tune data/experiments/tune-smoke.toml                  # a small study, about a minute",
            "climb tune data/experiments/tune.toml --trials 200 --workers 2",
            "climb tune data/experiments/tune.toml --resume --trials 300  # continue it, a larger budget",
            "climb tune data/experiments/tune.toml --samples 3 --engines pybullet --dry-run  # a smaller study"))
    p.add_argument("tuning", type=Path, help="tuning file (TOML; docs/tuning.md, 'The tuning file')")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder (default: data/tune/NAME, NAME from the tuning file; "
                        "with --samples/--engines data/tune/NAME-samplesN-ENGINES)")
    p.add_argument("--trials", type=int, default=None, metavar="N",
                   help="budget: candidates in the study in all, finished or pruned (default: "
                        "[study] trials of the file; on --resume the study's own budget)")
    p.add_argument("--resume", action="store_true",
                   help="continue the study in --out (an interrupted candidate first)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local worker processes per candidate (default: one per CPU)")
    p.add_argument("--ray", metavar="ADDRESS", default=None,
                   help="run the trials on an existing Ray cluster: 'auto' or HOST:PORT")
    p.add_argument("--samples", type=int, default=None, metavar="N",
                   help="only the first N of the file's [random] worlds (as climb sweep "
                        "--samples; pruning stages at N or more fall away): a small, quick study")
    p.add_argument("--engines", default=None, metavar="E1,E2",
                   help="run the worlds in these engines only (pybullet, mujoco, ode; "
                        "comma-separated; default: the file's [grid] physics.engine)")
    p.add_argument("--dry-run", action="store_true",
                   help="validate the tuning file, print the search space and the trials per "
                        "candidate, run nothing")
    p.set_defaults(func=cmd_tune)


def _engines(args: argparse.Namespace) -> tuple[str, ...] | None:
    if args.engines is None:
        return None
    return tuple(e.strip() for e in args.engines.split(",") if e.strip())


def _out(args: argparse.Namespace, name: str) -> Path:
    """--out, else data/tune/NAME (a smaller study of the file gets its own folder: another
    study, which the full one's folder would refuse)."""
    if args.out is not None:
        return args.out
    if args.samples is not None:
        name += f"-samples{args.samples}"
    if args.engines is not None:
        name += "-" + "-".join(_engines(args) or ())
    return Path("data/tune") / name


def _space_lines(spec) -> list[str]:
    from climb.tune.report import _range

    lines = [f"{spec.source}: study {spec.name!r}, family {spec.family}, {spec.sampler} sampler, "
             f"{spec.pruner} pruner, budget {spec.trials} candidates",
             f"  per candidate: {spec.samples} worlds x {spec.trials_per_world} = "
             f"{spec.samples * spec.trials_per_world} trials of {spec.duration_s:g} s, stages "
             f"{', '.join(map(str, spec.stages))} worlds"]
    if spec.race is not None:
        looks = spec.race.looks(spec.samples)
        lines.append(f"  [stop]: raced against the incumbent after "
                     f"{', '.join(map(str, looks)) or 'no'} worlds (alpha {spec.race.alpha:g}, "
                     f"margin {spec.race.margin:g})")
    lines += [f"  {p.name}: {_range(p)}" for p in spec.params]
    lines += [f"  {k} = {v!r} (fixed)" for k, v in spec.fixed.items()]
    return lines


def cmd_tune(args: argparse.Namespace) -> int:
    from climb.tune.spec import load_tuning

    t0 = time.monotonic()
    if args.trials is not None and args.trials < 1:
        raise TuneError(f"--trials {args.trials}: must be >= 1")
    spec = load_tuning(args.tuning, samples=args.samples, engines=_engines(args))
    out = _out(args, spec.name)
    if args.dry_run:
        print("\n".join(_space_lines(spec)))
        return 0
    if out.exists() and not out.is_dir():
        raise TuneError(f"--out {out}: exists and is not a folder")
    from climb.sweep.cli import make_backend
    from climb.tune.report import write_report
    from climb.tune.study import run_study

    backend = make_backend(args)
    try:
        outcome = run_study(spec, out, backend, budget=args.trials, resume=args.resume)
    except SweepError as exc:
        raise TuneError(str(exc)) from None
    finally:
        close = getattr(backend, "close", None)
        if close:
            close()
    report = write_report(spec, out, outcome.study)
    print(f"report: {report}")
    print(f"climb tune: {outcome.new} candidates this run, {len(outcome.study.trials)} in the "
          f"study, {time.monotonic() - t0:.1f} s wall time; dashboard: optuna-dashboard "
          f"sqlite:///{out / 'study.db'}")
    return 1 if outcome.failed else 0
