"""Scenario validation (docs/scenarios.md): prints the numbers the doc quotes.

    .venv/bin/python benchmarks/scenario_validation.py            # pybullet and MuJoCo
    .venv/bin/python benchmarks/scenario_validation.py pybullet   # one

1. The first obstacle between a running belt (3 rad/s, 0.1125 m/s) and the ground, robot
   held level: sphere (the paper's), lying cylinder (r = 0.05 m, 0.06 m long, across the
   belt) and box (0.1 x 0.06 x 0.1 m): centre speed and spin vs the no-slip rates
   (-v r / 2, -v r / (2 R)); a box must not roll.
2. The braked robot alone on an incline (ground friction 0.3, so mu = 0.255 and the
   friction angle atan(mu) = 14.3 deg along the tracks, 7.3 deg across them with k = 0.5):
   displacement over 1 s at 0.5, 0.9, 1.1 and 1.5 x the friction angle.
"""

import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from climb.config import ObstacleConfig, TrialConfig  # noqa: E402
from tests.record.validation import belt_roll, slope_hold  # noqa: E402


def main(engines: list[str]) -> None:
    rows_roll, rows_slope = [], []
    for engine in engines:
        e = {"physics.engine": engine}
        cyl = TrialConfig(obstacles=(ObstacleConfig(shape="cylinder", radius_m=0.05, length_m=0.06,
                                                    density_kg_m3=700.0),)).with_overrides(e)
        box = TrialConfig(obstacles=(ObstacleConfig(shape="box", length_m=0.1, width_m=0.06, height_m=0.1,
                                                    density_kg_m3=2000.0),)).with_overrides(e)
        for name, c in (("sphere", TrialConfig().with_overrides(e)), ("cylinder", cyl), ("box", box)):
            for side in ("left", "right"):
                r = belt_roll(c, 3.0, side=side)
                rows_roll.append(f"| {engine} | {name} | {side} | {r.center_speed_m_s:.4f} ({r.predicted_center_m_s:.4f}) | "
                                 f"{r.spin_rad_s:.3f} ({r.predicted_spin_rad_s:.3f}) | {r.turned_deg:.1f} | "
                                 f"{r.max_penetration_m * 1000:.2f} |")
        low = TrialConfig().with_overrides({"ground.friction": 0.3, **e})
        for yaw, label in ((0.0, "along the tracks"), (90.0, "across the tracks")):
            angle = math.degrees(math.atan(0.255 * (0.5 if yaw else 1.0)))
            for ratio in (0.5, 0.9, 1.1, 1.5):
                h = slope_hold(low, round(ratio * angle, 3), yaw)
                rows_slope.append(f"| {engine} | {label} | {h.friction_angle_deg:.2f} | {h.slope_deg:.2f} | "
                                  f"{h.displacement_m:.4f} |")
    print("| engine | obstacle | belt side | centre speed m/s (no-slip) | spin rad/s (no-slip) | turned deg | "
          "max penetration mm |")
    print("|---|---|---|---|---|---|---|")
    print("\n".join(rows_roll))
    print()
    print("| engine | pulled | friction angle deg | slope deg | displacement in 1 s (m) |")
    print("|---|---|---|---|---|")
    print("\n".join(rows_slope))


if __name__ == "__main__":
    main(sys.argv[1:] or ["pybullet", "mujoco"])
