"""A trial recording as columns: numpy arrays per topic, ready for bulk logging (pure).

`replay_data(rec)` turns a `climb.trialfile.TrialRecording` into a `ReplayData`: one row
per recorded message and topic, times in ns of simulation time, positions in metres,
angles in radians, nulls as NaN (so every series keeps one row per recorded frame).
Nothing here touches rerun, files or a viewer; `replay.rerun_io` logs the result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from orjson import loads as _loads

from climb.config import TrialConfig
from climb.geometry import d1_triangle
from climb.trialfile import TrialRecording
from climb.replay.shapes import Shape, config_shapes, scene_shapes, urdf_shapes

#: Contact pair kinds (index into CONTACT_KINDS), by the two body names. In a scenario
#: (docs/scenarios.md) every obstacle ("sphere" = obstacle 0, "obstacle_1", ...) counts
#: as the sphere: robot-obstacle contacts are "robot-sphere", obstacle-ground ones
#: "sphere-ground", obstacle-obstacle ones "other".
CONTACT_KINDS = ("robot-ground", "robot-sphere", "sphere-ground", "other")
_KIND_OF = {frozenset(("robot", "ground")): 0, frozenset(("robot", "sphere")): 1,
            frozenset(("sphere", "ground")): 2}


def _obstacle_as_sphere(body: Any) -> Any:
    return "sphere" if isinstance(body, str) and body.startswith("obstacle_") else body

#: foxglove.LogLevel -> rerun text-log level name.
_LEVELS: dict[Any, str] = {0: "INFO", 1: "DEBUG", 2: "INFO", 3: "WARN", 4: "ERROR", 5: "CRITICAL"}


@dataclass(frozen=True)
class RobotDims:
    """What the 3D regions need from the resolved config (m)."""

    length_m: float
    width_m: float
    region_b_m: float

    @classmethod
    def from_config(cls, config: dict[str, Any] | None) -> "RobotDims":
        cfg = TrialConfig()
        robot = (config or {}).get("robot") or {}
        control = (config or {}).get("control") or {}
        return cls(float(robot.get("length_m", cfg.robot.length_m)),
                   float(robot.get("width_m", cfg.robot.width_m)),
                   float(control.get("region_b_m", cfg.control.region_b_m)))


@dataclass
class Poses:
    """Pose of one frame in its parent frame over time: translation (n, 3) m, rotation
    (n, 4) x y z w."""

    parent: str
    t_ns: np.ndarray
    translation_m: np.ndarray
    rotation_xyzw: np.ndarray


@dataclass
class ContactColumns:
    """Every contact of every step, flattened; `lengths[i]` rows belong to step i."""

    t_ns: np.ndarray
    lengths: np.ndarray
    position_m: np.ndarray
    """(total, 3) world frame."""
    normal: np.ndarray
    """(total, 3) unit normal, world frame."""
    normal_force_n: np.ndarray
    kind: np.ndarray
    """(total,) index into CONTACT_KINDS."""


@dataclass
class StabilityColumns:
    """/stability per step; NaN where the recorder wrote null."""

    t_ns: np.ndarray
    s_rad: np.ndarray
    theta_rad: np.ndarray
    """(n, 3)."""
    p1_m: np.ndarray
    p2_m: np.ndarray
    p3_m: np.ndarray
    """(n, 3) world frame each."""
    p2_robot_m: np.ndarray
    """(n, 2) robot frame."""
    d1_robot_m: np.ndarray
    """(n, 3, 2): triangle P1 P4 P3 in the robot frame, NaN where D1 is undefined."""
    in_d1: np.ndarray
    in_d2: np.ndarray
    in_d1_d2: np.ndarray


@dataclass
class CommandColumns:
    t_ns: np.ndarray
    motion: np.ndarray
    c_left_rad_s: np.ndarray
    c_right_rad_s: np.ndarray
    reason: list[str]


@dataclass(frozen=True)
class LogEntry:
    t_ns: int
    level: str
    """rerun text-log level: DEBUG, INFO, WARN, ERROR."""
    text: str


@dataclass
class ReplayData:
    """Everything a replay shows, as columns (see the module docstring for units)."""

    title: str
    dims: RobotDims
    shapes: list[Shape]
    shapes_source: str
    """"scene" (the recorded /scene), "urdf" (the attached robot.urdf) or "none"."""
    poses: dict[str, Poses]
    contacts: ContactColumns
    stability: StabilityColumns
    command: CommandColumns
    log: list[LogEntry]
    complete: bool
    error: str | None
    skipped_messages: int = 0
    analysis: dict[str, Any] | None = None
    notes: list[str] = field(default_factory=list)
    """One-line remarks for the user (partial file, missing analysis, ...)."""
    strategy: str = ""
    """The trial's strategy as recorded (metadata ``strategy``; "" if unknown): the robot's
    trajectory takes its colour (`climb.palette`), as in every report figure."""

    @property
    def end_t_ns(self) -> int:
        ends = [int(a[-1]) for a in (self.stability.t_ns, self.command.t_ns, self.contacts.t_ns)
                if len(a)]
        ends += [int(p.t_ns[-1]) for p in self.poses.values() if len(p.t_ns)]
        return max(ends, default=0)


# ------------------------------------------------------------------------ decoding
def time_gaps(t_ns) -> list[tuple[int, int]]:
    """(last time before, first time after) of every gap in the per-step times longer than
    three steps: data lost inside the recording (a damaged chunk skipped)."""
    t = np.asarray(t_ns, dtype=np.int64)
    if len(t) < 3:
        return []
    d = np.diff(t)
    step = int(np.median(d))
    if step <= 0:
        return []
    at = np.nonzero(d > 3 * step)[0]
    return [(int(t[i]), int(t[i + 1])) for i in at]


def _decode(rec: TrialRecording, topic: str) -> tuple[list[int], list[Any], int]:
    """(log times ns, decoded messages, number skipped as undecodable)."""
    td = rec.topic(topic)
    if not td.data:
        return [], [], 0
    try:  # one parse of all messages as a JSON array: ~30% faster than one call each
        msgs_all = _loads(b"[" + b",".join(td.data) + b"]")
        if isinstance(msgs_all, list) and len(msgs_all) == len(td.data):
            return list(td.log_time_ns), msgs_all, 0
    except ValueError:
        pass  # some message is damaged: decode one by one and skip the bad ones
    times: list[int] = []
    msgs: list[Any] = []
    bad = 0
    loads = _loads
    for t, raw in zip(td.log_time_ns, td.data):
        try:
            msgs.append(loads(raw))
        except ValueError:
            bad += 1
            continue
        times.append(t)
    return times, msgs, bad


def _xyz(v: Any) -> tuple[float, float, float]:
    if not v:
        return (math.nan, math.nan, math.nan)
    return (_f(v.get("x")), _f(v.get("y")), _f(v.get("z")))


def _xy(v: Any) -> tuple[float, float]:
    if not v:
        return (math.nan, math.nan)
    return (_f(v.get("x")), _f(v.get("y")))


def _f(v: Any) -> float:
    return math.nan if v is None else float(v)


def _poses(times: list[int], msgs: list[dict]) -> dict[str, Poses]:
    rows: dict[str, tuple[list[int], list[tuple], list[tuple]]] = {}
    parents: dict[str, str] = {}
    for t, m in zip(times, msgs):
        child = m.get("child_frame_id") or "?"
        parents.setdefault(child, m.get("parent_frame_id") or "world")
        tr, rot = m.get("translation") or {}, m.get("rotation") or {}
        ts, trs, rots = rows.setdefault(child, ([], [], []))
        ts.append(t)
        trs.append((tr.get("x", 0.0), tr.get("y", 0.0), tr.get("z", 0.0)))
        rots.append((rot.get("x", 0.0), rot.get("y", 0.0), rot.get("z", 0.0), rot.get("w", 1.0)))
    return {child: Poses(parents[child], np.asarray(ts, np.int64), np.asarray(trs, np.float64).reshape(-1, 3),
                         np.asarray(rots, np.float64).reshape(-1, 4))
            for child, (ts, trs, rots) in rows.items()}


def _contacts(times: list[int], msgs: list[dict]) -> ContactColumns:
    lengths: list[int] = []
    pos: list[tuple] = []
    nrm: list[tuple] = []
    force: list[float] = []
    kind: list[int] = []
    for m in msgs:
        cs = m.get("contacts") or []
        lengths.append(len(cs))
        for c in cs:
            p, n = c["position_world"], c["normal_world"]
            pos.append((p["x"], p["y"], p["z"]))
            nrm.append((n["x"], n["y"], n["z"]))
            force.append(c.get("normal_force_n") or 0.0)
            kind.append(_KIND_OF.get(frozenset((_obstacle_as_sphere(c.get("body_a")),
                                                _obstacle_as_sphere(c.get("body_b")))), 3))
    return ContactColumns(np.asarray(times, np.int64), np.asarray(lengths, np.int64),
                          np.asarray(pos, np.float64).reshape(-1, 3),
                          np.asarray(nrm, np.float64).reshape(-1, 3),
                          np.asarray(force, np.float64), np.asarray(kind, np.int64))


def _stability(times: list[int], msgs: list[dict], dims: RobotDims) -> StabilityColumns:
    n = len(msgs)
    s = np.full(n, np.nan)
    theta = np.full((n, 3), np.nan)
    p1, p2, p3 = (np.full((n, 3), np.nan) for _ in range(3))
    p2r = np.full((n, 2), np.nan)
    d1 = np.full((n, 3, 2), np.nan)
    in_d1, in_d2, in_d12 = (np.zeros(n, bool) for _ in range(3))
    for i, m in enumerate(msgs):
        s[i] = _f(m.get("s_rad"))
        th = [_f(v) for v in (m.get("theta_rad") or [])][:3]
        theta[i, :len(th)] = th
        p1[i], p2[i], p3[i] = _xyz(m.get("p1")), _xyz(m.get("p2")), _xyz(m.get("p3"))
        p2r[i] = _xy(m.get("p2_robot"))
        a, p, b = m.get("p1_robot"), m.get("p_robot"), m.get("p3_robot")
        if a and p and b:
            tri = d1_triangle(_xy(a), _xy(p), _xy(b), dims.width_m)
            if tri is not None:
                d1[i] = tri
        in_d1[i] = bool(m.get("in_d1"))
        in_d2[i] = bool(m.get("in_d2"))
        in_d12[i] = bool(m.get("in_d1_d2"))
    return StabilityColumns(np.asarray(times, np.int64), s, theta, p1, p2, p3, p2r, d1,
                            in_d1, in_d2, in_d12)


def _command(times: list[int], msgs: list[dict]) -> CommandColumns:
    return CommandColumns(
        np.asarray(times, np.int64),
        np.asarray([int(m.get("motion") or 0) for m in msgs], np.int64),
        np.asarray([_f(m.get("c_left_rad_s")) for m in msgs], np.float64),
        np.asarray([_f(m.get("c_right_rad_s")) for m in msgs], np.float64),
        [str(m.get("reason", "")) for m in msgs])


# ------------------------------------------------------------------------ the log
def motion_switches(command: CommandColumns) -> list[LogEntry]:
    """One entry per change of the commanded motion (the first command included)."""
    out: list[LogEntry] = []
    prev: int | None = None
    for i, motion in enumerate(command.motion.tolist()):
        if motion != prev:
            before = "start" if prev is None else f"motion {prev}"
            out.append(LogEntry(int(command.t_ns[i]), "INFO",
                                f"command: {before} -> motion {motion} "
                                f"(c_left {command.c_left_rad_s[i]:g}, c_right "
                                f"{command.c_right_rad_s[i]:g} rad/s) {command.reason[i]}".rstrip()))
            prev = motion
    return out


def event_entries(times: list[int], msgs: list[dict]) -> list[LogEntry]:
    return [LogEntry(t, _LEVELS.get(m.get("level"), "INFO"), f"event: {m.get('message', '')}")
            for t, m in zip(times, msgs)]


#: analyze_recording keys -> what the log says at that time.
ANALYSIS_TIMES = (("t_enter_d2_s", "P2 enters D2"), ("t_enter_d1_d2_s", "P2 enters D1 ∩ D2"),
                  ("t_s_negative_s", "S < 0"), ("t_outcome_s", "outcome"))


def analysis_entries(analysis: dict[str, Any]) -> list[LogEntry]:
    """The analysis' outcome and entry times, each at its own time (and a summary at 0)."""
    outcome = analysis.get("outcome")
    parts = [f"analysis: outcome {outcome}"]
    if analysis.get("outcome_reason"):
        parts[0] += f" ({analysis['outcome_reason']})"
    out: list[LogEntry] = []
    for key, label in ANALYSIS_TIMES:
        t_s = analysis.get(key)
        if t_s is None or not isinstance(t_s, (int, float)) or not math.isfinite(t_s):
            parts.append(f"{key} = none")
            continue
        parts.append(f"{key} = {t_s:.3f}")
        text = f"analysis: {label} ({outcome})" if key == "t_outcome_s" else f"analysis: {label}"
        out.append(LogEntry(int(round(t_s * 1e9)), "INFO", f"{text} at t = {t_s:.3f} s"))
    return [LogEntry(0, "INFO", ", ".join(parts))] + out


