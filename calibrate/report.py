"""The calibration's report: ``OUT/report.md``, ``OUT/report.html`` and ``OUT/figures/``.

Built as an `climb.analyze.document.Document` (rendered by `climb.analyze.render`), from
``OUT/result.json``, the study and the re-simulations kept in OUT/runs/: the best values
beside their ranges and intervals, the error before and after (and on held-out
recordings), per recording the recorded, base-model and calibrated trajectories overlaid,
per field the residual landscape (every candidate, the profile, the interval), and the
identifiability note. An outcome search shows the target beside the best model's outcome
per strategy and offset, and its failure modes.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from climb.analyze.document import Block, Bullets, Document, Figure, Paragraph, Section, Table
from climb.analyze.render import write_document
from climb.calibrate.intervals import Candidate, profile
from climb.calibrate.residual import Track
from climb.calibrate.space import CalibrationSpace, FittedField
from climb.errors import CalibrateError

DATA_COLOUR, BASE_COLOUR, BEST_COLOUR = "#222222", "#999999", "#D55E00"


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return "" if v is None else str(v)


def _png(fig: Any) -> bytes:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def trajectory_figure(label: str, data: Track, base: Track | None, best: Track | None, horizon_s: float) -> bytes:
    """The recorded run and its re-simulations (base model, calibrated) in the robot's
    frame at t = 0: the paths seen from above, and robot / sphere x over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.8))
    runs = [("recorded", data, DATA_COLOUR, "-"), ("base model", base, BASE_COLOUR, "--"),
            ("calibrated", best, BEST_COLOUR, "-")]
    for name, tr, colour, style in runs:
        if tr is None:
            continue
        t = tr.in_start_frame()
        keep = t.t_s <= horizon_s + 1e-9
        ax.plot(t.robot_xy[keep, 0], t.robot_xy[keep, 1], style, color=colour, lw=1.4, label=f"robot, {name}")
        ax.plot(t.sphere_xy[keep, 0], t.sphere_xy[keep, 1], style, color=colour, lw=0.9, alpha=0.8,
                marker="o", markevery=max(1, int(keep.sum() // 8)), ms=3, label=f"sphere, {name}")
        bx.plot(t.t_s[keep], t.robot_xy[keep, 0], style, color=colour, lw=1.4)
        bx.plot(t.t_s[keep], t.sphere_xy[keep, 0], style, color=colour, lw=0.9, alpha=0.8,
                marker="o", markevery=max(1, int(keep.sum() // 8)), ms=3)
    ax.set_xlabel("x at t = 0 frame (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.set_title(f"{label}: paths (robot centre; sphere: dots)", fontsize=9)
    bx.set_xlabel("t (s)")
    bx.set_ylabel("x (m)")
    bx.set_title("robot (line) and sphere (dots) along x", fontsize=9)
    bx.grid(alpha=0.3)
    ax.legend(fontsize=6.5, loc="best")
    return _png(fig)


def landscape_figure(f: FittedField, cands: list[Candidate], best: dict[str, Any], base: Any,
                     interval: tuple[Any, Any] | None, ylabel: str) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.2, 3.2))
    xs = [c.values[f.path] for c in cands]
    ys = [c.rms_m for c in cands]
    finite = [(x, y) for x, y in zip(xs, ys) if math.isfinite(y)]
    if finite:
        px, py = zip(*finite)
        if f.continuous:
            ax.plot(px, py, "o", color="#0072B2", ms=3.5, alpha=0.6, label="candidates")
        else:
            pos = {v: i for i, v in enumerate(f.values)}
            ax.plot([pos[x] for x in px], py, "o", color="#0072B2", ms=3.5, alpha=0.6, label="candidates")
            ax.set_xticks(range(len(f.values)), [str(v) for v in f.values])
    if f.continuous:
        prof_x, prof_y = profile(cands, f)
        if prof_x:
            order = np.argsort(prof_x)
            ax.plot(np.array(prof_x)[order], np.array(prof_y)[order], "-", color="#009E73", lw=1.2,
                    label="profile (best per bin)")
        if interval is not None and None not in interval:
            ax.axvspan(float(interval[0]), float(interval[1]), color=BEST_COLOUR, alpha=0.12, label="interval")
        if f.kind == "loguniform":
            ax.set_xscale("log")
        if isinstance(base, (int, float)):
            ax.axvline(float(base), color=BASE_COLOUR, ls="--", lw=1, label="base model")
        ax.axvline(float(best[f.path]), color=BEST_COLOUR, lw=1.2, label="best")
    ax.set_xlabel(f.path)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6.5, loc="best")
    return _png(fig)


def _figname(path: str) -> str:
    return "landscape_" + path.replace(".", "_")


def build_trajectory_report(space: CalibrationSpace, result: dict[str, Any], cands: list[Candidate],
                            tracks: dict[str, tuple[Track, Track | None, Track | None]]) -> Document:
    """The report of a trajectory calibration (module docstring)."""
    err = result["error"]
    before, after = err["before"].get("rms_m"), err["after"].get("rms_m")
    if before is None or after is None:
        verdict = "No candidate was evaluated."
    else:
        change = f" ({100 * (1 - after / before):.0f} % lower)" if before > 0 else ""
        verdict = (f"Residual RMS {before * 1000:.2f} mm with the base model, {after * 1000:.2f} mm "
                   f"calibrated{change}.")
    lead: list[Block] = [
        Paragraph(verdict, "verdict"),
        Bullets(tuple([f"space `{space.source}` ({len(space.fields)} field(s)), engine {space.engine}",
                       f"data: {len(result['data'])} recording(s): " + ", ".join(r["label"] for r in result["data"]),
                       f"search: {result['method']}, {result['candidates']} candidates evaluated"
                       + (f" in {result['wall_s']:.0f} s" if result.get("wall_s") else ""),
                       f"residual: robot and sphere trajectories over the first {space.objective.horizon_s:g} s, "
                       f"every {space.objective.sample_dt_s:g} s, errors soft-capped at {space.objective.cap_m:g} m "
                       "(docs/calibration.md, \"The residual\")",
                       f"intervals: {result['interval_method']}"]), "provenance")]
    rows = []
    for f in space.fields:
        lo, hi = result["interval"].get(f.path, (None, None))
        rows.append([f.path, f.text(), _fmt(result["base"].get(f.path)), _fmt(result["best"][f.path]),
                     f"[{_fmt(lo)}, {_fmt(hi)}]" if lo is not None else "-"])
    secs: list[Section] = [Section("Best values", (Table.of(["field", "range", "base model", "best", "interval (method above)"],
                                                              rows),))]
    per_b = err["before"].get("per_recording_m", {})
    per_a = err["after"].get("per_recording_m", {})
    err_rows = [[k, f"{per_b[k] * 1000:.2f}", f"{per_a.get(k, math.nan) * 1000:.2f}"] for k in per_b]
    blocks: list[Block] = [Table.of(["recording", "RMS base model (mm)", "RMS calibrated (mm)"], err_rows)]
    hold = result.get("holdout")
    if hold:
        hb, ha = hold["before"].get("per_recording_m", {}), hold["after"].get("per_recording_m", {})
        blocks.append(Paragraph(f"Held out (not fitted): RMS {hold['before']['rms_m'] * 1000:.2f} mm with the base "
                                f"model, {hold['after']['rms_m'] * 1000:.2f} mm calibrated (ratio "
                                f"{hold['after']['rms_m'] / hold['before']['rms_m']:.2f})."))
        blocks.append(Table.of(["held-out recording", "RMS base model (mm)", "RMS calibrated (mm)"],
                               [[k, f"{hb[k] * 1000:.2f}", f"{ha.get(k, math.nan) * 1000:.2f}"] for k in hb]))
    secs.append(Section("Error before and after", tuple(blocks)))
    figs: list[Block] = []
    for label, (data, base, best) in tracks.items():
        figs.append(Figure(f"trajectory_{label}", trajectory_figure(label, data, base, best, space.objective.horizon_s),
                           f"{label}: recorded and re-simulated"))
    secs.append(Section("Trajectories", (Paragraph("Recorded (black), the base model (grey, dashed) and the "
                                                   "calibrated model (orange), each in its robot frame at t = 0, "
                                                   "over the horizon."), *figs)))
    secs.append(_landscape_section(space, cands, result, "residual RMS (m)"))
    secs.append(_identifiability_section(result))
    return Document(f"climb calibrate: {space.name}", tuple(lead), tuple(secs))


def _landscape_section(space: CalibrationSpace, cands: list[Candidate], result: dict[str, Any], ylabel: str) -> Section:
    figs: list[Block] = [Paragraph("Every candidate's value against each field, the profile (the best candidate "
                                   "in each tenth of the range) and the interval.")]
    for f in space.fields:
        figs.append(Figure(_figname(f.path), landscape_figure(f, cands, result["best"], result["base"].get(f.path),
                                                             tuple(result["interval"].get(f.path, (None, None))), ylabel),
                           f"landscape of {f.path}"))
    return Section("Residual landscape", tuple(figs))


def _identifiability_section(result: dict[str, Any]) -> Section:
    items = tuple(f"`{k}`: {v['note']}" for k, v in result["identifiability"].items())
    return Section("Identifiability", (Bullets(items),))


def build_outcome_report(space: CalibrationSpace, result: dict[str, Any], cands: list[Candidate]) -> Document:
    """The report of an outcome search (module docstring)."""
    best = result.get("best_outcomes") or {}
    target = result["target"]
    lead: list[Block] = [Paragraph(result["verdict"], "verdict"),
                         Bullets((f"target: {target['text']} ({target['source']}; {len(target['seeds'])} trial(s) per offset)",
                                  f"space `{space.source}` ({len(space.fields)} field(s)), engine {space.engine}",
                                  f"search: {result['method']}, {result['candidates']} candidates of "
                                  f"{result['trials_per_candidate']} trials"
                                  + (f", {result['wall_s'] / 60:.0f} min" if result.get("wall_s") else "")),
                                 "provenance")]
    rows = [[f.path, f.text(), _fmt(result["base"].get(f.path)), _fmt(result["best"].get(f.path))] for f in space.fields]
    secs = [Section("Best model found", (Table.of(["field", "range", "base model", "best"], rows),))]
    offs = target["offsets"]
    orow = []
    for s, d in best.items():
        orow.append([s, f"{d['climbed_offsets']}/{d['of']}", _fmt(d["climb_rate"]),
                     " ".join("Y" if c else "." for c in d["climbed_at"])])
    secs.append(Section("Outcomes of the best model", (
        Paragraph("Y: climbed at that offset (most of its trials), in the order " + ", ".join(f"{v:g}" for v in offs) + "."),
        Table.of(["strategy", "offsets climbed", "climb rate", "per offset"], orow),
        Bullets(tuple(f"{k}: {v}" for k, v in sorted((result.get("best_modes") or {}).items()))))))
    top = sorted(cands, key=lambda c: c.rms_m)[:10]
    secs.append(Section("The ten best candidates", (Table.of(
        ["#", "value", *[f.path for f in space.fields]],
        [[c.number, f"{c.rms_m:.3f}", *[_fmt(c.values.get(f.path)) for f in space.fields]] for c in top]),)))
    secs.append(_landscape_section(space, cands, {**result, "interval": {}}, "misses + rate distance"))
    return Document(f"climb calibrate --target-outcomes: {space.name}", tuple(lead), tuple(secs))


def write_report(doc: Document, out: Path) -> Path:
    """report.md, report.html and figures/*.png (each whole or not at all)."""
    return write_document(doc, out, md_name="report.md", md_what="the calibration report",
                          html_what="the calibration report", error=CalibrateError)
