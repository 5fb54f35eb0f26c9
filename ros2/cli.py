"""The command line for ROS 2 bags: ``climb export``, and what ``climb analyze``,
``climb replay`` and ``climb doctor`` hand over to here when given a bag or a map (this
module registers ROS 2 bags as a `climb.formats.ForeignFormat` when it is imported).

    climb export data/samples/fa_pybullet_y-0.1425_s1_c3cb9fd32d1f.mcap --ros2 data/bags/fa
    climb analyze data/bags/fa --ros2-map data/bags/fa/climb_map.toml --out data/real
    climb replay data/bags/fa --ros2-map data/bags/fa/climb_map.toml --save data/fa.rrd
    climb doctor data/bags/fa [--ros2-map data/bags/fa/climb_map.toml]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from climb.terminal import printable
from climb.cliargs import HelpFormatter, examples
from climb.errors import Ros2Error
from climb.formats import ForeignFormat, register_format


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("export", help="write recordings as ROS 2 bags (rosbag2, MCAP, CDR) with a map",
                       formatter_class=HelpFormatter,
                       epilog=examples(
                           "climb export data/samples/fa_*.mcap --ros2 data/bags/fa",
                           "climb export data/runs --ros2 data/bags      # one bag folder per recording",
                           "climb analyze data/bags/fa --ros2-map data/bags/fa/climb_map.toml"),
                       description="Export climb recordings as rosbag2 folders (MCAP storage, CDR): "
                                   "/tf, /robot/odom, /sphere/odom, /contacts (gazebo_msgs), "
                                   "/tracks/command, /robot_description, and climb_map.toml inside "
                                   "the folder (for `climb analyze BAG --ros2-map`). One file: OUT is "
                                   "the bag folder; a folder of recordings: OUT/<name>/ per recording.")
    p.add_argument("paths", nargs="+", type=Path, help="recordings (*.mcap) or folders of them")
    p.add_argument("--ros2", type=Path, required=True, metavar="OUT",
                   help="output: the bag folder (one recording) or a folder of bag folders")
    p.set_defaults(func=run_export)


def run_export(args: argparse.Namespace) -> int:
    from climb.ros2.export import export_paths

    done = export_paths(args.paths, args.ros2)
    for e in done:
        print(f"wrote {e.bag}/ ({e.messages} messages) and {e.map_path}")
        for w in e.warnings:
            print(f"climb export: {e.bag}: note: {w}", file=sys.stderr)
    return 0


def analyze(args: argparse.Namespace) -> int:
    """`climb analyze BAG... --ros2-map MAP [--out DIR]`."""
    from climb.analyze.metrics import metrics_text
    from climb.analyze.report import summary_table_text
    from climb.ros2.analysis import analyze_bags, write_bag_report
    from climb.ros2.bagmap import load_map

    bag_map = load_map(args.ros2_map)
    result = analyze_bags(args.paths, bag_map)
    trials = result.trials
    if trials.height == 1 and args.out is None:
        print(printable(metrics_text(trials.row(0, named=True)), lines=True))
    else:
        print(printable(summary_table_text(trials), lines=True))
    for note in result.notes():
        print(printable(f"note: {note}", lines=True), file=sys.stderr)
    if args.out is not None:
        report = write_bag_report(result, args.out, args.title)
        print(f"wrote {args.out}/trials.parquet, trials.csv, summary.md, figures/ and {report}")
    bad = trials.filter(trials.get_column("status") != "ok")
    for r in bad.select("file", "status", "error").iter_rows(named=True):
        print(printable(f"  {r['file']}: {r['status']}: {r['error']}", lines=True), file=sys.stderr)
    return 1 if bad.height else 0


def replay_data(path: Path, map_path: Path | None, *, with_analysis: bool):
    """What `climb replay BAG --ros2-map MAP` shows."""
    from climb.ros2.analysis import bag_replay_data
    from climb.ros2.bagmap import load_map

    if map_path is None:
        raise Ros2Error(f"{path}: a ROS 2 bag: give --ros2-map MAP.toml (docs/ros2.md; "
                        "`climb doctor` lists its topics)")
    return bag_replay_data(path, load_map(map_path), with_analysis=with_analysis)


def doctor(paths: list[str], map_path: str | None, *, recover: bool = False,
           out: str | None = None) -> int:
    """`climb doctor BAG... [--ros2-map MAP] [--recover [--out PATH]]`: topics, types,
    counts, rates; the map's topics; a damaged bag (its MCAP cut short or with a damaged
    chunk) is read as far as it goes, and with --recover written as a new bag
    (``BAG.recovered``, climb.ros2.bag.recover_bag)."""
    from climb.ros2.analysis import doctor_text
    from climb.ros2.bag import damage, default_recovered, recover_bag
    from climb.ros2.bagmap import load_map

    bag_map = load_map(map_path) if map_path else None
    ok = True
    for p in paths:
        try:
            text, good = doctor_text(p, bag_map)
        except Ros2Error as exc:
            msg = str(exc)
            text, good = (msg if msg.startswith(str(p)) else f"{p}: {msg}"), False
        print(printable(text, lines=True))
        ok = ok and good
        if not recover or good:
            continue
        try:
            if damage(p) is None:
                continue  # not damaged storage: nothing a copy would mend
            dst = None
            if out is not None:
                dst = Path(out) / default_recovered(Path(p)).name if Path(out).is_dir() else Path(out)
            res = recover_bag(p, dst)
        except Ros2Error as exc:
            print(printable(f"climb doctor: error: {exc}", lines=True), file=sys.stderr)
            continue
        lost = ("how many were lost is unknown" if res.messages_lost is None
                else f"{res.messages_lost} lost")
        print(printable(f"recovered  {res.output}/  ({res.messages_saved} messages saved, {lost}; "
                    f"from {p})", lines=True))
    return 0 if ok else 1


def _is_bag(path: str | Path) -> bool:
    from climb.ros2.bag import is_bag

    return is_bag(path)


def _bags_in(path: str | Path) -> list[str]:
    """The bags inside folder `path`: rosbag2 folders and loose ROS 2 .mcap files."""
    from climb.ros2.bag import find_bags

    return [str(b) for b in find_bags([path])]


register_format(ForeignFormat(
    name="ros2", label="a ROS 2 bag", doc="docs/ros2.md", map_option="ros2_map",
    claims=_is_bag, find_in=_bags_in, analyze=analyze, replay_data=replay_data, doctor=doctor))
