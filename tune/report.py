"""The study's report: ``OUT/report.md`` and ``OUT/figures/`` (history, importances).

Written from the study (``OUT/study.db``) and the candidates' ``result.json`` (analyze/'s
outcome and failure mode of each trial), so it can be rewritten at any time from what is
on disk: the best parameters beside their ranges, which `Observation` fields the winner
reads, the optimisation history and the parameter importances (optuna.importance,
PED-ANOVA) as figures, and the best candidate's failure modes per engine.
"""

from __future__ import annotations

import io
import json
import sys
from collections import Counter
from pathlib import Path
from typing import Any

from climb.analyze.document import Block, Document, Figure, Paragraph, Section, Table
from climb.analyze.render import to_markdown
from climb.analyze.stats import wilson_interval
from climb.errors import TuneError
from climb.outfiles import write_bytes, write_text
from climb.tune.spec import TuningSpec
from climb.tune.study import STUDY_DB, candidate_dir, trial_score

REPORT = "report.md"


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _range(p) -> str:
    if p.kind == "choice":
        return "choice " + ", ".join(_fmt(v) for v in p.values)
    return f"{p.kind} [{_fmt(p.values[0])}, {_fmt(p.values[1])}]"


def history_figure(trials: list[Any]) -> bytes:
    """Each candidate's value (pruned ones at their last intermediate climb rate) and the
    best so far, against the candidate number."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from optuna.trial import TrialState

    fig, ax = plt.subplots(figsize=(7, 3.6))
    done = [(t.number, t.value) for t in trials if t.state == TrialState.COMPLETE]
    stopped = [t for t in trials if t.state == TrialState.PRUNED and t.intermediate_values]
    pruned = [(t.number, t.intermediate_values[max(t.intermediate_values)])
              for t in stopped if "raced" not in t.user_attrs]
    raced = [(t.number, t.intermediate_values[max(t.intermediate_values)])
             for t in stopped if "raced" in t.user_attrs]
    if done:
        ax.plot(*zip(*done), "o", color="#0072B2", label="evaluated on every world (value)")
        best, line = -1.0, []
        for n, v in sorted(done):
            best = max(best, v)
            line.append((n, best))
        ax.step(*zip(*line), where="post", color="#D55E00", label="best so far")
    if pruned:
        ax.plot(*zip(*pruned), "x", color="#7F7F7F", label="pruned (climb rate when pruned)")
    if raced:
        ax.plot(*zip(*raced), "v", color="#009E73", ms=4,
                label="raced out ([stop]; climb rate when stopped)")
    ax.set_xlabel("candidate (optuna trial number)")
    ax.set_ylabel("climb rate (+ tie break)")
    ax.set_ylim(-0.02, 1.05)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


#: PED-ANOVA's "top" candidates: the best quarter.
TARGET_QUANTILE = 0.25


def importances(study) -> tuple[dict[str, float] | None, str]:
    """optuna's parameter importances over the complete candidates, or None and why not.
    PED-ANOVA (optuna's `PedAnovaImportanceEvaluator`: how much each parameter's
    distribution in the best quarter of the candidates differs from its distribution over
    all of them), which needs no scikit-learn, unlike fANOVA, and suits a few dozen candidates."""
    import optuna
    from optuna.trial import TrialState

    complete = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))]
    if len(complete) < 2:
        return None, f"{len(complete)} candidate(s) evaluated on every world: importances need at least 2"
    if len({t.value for t in complete}) < 2:
        return None, "every complete candidate has the same value: nothing to attribute"
    try:
        ev = optuna.importance.PedAnovaImportanceEvaluator(target_quantile=TARGET_QUANTILE)
        return optuna.importance.get_param_importances(study, evaluator=ev), ""
    except Exception as exc:  # too few distinct parameter values, ...
        return None, f"optuna.importance could not compute them ({type(exc).__name__}: {exc})"


def importance_figure(imp: dict[str, float]) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(imp)[::-1]
    fig, ax = plt.subplots(figsize=(6, 0.35 * len(names) + 1.2))
    ax.barh(names, [imp[n] for n in names], color="#009E73")
    ax.set_xlabel("importance (PED-ANOVA: best quarter of the candidates vs all, normalised)")
    ax.grid(alpha=0.3, axis="x")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def failure_table(rows: list[dict[str, Any]]) -> Table:
    """Per engine, climbed k/n and the failures by analyze's outcome / failure mode."""
    by_engine: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        by_engine.setdefault(str(r.get("physics.engine") or "?"), []).append(r)
    out = []
    for eng in sorted(by_engine):
        rs = by_engine[eng]
        k = sum(1 for r in rs if r.get("outcome") == "climbed")
        lo, hi = wilson_interval(k, len(rs))
        modes = Counter((r.get("failure_mode") or r.get("outcome") or f"no outcome ({r.get('status')})")
                        for r in rs if r.get("outcome") != "climbed")
        out.append([eng, f"{k}/{len(rs)} ({100 * k / len(rs):.0f} %, CI {100 * lo:.0f}–{100 * hi:.0f} %)",
                    ", ".join(f"{m} {n}" for m, n in modes.most_common()) or "none"])
    return Table.of(["engine", "climbed", "failures (outcome / failure mode: trials)"], out)


