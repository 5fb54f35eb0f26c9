"""Validate the recorder's heuristic end rules on recordings made without them.

    python benchmarks/end_rules.py FOLDER... [--workers 2] [--list] [--ended]
        [--hold-s 3] [--tol-m 0.02]

Every recording is stepped through the rules of record/scene.py (`RidingSteady`, the
objects the recorder itself uses, fed the recorded poses and loads: the same floats the
recorder's sensing had), and where a rule fires before the recording's end the recording
is cut there (every topic up to that step, as a trial the rule had ended would hold) and
classified again with `climb analyze`'s own classifier (`analyze_recording`). Printed: per
engine and strategy, the trials, how many a rule ends early, how many of those change
outcome or failure mode, and the simulated time saved; `--list`: every disagreement;
`--ended`: every trial a rule ends early. A recording that the recorder's rules ended
(climbed_over / tipped_over) is compared as it is: the heuristic rule can only end it
sooner. `--hold-s` / `--tol-m` try `riding_steady` with another hold time or tolerance
(``--tol-m inf``: no tolerance), the exploration its settings were chosen by
(docs/benchmarks.md).
"""

from __future__ import annotations

import argparse
import dataclasses
import glob
import json
import sys
from collections import defaultdict
from multiprocessing import Pool
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from climb.analyze.metrics import ANALYSIS_TOPICS, analyze_recording  # noqa: E402
from climb.config import TrialConfig  # noqa: E402
from climb.geometry import RobotFrame  # noqa: E402
from climb.record.scene import HEURISTIC_RULES  # noqa: E402
from climb.trialfile import TopicData, read_trial  # noqa: E402


def _cut(rec, t_ns: int):
    topics = {name: TopicData(td.schema_name, [t for t in td.log_time_ns if t <= t_ns],
                              td.data[:sum(1 for t in td.log_time_ns if t <= t_ns)])
              for name, td in rec.topics.items()}
    return dataclasses.replace(rec, topics=topics)


def _set_rule(hold_s: float | None, tol_m: float | None) -> None:
    from climb.record import scene
    if hold_s is not None:
        scene.RIDING_STEADY_S = hold_s
    if tol_m is not None:
        scene.RIDING_STEADY_TOL_M = tol_m


def one(path: str) -> dict | None:
    rec = read_trial(path, topics=set(ANALYSIS_TOPICS))
    full = analyze_recording(rec)
    if full["status"] != "ok" or not rec.config:
        return None
    cfg = TrialConfig.from_dict(rec.config, source=path)
    period_s = 1.0 / float(rec.trial_meta.get("control_rate_hz", 60.0))
    robot = [json.loads(d) for d in rec.topic("/robot/state").data]
    sphere = [json.loads(d) for d in rec.topic("/sphere/state").data]
    loads = [next((o["robot_load_n"] for o in json.loads(d)["obstacles"] if o["body"] == "sphere"), 0.0)
             for d in rec.topic("/obstacles/state").data]
    times = rec.topic("/robot/state").log_time_ns
    out = {"file": path, "engine": cfg.physics.engine, "strategy": cfg.control.strategy,
           "full": (full["outcome"], full["failure_mode"]), "t_end_s": times[-1] * 1e-9, "rule": None}
    for name, cls in HEURISTIC_RULES.items():
        rule = cls(cfg, period_s)
        for k, (r, s, load) in enumerate(zip(robot, sphere, loads)):
            p, o = r["pose"]["position"], r["pose"]["orientation"]
            frame = RobotFrame((p["x"], p["y"], p["z"]), (o["x"], o["y"], o["z"], o["w"]))
            sp = s["pose"]["position"]
            sphere_robot = frame.to_robot((sp["x"], sp["y"], sp["z"]))
            obs = type("Obs", (), {"sphere_robot": sphere_robot, "obstacle_loads_n": (("sphere", load),)})
            if rule.check(obs, None, [("sphere",)]):
                if k < len(times) - 1:
                    cut = analyze_recording(_cut(rec, times[k]))
                    out.update(rule=name, t_stop_s=times[k] * 1e-9, cut=(cut["outcome"], cut["failure_mode"]))
                break
        if out["rule"]:
            break
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--list", action="store_true", help="print every disagreement")
    ap.add_argument("--ended", action="store_true", help="print every trial a rule ends early")
    ap.add_argument("--hold-s", type=float, help="riding_steady's hold time (default: the recorder's)")
    ap.add_argument("--tol-m", type=float, help="riding_steady's tolerance (inf: none)")
    args = ap.parse_args()
    files = sorted(f for d in args.folders for f in glob.glob(str(Path(d) / "**" / "*.mcap"), recursive=True))
    with Pool(args.workers, initializer=_set_rule, initargs=(args.hold_s, args.tol_m)) as pool:
        rows = [r for r in pool.imap(one, files, chunksize=8) if r]
    table: dict = defaultdict(lambda: [0, 0, 0, 0.0, 0.0])
    bad = []
    for r in rows:
        for key in ((r["engine"], r["strategy"]), (r["engine"], "all"), ("all", "all")):
            t = table[key]
            t[0] += 1
            t[4] += r["t_end_s"]
            if r["rule"]:
                t[1] += 1
                t[3] += r["t_end_s"] - r["t_stop_s"]
                if r["cut"] != r["full"]:
                    t[2] += 1
        if r["rule"] and r["cut"] != r["full"]:
            bad.append(r)
    print(f"{len(rows)} trials ({len(files)} files) in {', '.join(args.folders)}"
          + (f"; riding_steady with hold {args.hold_s} s, tolerance {args.tol_m} m" if args.hold_s or args.tol_m else ""))
    print("| engine | strategy | trials | ended early | outcome or failure mode changed | simulated time saved |")
    print("|---|---|---|---|---|---|")
    for (engine, strategy), (n, early, changed, saved, total) in sorted(table.items()):
        print(f"| {engine} | {strategy} | {n} | {early} | {changed} ({100 * changed / n:.2f} %) | "
              f"{saved:.0f} of {total:.0f} s ({100 * saved / total:.1f} %) |")
    n, _, changed, _, _ = table[("all", "all")]
    print(f"agreement: {n - changed}/{n} ({100 * (n - changed) / n:.2f} %)")
    if args.list:
        for r in bad:
            print(f"- {Path(r['file']).name}: {r['full']} to t = {r['t_end_s']:.2f} s, "
                  f"{r['cut']} cut at {r['t_stop_s']:.2f} s ({r['rule']})")
    if args.ended:
        for r in rows:
            if r["rule"]:
                print(f"- {r['engine']} {Path(r['file']).name}: ended at {r['t_stop_s']:.2f} s of {r['t_end_s']:.2f} s "
                      f"({r['rule']}), {r['full'][0]}/{r['full'][1]} "
                      f"{'unchanged' if r['cut'] == r['full'] else 'CHANGED to ' + str(r['cut'])}")


if __name__ == "__main__":
    main()
