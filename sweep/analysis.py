"""After the trials: analyse the sweep's recordings and write its report (all by analyze/).

`analyze_sweep` / `analyze_paper`: analyze/'s `analyze_paths` over exactly the
experiment's recordings (not whatever else is in the folder), then make sure every swept
field is a column (analyze/ adds every config field as a dotted-path column; a row it
could not read gets the value from the experiment's own config by trial id), then
`analyze.report.write_report` with the experiment as its `SweepDesign`: the report's
sections decide themselves which apply (the paper comparison, the uncertainty verdict,
the benchmark, the engines and scenarios side by side, the heat maps), in one pass.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import polars as pl

from climb.analyze.batch import analyze_paths
from climb.analyze.benchmark_tables import benchmark
from climb.analyze.context import SweepDesign
from climb.analyze.paper import counts_lines
from climb.analyze.report import report_context, write_report
from climb.analyze.stop_tables import stop_lines, stop_report
from climb.analyze.tables import STRATEGY, fmt_rate, success_table, with_strategy_labels
from climb.analyze.uncertainty import headline_lines, uncertainty
from climb.config import field_value
from climb.errors import SweepError
from climb.sweep.experiment import Experiment, is_uncertainty_experiment


@dataclass(frozen=True)
class SweepAnalysis:
    trials: pl.DataFrame
    report_path: Path
    summary_text: str
    analyze_s: float


def swept_columns(trials: pl.DataFrame, experiment: Experiment) -> pl.DataFrame:
    """Add/complete a column per swept field (values from the experiment's configs) and
    a ``sweep`` column (the experiment name)."""
    fields = list(dict.fromkeys(["control.strategy", "start.y0_m", "seed",
                                 *experiment.swept_fields]))
    own = pl.DataFrame([{"trial_id": c.trial_id,
                         **{f"__{f}": field_value(c, f) for f in fields}}
                        for c in experiment.configs])
    out = trials.join(own, on="trial_id", how="left")
    for f in fields:
        if f in out.columns:
            out = out.with_columns(pl.coalesce(pl.col(f), pl.col(f"__{f}").cast(out.schema[f]))
                                   .alias(f))
        else:
            out = out.with_columns(pl.col(f"__{f}").alias(f))
    out = out.drop([f"__{f}" for f in fields])
    if experiment.worlds:  # [random]: which sampled world each trial ran (pairs strategies)
        worlds = pl.DataFrame({"trial_id": list(experiment.worlds),
                               "world": list(experiment.worlds.values())},
                              schema={"trial_id": pl.String, "world": pl.Int64})
        out = out.drop("world", strict=False).join(worlds, on="trial_id", how="left")
    return out.with_columns(pl.lit(experiment.name).alias("sweep"))


def _analyze(experiment: Experiment, paths: list[Path], workers: int | None) -> pl.DataFrame:
    if not paths:
        raise SweepError(f"sweep {experiment.name!r}: no finished recordings to analyse")
    return swept_columns(analyze_paths(paths, workers=workers), experiment)


def design_of(experiment: Experiment, paper: bool = False) -> SweepDesign:
    """The experiment as the report's sections read it (analyze.context.SweepDesign)."""
    rnd = experiment.random
    return SweepDesign(
        name=experiment.name, source=str(experiment.source), description=experiment.description,
        n_trials=len(experiment), base=experiment.base, grids=tuple(experiment.grids),
        swept_fields=list(experiment.swept_fields),
        sampled_fields=tuple(experiment.sampled_fields) if rnd is not None else (),
        samples=rnd.samples if rnd is not None else None,
        uncertainty=rnd is not None and is_uncertainty_experiment(experiment),
        paper=paper, prior=prior_descriptions(experiment), stop=experiment.stop)


def strategy_lines(trials: pl.DataFrame) -> list[str]:
    t = success_table(trials, [STRATEGY])
    return [f"  {r[STRATEGY]}: climbed {fmt_rate(r['k'], r['n'], r['ci_low'], r['ci_high'])}"
            + (f"; {r['stopped']} stopped by the recorder (interrupted / timeout / failed: "
               "not in the rate)" if r.get("stopped") else "")
            for r in t.iter_rows(named=True)]


def analyze_sweep(experiment: Experiment, paths: list[Path], out_dir: Path,
                  workers: int | None = None) -> SweepAnalysis:
    """Analyse a sweep; its report leads with its own sections: the uncertainty verdict
    or the benchmark for an experiment with [random] worlds, else the engines and
    scenarios side by side and the heat maps of the swept parameters."""
    t0 = time.monotonic()
    trials = _analyze(experiment, paths, workers)
    design = design_of(experiment)
    ctx = report_context(trials, title=f"climb sweep: {experiment.name}", design=design)
    report = write_report(trials, out_dir, context=ctx)
    unc, bench = uncertainty(ctx), benchmark(ctx)
    stop = stop_report(ctx)
    if unc is not None:
        text = [f"{trials.height} trials analysed ({design.samples} sampled models):",
                *(f"  {ln}" for ln in headline_lines(unc[1]))]
    elif bench is not None:
        worlds = (trials["world"].drop_nulls().n_unique() if stop is not None
                  and "world" in trials.columns else design.samples)
        text = [f"{trials.height} trials analysed ({worlds} worlds):", *bench[1]]
    else:
        text = [f"{trials.height} trials analysed:", *strategy_lines(ctx.trials)]
    if stop is not None:
        text += stop_lines(stop)
    return SweepAnalysis(trials, report, "\n".join(text), time.monotonic() - t0)


def prior_descriptions(experiment: Experiment) -> dict[str, str]:
    """field path -> its distribution as written in [random] (for the report)."""
    out: dict[str, str] = {}
    for path, d in (experiment.random.fields.items() if experiment.random else ()):
        params = ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in d.params)
        out[path] = f"{d.kind} [{params}]" + (f" clipped to {list(d.clip)}" if d.clip else "")
    return out


def analyze_paper(experiment: Experiment, paths: list[Path], out_dir: Path,
                  workers: int | None = None) -> SweepAnalysis:
    """Analyse the paper's grid; its report leads with the Fig. 9 / Fig. 11 comparison."""
    t0 = time.monotonic()
    trials = _analyze(experiment, paths, workers)
    report = write_report(trials, out_dir, design=design_of(experiment, paper=True),
                          title="climb paper: the paper's experiment (Fig. 9, Fig. 11), re-run")
    counts = counts_lines(with_strategy_labels(trials))
    return SweepAnalysis(trials, report, "\n".join(counts), time.monotonic() - t0)
