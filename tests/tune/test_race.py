"""Racing candidates ([stop] in tuning files, tune/race.py): the pairing, the decision, the
table's validation, and a study on synthetic recordings (tests/tune/tune_fakes.py) in
which a candidate clearly worse than the incumbent stops before the last world."""

from __future__ import annotations

import io

import pytest

from climb.errors import TuneError
from climb.tune.race import race, world_differences
from climb.tune.spec import RaceSpec, tuning_from_dict
from tests.tune.test_study_fake import FAKE, InProcess


def rows(outcomes, engines=("pybullet", "mujoco"), slots=True):
    """outcomes[w][e]: climbed in world w, engine e."""
    out = []
    for w, per in enumerate(outcomes):
        for j, e in enumerate(engines):
            out.append({"world": w, "physics.engine": e, "slot": j if slots else None,
                        "outcome": "climbed" if per[j] else "riding_sphere"})
    return out


def test_worlds_pair_trial_by_trial_and_average_over_engines():
    cand = rows([(1, 0), (0, 0), (1, 1)])
    inc = rows([(1, 1), (1, 0), (0, 1)])
    assert world_differences(cand, inc, before=3) == [-0.5, -0.5, 0.5]
    assert world_differences(cand, inc, before=2) == [-0.5, -0.5]
    # results written before slots existed pair by (world, engine)
    assert world_differences(rows([(1, 0)], slots=False), rows([(0, 0)]), 1) == [0.5]


def test_a_clearly_worse_candidate_is_stopped_an_equal_one_never():
    inc = rows([(1, 1)] * 40)
    worse = rows([(0, 0)] * 40)
    spec = RaceSpec(alpha=0.05, batch=4, margin=0.0)
    early = race(worse, inc, spec, before=4)
    assert not early.stop and early.worlds == 4 and early.estimate == -1.0
    late = race(worse, inc, spec, before=20)
    assert late.stop and late.high < 0 and "decided worse than #3" in late.text(3, 0.0)
    same = race(inc, inc, spec, before=40)
    assert not same.stop and same.low < 0 < same.high
    # with a margin a tie stops once it cannot be better by the margin
    mixed = rows([(w % 2, 1) for w in range(40)])
    assert race(mixed, mixed, RaceSpec(0.05, 4, 0.3), before=40).stop
    assert not race(mixed, mixed, RaceSpec(0.05, 4, 0.0), before=40).stop
    assert race([], inc, spec, before=40).stop is False


def doc(**stop):
    return {"name": "race", "family": "family",
            "study": {"trials": 3, "startup_trials": 1},
            "params": {"steer_inner": {"uniform": [-0.89, 1.0]}},
            "candidates": [{"steer_inner": -0.85}],
            "base": {"duration_s": 7.5, "control": {"rate_hz": 5.0}},
            "random": {"samples": 24, "seed": 3,
                       "start.y0_m": {"choice": [-0.08, -0.04, 0.0, 0.02]}},
            "stop": {"batch": 4, **stop}}


@pytest.mark.parametrize("stop, needle", [
    ({"bach": 4}, "[stop]: unknown key 'bach'; did you mean batch?"),
    ({"batch": 0}, "[stop] batch = 0: must be an integer >= 1"),
    ({"alpha": 0.0}, "[stop] alpha = 0.0: the error rate of each race"),
    ({"margin": 1.5}, "[stop] margin = 1.5"),
])
def test_a_bad_stop_table_gives_one_line(stop, needle):
    with pytest.raises(TuneError) as exc:
        tuning_from_dict(doc(**stop), "t.toml")
    assert needle in str(exc.value) and "\n" not in str(exc.value)


def test_the_race_is_no_part_of_the_fingerprint():
    a = tuning_from_dict(doc(), "t.toml")
    d = doc()
    del d["stop"]
    b = tuning_from_dict(d, "t.toml")
    assert a.fingerprint() == b.fingerprint()
    assert a.race == RaceSpec(0.05, 4, 0.0) and b.race is None
    assert a.race.looks(a.samples) == [4, 8, 12, 16, 20]


def test_a_worse_candidate_is_raced_out_before_the_last_world(tmp_path):
    """#0 (the family's defaults, steer_inner 0.5) climbs every world; #1 (steer_inner
    -0.85) none: it is stopped once its interval lies below 0, well before world 24."""
    from optuna.trial import TrialState

    from climb.tune.report import write_report
    from climb.tune.study import candidate_dir, run_study

    spec = tuning_from_dict(doc(), str(tmp_path / "race.toml"))
    err = io.StringIO()
    res = run_study(spec, tmp_path / "out", InProcess(1), progress_stream=err, tty=False,
                    trial_fn=FAKE)
    first, second, third = res.study.trials  # the defaults, [[candidates]] #1, a sampled one
    assert first.state == TrialState.COMPLETE and first.user_attrs["score"]["n"] == 24
    assert second.state == TrialState.PRUNED
    raced = second.user_attrs["raced"]
    assert raced["incumbent"] == 0 and raced["high"] < 0 and raced["worlds"] < 24
    assert raced["worlds"] % 4 == 0 and second.user_attrs["score"]["n"] == raced["worlds"]
    runs = list((candidate_dir(tmp_path / "out", 1) / "runs").iterdir())
    assert len(runs) == raced["worlds"]                   # the rest never ran
    assert f"#1 raced out after {raced['worlds']} worlds: decided worse than #0" in err.getvalue()
    text = write_report(spec, tmp_path / "out", res.study).read_text()
    n3 = third.user_attrs["score"]["n"]
    assert f"Trials run: {24 + raced['worlds'] + n3} of the 72" in text
    assert f"{1 + ('raced' in third.user_attrs)} raced out" in text
