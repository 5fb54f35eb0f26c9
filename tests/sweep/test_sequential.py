"""[stop] in experiment files (climb/sweep/sequential.py): the table's validation, the batch
loop (stops when decided, records only the worlds it looked at), the resume (raise max, add
a comparison: no world re-recorded, the rule re-applied from the start) and the CLI's
report section. Trials are synthetic recordings whose analysed outcome is a known function
of strategy and world (tests/sweep/sweep_fakes.py `outcome_trial`): no physics."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

from climb.errors import SweepError
from climb.sweep.backends import LocalBackend
from climb.sweep.experiment import experiment_from_dict
from climb.sweep.sequential import run_sequential
from tests.sweep.sweep_fakes import climbs

FAKE = "tests.sweep.sweep_fakes:outcome_trial"


def doc(samples: int = 40, grid=None, **stop):
    return {"name": "seq", "base": {"duration_s": 7.5, "control": {"rate_hz": 5.0}},
            "random": {"samples": samples, "seed": 3,
                       "sphere.radius_m": {"uniform": [0.04, 0.07]}},
            "grid": grid or {"control.strategy": ["robust", "fa", "baseline"]},
            "stop": {"compare": [["robust", "best_other"]], "batch": 5, "max": samples, **stop}}


class InProcess(LocalBackend):
    """The pool's interface, each trial in this process (fast; the fake imports)."""

    def run(self, jobs, out_dir, trial_fn):
        from climb.sweep.jobs import run_job

        for j in jobs:
            yield run_job(j.cfg_json, str(out_dir), trial_fn)


def run(exp, runs: Path, looks: list | None = None):
    err = io.StringIO()
    out = run_sequential(exp, runs, InProcess(1), trial_fn=FAKE, progress_stream=err, tty=False,
                         workers=1, on_look=(looks.append if looks is not None else None))
    return out, err.getvalue()


@pytest.mark.parametrize("stop, needle", [
    ({"comapre": []}, "[stop] unknown key 'comapre'; did you mean compare?"),
    ({"compare": [["robust", "best_othr"]]}, "'best_othr' is not a strategy of [grid] "
                                              "control.strategy; did you mean best_other?"),
    ({"compare": [["robsut", "fa"]]}, "did you mean robust?"),
    ({"compare": [["best_other", "fa"]]}, "is the second of a pair"),
    ({"compare": [["fa", "fa"]]}, "compares a strategy with itself"),
    ({"compare": [["fa", "robust"], ["fa", "robust"]]}, "listed twice"),
    ({"compare": []}, "compare = []: give a list of [A, B] pairs"),
    ({"compare": [["fa"]]}, "is not a pair [A, B]"),
    ({"batch": 0}, "batch = 0: worlds per look, an integer >= 1"),
    ({"alpha": 1.5}, "alpha = 1.5"),
    ({"margin": -0.1}, "margin = -0.1"),
    ({"max": 41}, "max = 41: more than [random] samples = 40; raise samples too"),
])
def test_a_bad_stop_table_gives_one_line_naming_the_key(stop, needle):
    with pytest.raises(SweepError) as exc:
        experiment_from_dict(doc(**stop), "exp.toml")
    msg = str(exc.value)
    assert needle in msg and msg.startswith("exp.toml: [stop]") and "\n" not in msg


def test_stop_needs_random_worlds_and_two_strategies():
    d = doc()
    del d["random"]
    d["grid"]["seed"] = [0]
    with pytest.raises(SweepError, match=r"\[stop\] needs \[random\] worlds"):
        experiment_from_dict(d, "exp.toml")
    with pytest.raises(SweepError, match="list two or more"):
        experiment_from_dict(doc(grid={"control.strategy": ["fa"]}), "exp.toml")


def test_stop_is_a_run_control_not_part_of_any_trial():
    """The same trial ids and worlds with and without [stop]: it never enters a config."""
    with_stop = experiment_from_dict(doc(margin=0.1, alpha=0.01), "exp.toml")
    d = doc()
    del d["stop"]
    without = experiment_from_dict(d, "exp.toml")
    assert with_stop.trial_ids == without.trial_ids and with_stop.worlds == without.worlds
    assert with_stop.stop is not None and with_stop.stop.compare == (("robust", "best_other"),)
    assert (with_stop.stop.margin, with_stop.stop.alpha, with_stop.stop.batch,
            with_stop.stop.max_worlds) == (0.1, 0.01, 5, 40)
    assert without.stop is None


def test_the_batches_stop_when_every_comparison_is_decided(tmp_path):
    exp = experiment_from_dict(doc(), str(tmp_path / "exp.toml"))
    looks: list = []
    out, err = run(exp, tmp_path / "runs", looks)
    r = out.report
    assert r.reason == "decided" and 5 <= r.stopped_at < 40 and r.stopped_at % 5 == 0
    assert [x.looks[-1] for x in looks] == list(range(5, r.stopped_at + 1, 5))  # one call per look
    c = r.comparisons[0]
    assert c.decision == "a_better" and c.low > 0 and c.worlds == r.stopped_at
    # the rule's counts are the fake's known outcomes on the worlds it looked at
    cfgs = [cf for cf in exp.configs if exp.worlds[cf.trial_id] < r.stopped_at]
    by_world: dict[int, dict[str, bool]] = {}
    for cf in cfgs:
        by_world.setdefault(exp.worlds[cf.trial_id], {})[cf.control.strategy] = climbs(cf)
    only_a = sum(w["robust"] and not (w["fa"] or w["baseline"]) for w in by_world.values())
    only_b = sum(not w["robust"] and (w["fa"] or w["baseline"]) for w in by_world.values())
    assert (c.counts.only_a, c.counts.only_b) == (only_a, only_b)
    # only the worlds looked at were recorded: every strategy of each, nothing after
    names = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert names == sorted(cf.file_stem + ".mcap" for cf in cfgs)
    assert len(out.sweep.paths) == len(cfgs) == 3 * r.stopped_at
    assert f"[stop] {r.stopped_at} worlds:" in err and "every comparison decided" in err


