"""``climb sweep FILE.toml`` and ``climb paper``: record a grid of trials, then analyse it.

Output folder layout (``--out DIR``)::

    DIR/sweep.json        what was asked: experiment name, source, trial ids, backend
    DIR/runs/*.mcap       one recording per trial (NAME = cfg.file_stem; .part while running)
    DIR/trials.parquet    one row per trial (analyze/ columns + every swept field)
    DIR/report.md|.html   the analysis report (paper comparison / heat maps up front)
    DIR/stop.json         with [stop]: the stopping rule's state after every look

Re-running the same command resumes: finished trials are skipped, partial ones redone;
a finished trial made by another strategy source or climb model code (``strategy_sha256``,
``model_sha256`` in its metadata) is stale and re-recorded, unless ``--keep-stale``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from climb.cliargs import HelpFormatter, add_set_option, examples, parse_set
from climb.errors import SweepError
from climb.sweep.experiment import Experiment, load_experiment
from climb.sweep.jobs import DEFAULT_TRIAL_FN


def make_backend(args: argparse.Namespace):
    from climb.sweep.backends import LocalBackend, RayBackend

    if args.ray:
        if args.workers:
            raise SweepError("--workers and --ray exclude each other (Ray schedules by CPUs)")
        return RayBackend(args.ray)
    return LocalBackend(args.workers)


def _add_common(p: argparse.ArgumentParser, out_default: Path | None = None) -> None:
    if out_default is None:
        p.add_argument("--out", type=Path, required=True,
                       help="output folder (created; re-running resumes)")
    else:
        p.add_argument("--out", type=Path, default=out_default,
                       help=f"output folder (created; re-running resumes; default: {out_default})")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local worker processes (default: one per CPU)")
    p.add_argument("--ray", metavar="ADDRESS", default=None,
                   help="run on an existing Ray cluster: 'auto' or HOST:PORT "
                        "(needs pip install climb[ray]; default: local processes)")
    add_set_option(p)  # applied to the base config; a swept field keeps the grid's values
    p.add_argument("--no-analyze", action="store_true", help="record only, skip the analysis")
    p.add_argument("--keep-stale", action="store_true",
                   help="on a resume, keep finished trials made by another strategy source or "
                        "model code as results (default: re-record them, old files kept as "
                        "NAME.mcap.stale)")
    p.add_argument("--trial-fn", default=DEFAULT_TRIAL_FN, help=argparse.SUPPRESS)


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "sweep", help="record and analyse a grid of trials from an experiment file",
        formatter_class=HelpFormatter,
        description="Record every trial of an experiment file (the cartesian product of its "
                    "[grid] lists over [base], or [random] worlds) in parallel, resumably, then "
                    "analyse them; with a [stop] table the worlds run in batches until every "
                    "comparison it names is decided (docs/sweeps.md). --set changes the base "
                    "config; a swept field keeps the grid's values (with a warning naming the "
                    "field).",
        epilog=examples(
            "climb sweep data/experiments/smoke.toml --out data/smoke",
            "climb sweep data/experiments/paper.toml --set physics.engine=mujoco --out data/paper-mujoco",
            "climb sweep my.toml --out data/my --ray auto                  # on a Ray cluster",
            "climb sweep data/experiments/benchmark.toml --samples 40 --dry-run --out data/bench   # list its first 40 worlds' trials"))
    p.add_argument("experiment", type=Path, help="experiment file (TOML; see docs/sweeps.md, 'Experiment files')")
    _add_common(p)
    p.add_argument("--samples", type=int, default=None, metavar="N",
                   help="only the first N of the file's [random] worlds (the same worlds: "
                        "running the whole file later in the same --out keeps their trials)")
    p.add_argument("--dry-run", action="store_true",
                   help="validate the file and list the trials, record nothing")
    p.set_defaults(func=cmd_sweep)

    q = subparsers.add_parser(
        "paper", help="the paper's experiment (54 trials) and its report",
        formatter_class=HelpFormatter,
        description="Record the paper's grid (9 offsets x 3 seeds x {baseline, fa}), analyse "
                    "it and write the report that compares it with the paper's Fig. 9 and "
                    "Fig. 11 (docs/paper.md). Prints the counts next to the paper's and the "
                    "report's path. Re-running resumes.",
        epilog=examples(
            "climb paper                                   # writes data/paper/report.html",
            "climb paper --workers 2 --out data/paper",
            "climb paper --set physics.engine=mujoco --out data/paper-mujoco"))
    _add_common(q, out_default=Path("data/paper"))
    q.set_defaults(func=cmd_paper)


def _write_manifest(experiment: Experiment, out: Path, backend_desc: str) -> None:
    from climb.outfiles import describe_os_error, write_text

    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SweepError(f"--out {out}: cannot create the folder ({describe_os_error(exc)})") from exc
    manifest = {
        "name": experiment.name, "source": experiment.source,
        "description": experiment.description,
        "swept_fields": experiment.swept_fields,
        "base_overrides": experiment.base_overrides,
        "grids": [{k: list(v) for k, v in g.items()} for g in experiment.grids],
        "random": None if experiment.random is None else {
            "samples": experiment.random.samples, "seed": experiment.random.seed,
            "fields": {k: {d.kind: list(d.params), **({"clip": list(d.clip)} if d.clip else {})}
                       for k, d in experiment.random.fields.items()}},
        "backend": backend_desc,
        **({"stop": {"compare": [list(p) for p in experiment.stop.compare],
                     "margin": experiment.stop.margin, "alpha": experiment.stop.alpha,
                     "batch": experiment.stop.batch, "max": experiment.stop.max_worlds}}
           if experiment.stop is not None else {}),
        "trials": [{"trial_id": c.trial_id, "file": _file_name(c, out / "runs"),
                    **({"world": experiment.worlds[c.trial_id]} if experiment.worlds else {})}
                   for c in experiment.configs],
    }
    write_text(out / "sweep.json", json.dumps(manifest, indent=1), what="the sweep manifest",
               error=SweepError)


def _file_name(cfg, runs: Path) -> str:
    """The trial's file: the one already in `runs` (today's name or the one without the
    engine, climb/trialnames.py), else the name a new recording gets."""
    from climb.sweep.jobs import finished_trial_file, trial_file_name

    found = finished_trial_file(cfg, runs)
    return found.name if found is not None else trial_file_name(cfg)


def _record(experiment: Experiment, args: argparse.Namespace):
    from climb.sweep.runner import run_sweep

    backend = make_backend(args)
    try:
        _write_manifest(experiment, args.out, backend.description)
        if experiment.stop is not None:
            return _record_sequential(experiment, args, backend)
        return run_sweep(experiment, args.out / "runs", backend, trial_fn=args.trial_fn,
                         keep_stale=args.keep_stale, folder_locked=True)
    finally:
        close = getattr(backend, "close", None)
        if close:
            close()


def _record_sequential(experiment: Experiment, args: argparse.Namespace, backend):
    """A [stop] experiment: batches of worlds until decided (climb/sweep/sequential.py);
    OUT/stop.json holds the rule's state after every look."""
    from climb.outfiles import write_text
    from climb.sweep.sequential import run_sequential

    def save(report) -> None:
        write_text(args.out / "stop.json", json.dumps(report.to_dict(), indent=1),
                   what="the stopping rule's state", error=SweepError)

    return run_sequential(experiment, args.out / "runs", backend, trial_fn=args.trial_fn,
                          keep_stale=args.keep_stale, folder_locked=True,
                          workers=args.workers, on_look=save).sweep