# ------------------------------------------------------------------------ entry point
def replay_data(rec: TrialRecording, analysis: dict[str, Any] | None = None,
                analysis_note: str | None = None) -> ReplayData:
    """Columns of everything `climb replay` shows for one recording.

    `analysis`: the result of ``analyze.metrics.analyze_recording(rec)`` if available;
    `analysis_note`: why it is not (goes to the log).
    """
    dims = RobotDims.from_config(rec.config)
    skipped = 0
    decoded: dict[str, tuple[list[int], list[Any]]] = {}
    for topic in ("/tf", "/scene", "/contacts", "/stability", "/command", "/events"):
        times, msgs, bad = _decode(rec, topic)
        skipped += bad
        decoded[topic] = (times, msgs)

    shapes: list[Shape] = []
    source = "none"
    for msg in decoded["/scene"][1]:
        shapes.extend(scene_shapes(msg))
    if shapes:
        source = "scene"
    elif "robot.urdf" in rec.attachments:
        shapes = urdf_shapes(rec.attachments["robot.urdf"])
        source = "urdf" if shapes else "none"
    if source != "scene":
        shapes = shapes + config_shapes(rec.config, robot=not shapes)
        source = source if shapes and source != "none" else "config"

    stab = _stability(*decoded["/stability"], dims)
    cmd = _command(*decoded["/command"])
    log = event_entries(*decoded["/events"]) + motion_switches(cmd)
    meta = rec.trial_meta
    trial_id = meta.get("trial_id", rec.path.stem)
    log.insert(0, LogEntry(0, "INFO", f"trial {trial_id}: strategy {meta.get('strategy', '?')}, "
                                      f"y0 {meta.get('y0_m', '?')} m, seed {meta.get('seed', '?')}"))
    notes: list[str] = []
    if analysis is not None:
        log.extend(analysis_entries(analysis))
    elif analysis_note:
        log.append(LogEntry(0, "DEBUG", f"analysis unavailable: {analysis_note}"))
    data = ReplayData(title=f"climb {trial_id}", dims=dims, shapes=shapes, shapes_source=source,
                      poses=_poses(*decoded["/tf"]), contacts=_contacts(*decoded["/contacts"]),
                      stability=stab, command=cmd, log=log, complete=rec.complete,
                      error=rec.error, skipped_messages=skipped, analysis=analysis, notes=notes,
                      strategy=str(meta.get("strategy", "") or ""))
    end = data.end_t_ns
    if "termination_reason" in rec.metadata.get("trial", {}):
        log.append(LogEntry(end, "INFO",
                            f"recorder: termination {rec.metadata['trial']['termination_reason']}"))
    if not rec.complete:
        gaps = time_gaps(stab.t_ns)
        gap_text = "".join(f"; no data from t = {a / 1e9:.3f} s to t = {b / 1e9:.3f} s "
                           "(lost with a damaged chunk)" for a, b in gaps[:3])
        if len(gaps) > 3:
            gap_text += f"; {len(gaps) - 3} more gaps"
        note = (f"partial recording: {rec.error or 'incomplete'}; replay ends at "
                f"t = {end / 1e9:.3f} s ({len(stab.t_ns)} steps){gap_text}")
        notes.append(note)
        log.append(LogEntry(end, "WARN", note))
    if skipped:
        note = f"{skipped} undecodable message(s) skipped"
        notes.append(note)
        log.append(LogEntry(end, "WARN", note))
    if not len(stab.t_ns):
        notes.append("no /stability messages: nothing to plot")
    log.sort(key=lambda e: e.t_ns)
    return data
