"""DATA: the recordings a calibration fits, and how each is re-simulated.

A path is a climb recording (``.mcap``), a folder (every recording under it), or, with
``--ros2-map MAP``, a ROS 2 bag (a rosbag2 folder or a ``ros2``-profile ``.mcap``; a folder
of bags). Each becomes a `Recording`: its poses (`climb.calibrate.residual.Track`), the
file whose ``/command`` track the playback strategy replays (``replay:FILE``,
climb/strategies/replay.py) and the start it is re-simulated from.

The start (`Recording.start`):

- a climb recording: its ``[start]`` section and ``seed`` as recorded, so the scene draws
  the same start perturbation (dx, dyaw); `check_start` verifies it against the file's
  ``start_pose`` metadata (``dx0_m``, ``dyaw_rad``) and otherwise places the sphere at
  x0 + dx with the heading dyaw directly (jitters 0, ``ground.yaw_deg`` = dyaw on level
  ground), so a recording climb made is re-simulated from exactly its start;
- a ROS 2 bag (no such metadata): the sphere's centre in the robot's level frame at the
  first poses (robot-frame x, y) is the placement (``start.x0_m``, ``start.y0_m``, jitters
  0, seed 0); the simulation settles the robot onto it as for its own trials, and the
  residual compares both runs in their own robot frames at t = 0.

Nothing else is read from a recording's config: the model (robot geometry, sphere, every
fitted field) is the space file's [base] (and ``--config``, ``--set``), never the values
the recording was made with. Its control rate sets the simulation's control steps (the
commands are replayed at them), unless ``control.rate_hz`` is fitted.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from climb.calibrate.residual import Track
from climb.errors import AnalyzeError, CalibrateError, ClimbError, TrialFileError
from climb.geometry import quat_to_rpy

KINDS = ("climb", "ros2")


@dataclass(frozen=True)
class Recording:
    """One recording to fit (module docstring)."""

    label: str
    """Its name in tables and figures (the file's stem)."""
    source: Path
    kind: str
    """"climb" (a climb recording) or "ros2" (a bag)."""
    replay_file: Path
    """The climb recording whose /command track the playback replays (the source itself,
    or the bag's commands written by `write_command_file`)."""
    track: Track
    start: dict[str, Any]
    """Config fields (dotted) that put the simulation at the recording's start."""
    rate_hz: float | None
    """Its control rate (None: a bag's, the model's is used)."""
    duration_s: float
    engine: str = ""
    """The engine it was recorded in ("" for a bag)."""
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def replay(self) -> str:
        return f"replay:{self.replay_file.resolve()}"


def _track_of(rec: Any, label: str, with_contacts: bool) -> Track:
    """The Track of an in-memory recording (climb's reader's `TrialRecording`)."""
    from climb.analyze.frames import body_frame, sphere_load_frame

    robot = body_frame(rec.topic("/robot/state"), "/robot/state")
    sphere = body_frame(rec.topic("/sphere/state"), "/sphere/state")
    if robot.height == 0 or sphere.height == 0:
        raise CalibrateError(f"{label}: no /robot/state or /sphere/state poses to fit")
    joined = robot.join(sphere, on="t_ns", how="inner", suffix="_s").sort("t_ns")
    if joined.height == 0:
        raise CalibrateError(f"{label}: the robot's and the sphere's poses share no time step")
    t = joined.get_column("t_s").to_numpy()
    q = joined.select("qx", "qy", "qz", "qw").to_numpy()
    yaw = np.array([quat_to_rpy(tuple(row))[2] for row in q])
    contact = None
    if with_contacts and len(rec.topic("/contacts")):
        loads = sphere_load_frame(rec.topic("/contacts"), "robot", "sphere")
        by_t = dict(zip(loads.get_column("t_ns").to_list(), loads.get_column("sphere_load_n").to_list()))
        contact = np.array([by_t.get(tn, 0.0) > 1e-3 for tn in joined.get_column("t_ns").to_list()])
    return Track(t - t[0], joined.select("x_m", "y_m").to_numpy(), yaw,
                 joined.select("x_m_s", "y_m_s").to_numpy(), contact)


def track_of_file(path: Path, with_contacts: bool = False) -> Track:
    """The Track of a climb recording on disk (a simulation's, or the data's)."""
    from climb.trialfile import read_trial

    try:
        rec = read_trial(path, topics={"/robot/state", "/sphere/state", "/contacts"} if with_contacts
                         else {"/robot/state", "/sphere/state"})
        return _track_of(rec, str(path), with_contacts)
    except (TrialFileError, AnalyzeError) as exc:
        raise CalibrateError(f"{path}: cannot read its poses ({exc})") from None


def _climb_start(config: dict[str, Any], meta: dict[str, str], label: str) -> tuple[dict[str, Any], tuple[str, ...]]:
    """The start fields of a climb recording (module docstring) and a note when its
    start_pose had to be used directly."""
    from climb.config import TrialConfig
    from climb.record.scene import draw_perturbation

    start = config.get("start")
    if not isinstance(start, dict):
        raise CalibrateError(f"{label}: its config has no [start] section to re-simulate it from")
    fields = {f"start.{k}": v for k, v in start.items()}
    fields["seed"] = config.get("seed", 0)
    try:
        pose = json.loads(meta.get("start_pose", "null")) or {}
    except ValueError:
        pose = {}
    dx, dyaw = pose.get("dx0_m"), pose.get("dyaw_rad")
    if not isinstance(dx, (int, float)) or not isinstance(dyaw, (int, float)):
        return fields, (f"{label}: no start_pose perturbation in its metadata; its start is "
                        "redrawn from its seed and jitters",)
    try:
        drawn = draw_perturbation(TrialConfig().with_overrides(fields, source=label))
    except ClimbError as exc:
        raise CalibrateError(f"{label}: its start cannot be re-simulated ({exc})") from None
    if (drawn.dx_m, drawn.dyaw_rad) == (float(dx), float(dyaw)):
        return fields, ()
    x0 = float(start.get("x0_m", 0.21)) + float(dx)
    direct = {**fields, "start.x0_m": x0, "start.x0_jitter_m": 0.0, "start.yaw_jitter_deg": 0.0,
              "ground.yaw_deg": math.degrees(float(dyaw))}
    return direct, (f"{label}: its seed does not redraw its start_pose; the start is placed "
                    f"from it (x0 + dx = {x0:.6f} m, heading {math.degrees(float(dyaw)):.4f} deg)",)


def load_climb_recording(path: Path, with_contacts: bool = False) -> Recording:
    """A climb recording as data (one line naming the file for one that is not usable)."""
    from climb.trialfile import read_trial

    label = path.stem
    try:
        rec = read_trial(path, topics={"/robot/state", "/sphere/state", "/contacts", "/command"})
    except TrialFileError as exc:
        raise CalibrateError(str(exc)) from None
    if rec.status != "ok":
        raise CalibrateError(f"{path}: {rec.status} ({rec.error}); recover it first: climb doctor --recover {path}")
    if not len(rec.topic("/command")):
        raise CalibrateError(f"{path}: no /command messages: nothing to replay")
    config = rec.config
    if config is None:
        raise CalibrateError(f"{path}: no readable config metadata (not a climb recording?)")
    meta = rec.trial_meta
    try:
        track = _track_of(rec, str(path), with_contacts)
    except AnalyzeError as exc:
        raise CalibrateError(f"{path}: {exc}") from None
    start, notes = _climb_start(config, meta, str(path))
    rate = config.get("control", {}).get("rate_hz")
    return Recording(label, path, "climb", path, track, start, float(rate) if rate else None,
                     track.duration_s, str(meta.get("physics_engine", config.get("physics", {}).get("engine", ""))),
                     notes)


def bag_start(track: Track, width_m: float, length_m: float, label: str) -> dict[str, Any]:
    """A bag's start: the sphere's centre in the robot's level frame at the first poses."""
    c, s = math.cos(float(track.robot_yaw[0])), math.sin(float(track.robot_yaw[0]))
    dx, dy = (track.sphere_xy[0] - track.robot_xy[0]).tolist()
    x, y = c * dx + s * dy, -s * dx + c * dy
    if abs(y) > width_m / 2 or abs(x) > length_m / 2:
        raise CalibrateError(f"{label}: at the first poses the sphere is at robot-frame ({x:.3f}, {y:.3f}) m, "
                             "not under the robot: a calibration re-simulates runs that start on the sphere")
    return {"start.x0_m": round(x, 9), "start.y0_m": round(y, 9), "start.x0_jitter_m": 0.0,
            "start.yaw_jitter_deg": 0.0, "seed": 0}


def write_command_file(rec: Any, out: Path) -> Path:
    """Write a bag's converted /command track as a climb recording (the playback reads it)."""
    from climb.trialfile import TrialWriter

    td = rec.topic("/command")
    if not len(td):
        raise CalibrateError(f"{rec.path}: its map names no [command] topic (or it has no messages): "
                             "nothing to replay (docs/ros2.md, the map's [command])")
    out.parent.mkdir(parents=True, exist_ok=True)
    final = out
    if final.exists():
        final.unlink()
    w = TrialWriter(final)
    for t_ns, raw in zip(td.log_time_ns, td.data):
        msg = json.loads(raw)
        if msg.get("c_left_rad_s") is None or msg.get("c_right_rad_s") is None:
            w.abort()
            raise CalibrateError(f"{rec.path}: a /command sample without track speeds "
                                 "(the map's [command] topic gives none): nothing to replay")
        w.write("/command", t_ns, msg)
    w.add_metadata("trial", {"source": str(rec.path), "written_by": "climb calibrate (the bag's commands)"})
    return w.close()


def load_bag(path: Path, bag_map: Any, out_dir: Path, width_m: float, length_m: float,
             with_contacts: bool = False) -> Recording:
    """A ROS 2 bag as data: converted (climb/ros2), its commands written to OUT/data/."""
    from climb.errors import Ros2Error
    from climb.ros2.analysis import load_bag as convert

    try:
        conv = convert(path, bag_map)
    except Ros2Error as exc:
        raise CalibrateError(str(exc)) from None
    rec = conv.recording
    label = path.name[:-5] if path.name.endswith(".mcap") else path.name
    track = _track_of(rec, str(path), with_contacts)
    replay_file = write_command_file(rec, out_dir / "data" / f"{label}.commands.mcap")
    return Recording(label, path, "ros2", replay_file, track, bag_start(track, width_m, length_m, str(path)),
                     None, track.duration_s, "", tuple(conv.notes))


def find_recordings(paths: list[Path], ros2_map: Path | None) -> list[tuple[Path, str]]:
    """(path, kind) of every recording the DATA paths name (module docstring), in order."""
    out: list[tuple[Path, str]] = []
    bag_map_given = ros2_map is not None
    for p in paths:
        if not p.exists():
            raise CalibrateError(f"{p}: no such file or folder (give recordings, folders of them, "
                                 "or ROS 2 bags with --ros2-map)")
        if bag_map_given:
            from climb.ros2.bag import find_bags, is_bag

            if is_bag(p) or p.is_dir():
                try:
                    bags = find_bags([p])
                except ClimbError as exc:
                    raise CalibrateError(str(exc)) from None
                if bags:
                    out += [(b, "ros2") for b in bags]
                    continue
        if p.is_dir():
            found = sorted(q for q in p.rglob("*.mcap") if _is_climb_recording(q))
            if not found:
                raise CalibrateError(f"{p}: a folder without recordings (*.mcap)"
                                     + ("" if bag_map_given else "; ROS 2 bags need --ros2-map MAP"))
            out += [(q, "climb") for q in found]
        elif p.suffix == ".mcap":
            if not bag_map_given and _is_bag_file(p):
                raise CalibrateError(f"{p}: a ROS 2 bag; give its map with --ros2-map MAP (docs/ros2.md)")
            out.append((p, "climb"))
        else:
            raise CalibrateError(f"{p}: not a recording (.mcap), a folder of them, or a ROS 2 bag")
    seen: set[Path] = set()
    unique = []
    for p, kind in out:
        r = p.resolve()
        if r not in seen:
            seen.add(r)
            unique.append((p, kind))
    return unique


def _is_bag_file(p: Path) -> bool:
    from climb.ros2.bag import mcap_profile

    return mcap_profile(p) == "ros2"


def _is_climb_recording(p: Path) -> bool:
    return p.is_file() and not _is_bag_file(p) and ".commands." not in p.name


def load_data(paths: list[Path], *, ros2_map: Path | None, out_dir: Path, width_m: float,
              length_m: float, with_contacts: bool = False) -> list[Recording]:
    """Every recording of DATA (module docstring); one line for the first unusable one."""
    bag_map = None
    if ros2_map is not None:
        from climb.ros2.bagmap import load_map

        try:
            bag_map = load_map(ros2_map)
        except ClimbError as exc:
            raise CalibrateError(str(exc)) from None
    out = []
    for p, kind in find_recordings(paths, ros2_map):
        if kind == "ros2":
            out.append(load_bag(p, bag_map, out_dir, width_m, length_m, with_contacts))
        else:
            out.append(load_climb_recording(p, with_contacts))
    if not out:
        raise CalibrateError("no recordings to fit in " + ", ".join(map(str, paths)))
    labels = [r.label for r in out]
    if len(set(labels)) != len(labels):
        dup = next(x for x in labels if labels.count(x) > 1)
        raise CalibrateError(f"two recordings are named {dup!r}: give each once")
    return out
