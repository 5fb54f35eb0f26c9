"""What the [stop] rule (analyze/sequential.py) costs and saves.

    python benchmarks/sequential_bench.py                      # operating characteristics
    python benchmarks/sequential_bench.py --replay DIR/trials.parquet   # a recorded benchmark
    python benchmarks/sequential_bench.py --race DIR/trials.parquet     # racing, replayed
    python benchmarks/sequential_bench.py --fake-study 40               # a tuning study, fake trials

1. **Operating characteristics** (always): simulated studies of one comparison with known
   success probabilities (d = +1 with p_only_a, -1 with p_only_b), a look every `--batch`
   worlds up to `--max`: the share of each decision, the false-decision rate, and the
   worlds to a decision (mean, median, 90th percentile), beside Wald's bound for any test
   at the same level that knew the effect: ln(2/alpha) / KL_inf, KL_inf = p+ ln(p+/r) +
   p- ln(p-/r) with r = (p+ + p-)/2 (the closest distribution with Delta = 0).
2. **--replay**: the rule of a `[stop]` table (`--compare robust best_other`, batch, margin,
   alpha) replayed over a recorded benchmark's trials.parquet (its `world` column, analyze's
   outcomes), per engine: where it would have stopped, the anytime-valid interval beside the
   naive one, and the trials it would not have run.
3. **--race**: racing (tune/race.py) replayed on recorded outcomes: every strategy of the
   table as a candidate against `--incumbent` (default robust) on the same worlds, all
   engines of a world paired trial by trial, a look every `--race-batch` worlds: the worlds
   after which each candidate would have been stopped, and the trials saved.
4. **--fake-study N**: the real `climb tune` loop (tune/study.py: optuna TPE, the sweep
   machinery, analyze) on synthetic recordings whose outcome is a known function of the
   candidate (tests/tune/tune_fakes.py: climbed iff steer_inner > 10 y0, y0 uniform in
   +-0.08 m), N candidates on `--fake-worlds` worlds (tune.toml's layout: 60 worlds, the
   median pruner after 6 and 20 worlds from the 9th candidate on), with optuna's pruner
   alone and with [stop] beside it (a look every `--race-batch` worlds): the trials each
   study ran.
"""

from __future__ import annotations

import argparse
import io
import math
import shutil
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from climb.analyze.sequential import StopSpec, evaluate_stop, simulate  # noqa: E402

EFFECTS = [(0.30, 0.40), (0.22, 0.36), (0.18, 0.30), (0.10, 0.30), (0.05, 0.30), (0.0, 0.30),
           (0.0, 0.10), (-0.18, 0.30)]


def wald_worlds(delta: float, q: float, alpha: float) -> float | None:
    pa, pb = (q + delta) / 2, (q - delta) / 2
    if delta == 0 or pa <= 0 or pb < 0:
        return None
    r = q / 2
    kl = sum(p * math.log(p / r) for p in (pa, pb) if p > 0)
    return math.log(2 / alpha) / kl


def characteristics(args) -> None:
    print(f"operating characteristics: {args.studies} simulated studies per row, alpha "
          f"{args.alpha}, margin {args.margin}, max {args.max} worlds")
    print(f"{'Delta':>6} {'discord':>7} {'batch':>5} | {'A better':>8} {'B better':>8} "
          f"{'within':>7} {'undecid':>7} | {'false':>6} {'ever':>6} | worlds: {'mean':>5} "
          f"{'median':>6} {'p90':>5} | Wald bound")
    for batch in args.batches:
        for delta, q in EFFECTS:
            t0 = time.perf_counter()
            s = simulate((q + delta) / 2, (q - delta) / 2, studies=args.studies, batch=batch,
                         max_worlds=args.max, alpha=args.alpha, margin=args.margin, seed=1)
            p90 = _p90(delta, q, batch, args)
            w = wald_worlds(delta, q, args.alpha)
            print(f"{delta:+6.2f} {q:7.2f} {batch:5d} | {s.decided['a_better']:8.3f} "
                  f"{s.decided['b_better']:8.3f} {s.decided['within_margin']:7.3f} "
                  f"{s.decided['undecided']:7.3f} | {s.false_at_stop:6.4f} {s.false_ever:6.4f} | "
                  f"       {s.mean_worlds:5.0f} {s.median_worlds:6.0f} {p90:5.0f} | "
                  f"{'-' if w is None else f'{w:.0f}'}   ({time.perf_counter() - t0:.2f} s)")


