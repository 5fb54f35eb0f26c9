"""Measured mechanisms behind the outcomes, per engine: where pybullet and MuJoCo differ.

    python benchmarks/engine_mechanisms.py data/engines [--where robot.lateral_friction_ratio=0.5 ...]

Reads the sweep's trials.parquet (analyze/ columns, ``physics.engine`` among them), keeps
the trials at the base config (or the --where filters), and measures from each recording
(the 60 Hz control-step messages):

- ``load``: mean robot–sphere normal force over the first 3 s, as a fraction of the
  robot's weight (19.53 kg x 9.81): how much of the robot rides on the sphere;
- ``drive``: the robot's forward speed over the ground / (omega r) while both tracks are
  commanded forward and the robot rides the sphere (load above half its weight): 1 = the
  tracks drive the robot, 0 = they only roll the sphere, -1 = the robot is carried
  backward on the rolling sphere at the belt speed ("riding the ball");
- ``pivot``: the robot's yaw rate during Motion 1 (c_r = 0, c_l = -v: pivoting about the
  right crawler), deg/s, and ``pivot y``: the lateral position of the turning centre in
  the robot frame (forward speed / yaw rate), m: where the robot pivots;
- ``riding``: the share of the trial the robot rides the sphere (robot–sphere load above
  half the robot's weight), and while it rides: ``lateral``, how far the sphere moves
  sideways under the robot (max |y - y at the start of riding| in the robot frame, m),
  and ``yaw``, how far the robot turns (max |yaw - yaw at the start of riding|, deg);
- ``sphere max``: the sphere's largest speed over the trial, m/s (a kicked sphere shows
  up here).
Prints a markdown table: medians over the trials of each (engine, strategy, outcome).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import polars as pl

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from climb.analyze.frames import _decode, sphere_load_n  # noqa: E402
from climb.config import TrialConfig  # noqa: E402
from climb.trialfile import read_trial  # noqa: E402
from climb.record.cli import parse_set  # noqa: E402

_V3 = pl.Struct({"x": pl.Float64, "y": pl.Float64, "z": pl.Float64})
STATE = pl.Struct({"pose": pl.Struct({"position": _V3, "orientation": pl.Struct(
    {"x": pl.Float64, "y": pl.Float64, "z": pl.Float64, "w": pl.Float64})}),
    "linear_velocity_m_s": _V3, "angular_velocity_rad_s": _V3, "yaw_rad": pl.Float64})
CMD = pl.Struct({"motion": pl.Int64, "c_left_rad_s": pl.Float64, "c_right_rad_s": pl.Float64})


def _state(rec, topic: str) -> dict[str, np.ndarray]:
    df = _decode(rec.topic(topic), topic, STATE)
    pos = df["pose"].struct.field("position").struct
    lin = df["linear_velocity_m_s"].struct
    ang = df["angular_velocity_rad_s"].struct
    return {"x": pos.field("x").to_numpy(), "y": pos.field("y").to_numpy(),
            "vx": lin.field("x").to_numpy(), "vy": lin.field("y").to_numpy(),
            "wz": ang.field("z").to_numpy(), "yaw": df["yaw_rad"].to_numpy()}


def mechanisms(path: str, cfg: TrialConfig) -> dict[str, float | None]:
    rec = read_trial(path)
    robot, sphere = _state(rec, "/robot/state"), _state(rec, "/sphere/state")
    cmd = _decode(rec.topic("/command"), "/command", CMD)
    motion = cmd["motion"].to_numpy()
    cl, cr = cmd["c_left_rad_s"].to_numpy(), cmd["c_right_rad_s"].to_numpy()
    load = sphere_load_n(rec.topic("/contacts"), "robot", "sphere")
    n = min(len(motion), len(load), len(robot["x"]), len(sphere["x"]))
    rate = 60.0
    weight = cfg.robot.mass_kg * 9.81
    omega_r = cfg.control.omega_rad_s * cfg.robot.sprocket_radius_m
    c, s = np.cos(robot["yaw"][:n]), np.sin(robot["yaw"][:n])
    fwd = robot["vx"][:n] * c + robot["vy"][:n] * s
    wz = robot["wz"][:n]
    # sphere x in the robot frame (yaw only) and its rate
    dx, dy = sphere["x"][:n] - robot["x"][:n], sphere["y"][:n] - robot["y"][:n]
    on = load[:n] > 1.0
    drive = (cl[:n] > 0) & (cr[:n] > 0) & on
    piv = motion[:n] == 1
    first = slice(0, min(n, int(3 * rate)))
    out: dict[str, float | None] = {"load": float(np.mean(load[first])) / weight}
    ride_drive = drive & (load[:n] > 0.5 * weight)
    out["drive"] = float(np.mean(fwd[ride_drive]) / omega_r) if ride_drive.sum() > 10 else None
    if piv.sum() > 10:
        w = float(np.mean(wz[piv]))
        out["pivot"] = math.degrees(w)
        out["pivot_y"] = float(np.mean(fwd[piv]) / w) if abs(w) > 1e-3 else None
    else:
        out["pivot"] = out["pivot_y"] = None
    sy = -dx * s + dy * c
    ride = load[:n] > 0.5 * weight
    out["riding"] = float(np.mean(ride))
    if ride.any():
        i0 = int(np.argmax(ride))
        out["lateral"] = float(np.max(np.abs(sy[ride] - sy[i0])))
        yaw_un = np.unwrap(robot["yaw"][:n])
        out["yaw"] = math.degrees(float(np.max(np.abs(yaw_un[ride] - yaw_un[i0]))))
    else:
        out["lateral"] = out["yaw"] = None
    out["sphere_max"] = float(np.max(np.hypot(sphere["vx"], sphere["vy"])))
    return out


def _med(values: list) -> str:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return "–" if not v else f"{float(np.median(v)):.2f}"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("folder", type=Path, help="a sweep's output folder (has trials.parquet)")
    ap.add_argument("--where", action="append", default=[], metavar="FIELD=VALUE",
                    help="keep trials with this config value (default: the base config's k, r, friction model)")
    ap.add_argument("--by-offset", action="store_true",
                    help="group also by offset band: y0 <= -0.1025 m (sphere under the right grousers) or not")
    args = ap.parse_args()
    df = pl.read_parquet(args.folder / "trials.parquet")
    base = TrialConfig()
    where = {"robot.lateral_friction_ratio": base.robot.lateral_friction_ratio,
             "robot.sprocket_radius_m": base.robot.sprocket_radius_m,
             "physics.friction_model": base.physics.friction_model}
    where.update(parse_set(args.where))
    for f, v in where.items():
        df = df.filter(pl.col(f) == v)
    groups: dict[tuple, list[dict]] = {}
    for row in df.iter_rows(named=True):
        if row["status"] != "ok":
            continue
        cfg = base.with_overrides({f: row[f] for f in where} | {"physics.engine": row["physics.engine"]})
        key = (row["physics.engine"], row["control.strategy"], row["outcome"] or "undecided")
        if args.by_offset:
            key = (row["physics.engine"], row["control.strategy"],
                   "y0 <= -0.1025" if row["start.y0_m"] <= -0.1025 else "y0 >= -0.0825", key[2])
        groups.setdefault(key, []).append(mechanisms(row["file"], cfg))
    print(f"trials: {df.height} ({', '.join(f'{k}={v}' for k, v in where.items())})\n")
    cols = ["load", "drive", "pivot", "pivot_y", "riding", "lateral", "yaw", "sphere_max"]
    band = "offsets | " if args.by_offset else ""
    print(f"| engine | strategy | {band}outcome | n | load on sphere, first 3 s (x weight) | "
          "ground speed riding, both tracks forward (x omega r) | Motion 1 yaw rate (deg/s) | pivot point y (m) | "
          "riding share | sphere sideways while riding (m) | robot yaw while riding (deg) | "
          "sphere max speed (m/s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|" + ("---|" if args.by_offset else ""))
    for key in sorted(groups):
        rows = groups[key]
        print("| " + " | ".join(key) + f" | {len(rows)} | "
              + " | ".join(_med([r[c] for r in rows]) for c in cols) + " |")
    for engine in sorted({k[0] for k in groups}):
        v = [r["sphere_max"] for k, rows in groups.items() if k[0] == engine for r in rows]
        print(f"\n{engine}: sphere's largest speed over all {len(v)} trials {max(v):.2f} m/s; "
              f"trials above 0.5 m/s: {sum(x > 0.5 for x in v)}")


if __name__ == "__main__":
    main()
