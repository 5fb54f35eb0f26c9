"""`climb sweep` and `climb paper` end to end: recordings -> analyze/ -> report."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import polars as pl
import pytest

REPO = Path(__file__).resolve().parents[2]
CLIMB = [sys.executable, "-m", "climb.cli"]


def run(args: list[str], **env) -> subprocess.CompletedProcess:
    return subprocess.run([*CLIMB, *args], capture_output=True, text=True, timeout=300,
                          cwd=REPO, env=dict(os.environ, PYTHONPATH=str(REPO), **env))


def test_climb_paper_wiring_with_stand_in_trials(tmp_path):
    # 54 stand-in recordings (no physics): analyze/ cannot classify them (no poses), so
    # every trial is "not climbed"; what is checked is the grid, the printed table and
    # the report's front matter.
    res = run(["paper", "--out", str(tmp_path), "--trial-fn", "tests.sweep.sweep_fakes:fake_trial"])
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.startswith("strategy"))
    assert "paper" in lines[head] and "offsets climbed" in lines[head]
    assert lines[head + 2].split()[:4] == ["baseline", "0/9", "0/9", "3/9"]
    assert lines[head + 3].split()[:4] == ["fa", "0/9", "0/9", "9/9"]
    assert lines[-2] == f"report: {tmp_path / 'report.html'}"
    assert "54 trials recorded and analysed in" in lines[-1]
    assert len(list((tmp_path / "runs").glob("*.mcap"))) == 54
    md = (tmp_path / "summary.md").read_text()
    # the verdict and the agreement table first, then the one Fig. 9, then the paper's tables
    order = [md.index(h) for h in ("**Verdict:", "## Agreement with the paper",
                                   "## Fig. 9: climbed per offset, this run beside the paper",
                                   "Comparison with the paper", "## Outcomes per strategy")]
    assert order == sorted(order), order
    assert md.count("![Fig. 9]") == 1 and (tmp_path / "figures" / "fig9_climbed_per_offset.png").exists()
    assert "Fig. 11" in md and "reproduced" not in md.splitlines()[0]
    assert "by `climb paper --out" in md  # provenance: the command


@pytest.mark.slow
def test_climb_sweep_smoke_real_trials(tmp_path):
    res = run(["sweep", str(REPO / "data/experiments/smoke.toml"), "--out", str(tmp_path)])
    assert res.returncode == 0, res.stderr
    trials = pl.read_parquet(tmp_path / "trials.parquet")
    assert trials.height == 4
    for col in ("control.strategy", "start.y0_m", "seed", "duration_s", "recorded_duration_s",
                "outcome", "sweep"):
        assert col in trials.columns
    assert set(trials["control.strategy"]) == {"baseline", "fa"}
    assert set(trials["status"]) == {"ok"}
    assert trials["recorded_duration_s"].max() <= trials["duration_s"].min() + 1e-6
    assert "report:" in res.stdout and "4 trials analysed" in res.stdout
    # re-running skips every trial and re-analyses
    again = run(["sweep", str(REPO / "data/experiments/smoke.toml"), "--out", str(tmp_path)])
    assert again.returncode == 0 and "4 already done" in again.stderr


def test_climb_sweep_uncertainty_report_leads_with_the_verdict(tmp_path):
    # stand-in recordings (no physics, nothing climbs): what is checked is that an
    # experiment with [random] over the paper grid gets the uncertainty report first
    exp = tmp_path / "u.toml"
    exp.write_text('name = "u"\n[base]\nduration_s = 1.0\n[random]\nsamples = 2\nseed = 3\n'
                   '"robot.lateral_friction_ratio" = { uniform = [0.3, 0.7] }\n'
                   '"physics.friction_model" = { choice = ["pyramid", "cone"] }\n'
                   '[grid]\n"control.strategy" = ["baseline", "fa"]\n'
                   '"start.y0_m" = [-0.1425, -0.1225, -0.1025, -0.0825, -0.0625, -0.0425, '
                   '-0.0225, -0.0025, 0.0]\n')
    res = run(["sweep", str(exp), "--out", str(tmp_path / "out"),
               "--trial-fn", "tests.sweep.sweep_fakes:fake_trial"])
    assert res.returncode == 0, res.stderr
    assert "36 trials analysed (2 sampled models)" in res.stdout
    assert "fa: climbs in 0 % of trials over the prior" in res.stdout
    md = (tmp_path / "out" / "summary.md").read_text()
    assert md.index("## The verdict under the model's uncertainty") < md.index("## Outcomes per strategy")
    assert "holds in 0 of 2 models" in md and "uniform [0.3, 0.7]" in md
    assert "Each sampled model" in md


def test_climb_sweep_benchmark_over_engines_pairs_per_engine_and_bins_offsets(tmp_path):
    # the issue-16 defect: a benchmark whose [grid] also sweeps physics.engine
    exp = tmp_path / "b.toml"
    exp.write_text('name = "b"\n[base]\nduration_s = 1.0\n[random]\nsamples = 12\nseed = 3\n'
                   '"start.y0_m" = { uniform = [-0.165, 0.165] }\n'
                   '[grid]\n"physics.engine" = ["pybullet", "mujoco"]\n'
                   '"control.strategy" = ["baseline", "fa"]\n')
    res = run(["sweep", str(exp), "--out", str(tmp_path / "out"),
               "--trial-fn", "tests.sweep.sweep_fakes:fake_trial"])
    assert res.returncode == 0, res.stderr
    md = (tmp_path / "out" / "summary.md").read_text()
    assert "12 sampled worlds × 2 combinations of physics.engine" in md and "24 trials per strategy" in md
    assert "### physics.engine = pybullet" in md and "### physics.engine = mujoco" in md
    assert "| baseline vs fa | 12 |" in md and "The engines on the same worlds" in md
    assert "Not paired" not in md
    start = md.index("## Outcomes per strategy and initial offset (offsets sampled")
    per_offset = md[start:md.index("\n## ", start + 1)]
    # binned (at most 6 equal-width ranges, empty ones left out), not 12 values; per engine
    assert 2 <= per_offset.count("| baseline | pybullet | [") <= 6, per_offset
    assert per_offset.count("| baseline | mujoco | [") == per_offset.count("| baseline | pybullet | [")