def _p90(delta: float, q: float, batch: int, args) -> float:
    """The 90th percentile of the worlds to a decision (same draws as `simulate`)."""
    import numpy as np

    from climb.analyze.sequential import log_capital

    rng = np.random.default_rng(1)
    pa, pb = (q + delta) / 2, (q - delta) / 2
    u = rng.random((args.studies, args.max))
    d = np.where(u < pa, 1.0, np.where(u < pa + pb, -1.0, 0.0))
    pts = [0.0] + ([-args.margin, args.margin] if args.margin > 0 else [])
    up, down = log_capital(d, pts, args.alpha)
    thr = math.log(2 / args.alpha)
    looks = np.array(StopSpec((), args.margin, args.alpha, batch, args.max).looks()) - 1
    dec = (up[:, 0, looks] >= thr) | (down[:, 0, looks] >= thr)
    if args.margin > 0:
        dec |= (up[:, 1, looks] >= thr) & (down[:, 2, looks] >= thr)
    n = np.where(dec.any(1), looks[dec.argmax(1)] + 1, args.max)
    return float(np.percentile(n, 90))


def replay(args) -> None:
    import polars as pl

    from climb.analyze.stop_tables import stop_lines

    t = pl.read_parquet(args.replay)
    n_worlds = t["world"].n_unique()
    strategies = t["control.strategy"].unique().to_list()
    engines = t["physics.engine"].unique().to_list() if "physics.engine" in t.columns else [None]
    a, b = args.compare
    for batch in args.batches:
        spec = StopSpec(((a, b),), args.margin, args.alpha, batch, min(args.max, n_worlds))
        r = evaluate_stop(t, spec, group_fields=["physics.engine"], pair_fields=["physics.engine"])
        print(f"\n{args.replay}: {n_worlds} worlds x {len(strategies)} strategies x "
              f"{len(engines)} engines = {t.height} trials; [stop] {a} vs {b}, batch {batch}, "
              f"margin {args.margin}, alpha {args.alpha}")
        print("\n".join(stop_lines(r)))
        for c in r.comparisons:
            print(f"    {c.group_text}: decided at {c.decided_at} worlds")
        if r.stopped_at is not None:
            used = r.stopped_at * len(strategies) * len(engines)
            print(f"  trials: {used} of {t.height} ({100 * used / t.height:.0f} %) for the same "
                  f"decision in every engine; {t.height - used} not run")


def race_replay(args) -> None:
    import polars as pl

    from climb.tune.race import race
    from climb.tune.spec import RaceSpec

    t = pl.read_parquet(args.race)
    n_worlds = t["world"].n_unique()
    engines = sorted(t["physics.engine"].unique().to_list())
    rows = {s: [{"world": r["world"], "physics.engine": r["physics.engine"],
                 "outcome": r["outcome"]} for r in sub.iter_rows(named=True)]
            for (s,), sub in t.group_by(["control.strategy"])}
    inc = rows[args.incumbent]
    spec = RaceSpec(args.alpha, args.race_batch, args.race_margin)
    print(f"\nracing replayed on {args.race}: incumbent {args.incumbent}, {n_worlds} worlds x "
          f"{len(engines)} engines; a look every {spec.batch} worlds, alpha {spec.alpha}, "
          f"margin {spec.margin}")
    full = total = 0
    for s in sorted(rows):
        if s == args.incumbent:
            continue
        stopped = None
        for n in spec.looks(n_worlds):
            v = race(rows[s], inc, spec, n)
            if v.stop:
                stopped = v
                break
        worlds = stopped.worlds if stopped is not None else n_worlds
        full += n_worlds * len(engines)
        total += worlds * len(engines)
        final = race(rows[s], inc, spec, n_worlds)
        print(f"  {s}: candidate - incumbent {100 * final.estimate:+.1f} points over all "
              f"{n_worlds} worlds; " + (f"stopped after {worlds} worlds "
                                        f"[{100 * stopped.low:+.1f}, {100 * stopped.high:+.1f}]"
                                        if stopped else "never stopped"))
    print(f"  trials for these candidates: {total} of {full} ({100 * total / full:.0f} %)")


