"""Track-model validation table (the numbers docs/model.md quotes).

    python benchmarks/track_validation.py [--set robot.lateral_friction_ratio=0.5 ...]

Prints, for the configured model: straight-line speed vs omega*r; for each skid-steer
command (c_r, c_l) = (v, 0), (0, -v), (v, -v) at headings 0/30/45/90 deg, the yaw rate and
turning centre beside the no-slip skid-steer model; and the sphere rolled under a running
belt vs no-slip rolling.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from climb.config import TrialConfig  # noqa: E402
from record.cli import parse_set  # noqa: E402
from record.validation import belt_roll, flat_drive, skid_steer, track_gauge_m  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--set", action="append", default=[])
    args = ap.parse_args()
    cfg = TrialConfig().with_overrides(parse_set(args.set))
    v, r, gauge = cfg.control.omega_rad_s, cfg.robot.sprocket_radius_m, track_gauge_m(cfg)
    print(f"model: friction_model={cfg.physics.friction_model} k={cfg.robot.lateral_friction_ratio} "
          f"r={r} m v={v} rad/s gauge={gauge} m")
    print("\n| test | heading | measured | model (no slip) | ratio |\n|---|---|---|---|---|")
    for h in (0.0, 45.0):
        m = flat_drive(cfg, v, v, h)
        print(f"| straight, forward speed m/s | {h:.0f} | {m.forward_m_s:.4f} | {v * r:.4f} | "
              f"{m.forward_m_s / (v * r):.3f} |")
    for cr, cl in ((v, 0.0), (0.0, -v), (v, -v)):
        ref = skid_steer(cl, cr, r, gauge)
        for h in (0.0, 30.0, 45.0, 90.0):
            m = flat_drive(cfg, cl, cr, h)
            print(f"| (c_r, c_l) = ({cr:g}, {cl:g}) yaw rate deg/s | {h:.0f} | "
                  f"{math.degrees(m.yaw_rate_rad_s):.1f} | {math.degrees(ref.yaw_rate_rad_s):.1f} | "
                  f"{m.yaw_rate_rad_s / ref.yaw_rate_rad_s:.2f} |")
            print(f"| (c_r, c_l) = ({cr:g}, {cl:g}) turning centre y m | {h:.0f} | {m.icr_y_m:+.3f} | "
                  f"{ref.icr_y_m:+.3f} | |")
    for side in ("left", "right"):
        b = belt_roll(cfg, v, side=side)
        print(f"| sphere under running {side} belt, centre speed m/s | - | {b.center_speed_m_s:+.4f} | "
              f"{b.predicted_center_m_s:+.4f} | {b.center_speed_m_s / b.predicted_center_m_s:.3f} |")
        print(f"| sphere under running {side} belt, spin rad/s | - | {b.spin_rad_s:+.3f} | "
              f"{b.predicted_spin_rad_s:+.3f} | {b.spin_rad_s / b.predicted_spin_rad_s:.3f} |")


if __name__ == "__main__":
    main()
