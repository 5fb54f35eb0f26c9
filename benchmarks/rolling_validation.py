"""Rolling resistance in every engine: the free-roll rig's decelerations (docs/engine-models.md).

    python benchmarks/rolling_validation.py [--engines pybullet,mujoco,ode] [--speeds 0.1,0.3]
                                            [--rho 0.0005,0.002,0.005,0.01] [--set FIELD=VALUE ...]

For each engine, rolling-resistance lever arm rho (``sphere.rolling_friction``, m) and
launch speed: the paper's sphere launched rolling without slip on level ground
(tests/record/validation.py `free_roll`), its measured deceleration beside 5/7 g rho / R, the
ratio, when it stopped and its speed at the end, and the largest deviation of any ratio
from 1 (tests/record/test_rolling.py holds it within 5 %). Then the sphere released at
rest on inclines of 3 deg (rolling resistance of 0.005 m holds it) and 8 deg (it rolls).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from climb.cliargs import parse_set  # noqa: E402
from climb.config import TrialConfig  # noqa: E402
from tests.record.validation import free_roll, slope_roll  # noqa: E402


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--engines", default="pybullet,mujoco,ode")
    ap.add_argument("--speeds", default="0.1,0.3")
    ap.add_argument("--rho", default="0.0005,0.002,0.005,0.01")
    ap.add_argument("--set", action="append", default=[])
    args = ap.parse_args()
    base = TrialConfig().with_overrides(parse_set(args.set))
    print(f"sphere R = {base.sphere.radius_m} m, m = {base.sphere.mass_kg:.3f} kg, "
          f"ground.friction = {base.ground.friction}, sphere.friction = {base.sphere.friction}, "
          f"dt = {base.physics.timestep_s:.6g} s")
    print("\n| engine | rho (m) | C_rr = rho/R | speed (m/s) | deceleration (m/s^2) | 5/7 g rho/R | ratio "
          "| stopped after (s) | final speed (m/s) |\n|---|---|---|---|---|---|---|---|---|")
    worst = 0.0
    for engine in [e.strip() for e in args.engines.split(",") if e.strip()]:
        for rho in _floats(args.rho):
            for v in _floats(args.speeds):
                cfg = base.with_overrides({"physics.engine": engine, "sphere.rolling_friction": rho})
                r = free_roll(cfg, speed_m_s=v)
                if not math.isnan(r.ratio):
                    worst = max(worst, abs(r.ratio - 1.0))
                print(f"| {engine} | {rho:g} | {rho / cfg.sphere.radius_m:.3g} | {v:g} | "
                      f"{r.deceleration_m_s2:.4f} | {r.predicted_m_s2:.4f} | {r.ratio:.4f} | "
                      f"{r.stopped_after_s:.3f} | {r.final_speed_m_s:.1e} |")
    print(f"\nlargest |ratio - 1|: {100 * worst:.2f} %")
    rho = 0.005
    print(f"\nReleased at rest on an incline, rho = {rho} m (holds up to atan(rho/R) = "
          f"{math.degrees(math.atan(rho / base.sphere.radius_m)):.2f} deg), 2 s:\n")
    print("| engine | slope (deg) | should hold | mean speed (mm/s) | acceleration (m/s^2) | predicted |\n"
          "|---|---|---|---|---|---|")
    for engine in [e.strip() for e in args.engines.split(",") if e.strip()]:
        for slope in (3.0, 8.0):
            cfg = base.with_overrides({"physics.engine": engine, "sphere.rolling_friction": rho})
            s = slope_roll(cfg, slope)
            print(f"| {engine} | {slope:g} | {'yes' if s.holds else 'no'} | {1000 * s.mean_speed_m_s:.2f} | "
                  f"{s.acceleration_m_s2:.4f} | {s.predicted_m_s2:.4f} |")


if __name__ == "__main__":
    main()
