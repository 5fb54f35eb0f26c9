"""How smooth is the calibration's residual? Perturb one field of the true model and
measure the residual RMS against the recordings at several horizons (docs/calibration.md).

    python benchmarks/calibration_sensitivity.py --engine pybullet \\
        [--runs data/calibrate-recovery/runs] [--horizons 1,2,3,4,6]

The recordings are data/experiments/calibrate-recovery.toml's fit set in that engine (made
with ground friction 0.8, lateral ratio 0.4, rolling resistance 0.002 m); at the true
values every re-simulation reproduces its recording (RMS 0). A residual that is smooth in
a field grows in proportion to the perturbation (5 % gives five times 1 %'s error); where
1 % and 5 % give about the same error the run has become chaotic at that horizon.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from climb.calibrate.data import load_data, track_of_file  # noqa: E402
from climb.calibrate.residual import residual_vector, rms_m  # noqa: E402
from climb.calibrate.simulate import InlineBackend, evaluate  # noqa: E402
from climb.calibrate.space import Objective, load_space  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
TRUTH = {"ground.friction": 0.8, "robot.lateral_friction_ratio": 0.4, "sphere.rolling_friction": 0.002}
PERTURBATIONS = (("ground.friction", 1.01), ("ground.friction", 1.05), ("robot.lateral_friction_ratio", 1.05),
                 ("sphere.rolling_friction", 1.2))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--engine", required=True)
    ap.add_argument("--runs", type=Path, default=REPO / "data" / "calibrate-recovery" / "runs")
    ap.add_argument("--horizons", default="1,2,3,4,6")
    args = ap.parse_args()
    horizons = [float(h) for h in args.horizons.split(",")]
    e = args.engine
    files = []
    for pattern in (f"fa_{e}_y-0.1425_*.mcap", f"fa_{e}_y-0.0625_*.mcap", f"fa_{e}_y+0.0000_*.mcap",
                    f"baseline_{e}_*.mcap"):
        files += sorted(args.runs.glob(pattern))
    space = load_space(REPO / "data" / "experiments" / "calibrate-recovery-space.toml", engine=e)
    tmp = Path(tempfile.mkdtemp(prefix="calibrate-sensitivity-"))
    data = load_data(files, ros2_map=None, out_dir=tmp, width_m=space.base.robot.width_m,
                     length_m=space.base.robot.length_m)
    arm = space.base.robot.length_m / 2
    print(f"{e}: {len(data)} recordings; residual RMS (mm) at horizons {', '.join(f'{h:g}' for h in horizons)} s")
    print("\n| field | x true value | " + " | ".join(f"{h:g} s" for h in horizons) + " |\n|---|---|"
          + "---|" * len(horizons))
    for field, rel in (("(the true values)", 1.0), *PERTURBATIONS):
        cand = dict(TRUTH)
        if field in cand:
            cand[field] = TRUTH[field] * rel
        ev = evaluate(space, data, [cand], tmp / "runs", InlineBackend())[0]
        tracks = [track_of_file(p) for p in ev.paths]
        row = [rms_m([residual_vector(d.track, t, Objective(horizon_s=h, heading_arm_m=arm))
                      for d, t in zip(data, tracks)]) for h in horizons]
        print(f"| {field} | {rel:g} | " + " | ".join(f"{1000 * v:.1f}" for v in row) + " |")


if __name__ == "__main__":
    main()
