"""Bag + map -> the analysis row, the report, the replay data and the doctor's text.

The bag is turned into the in-memory recording climb's reader returns
(`climb.ros2.convert`), and then the same `climb.analyze.metrics.analyze_recording`,
report and `climb.replay.columns.replay_data` run on it. Without contacts in the map the
region, S and motion columns stay empty; the row is still ``ok`` and the report says why
once (`NO_CONTACTS_NOTE`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

from climb.errors import Ros2Error
from climb.ros2.bag import BagInfo, bag_info, find_bags, read_topics
from climb.ros2.bagmap import BagMap
from climb.ros2.contactnames import name_lines
from climb.ros2.convert import RECOVERED_KEY, Conversion, to_recording

ROBOT_DESCRIPTION = "/robot_description"
NO_CONTACTS_NOTE = ("Region entry times, S and the motion table are empty for bags whose map names "
                    "no contacts topic: they need the contact points P1, P2, P3 (map [contacts]).")
MOTION_NOTE = ("In a ROS 2 bag the motion column is Fig. 7's case of the sensed state (0: S "
               "undefined, 1, 2, 3), as the paper's controller decides it; a bag does not say "
               "what its own controller commanded.")


def check_bags(bags: Sequence[Path], bag_map: BagMap) -> dict[Path, tuple[BagInfo, dict[str, str]]]:
    """Every bag against the map (topics present, types supported), before any work."""
    out = {}
    for b in bags:
        info = bag_info(b, times=False)
        out[b] = (info, bag_map.check(info.types(), str(b)))
    return out


def load_bag(path: str | Path, bag_map: BagMap, checked: tuple[BagInfo, dict[str, str]] | None = None
             ) -> Conversion:
    """Read the mapped topics (and /robot_description) and convert them."""
    p = Path(path)
    info, types = checked or (bag_info(p, times=False), None)
    if types is None:
        types = bag_map.check(info.types(), str(p))
    wanted = set(bag_map.topics().values())
    desc_topic = info.topics.get(ROBOT_DESCRIPTION)
    if desc_topic is not None and desc_topic.msgtype == "std_msgs/msg/String":
        wanted.add(ROBOT_DESCRIPTION)
    msgs = read_topics(p, wanted)
    for role, topic in bag_map.topics().items():
        if role in ("robot_pose", "obstacle_pose") and not msgs.get(topic):
            raise Ros2Error(f"{p}: {role}: topic {topic} has no messages")
    desc = msgs.get(ROBOT_DESCRIPTION) or []
    return to_recording(p, msgs, types, bag_map, custom_data=info.custom_data,
                        robot_description=desc[-1][1].data if desc else None,
                        status=info.status, reason=info.reason)


def analyze_conversion(conv: Conversion) -> dict[str, Any]:
    """The analysis row of a converted bag (`climb.analyze.metrics.analyze_recording`)."""
    from climb.analyze.metrics import analyze_recording

    row = analyze_recording(conv.recording)
    if not conv.has_contacts and row.get("error"):
        parts = [x for x in str(row["error"]).split("; ")
                 if not (x.startswith("topic ") and x.endswith("missing (no messages)"))]
        row["error"] = "; ".join(parts) or None
        if not parts and row["status"] == "error":
            row["status"] = "ok"
    return row


@dataclass
class BagAnalysis:
    trials: Any
    """polars DataFrame, one row per bag (`climb.analyze.metrics.COLUMNS`)."""
    conversions: dict[str, Conversion] = field(default_factory=dict)

    def notes(self) -> list[str]:
        """What the report says once about these bags."""
        out = [MOTION_NOTE]
        without = [f for f, c in self.conversions.items() if not c.has_contacts]
        if without:
            out.insert(0, f"{len(without)} of {len(self.conversions)} bag(s) without contacts: "
                          + NO_CONTACTS_NOTE)
        for f, c in self.conversions.items():
            out += [f"{f}: {n}" for n in c.notes]
        return out


def analyze_bags(paths: Sequence[str | Path], bag_map: BagMap) -> BagAnalysis:
    """Analyse every bag in `paths` (bags, or folders holding bags) with one map."""
    from climb.analyze.batch import rows_to_frame

    bags = find_bags(paths)
    if not bags:
        raise Ros2Error("no ROS 2 bags found in " + ", ".join(map(str, paths)))
    checked = check_bags(bags, bag_map)
    rows, convs = [], {}
    for b in bags:
        conv = load_bag(b, bag_map, checked[b])
        convs[str(b)] = conv
        rows.append(analyze_conversion(conv))
    return BagAnalysis(rows_to_frame(rows), convs)


def write_bag_report(result: BagAnalysis, out_dir: Path, title: str) -> Path:
    """`climb.analyze.report.write_report` on the bags' rows (Fig. 11 and the comparison
    with the paper for the fa bags at the paper's y0, read from their conversions), plus a
    section on the bags: the notes, and Fig. 11 of up to three other bags with contacts."""
    from climb.analyze import figures
    from climb.analyze.document import Bullets, Figure, Section
    from climb.analyze.metrics import trial_series
    from climb.analyze.paper import select_fig11
    from climb.analyze.report import write_report

    paper_fig11 = set(select_fig11(result.trials).get_column("file").to_list()) \
        if result.trials.height else set()
    figs: dict[str, bytes] = {}
    rows = {r["file"]: r for r in result.trials.to_dicts()}
    for f, conv in result.conversions.items():
        if not conv.has_contacts or f in paper_fig11 or len(figs) >= 3:
            continue
        row = rows[f]
        cfg = conv.recording.config or {}
        times = {"P2 in D2": row.get("t_enter_d2_s"), "P2 in D1∩D2": row.get("t_enter_d1_d2_s"),
                 "S < 0": row.get("t_s_negative_s"),
                 f"{row.get('outcome') or 'no outcome'}": row.get("t_outcome_s")}
        figs[f"fig11_bag{len(figs) + 1}"] = figures.fig11_png(
            trial_series(conv.recording), title=f"{Path(f).name}: outcome {row.get('outcome')}",
            width_m=cfg.get("robot", {}).get("width_m", 0.33),
            b_m=cfg.get("control", {}).get("region_b_m", 0.0825), times=times)
    notes = result.notes()
    if figs:
        notes.append("P2 and S over time (as Fig. 11) for bags other than fa at the paper's y0: below.")
    section = Section("ROS 2 bags", (Bullets(tuple(notes)),
                                     *(Figure(name, png, name) for name, png in figs.items())))
    return write_report(result.trials, out_dir, title=title,
                        read_recording=lambda f: result.conversions[f].recording,
                        extra_sections=[section])


def bag_replay_data(path: str | Path, bag_map: BagMap, *, with_analysis: bool = True):
    """`climb.replay.columns.ReplayData` of a bag (robot from /robot_description when the
    bag has one, else a box of the mapped size)."""
    from climb.replay.columns import replay_data

    conv = load_bag(path, bag_map)
    analysis: dict[str, Any] | None = None
    note: str | None = "not requested (--no-analysis)"
    if with_analysis:
        row = analyze_conversion(conv)
        analysis, note = (row, None) if row.get("status") != "error" else (None, row.get("error"))
    data = replay_data(conv.recording, analysis=analysis, analysis_note=note)
    if data.shapes_source == "urdf":
        _urdf_in_pose_frame(data, bag_map)
    data.notes.extend(conv.notes)
    if not conv.has_contacts:
        data.notes.append("no contacts in the map: robot and obstacle only (no S, P1-P3, regions)")
    return data


#: Replay frame of the robot pose's child frame (where a bag's URDF root link is).
POSE_CHILD_FRAME = "robot_pose_child"


def _urdf_in_pose_frame(data, bag_map: BagMap) -> None:
    """A bag's URDF hangs off the robot pose's child frame, not our robot frame O: put its
    shapes in a frame that sits, fixed, where the map says that child frame is."""
    import dataclasses

    import numpy as np

    from climb.geometry import quat_conj, quat_rotate
    from climb.replay.columns import Poses
    from climb.ros2.convert import rpy_quat

    if bag_map.robot_frame_xyz_m == (0.0, 0.0, 0.0) and bag_map.robot_frame_rpy_rad == (0.0, 0.0, 0.0):
        return
    q_child = quat_conj(rpy_quat(*bag_map.robot_frame_rpy_rad))  # the child frame seen from O
    p_child = tuple(-x for x in quat_rotate(q_child, bag_map.robot_frame_xyz_m))
    data.poses[POSE_CHILD_FRAME] = Poses("robot", np.zeros(1, np.int64),
                                         np.asarray([p_child], np.float64), np.asarray([q_child], np.float64))
    data.shapes = [dataclasses.replace(sh, frame=POSE_CHILD_FRAME) if sh.frame == "robot" else sh
                   for sh in data.shapes]


def doctor_text(path: str | Path, bag_map: BagMap | None = None) -> tuple[str, bool]:
    """(report, ok) for `climb doctor BAG`: topics, types, counts, rates; the map's topics."""
    info = bag_info(path)
    lines = [f"{info.path}: ROS 2 bag ({info.storage}), {len(info.topics)} topic(s)"
             + (f"; {info.status}: {info.reason}" if info.status != "ok" else "")]
    if info.status != "ok":
        lines.append(f"  read as far as it goes (every message of every intact chunk); "
                     f"climb doctor --recover {path} writes them as a new bag")
    if info.start_ns is not None and info.end_ns is not None:
        lines.append(f"  log time {info.start_ns / 1e9:.3f} .. {info.end_ns / 1e9:.3f} s "
                     f"({(info.end_ns - info.start_ns) / 1e9:.3f} s)")
    width = max((len(t) for t in info.topics), default=5)
    lines.append(f"  {'topic':{width}s}  {'type':38s} {'count':>7s} {'rate':>9s}")
    for t, summary in sorted(info.topics.items()):
        rate = f"{summary.rate_hz:.1f} Hz" if summary.rate_hz is not None else "-"
        kind = summary.msgtype or '(several types)'
        lines.append(f"  {t:{width}s}  {kind:38s} {summary.count:7d} {rate:>9s}")
    names = _collision_names(path, info)
    for topic, found in names.items():
        lines += name_lines(topic, found)
    map_ok = True
    if bag_map is not None:
        lines.append(f"map {bag_map.source}:")
        for role, topic in bag_map.topics().items():
            s = info.topics.get(topic)
            if s is None:
                map_ok = False
                lines.append(f"  {role:14s} {topic}: MISSING")
                continue
            lines.append(f"  {role:14s} {topic}: present ({s.msgtype}, {s.count} messages)")
        try:
            bag_map.check(info.types(), str(path))
        except Ros2Error as exc:
            map_ok = False
            lines.append(f"  problem: {exc}")
        if map_ok:
            try:
                load_bag(path, bag_map, (info, bag_map.check(info.types(), str(path))))
            except Ros2Error as exc:
                map_ok = False
                lines.append(f"  problem: {exc}")
            else:
                problems = _unmatched(bag_map, names)
                lines += [f"  problem: {p}" for p in problems]
                map_ok = not problems
                if map_ok:
                    lines.append("  the map's topics and frames are all present")
    if "climb.trial" in info.custom_data:
        lines.append("  exported by climb (custom_data climb.trial holds the trial's labels)")
    if RECOVERED_KEY in info.custom_data:
        lines.append("  a copy written by climb doctor --recover (custom_data climb.recovered): "
                     "the trial itself is incomplete")
    return "\n".join(lines), map_ok and info.status == "ok"


def _collision_names(path: str | Path, info: BagInfo) -> dict[str, Any]:
    """Topic -> collision names (`climb.ros2.contactnames`) of every ContactsState topic."""
    from climb.ros2 import msgdefs
    from climb.ros2.contactnames import collision_names

    topics = [t for t, s in sorted(info.topics.items()) if s.msgtype in msgdefs.CONTACT_TYPES]
    if not topics:
        return {}
    msgs = read_topics(path, topics)
    return {t: collision_names(msgs.get(t) or []) for t in topics}


def _unmatched(bag_map: BagMap, names: dict[str, Any]) -> list[str]:
    """One problem per map [contacts] pattern that matches no collision name in the bag."""
    from climb.ros2.contactnames import unmatched_patterns, unmatched_problem

    c = bag_map.contacts
    if c is None or c.topic not in names:
        return []
    return [unmatched_problem(role, pat, c, names[c.topic], bag_map.source)
            for role, pat in unmatched_patterns(c, names[c.topic])]