def _best_section(spec: TuningSpec, out: Path, best) -> Section:
    sc = trial_score(best)
    k, n = sc.climbed, sc.n
    lo, hi = wilson_interval(int(k), int(n)) if n else (0.0, 0.0)
    t = sc.mean_t_climb_s
    folder = candidate_dir(out, best.number)
    blocks: list[Block] = [Paragraph(
        f"Candidate #{best.number} (`{folder}/strategy.py`): climbed {k}/{n} "
        f"({100 * k / max(n, 1):.1f} %, 95 % Wilson CI {100 * lo:.1f}–{100 * hi:.1f} %)"
        + (f", mean time to climb {t:.2f} s" if t is not None else "")
        + f"; value {best.value:.4f}.")]
    result = _read_result(folder)
    params = (result or {}).get("params") or {**spec.defaults(), **best.params}
    tuned = {p.name: p for p in spec.params}
    base = spec.family_cls.PARAMS
    defaults = {k: getattr(base, k, None) for k in params}
    blocks.append(Table.of(
        ["parameter", "value", "range in the tuning file", "family default"],
        [[name, _fmt(v), _range(tuned[name]) if name in tuned else
          "fixed" if name in spec.fixed else "not tuned (the default)", _fmt(defaults.get(name))]
         for name, v in params.items()]))
    used = _fields_used(spec, params)
    if used:
        blocks.append(Paragraph(
            f"Observation fields it reads: {', '.join(f'`{f}`' for f in used)}"
            + (" (it uses the sphere's centre: measure the variant with "
               "use_sphere_centre = false too)" if "sphere_robot" in used else
               " (not the sphere's centre)") + "."))
    if result and result.get("trials"):
        blocks.append(Section("Its failure modes (climb analyze's outcome and failure_mode)", (
            failure_table(result["trials"]),
            Paragraph(f"Its recordings: `{folder}/runs/`; the full report: `climb analyze "
                      f"{folder}/runs --out {folder}/report`; one trial: `climb replay "
                      f"{folder}/runs/FILE.mcap`."))))
    return Section("The best candidate", tuple(blocks))


