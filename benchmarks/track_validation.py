"""Track-model validation table (the numbers docs/model.md quotes).

    python benchmarks/track_validation.py [--set physics.engine=mujoco] [--set robot.lateral_friction_ratio=0.5 ...]

Prints, for the configured model: straight-line speed vs omega*r; for each skid-steer
command (c_r, c_l) = (v, 0), (0, -v), (v, -v) at headings 0/30/45/90 deg, the yaw rate and
turning centre beside the no-slip skid-steer model; and the sphere rolled under a running
belt vs no-slip rolling; the braked robot pushed along/across its tracks at 0.9 and 1.1 x
the configured friction limit; the braked robot on a fixed box pushed the same way at 0.9 and
1.1 x the isotropic belt–obstacle limit. Runs in the engine of physics.engine (default pybullet).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from climb.config import TrialConfig  # noqa: E402
from climb.record.cli import parse_set  # noqa: E402
from tests.record.validation import (belt_roll, flat_drive, friction_slide, obstacle_slide, skid_steer,  # noqa: E402
                                     track_gauge_m)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--set", action="append", default=[])
    args = ap.parse_args()
    cfg = TrialConfig().with_overrides(parse_set(args.set))
    v, r, gauge = cfg.control.omega_rad_s, cfg.robot.sprocket_radius_m, track_gauge_m(cfg)
    print(f"model: engine={cfg.physics.engine} friction_model={cfg.physics.friction_model} "
          f"k={cfg.robot.lateral_friction_ratio} "
          f"r={r} m v={v} rad/s gauge={gauge} m")
    print("\n| test | heading | measured | model (no slip) | ratio |\n|---|---|---|---|---|")
    for h in (0.0, 45.0):
        m = flat_drive(cfg, v, v, h)
        print(f"| straight, forward speed m/s | {h:.0f} | {m.forward_m_s:.4f} | {v * r:.4f} | "
              f"{m.forward_m_s / (v * r):.3f} |")
    spreads = []
    for cr, cl in ((v, 0.0), (0.0, -v), (v, -v)):
        ref = skid_steer(cl, cr, r, gauge)
        rates = []
        for h in (0.0, 30.0, 45.0, 90.0):
            m = flat_drive(cfg, cl, cr, h)
            rates.append(m.yaw_rate_rad_s)
            print(f"| (c_r, c_l) = ({cr:g}, {cl:g}) yaw rate deg/s | {h:.0f} | "
                  f"{math.degrees(m.yaw_rate_rad_s):.1f} | {math.degrees(ref.yaw_rate_rad_s):.1f} | "
                  f"{m.yaw_rate_rad_s / ref.yaw_rate_rad_s:.2f} |")
            print(f"| (c_r, c_l) = ({cr:g}, {cl:g}) turning centre y m | {h:.0f} | {m.icr_y_m:+.3f} | "
                  f"{ref.icr_y_m:+.3f} | |")
        mean = sum(rates) / len(rates)
        spreads.append(f"({cr:g}, {cl:g}): mean {math.degrees(mean):.1f} deg/s, max deviation "
                       f"{100 * max(abs(x - mean) for x in rates) / abs(mean):.1f} %")
    for side in ("left", "right"):
        b = belt_roll(cfg, v, side=side)
        print(f"| sphere under running {side} belt, centre speed m/s | - | {b.center_speed_m_s:+.4f} | "
              f"{b.predicted_center_m_s:+.4f} | {b.center_speed_m_s / b.predicted_center_m_s:.3f} |")
        print(f"| sphere under running {side} belt, spin rad/s | - | {b.spin_rad_s:+.3f} | "
              f"{b.predicted_spin_rad_s:+.3f} | {b.spin_rad_s / b.predicted_spin_rad_s:.3f} |")
        print(f"| sphere under running {side} belt, deepest sphere contact mm | - | "
              f"{1000 * b.max_penetration_m:.2f} | 0 | |")
    for direction in ("longitudinal", "lateral"):
        for ratio in (0.9, 1.1):
            sl = friction_slide(cfg, direction, ratio)
            print(f"| braked robot pushed {direction}ly at {ratio:g} x mu m g (mu = {sl.expected_mu:.3f}), "
                  f"displacement in 1 s mm | - | {1000 * sl.displacement_m:.1f} | "
                  f"{'holds' if ratio < 1 else 'slides'} | |")
    for direction in ("longitudinal", "lateral"):
        for ratio in (0.9, 1.1):
            sl = obstacle_slide(cfg, direction, ratio)
            print(f"| braked robot on a fixed box pushed {direction}ly at {ratio:g} x mu m g "
                  f"(mu = {sl.expected_mu:.3f}, isotropic), displacement in 1 s mm | - | "
                  f"{1000 * sl.displacement_m:.1f} | {'holds' if ratio < 1 else 'slides'} | |")
    print("\nheading spread of the yaw rate (headings 0/30/45/90 deg):")
    for line in spreads:
        print("  " + line)


if __name__ == "__main__":
    main()