def fake_study(args) -> None:
    from climb.sweep.backends import LocalBackend
    from climb.tune.report import study_cost
    from climb.tune.spec import tuning_from_dict
    from climb.tune.study import run_study

    class InProcess(LocalBackend):
        def run(self, jobs, out_dir, trial_fn):
            from climb.sweep.jobs import run_job

            for j in jobs:
                yield run_job(j.cfg_json, str(out_dir), trial_fn)

    def doc(race: bool) -> dict:
        d = {"name": "fake", "family": "family",
             "study": {"trials": args.fake_study, "startup_trials": 8, "seed": 0},
             "pruning": {"pruner": "median", "stages": args.fake_stages, "startup_trials": 8},
             "params": {"steer_inner": {"uniform": [-0.89, 1.0]}},
             "base": {"duration_s": 7.5, "control": {"rate_hz": 5.0}},
             "random": {"samples": args.fake_worlds, "seed": 11,
                        "start.y0_m": {"uniform": [-0.08, 0.08]}}}
        if race:
            d["stop"] = {"batch": args.race_batch, "alpha": args.alpha}
        return d

    sys.path.insert(0, str(REPO / "tests"))
    for race in (False, True):
        tmp = Path(tempfile.mkdtemp(prefix="climb-seqbench-"))
        try:
            spec = tuning_from_dict(doc(race), str(tmp / "fake.toml"))
            t0 = time.perf_counter()
            res = run_study(spec, tmp / "out", InProcess(1), progress_stream=io.StringIO(),
                            tty=False, trial_fn="tests.tune.tune_fakes:fake_tune_trial")
            trials = res.study.get_trials(deepcopy=False)
            ran, full, raced, pruned = study_cost(spec, trials)
            best = res.study.best_trial
            print(f"  {'with [stop] (batch ' + str(args.race_batch) + ')' if race else 'median pruner only':<26}: "
                  f"{len(trials)} candidates, {ran} of {full} trials ({100 * ran / full:.0f} %), "
                  f"{pruned} pruned, {raced} raced out, best #{best.number} climbed "
                  f"{best.user_attrs['score']['climbed']}/{best.user_attrs['score']['n']}, "
                  f"{time.perf_counter() - t0:.0f} s")
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--studies", type=int, default=5000)
    ap.add_argument("--batches", type=int, nargs="+", default=[20, 10])
    ap.add_argument("--max", type=int, default=400)
    ap.add_argument("--alpha", type=float, default=0.05)
    ap.add_argument("--margin", type=float, default=0.10)
    ap.add_argument("--no-oc", action="store_true", help="skip the operating characteristics")
    ap.add_argument("--replay", type=Path, help="a recorded benchmark's trials.parquet")
    ap.add_argument("--compare", nargs=2, default=["robust", "best_other"])
    ap.add_argument("--race", type=Path, help="a recorded benchmark's trials.parquet")
    ap.add_argument("--incumbent", default="robust")
    ap.add_argument("--race-batch", type=int, default=6)
    ap.add_argument("--race-margin", type=float, default=0.0)
    ap.add_argument("--fake-study", type=int, default=0, metavar="N")
    ap.add_argument("--fake-worlds", type=int, default=60)
    ap.add_argument("--fake-stages", type=int, nargs="*", default=[6, 20],
                    help="the median pruner's stages (tune.toml's: 6 20)")
    args = ap.parse_args()
    if not args.no_oc:
        characteristics(args)
    if args.replay:
        replay(args)
    if args.race:
        race_replay(args)
    if args.fake_study:
        print(f"\ntuning study, fake trials: {args.fake_study} candidates x "
              f"{args.fake_worlds} worlds (median pruner after {args.fake_stages} worlds, "
              "from the 9th candidate on, as tune.toml)")
        fake_study(args)


if __name__ == "__main__":
    main()