def known_report(exp, stop):
    """What the rule decides on the fake's known outcomes of every world, without any
    recording (analyze/sequential.py's `evaluate_stop` on a hand-made trials table)."""
    import polars as pl

    from climb.analyze.sequential import evaluate_stop

    rows = [{"control.strategy": c.control.strategy, "world": exp.worlds[c.trial_id],
             "outcome": "climbed" if climbs(c) else "riding_sphere", "status": "ok"}
            for c in exp.configs]
    return evaluate_stop(pl.DataFrame(rows), stop, available=stop.max_worlds)


def test_a_resume_keeps_the_worlds_and_reapplies_the_rule_from_the_start(tmp_path):
    src = str(tmp_path / "a.toml")
    full = experiment_from_dict(doc(), src)
    expected = known_report(full, full.stop)
    assert expected.reason == "decided" and 10 < expected.stopped_at < 40
    runs = tmp_path / "runs"
    first, _ = run(experiment_from_dict(doc(max=10), src), runs)
    assert first.report.reason == "max" and first.report.stopped_at == 10
    assert len(first.sweep.results) == 30
    # raise max: the 10 worlds are kept, and the rule, replayed from world 0, stops where
    # a run that was never stopped stops
    second, _ = run(full, runs)
    assert second.report.stopped_at == expected.stopped_at
    assert second.report.comparisons == expected.comparisons
    assert second.sweep.skipped == 30
    assert len(second.sweep.results) == 3 * (expected.stopped_at - 10)
    # add a comparison not decided yet (baseline vs fa): only new worlds are recorded, up
    # to its max; the first comparison stays decided
    more = doc(compare=[["robust", "best_other"], ["baseline", "fa"]],
               max=expected.stopped_at + 5)
    third, _ = run(experiment_from_dict(more, src), runs)
    assert third.sweep.skipped == 3 * expected.stopped_at
    assert len(third.sweep.results) == 15 and all(r.ok for r in third.sweep.results)
    assert third.report.reason == "max"
    assert [c.decision for c in third.report.comparisons] == ["a_better", "undecided"]
    assert len(list(runs.iterdir())) == 3 * (expected.stopped_at + 5)


@pytest.mark.slow  # a process pool per batch (spawn): 5-11 s on the shared machine
def test_climb_sweep_reports_when_and_why_it_stopped(tmp_path, capsys):
    """The CLI end to end: stop.json after every look, the report's section with the
    anytime-valid interval beside the naive one, the summary lines."""
    from climb.cli import main

    f = tmp_path / "seq.toml"
    f.write_text("""name = "seq"
[base]
duration_s = 7.5
control.rate_hz = 5.0
[random]
samples = 40
seed = 3
"sphere.radius_m" = { uniform = [0.04, 0.07] }
[grid]
"control.strategy" = ["robust", "fa", "baseline"]
[stop]
compare = [["robust", "best_other"]]
margin = 0.1
batch = 5
max = 30
""")
    out = tmp_path / "out"
    assert main(["sweep", str(f), "--out", str(out), "--workers", "1", "--trial-fn", FAKE]) == 0
    printed = capsys.readouterr().out
    state = json.loads((out / "stop.json").read_text())
    assert state["reason"] == "decided" and state["comparisons"][0]["decision"] == "a_better"
    n = state["stopped_at"]
    assert f"[stop] stopped after {n} worlds" in printed and "anytime-valid [" in printed
    summary = (out / "summary.md").read_text()
    section = summary[summary.index("## Stopping rule"):]
    assert f"Stopped after {n} of at most 30 worlds" in section
    assert "| robust vs best_other | " in section and "Waudby-Smith & Ramdas" in section
    assert json.loads((out / "sweep.json").read_text())["stop"]["batch"] == 5
    assert len(list((out / "runs").iterdir())) == 3 * n


def test_the_dry_run_names_the_rule_and_lists_only_worlds_below_max(tmp_path, capsys):
    from climb.cli import main

    f = tmp_path / "seq.toml"
    f.write_text("""name = "seq"
[random]
samples = 40
seed = 3
"sphere.radius_m" = { uniform = [0.04, 0.07] }
[grid]
"control.strategy" = ["robust", "fa"]
[stop]
compare = [["robust", "best_other"]]
max = 12
""")
    assert main(["sweep", str(f), "--out", str(tmp_path / "o"), "--dry-run"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "24 trials" in out[0]                       # 12 worlds x 2 strategies, not 40 x 2
    assert out[1].startswith("[stop]: robust vs best_other; alpha 0.05, margin 0, a look "
                             "every 20 worlds, at most 12")
    assert len(out) == 2 + 24
