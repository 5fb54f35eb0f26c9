"""`climb analyze`: recordings (files or folders, recursively) -> summary table and report.

    climb analyze data/runs --out data/report     # folder: summary table + report files
    climb analyze data/runs/one.mcap              # one trial: prints its metrics

Exit status (the rule of every command, climb/cliargs.py): 0 when every file was analysed
(status ok), 1 when some were not (listed on stderr, one line each: file, status, reason),
2 when nothing could be analysed (no such path, no recordings in the folders).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from climb.terminal import printable
from climb.cliargs import HelpFormatter, examples
from climb.errors import AnalyzeError
from climb.formats import format_of, selected_by


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("analyze", help="classify recorded trials, write trials table and report",
                       formatter_class=HelpFormatter,
                       description="Analyse trial recordings (*.mcap; folders recursively). One "
                                   "file without --out: print its metrics. Otherwise print the "
                                   "outcome counts per strategy and y0, and with --out write "
                                   "trials.parquet, trials.csv, summary.md, report.html, figures/.",
                       epilog=examples(
                           "climb analyze data/samples --out data/report   # report.html + figures",
                           "climb analyze data/samples/fa_*.mcap           # one trial's metrics",
                           "climb analyze data/paper/runs --workers 2 --out data/paper-again"))
    p.add_argument("paths", nargs="+", type=Path, help="recordings or folders of recordings")
    p.add_argument("--out", type=Path, help="report folder (e.g. data/report)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes for a folder (default: every core)")
    p.add_argument("--fig11", action="append", type=Path, default=None, metavar="FILE",
                   help="draw Fig. 11 for this recording (repeatable; default: the fa "
                        "trial(s) at y0 = -0.1425)")
    p.add_argument("--title", default="climb: trial analysis",
                   help="report title (default: %(default)s)")
    p.add_argument("--ros2-map", type=Path, metavar="MAP.toml",
                   help="the paths are ROS 2 bags (rosbag2 folders or .mcap bags): read them "
                        "through this map file (docs/ros2.md)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:

    foreign = selected_by(args)
    if foreign is not None:  # e.g. ROS 2 bags: their package (climb.ros2) does the reading
        return foreign.analyze(args)
    from climb.analyze.batch import analyze_tree, find_trials
    from climb.analyze.metrics import metrics_text
    from climb.analyze.report import summary_table_text, write_report

    for p in args.paths:
        fmt = format_of(p)
        if fmt is not None:
            raise AnalyzeError(f"{p}: {fmt.label}; analyse it through a map file: "
                               f"climb analyze {p} {fmt.flag} MAP.toml ({fmt.doc})")
    found = find_trials(args.paths)
    if found.partial:
        print(f"note: skipped {len(found.partial)} unfinished *.mcap.part file(s) (a recorder "
              f"still writing, or one that crashed); name one explicitly to analyse it: "
              f"{printable(', '.join(str(p) for p in found.partial[:5]), lines=True)}"
              f"{' ...' if len(found.partial) > 5 else ''}", file=sys.stderr)
    if not found.files:
        raise AnalyzeError(printable("no recordings (*.mcap) found in "
                                 + ", ".join(str(p) for p in args.paths)
                                 + "; give recordings or folders holding them (climb record "
                                   "writes them into data/runs)", lines=True))
    analysis = analyze_tree(found.files, workers=args.workers)
    trials = analysis.trials
    for note in analysis.duplicate_notes():
        print(printable(f"note: {note}", lines=True), file=sys.stderr)
    single = trials.height == 1 and args.out is None and not args.paths[0].is_dir()
    if single:
        print(printable(metrics_text(trials.row(0, named=True)), lines=True))
    else:
        print(printable(summary_table_text(trials, verdict=True), lines=True))
    if args.out is not None:
        report = write_report(trials, args.out, title=args.title,
                              fig11_files=[str(f) for f in args.fig11] if args.fig11 else None)
        print(f"wrote {args.out}/trials.parquet, trials.csv, summary.md, figures/ and {report}")
    bad = trials.filter(trials.get_column("status") != "ok")
    if bad.height:
        print(f"{bad.height} of {trials.height} file(s) not fully analysed:", file=sys.stderr)
        copies = analysis.damaged_copy_of()
        for r in bad.select("file", "status", "error").iter_rows(named=True):
            also = f" ({copies[r['file']]})" if r["file"] in copies else ""
            print(printable(f"  {r['file']}: {r['status']}: {r['error']}{also}", lines=True),
                  file=sys.stderr)
        return 1
    return 0
