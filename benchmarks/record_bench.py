"""What a trial costs beyond its physics: physics only, the closed loop, and recording,
per engine, interleaved in one run.

    python benchmarks/record_bench.py [--engine pybullet mujoco ode] [--repeat 5]
        [--strategy fa] [--y0 -0.1425] [--duration 20] [--rate HZ] [--writer inline process]
        [--no-window]

For each engine and each repeat, interleaved (engine by engine, mode by mode), the same
20 s trial (`fa`, y0 = -0.1425 m, 60 Hz, ``stop_early = false``) from the same settled
start:
1. ``physics_only``: the recorded commands replayed open-loop (set_tracks + the physics
   steps, nothing read or written; each engine is deterministic, so this is the same
   trajectory).
2. ``closed_loop``: `record.runner.record_episode` with a recorder that drops everything: readers,
   the contact window, sensing and the controller, what a trial costs before recording.
3. ``inline`` (and/or ``process``): the full `record_episode` with `record.recorder.TrialRecorder`
   writing the MCAP in the simulation process (what sweep workers do) or in its writer
   process (`climb record`), timed until the file is closed and renamed.

Printed per engine, as the median (and best) over the repeats of ratios measured within
one repeat (robust to other load): ``closed_loop_cpu_percent`` = CPU of 2 minus CPU of 1,
over CPU of 1 (target <= 10 % at 60 Hz); ``recording_inline_cpu_percent`` = CPU of 3
(inline) minus CPU of 2, over CPU of 1 (target <= 15 %); for the writer process,
``recording_cpu_in_simulation_percent`` (the simulation's extra CPU) and
``writer_process_cpu_percent`` (the child's CPU), same denominator; wall-time ratios
beside them. The load average is printed before and after (`uptime`'s first figure).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from climb.config import TrialConfig  # noqa: E402
from climb.strategies.loader import load_strategy  # noqa: E402
from climb.trialfile import read_trial  # noqa: E402
from climb.record.engines import make_world  # noqa: E402
from climb.record.recorder import TrialRecorder, prestart  # noqa: E402
from climb.record.episode import Episode, control_substeps  # noqa: E402
from climb.record.runner import record_episode  # noqa: E402
from climb.record.scene import draw_perturbation, settle  # noqa: E402


class NullRecorder:
    """Drops every message: the closed loop without recording."""

    message_count = 0

    def step(self, *args) -> None:
        pass

    def write(self, *args) -> None:
        pass

    def add_metadata(self, *args) -> None:
        pass

    def add_attachment(self, *args) -> None:
        pass


def engine_available(engine: str) -> str | None:
    """None, or why `engine` cannot run here (ODE needs libode8)."""
    try:
        with make_world(TrialConfig().with_overrides({"physics.engine": engine})):
            return None
    except Exception as exc:  # noqa: BLE001 - reported, the other engines still run
        return f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"


def _cpu_s(pid: int) -> float:
    """CPU seconds (user + system) a process has used so far (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def run_modes(cfg: TrialConfig, modes: list[str], tmp: Path, i: int, commands: list | None
              ) -> tuple[dict[str, tuple[float, float, float]], list]:
    """{mode: (wall s, CPU s, writer process CPU s)} of one repeat, and the commands."""
    n_sub = control_substeps(cfg)
    pert = draw_perturbation(cfg)
    loaded = load_strategy(cfg.control.strategy)
    out: dict[str, tuple[float, float, float]] = {}
    for mode in modes:
        if mode == "physics_only" and commands is None:
            continue  # needs the commands of a recorded repeat (run after one)
        if mode == "process":
            prestart()  # as run_trial: the writer process starts while the world settles
        with make_world(cfg) as w:
            settle(w, cfg, pert)
            c0, t0 = time.process_time(), time.perf_counter()
            if mode == "physics_only":
                for cl, cr in commands[:-1]:
                    w.set_tracks(cl, cr)
                    for _ in range(n_sub):
                        w.step()
                out[mode] = (time.perf_counter() - t0, time.process_time() - c0, 0.0)
                continue
            if mode == "closed_loop":
                record_episode(Episode(w, cfg, keep_window=False), NullRecorder(), loaded, loaded.build(cfg), pert)
                out[mode] = (time.perf_counter() - t0, time.process_time() - c0, 0.0)
                continue
            path = tmp / f"{cfg.physics.engine}_{mode}_{i}.mcap"
            writer = TrialRecorder(path, writer=mode)
            pid = writer._child.proc.pid if mode == "process" else None
            w0 = _cpu_s(pid) if pid else 0.0
            record_episode(Episode(w, cfg), writer, loaded, loaded.build(cfg), pert)
            writer.close()
            out[mode] = (time.perf_counter() - t0, time.process_time() - c0,
                         _cpu_s(pid) - w0 if pid else 0.0)
            if commands is None:
                commands = [(c["c_left_rad_s"], c["c_right_rad_s"])
                            for c in read_trial(path).topic("/command").decoded()]
                out.update(run_modes(cfg, ["physics_only"], tmp, i, commands)[0])
    return out, commands or []


def figures(runs: list[dict[str, tuple[float, float, float]]], pick) -> dict[str, float]:
    """Per-repeat ratios (percent of the physics-only CPU / wall time), then `pick` over repeats."""
    def ratio(f) -> float:
        vals = [f(r) for r in runs]
        return round(pick(vals), 1)

    phys_cpu = lambda r: r["physics_only"][1]  # noqa: E731
    phys_wall = lambda r: r["physics_only"][0]  # noqa: E731
    out = {"closed_loop_cpu_percent": ratio(lambda r: 100 * (r["closed_loop"][1] - phys_cpu(r)) / phys_cpu(r)),
           "closed_loop_wall_percent": ratio(lambda r: 100 * (r["closed_loop"][0] - phys_wall(r)) / phys_wall(r))}
    if "inline" in runs[0]:
        out["recording_inline_cpu_percent"] = ratio(
            lambda r: 100 * (r["inline"][1] - r["closed_loop"][1]) / phys_cpu(r))
        out["trial_inline_cpu_over_physics"] = ratio(lambda r: r["inline"][1] / phys_cpu(r) * 100) / 100
    if "process" in runs[0]:
        out["recording_cpu_in_simulation_percent"] = ratio(
            lambda r: 100 * (r["process"][1] - r["closed_loop"][1]) / phys_cpu(r))
        out["writer_process_cpu_percent"] = ratio(lambda r: 100 * r["process"][2] / phys_cpu(r))
        out["recording_process_wall_percent"] = ratio(
            lambda r: 100 * (r["process"][0] - r["closed_loop"][0]) / r["closed_loop"][0])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engine", nargs="+", default=["pybullet", "mujoco", "ode"])
    ap.add_argument("--strategy", default="fa")
    ap.add_argument("--y0", type=float, default=-0.1425)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rate", type=float, default=None, help="control (= log) rate, Hz (default: config)")
    ap.add_argument("--writer", nargs="+", choices=("inline", "process"), default=["inline"],
                    help="recording modes to time (default: inline, what sweep workers use)")
    ap.add_argument("--no-window", action="store_true",
                    help="drop /contacts/window (as schema 2 recorded): what the window costs")
    args = ap.parse_args()
    if args.no_window:
        TrialRecorder.window = lambda self, *a: None  # type: ignore[method-assign]
    load0 = os.getloadavg()[0]
    engines, skipped = [], {}
    for e in args.engine:
        why = engine_available(e)
        if why is None:
            engines.append(e)
        else:
            skipped[e] = why
    modes = ["closed_loop", *args.writer, "physics_only"]
    runs: dict[str, list] = {e: [] for e in engines}
    info: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for e in engines:  # warm-up, not timed: imports, the model hash, first-call caches
            run_modes(TrialConfig().with_overrides({
                "control.strategy": args.strategy, "start.y0_m": args.y0, "duration_s": 0.5,
                "stop_early": False, "physics.engine": e}), modes, Path(tmp), -1, None)
        commands: dict[str, list | None] = {e: None for e in engines}
        for i in range(args.repeat):
            for e in (engines if i % 2 == 0 else engines[::-1]):
                cfg = TrialConfig().with_overrides({
                    "control.strategy": args.strategy, "start.y0_m": args.y0, "duration_s": args.duration,
                    "stop_early": False, "physics.engine": e,
                    **({"control.rate_hz": args.rate} if args.rate else {})})
                order = modes if i % 2 == 0 else [*args.writer, "closed_loop", "physics_only"]
                res, commands[e] = run_modes(cfg, order, Path(tmp), i, commands[e])
                runs[e].append(res)
                n_sub = control_substeps(cfg)
                info[e] = {"control_rate_hz": cfg.control.rate_hz, "physics_steps": (len(commands[e]) - 1) * n_sub,
                           "control_steps": len(commands[e])}
    report = {"trial": {"strategy": args.strategy, "y0_m": args.y0, "duration_s": args.duration},
              "contacts_window": not args.no_window,
              "repeats": args.repeat, "load_average_1min_before": round(load0, 2)}
    for e in engines:
        steps = info[e]["physics_steps"]
        report[e] = {**info[e],
                     "physics_only_steps_per_s": round(steps / statistics.median(r["physics_only"][0] for r in runs[e])),
                     "physics_cpu_us_per_control_step": round(
                         1e6 * statistics.median(r["physics_only"][1] for r in runs[e]) / info[e]["control_steps"], 1),
                     "median": figures(runs[e], statistics.median), "best": figures(runs[e], min),
                     "cpu_s": {m: [round(r[m][1], 3) for r in runs[e]] for m in runs[e][0]},
                     "wall_s": {m: [round(r[m][0], 3) for r in runs[e]] for m in runs[e][0]}}
    for e, why in skipped.items():
        report[e] = {"skipped": why}
    report["load_average_1min_after"] = round(os.getloadavg()[0], 2)
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
