"""How long `climb replay --save` takes to turn one 20 s trial (1,201 steps at 60 Hz) into an .rrd.

    .venv/bin/python benchmarks/replay_bench.py [TRIAL.mcap] [--repeat N]

Without a file it records a 20 s trial first (record.runner.run_trial, strategy fa,
y0 = -0.1425 m). Prints the median and best of N runs for each stage: read the MCAP
(read_trial), analysis (analyze.metrics, as `climb replay` runs it), columns (pure
decoding), rrd (rerun send_columns + save), and the total. Target: total <= 1 s on a
2-core machine. It measures; it asserts nothing.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from climb.config import TrialConfig
from climb.record.runner import run_trial


def make_trial(out_dir: Path) -> tuple[Path, str]:
    cfg = TrialConfig().with_overrides({"control.strategy": "fa", "start.y0_m": -0.1425,
                                        "duration_s": 20.0, "stop_early": False})
    return run_trial(cfg, out_dir).path, "recorded (record.runner.run_trial, fa, y0 -0.1425, 20 s)"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("mcap", nargs="?", type=Path)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()

    from climb.trialfile import read_trial
    from climb.replay.columns import replay_data
    from climb.replay.load import analyze
    from climb.replay.rerun_io import write_rrd

    with tempfile.TemporaryDirectory(prefix="replay-bench-") as tmp:
        tmpdir = Path(tmp)
        if args.mcap is not None:
            mcap, source = args.mcap, "given"
        else:
            mcap, source = make_trial(tmpdir)
        stages: dict[str, list[float]] = {k: [] for k in ("read", "analysis", "columns", "rrd", "total")}
        for i in range(args.repeat):
            t0 = time.perf_counter()
            rec = read_trial(mcap)
            t1 = time.perf_counter()
            analysis, note = analyze(rec)
            t2 = time.perf_counter()
            data = replay_data(rec, analysis=analysis, analysis_note=note)
            t3 = time.perf_counter()
            rrd = write_rrd(data, tmpdir / f"bench{i}.rrd")
            t4 = time.perf_counter()
            for k, v in zip(stages, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t4 - t0)):
                stages[k].append(v)
        n = len(data.stability.t_ns)
        print(f"trial: {mcap.name} ({source}), {mcap.stat().st_size / 1e6:.2f} MB, {n} steps, "
              f"{data.end_t_ns / 1e9:.2f} s simulated, {int(data.contacts.lengths.sum())} contacts, "
              f"analysis {'ok' if analysis is not None else 'unavailable: ' + str(note)}")
        print(f"rrd: {rrd.stat().st_size / 1e6:.2f} MB; {args.repeat} runs")
        for k, v in stages.items():
            print(f"  {k:9s} median {statistics.median(v) * 1e3:7.1f} ms   best {min(v) * 1e3:7.1f} ms")
        total = statistics.median(stages["total"])
        print(f"total (median) {total:.3f} s: {'within' if total <= 1.0 else 'OVER'} the 1 s target")
        # The whole command, as a user runs it: interpreter start, imports (rerun alone takes
        # a good part of a second), conversion, file written.
        import subprocess

        climb = Path(sys.executable).with_name("climb")
        py = [sys.executable, "-c", "import rerun"]
        imp, cli = [], []
        for i in range(3):
            t0 = time.perf_counter()
            subprocess.run(py, check=True, capture_output=True)
            imp.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            subprocess.run([str(climb), "replay", str(mcap), "--save", str(tmpdir / "cli.rrd")],
                           check=True, capture_output=True)
            cli.append(time.perf_counter() - t0)
        print(f"python -c 'import rerun': median {statistics.median(imp):.2f} s; "
              f"`climb replay FILE --save OUT.rrd` end to end: median {statistics.median(cli):.2f} s "
              f"(3 runs)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