def _one_sweep_per_folder(args: argparse.Namespace):
    """The folder lock (climb/locks.py), held over the manifest, the trials and the
    analysis, so a second sweep into the same --out refuses before it writes anything."""
    from climb.locks import FolderLock
    from climb.outfiles import describe_os_error

    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SweepError(f"--out {args.out}: cannot create the folder "
                         f"({describe_os_error(exc)})") from exc
    return FolderLock(args.out / "runs")


def warn_swept_overrides(experiment: Experiment, set_items: list[str], command: str) -> list[str]:
    """One warning line on stderr per ``--set FIELD=VALUE`` whose field the experiment
    sweeps (its [grid] or [random] values are used, not the --set one); returns the fields."""
    swept = set(experiment.swept_fields)
    where = "its grid" if experiment.source == "climb paper" else experiment.source
    hit = []
    for item in set_items or []:
        path = item.partition("=")[0].strip()
        if path in swept and path not in hit:
            hit.append(path)
            print(f"climb {command}: warning: --set {item} is ignored: {path} is swept by "
                  f"{where}, whose values are used", file=sys.stderr)
    return hit


def cmd_sweep(args: argparse.Namespace) -> int:
    t0 = time.monotonic()
    experiment = load_experiment(args.experiment, parse_set(args.set), samples=args.samples)
    if experiment.stop is not None:  # worlds past [stop] max never run
        experiment = experiment.world_configs(0, experiment.stop.max_worlds)
    warn_swept_overrides(experiment, args.set, "sweep")
    if args.dry_run:
        lines = [f"{experiment.source}: {experiment.name!r}, {len(experiment)} trials, "
                 f"swept: {', '.join(experiment.swept_fields)}"]
        if experiment.stop is not None:
            lines.append(f"[stop]: {experiment.stop.describe()} (the trials below are run "
                         "in batches of worlds until decided)")
        lines += [cfg.file_stem for cfg in experiment.configs]
        sys.stdout.write("\n".join(lines) + "\n")  # `| head`: climb/cli.py stops quietly
        return 0
    with _one_sweep_per_folder(args):
        return _sweep(experiment, args, t0)


def _sweep(experiment: Experiment, args: argparse.Namespace, t0: float) -> int:
    outcome = _record(experiment, args)
    if args.no_analyze:
        return 1 if outcome.failed else 0
    from climb.sweep.analysis import analyze_sweep

    result = analyze_sweep(experiment, outcome.paths, args.out, workers=args.workers)
    print(result.summary_text)
    print(f"report: {result.report_path}")
    print(f"climb sweep: {len(outcome.paths)} trials, {time.monotonic() - t0:.1f} s wall time")
    return 1 if outcome.failed else 0


def cmd_paper(args: argparse.Namespace) -> int:
    from climb.sweep.experiment import paper_experiment

    t0 = time.monotonic()
    experiment = paper_experiment(parse_set(args.set))
    warn_swept_overrides(experiment, args.set, "paper")
    with _one_sweep_per_folder(args):
        return _paper(experiment, args, t0)


def _paper(experiment: Experiment, args: argparse.Namespace, t0: float) -> int:
    outcome = _record(experiment, args)
    if args.no_analyze:
        return 1 if outcome.failed else 0
    from climb.sweep.analysis import analyze_paper

    result = analyze_paper(experiment, outcome.paths, args.out, workers=args.workers)
    print(result.summary_text)
    print(f"report: {result.report_path}")
    print(f"climb paper: {len(outcome.paths)} trials recorded and analysed in "
          f"{time.monotonic() - t0:.1f} s wall time")
    sys.stdout.flush()
    return 1 if outcome.failed else 0