def write_report(spec: TuningSpec, out: Path, study) -> Path:
    """Write ``OUT/report.md`` and its figures (each whole or not at all); returns the
    report's path."""
    from optuna.trial import TrialState

    trials = study.get_trials(deepcopy=False)
    states = Counter(t.state.name.lower() for t in trials)
    lead: list[Block] = [
        Paragraph(f"Tuning file `{spec.source}`, family `{spec.family}`; study `{out / STUDY_DB}` "
                  f"(optuna, {spec.sampler} sampler, {spec.pruner} pruner; open it with "
                  f"`optuna-dashboard sqlite:///{out / STUDY_DB}`)."),
        Paragraph(f"Each candidate: {spec.samples} worlds x {spec.trials_per_world} trials "
                  f"(engines and other [grid] fields), {spec.duration_s:g} s each, in stages of "
                  f"{', '.join(map(str, spec.stages))} worlds; objective: {spec.metric} "
                  f"(ties broken by {spec.tie_break.replace('_', ' ')}: value = k/n + (1 - mean time "
                  f"to climb / duration) / 2n)."),
        Paragraph(f"Candidates: {len(trials)} ("
                  + ", ".join(f"{n} {s}" for s, n in sorted(states.items())) + ")."),
        Paragraph(cost_text(spec, trials))]
    try:
        best = study.best_trial
    except ValueError:
        best = None
    if best is None:
        lead.append(Paragraph("No candidate has been evaluated on every world yet."))
    secs: list[Section] = [] if best is None else [_best_section(spec, out, best)]
    figures = {"history": history_figure(trials)}
    secs.append(Section("Optimisation history", (Figure("history", figures["history"], "history"),)))
    imp, why = importances(study)
    if imp is None:
        secs.append(Section("Parameter importances", (Paragraph(f"Not computed: {why}."),)))
    else:
        figures["importances"] = importance_figure(imp)
        secs.append(Section("Parameter importances", (
            Figure("importances", figures["importances"], "importances"),
            Table.of(["parameter", "importance"], [[k, f"{v:.3f}"] for k, v in imp.items()]))))
    top = sorted((t for t in trials if t.state == TrialState.COMPLETE),
                 key=lambda t: -(t.value or 0))[:10]
    if top:
        secs.append(Section("The ten best candidates", (Table.of(
            ["#", "climbed", "value"],
            [[t.number, f"{trial_score(t).climbed}/{trial_score(t).n}", f"{t.value:.4f}"] for t in top]),)))
    doc = Document(f"climb tune: {spec.name}", tuple(lead), tuple(secs))
    for name, png in figures.items():
        write_bytes(out / "figures" / f"{name}.png", png, what="a figure", error=TuneError)
    path = out / REPORT
    write_text(path, to_markdown(doc), what="the tuning report", error=TuneError)
    return path


def study_cost(spec: TuningSpec, trials: list[Any]) -> tuple[int, int, int, int]:
    """(trials run, trials a full evaluation of every candidate takes, candidates raced
    out, candidates pruned by optuna's pruner); trials run from each candidate's score."""
    from optuna.trial import TrialState

    run = sum(int((t.user_attrs.get("score") or {}).get("n", 0)) for t in trials)
    full = len(trials) * spec.samples * spec.trials_per_world
    raced = sum(1 for t in trials if "raced" in t.user_attrs)
    pruned = sum(1 for t in trials if t.state == TrialState.PRUNED) - raced
    return run, full, raced, pruned


def cost_text(spec: TuningSpec, trials: list[Any]) -> str:
    """How many trials the study ran against evaluating every candidate on every world."""
    run, full, raced, pruned = study_cost(spec, trials)
    share = f" ({100 * run / full:.0f} %)" if full else ""
    text = (f"Trials run: {run} of the {full} that evaluating every candidate on every world "
            f"takes{share}; {pruned} candidate(s) pruned by optuna's {spec.pruner} pruner")
    r = spec.race
    if r is None:
        return text + "."
    what = "below 0 (decided worse)" if r.margin == 0 else f"below {100 * r.margin:g} points"
    return (text + f", {raced} raced out ([stop]: stopped once the anytime-valid "
            f"{100 * (1 - r.alpha):g} % interval of its climb rate minus the incumbent's on the "
            f"same worlds lay {what}, a look every {r.batch} worlds; betting confidence "
            "sequence, Waudby-Smith & Ramdas 2024).")


def _read_result(folder: Path) -> dict[str, Any] | None:
    try:
        return json.loads((folder / "result.json").read_text())
    except (OSError, ValueError):
        return None


def _fields_used(spec: TuningSpec, params: dict[str, Any]) -> list[str]:
    module = sys.modules.get(spec.family_cls.__module__)
    fn = getattr(module, "fields_used", None)
    if fn is None:
        return []
    try:
        return list(fn(spec.family_cls.Params(**params)))
    except Exception:
        return []
