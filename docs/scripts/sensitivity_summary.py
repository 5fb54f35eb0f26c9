"""One-parameter-at-a-time summary of a (possibly partial) sensitivity sweep: trials.parquet in,
markdown tables out (docs/sensing.md, section 6). Usage:

    climb analyze data/sens/runs --out data/sens-partial
    python docs/scripts/sensitivity_summary.py data/sens-partial/trials.parquet
"""
import sys
import polars as pl
from climb.analyze import motions
from climb.analyze.stats import wilson_interval

DEFAULTS = {"sense.ground_points": "support_hull", "sense.contact_window": "control_period",
            "control.missing_point": "none", "physics.friction_model": "pyramid",
            "robot.lateral_friction_ratio": 0.5, "robot.sprocket_radius_m": 0.0375,
            "start.x0_m": 0.21, "control.rate_hz": 60.0}
GROUPS = [("physics.friction_model", "robot.lateral_friction_ratio"), ("sense.ground_points", "sense.contact_window"),
          ("control.missing_point",), ("robot.sprocket_radius_m",), ("start.x0_m",), ("control.rate_hz",)]
t = pl.read_parquet(sys.argv[1]).filter(pl.col("status") == "ok")
print(f"{t.height} trials analysed")
for group in GROUPS:
    sub = t
    for k, v in DEFAULTS.items():
        if k not in group:
            sub = sub.filter(pl.col(k) == v)
    print("\n##", " x ".join(group))
    print("| " + " | ".join(group) + " | baseline climbed | fa climbed | baseline offsets (majority) | fa offsets (majority) | fa Motion 1 yaw rad/s | fa Motion 1 dy mm/s | fa Motion 1 weight on sphere |")
    print("|" + "---|" * (len(group) + 7))
    for key, g in sorted(sub.group_by(list(group)), key=lambda kv: kv[0]):
        cells = []
        for s in ("baseline", "fa"):
            x = g.filter(pl.col("strategy") == s)
            k, n = int((x["outcome"] == "climbed").sum()), x.height
            lo, hi = wilson_interval(k, n)
            cells.append(f"{k}/{n} ({k / n:.0%}, CI {lo:.0%}–{hi:.0%})" if n else "–")
        for s in ("baseline", "fa"):
            x = g.filter(pl.col("strategy") == s)
            off = x.group_by("y0_m").agg(((pl.col("outcome") == "climbed").sum() * 2 > pl.len()).alias("m"), pl.len().alias("n"))
            cells.append(f"{int(off['m'].sum())}/{off.height} (n/offset {off['n'].min()}–{off['n'].max()})" if off.height else "–")
        m = motions.motions_table(g.filter(pl.col("strategy") == "fa"))
        m1 = m.filter(pl.col("motion") == 1).to_dicts() if m.height else []
        if m1:
            r = m1[0]
            cells += [f"{r['yaw_rate_rad_s']:.3f}", f"{r['dy_mm_s']:.1f} ({r['dy_ci_low']:.1f} to {r['dy_ci_high']:.1f})", f"{r['sphere_load_share']:.2f}"]
        else:
            cells += ["–"] * 3
        print("| " + " | ".join(str(v) for v in key) + " | " + " | ".join(cells) + " |")
