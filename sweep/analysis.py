"""After the trials: analyse the sweep's recordings and write its report (all by analyze/).

`analyze_sweep` / `analyze_paper`: analyze/'s `analyze_paths` over exactly the
experiment's recordings (not whatever else is in the folder), then make sure every swept
field is a column (analyze/ adds every config field as a dotted-path column; a row it
could not read gets the value from the experiment's own config by trial id), then
`analyze.report.write_report` with the sweep's own section first
(`analyze.report.put_up_front`): the paper comparison (`analyze.paper`), the benchmark
(`analyze.benchmark_tables`) or the heat maps (`analyze.heatmaps`), after the engines
(`analyze.engine_tables`) or scenarios (`analyze.scenario_tables`) side by side.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import polars as pl

from climb.analyze.batch import analyze_paths
from climb.analyze.benchmark_tables import benchmark_section
from climb.analyze.engine_tables import engine_comparison
from climb.analyze.heatmaps import heat_map_markdown, heat_maps
from climb.analyze.paper import paper_section
from climb.analyze.report import put_up_front, write_report
from climb.analyze.scenario_tables import scenario_comparison
from climb.analyze.tables import INDEX_FIELDS, STRATEGY, fmt_rate, success_table, with_strategy_labels
from climb.analyze.uncertainty import uncertainty_section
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


def _write(trials: pl.DataFrame, out_dir: Path, title: str, sampled: list[str] | None = None) -> Path:
    """analyze/'s report (trials.parquet, trials.csv, summary.md, report.html, figures/);
    returns report.html. `sampled`: the [random] fields (binned in its per-offset table)."""
    return Path(write_report(trials, out_dir, title=title, sampled_fields=sampled or ()))


def strategy_lines(trials: pl.DataFrame) -> list[str]:
    t = success_table(trials, [STRATEGY])
    return [f"  {r[STRATEGY]}: climbed {fmt_rate(r['k'], r['n'], r['ci_low'], r['ci_high'])}"
            + (f"; {r['stopped']} stopped by the recorder (interrupted / timeout / failed: "
               "not in the rate)" if r.get("stopped") else "")
            for r in t.iter_rows(named=True)]


def analyze_sweep(experiment: Experiment, paths: list[Path], out_dir: Path,
                  workers: int | None = None) -> SweepAnalysis:
    """Analyse a sweep; its report leads with the heat maps of the swept parameters, or,
    for an experiment with [random] worlds, with the benchmark (analyze/benchmark_tables.py)."""
    t0 = time.monotonic()
    trials = _analyze(experiment, paths, workers)
    view = with_strategy_labels(trials)  # one name per strategy in the sections
    if experiment.random is not None and is_uncertainty_experiment(experiment):
        return _analyze_uncertainty(experiment, trials, out_dir, t0)
    if experiment.random is not None:
        header = (f"Experiment {experiment.name!r} ({experiment.source}): {len(experiment)} trials. "
                  f"{experiment.description}")
        report = _write(trials, out_dir, f"climb sweep: {experiment.name}", experiment.sampled_fields)
        grid_fields = list(dict.fromkeys(f for g in experiment.grids for f in g))
        md, html, figures, lines = benchmark_section(
            view, experiment.sampled_fields, experiment.random.samples, header,
            group_fields=[f for f in grid_fields if f not in INDEX_FIELDS],
            pair_fields=[f for f in grid_fields if f != STRATEGY])
        put_up_front(out_dir, "Benchmark: strategies on the same random worlds", md, html, figures)
        text = [f"{trials.height} trials analysed ({experiment.random.samples} worlds):", *lines]
        return SweepAnalysis(trials, report, "\n".join(text), time.monotonic() - t0)
    maps = heat_maps(view, experiment)
    header = (f"Experiment {experiment.name!r} ({experiment.source}): {len(experiment)} trials, "
              f"swept {', '.join(experiment.swept_fields)}. {experiment.description}")
    report = _write(trials, out_dir, f"climb sweep: {experiment.name}")
    md, html, figures = heat_map_markdown(maps, header)
    heading = "Success rate over the swept parameters (heat maps)"
    if "physics.engine" in experiment.swept_fields and "physics.engine" in trials.columns:
        emd, ehtml = engine_comparison(view, experiment)
        md, html, figures = heat_map_markdown(maps, "")
        md, html = f"{header}\n\n{emd}\n\n{md}", f"<p>{header}</p>{ehtml}{html}"
        engines = ", ".join(sorted(set(trials.get_column("physics.engine").drop_nulls().to_list())))
        heading = f"The engines side by side ({engines}), then the heat maps"
    if "scenario" in experiment.swept_fields and "scenario" in trials.columns:
        smd, shtml = scenario_comparison(view, experiment)
        md, html, figures = heat_map_markdown(maps, "")
        md, html = f"{header}\n\n{smd}\n\n{md}", f"<p>{header}</p>{shtml}{html}"
        heading = "Scenarios side by side (success and failure modes per scenario and strategy)"
    put_up_front(out_dir, heading, md, html, figures)
    lines = [f"{trials.height} trials analysed:", *strategy_lines(view)]
    return SweepAnalysis(trials, report, "\n".join(lines), time.monotonic() - t0)


def prior_descriptions(experiment: Experiment) -> dict[str, str]:
    """field path -> its distribution as written in [random] (for the report)."""
    out: dict[str, str] = {}
    for path, d in (experiment.random.fields.items() if experiment.random else ()):
        params = ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in d.params)
        out[path] = f"{d.kind} [{params}]" + (f" clipped to {list(d.clip)}" if d.clip else "")
    return out


def _analyze_uncertainty(experiment: Experiment, trials: pl.DataFrame, out_dir: Path,
                         t0: float) -> SweepAnalysis:
    """The uncertainty experiment's report: the verdict over the prior first
    (analyze/uncertainty.py); every model is a cluster (its ``world`` plus any grid field
    other than strategy, offset and seed)."""
    extra = [f for g in experiment.grids for f in g if f not in INDEX_FIELDS]
    header = (f"Experiment {experiment.name!r} ({experiment.source}): {len(experiment)} trials, "
              f"{experiment.random.samples} sampled models. {experiment.description}")
    report = _write(trials, out_dir, f"climb sweep: {experiment.name}", experiment.sampled_fields)
    md, html, lead = uncertainty_section(trials, experiment.sampled_fields,
                                         extra_keys=list(dict.fromkeys(extra)),
                                         prior=prior_descriptions(experiment), header=header)
    put_up_front(out_dir, "The verdict under the model's uncertainty", md, html, {})
    text = [f"{trials.height} trials analysed ({experiment.random.samples} sampled models):",
            *(f"  {ln}" for ln in lead)]
    return SweepAnalysis(trials, report, "\n".join(text), time.monotonic() - t0)


def analyze_paper(experiment: Experiment, paths: list[Path], out_dir: Path,
                  workers: int | None = None) -> SweepAnalysis:
    """Analyse the paper's grid; its report leads with the Fig. 9 / Fig. 11 comparison."""
    t0 = time.monotonic()
    trials = _analyze(experiment, paths, workers)
    by_id: dict[str, Any] = {p.name.rsplit("_", 1)[-1].removesuffix(".mcap"): p for p in paths}
    comp = paper_section(trials, by_id)
    report = _write(trials, out_dir, "climb paper: the paper's experiment (Fig. 9, Fig. 11), re-run")
    put_up_front(out_dir, "Comparison with the paper (Fig. 9, Fig. 11)", comp.markdown,
                 comp.html, comp.figures)
    return SweepAnalysis(trials, report, "\n".join(comp.counts), time.monotonic() - t0)
