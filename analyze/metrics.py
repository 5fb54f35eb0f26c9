"""One trial recording -> one row of metrics (`analyze_recording`), plus the time series
of Fig. 11 (`trial_series`).

A row always comes back, whatever the file holds: ``status`` is ``ok``, ``incomplete``
(the file has no footer: analysed as far as it goes), ``corrupt`` (damage found, as
`climb doctor` says: analysed as far as it goes), ``not a trial`` (an MCAP without climb's
trial metadata: counted in no table), ``not mcap`` (missing, empty, a folder, not MCAP:
counted in no table), ``error`` (the
analysis could not run: a required topic is missing or a message breaks its schema), or
one of `STOPPED_STATUSES`: the recorder stopped the trial before it ran its course
(``interrupted``: Ctrl-C / SIGTERM; ``timeout``: its time limit; ``failed``: the
strategy raised or returned a bad command). A stopped trial has no outcome (``outcome``
null, whatever its poses show), is counted apart in every table and is left out of every
success rate. ``error`` is a one-line reason (null when ok). Column meanings: `COLUMNS`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, cast

import numpy as np
import polars as pl

from climb.analyze import frames, motions
from climb.analyze.classify import (DIVERGED, G_M_S2, ClassifyConfig, ObstacleTrack, classify, impossible,
                                    input_power_w, normalised, roll_pitch_rad, rotate_inverse, tilt_rad)
from climb.analyze.regions import region_masks, region_times
from climb.config import TrialConfig, field_paths
from climb.config.fields import flatten_dotted
from climb.errors import AnalyzeError, ClimbError
from climb.trialfile import TrialRecording, read_trial
from climb.schemas.messages import SCHEMA_VERSION, SCHEMA_VERSIONS

#: Recorder termination reasons of a trial that did not run its course -> its status.
STOPPED_REASONS = {"interrupted": "interrupted", "timeout": "timeout", "error": "failed"}
#: Statuses with no outcome, in no rate, counted apart (the ``stopped`` column): the
#: recorder's stops, and ``diverged`` (poses no physical world allows, `classify.impossible`).
STOPPED_STATUSES = (*STOPPED_REASONS.values(), DIVERGED)
#: Status of an MCAP file without climb's trial metadata (another tool's file), and of a
#: path that is no MCAP at all (missing, empty, a folder): `climb doctor`'s words.
NOT_A_TRIAL = "not a trial"
NOT_MCAP = "not mcap"
#: Rows that are no trial: counted in no table (listed as not analysed).
NOT_TRIALS = (NOT_A_TRIAL, NOT_MCAP)

#: Topics analysis reads (others are skipped while reading).
ANALYSIS_TOPICS = frozenset({"/robot/state", "/sphere/state", "/stability", "/command", "/contacts",
                             "/obstacles/state"})
#: Topics without which a trial cannot be analysed (status error in a complete file).
REQUIRED_TOPICS = ("/robot/state", "/sphere/state", "/stability", "/command", "/contacts")

_DEFAULT = TrialConfig()
_DEFAULT_FLAT: dict[str, Any] = flatten_dotted(_DEFAULT.to_dict())
CONFIG_COLUMNS: tuple[str, ...] = tuple(field_paths())
_PY_DTYPE = {float: pl.Float64, int: pl.Int64, bool: pl.Boolean, str: pl.String}

#: Row columns (name -> polars dtype), in order; config columns follow (dotted paths).
COLUMNS: dict[str, pl.DataType | type[pl.DataType]] = {
    "file": pl.String,                 # path of the recording
    "trial_id": pl.String,
    "strategy": pl.String,
    "y0_m": pl.Float64,                # initial sphere offset (robot y, m)
    "seed": pl.Int64,
    "status": pl.String,               # ok | incomplete | corrupt | error | interrupted | timeout | failed | not a trial | not mcap
    "error": pl.String,                # one-line reason, null when ok
    "outcome": pl.String,              # climbed | carried_back | slid | tipped | null (undecided)
    "failure_mode": pl.String,         # see analyze.classify.FAILURE_MODES (slid only)
    "outcome_reason": pl.String,       # the values that decided the label
    "t_outcome_s": pl.Float64,
    "t_enter_d2_s": pl.Float64,        # first time P2 in D2 (recomputed)
    "t_enter_d1_d2_s": pl.Float64,     # first time P2 in D1 ∩ D2 (recomputed)
    "t_s_negative_s": pl.Float64,      # first time S < 0
    "t_d2_before_s_negative_s": pl.Float64,  # start of the D2 stay leading to S < 0
    "min_s_rad": pl.Float64,
    "max_abs_roll_rad": pl.Float64,
    "max_abs_pitch_rad": pl.Float64,
    "max_tilt_rad": pl.Float64,        # max angle robot z vs world z
    "sphere_travel_m": pl.Float64,     # XY displacement of the sphere, first -> last sample
    "robot_travel_m": pl.Float64,      # XY displacement of the robot frame origin
    "motion_switches": pl.Int64,       # changes of /command motion
    "share_motion_0": pl.Float64,      # share of control steps in motion 0 (none) .. 3
    "share_motion_1": pl.Float64,
    "share_motion_2": pl.Float64,
    "share_motion_3": pl.Float64,
    "recorded_duration_s": pl.Float64,  # last - first /robot/state time (measured; the
                                        # config's time limit is the column duration_s)
    "n_steps": pl.Int64,               # aligned robot/sphere samples
    "flag_disagreements": pl.Int64,    # /stability rows whose recorder flags differ from ours
    "final_sphere_x_robot_m": pl.Float64,
    "final_sphere_y_robot_m": pl.Float64,
    "final_sphere_load_n": pl.Float64,  # median robot-sphere normal force, final window
    "n_obstacles": pl.Int64,           # obstacles in the world (1 in a v1 recording)
    "outcome_obstacle": pl.String,     # the obstacle a slid trial is judged on (null otherwise)
    "complete": pl.Boolean,            # the file ends with a valid footer
    "recorder_termination_reason": pl.String,
    "recorder_outcome": pl.String,     # the recorder's opinion (never used to classify)
    "recorder_disagrees": pl.Boolean,  # recorder_outcome vs ours (null if not comparable)
    "schema_version": pl.String,
    "climb_version": pl.String,
    "engine_version": pl.String,      # the version of the trial's own engine (`engine_version`)
}
# s_undefined_share and the motions' mechanisms per motion k (m{k}_*): analyze.motions
COLUMNS.update(motions.COLUMNS)
for _path in CONFIG_COLUMNS:
    COLUMNS[_path] = _PY_DTYPE[type(_DEFAULT_FLAT[_path])]


def empty_row(path: str | Path) -> dict[str, Any]:
    row: dict[str, Any] = {name: None for name in COLUMNS}
    row["file"] = str(path)
    return row


def _meta_fields(rec: TrialRecording, row: dict[str, Any]) -> dict[str, Any]:
    """Fill identity and config columns from the metadata; return the flat config."""
    meta = rec.trial_meta
    flat: dict[str, Any] = {}
    cfg = rec.config
    if cfg is not None:
        flat = flatten_dotted(cfg)
    for path in CONFIG_COLUMNS:
        if path in flat:
            row[path] = _coerce(flat[path], COLUMNS[path])
    row["trial_id"] = meta.get("trial_id") or None
    row["strategy"] = row.get("control.strategy") or meta.get("strategy") or None
    y0 = row.get("start.y0_m")
    row["y0_m"] = y0 if y0 is not None else _coerce(meta.get("y0_m"), pl.Float64)
    seed = row.get("seed")
    row["seed"] = seed if seed is not None else _coerce(meta.get("seed"), pl.Int64)
    for key in ("schema_version", "climb_version"):
        row[key] = meta.get(key) or None
    row["engine_version"] = engine_version(meta, row.get("physics.engine"))
    final = rec.metadata.get("trial", {})
    row["recorder_termination_reason"] = final.get("termination_reason") or None
    row["recorder_outcome"] = final.get("recorder_outcome") or None
    return flat


def engine_version(meta: dict[str, Any], engine: str | None) -> str | None:
    """The version of the engine that made the trial: ``physics_engine_version`` from the
    metadata; in an older recording (without it) the engine's older keys
    (`climb.engines.EngineSpec.version_keys`, ``mujoco_version``) or ``pybullet_version``
    for pybullet (the default engine then), else unknown (None)."""
    from climb.engines import ENGINES

    if meta.get("physics_engine_version"):
        return str(meta["physics_engine_version"])
    engine = engine or meta.get("physics_engine") or "pybullet"
    spec = ENGINES.get(engine)
    keys = ("pybullet_version",) if engine == "pybullet" else (spec.version_keys if spec else ())
    return next((str(meta[k]) for k in keys if meta.get(k)), None)


def _coerce(value: Any, dtype: pl.DataType | type[pl.DataType]) -> Any:
    if value is None:
        return None
    try:
        if dtype == pl.Float64:
            v = float(value)
            return v if math.isfinite(v) else None
        if dtype == pl.Int64:
            return int(value) if not isinstance(value, bool) else None
        if dtype == pl.Boolean:
            return value if isinstance(value, bool) else None
        return str(value)
    except (TypeError, ValueError):
        return None


def _dims(flat: dict[str, Any]) -> dict[str, float]:
    def get(path: str) -> float:
        v = _coerce(flat.get(path), pl.Float64)
        return v if v is not None and v > 0 else float(_DEFAULT_FLAT[path])
    return {"length_m": get("robot.length_m"), "width_m": get("robot.width_m"),
            "b_m": get("control.region_b_m"), "rate_hz": get("control.rate_hz")}


def is_finished(rec: TrialRecording) -> bool:
    """The recording ended properly: a footer, and not left under the ``.part`` name."""
    return rec.complete and not rec.path.name.endswith(".part")


def _missing(rec: TrialRecording) -> list[str]:
    return [t for t in REQUIRED_TOPICS if not len(rec.topic(t))]


def analyze_recording(rec: TrialRecording, cfg: ClassifyConfig = ClassifyConfig()) -> dict[str, Any]:
    """One row (dict keyed by `COLUMNS`) for a read recording. Never raises for bad data."""
    row = empty_row(rec.path)
    row["complete"] = rec.complete
    finished = is_finished(rec)
    flat = _meta_fields(rec, row)
    problems: list[str] = []
    if not rec.complete:
        problems.append(rec.error or "incomplete recording")
    elif not finished:
        problems.append("unfinished recording (*.mcap.part: the recorder did not finish it)")
    missing = _missing(rec)
    fatal = bool(missing)
    if missing:
        problems.append(f"topic {', '.join(missing)} missing (no messages)")
    version = rec.trial_meta.get("schema_version")
    if version is not None and version not in SCHEMA_VERSIONS:
        fatal = True
        problems.append(f"unknown schema version {version!r} (this climb reads "
                        f"{', '.join(map(repr, SCHEMA_VERSIONS))}; it writes {SCHEMA_VERSION!r}): "
                        "analyse it with the climb that recorded it")
    try:
        _analyze_into(rec, row, flat, cfg)
    except AnalyzeError as exc:
        problems.append(str(exc))
        fatal = True  # what was computed before the bad topic stays (topics are independent)
    # one vocabulary with `climb doctor`: a damaged file is corrupt, one cut short incomplete
    damaged = "corrupt" if rec.status == "corrupt" else "incomplete"
    row["status"] = damaged if not finished else ("error" if fatal else "ok")
    if rec.status == "ok" and not rec.metadata.get("trial") and not rec.metadata.get("trial_config"):
        row["status"] = NOT_A_TRIAL  # a sound MCAP of another tool: no outcome, in no count
        problems.insert(0, "not a climb trial (no trial metadata: written by another tool?)")
        row["outcome"] = row["failure_mode"] = row["t_outcome_s"] = None
        row["outcome_reason"] = problems[0]
    stopped = STOPPED_REASONS.get(row.get("recorder_termination_reason") or "")
    if stopped is not None and row["status"] in ("ok", "incomplete", "corrupt"):
        end = row.get("recorded_duration_s")
        at = f" at t = {end:.3f} s" if end is not None else ""
        why = rec.metadata.get("trial", {}).get("error", "")
        problems.insert(0, f"the recorder stopped the trial ({row['recorder_termination_reason']}"
                           f"{at}{': ' + why if why else ''}): no outcome")
        row["status"] = stopped
        row["outcome"] = row["failure_mode"] = row["t_outcome_s"] = None
        row["outcome_obstacle"] = None
        row["outcome_reason"] = problems[0]
    diverged = row.pop(_DIVERGED_KEY, None)
    if diverged and row["status"] in ("ok", "incomplete", "corrupt"):
        problems.insert(0, f"physically impossible: {diverged}: no outcome")
        row["status"] = DIVERGED
        row["outcome"] = row["failure_mode"] = row["t_outcome_s"] = None
        row["outcome_obstacle"] = None
        row["outcome_reason"] = problems[0]
    row["error"] = "; ".join(problems)[:400] if problems else None
    return row


#: Row key (dropped before the row is returned) of `classify.impossible`'s reason.
_DIVERGED_KEY = "_diverged"


def _energy_inputs(rec: TrialRecording, flat: dict[str, Any]) -> tuple[float, list[float], float] | None:
    """(robot mass, obstacle masses, the belts' power bound) from the recording's config,
    or None when it does not load (a hand-made or foreign config: no energy check)."""
    try:
        cfg = TrialConfig.from_dict(rec.config or {}, source="recording")
    except Exception:
        return None
    masses = [o.mass_kg for o in cfg.obstacle_list]
    weight = (cfg.robot.mass_kg + sum(masses)) * G_M_S2
    return cfg.robot.mass_kg, masses, input_power_w(
        cfg.control.omega_rad_s, cfg.robot.sprocket_radius_m, cfg.robot.max_track_force_n, weight)


def _analyze_into(rec: TrialRecording, row: dict[str, Any], flat: dict[str, Any],
                  cfg: ClassifyConfig) -> None:
    dims = _dims(flat)
    robot_td, sphere_td = rec.topic("/robot/state"), rec.topic("/sphere/state")
    if len(robot_td) and len(sphere_td):
        robot = frames.body_frame(robot_td, "/robot/state")
        sphere = frames.body_frame(sphere_td, "/sphere/state")
        both = robot.join(sphere, on="t_ns", how="inner", suffix="_sphere")
        row["n_steps"] = both.height
        if both.height:
            t = both.get_column("t_s").to_numpy()
            rxyz = both.select("x_m", "y_m", "z_m").to_numpy()
            q = both.select("qx", "qy", "qz", "qw").to_numpy()
            sxyz = both.select("x_m_sphere", "y_m_sphere", "z_m_sphere").to_numpy()
            roll, pitch = roll_pitch_rad(q)
            row["max_abs_roll_rad"] = float(np.abs(roll).max())
            row["max_abs_pitch_rad"] = float(np.abs(pitch).max())
            row["max_tilt_rad"] = float(tilt_rad(q).max())
            row["robot_travel_m"] = float(np.hypot(*(rxyz[-1, :2] - rxyz[0, :2])))
            row["sphere_travel_m"] = float(np.hypot(*(sxyz[-1, :2] - sxyz[0, :2])))
            row["recorded_duration_s"] = float(t[-1] - t[0])
            load = _final_load(rec, cfg, dims["rate_hz"])
            row["final_sphere_load_n"] = load
            scene = _obstacle_tracks(rec, both.get_column("t_ns"), cfg)
            if scene is None:  # a v1 recording: the sphere of /sphere/state
                radius = _coerce(flat.get("sphere.radius_m"), pl.Float64) or float(_DEFAULT_FLAT["sphere.radius_m"])
                scene = [ObstacleTrack.sphere(sxyz, radius, load)], 0.0
            row["n_obstacles"] = len(scene[0])
            if "ros2" not in rec.metadata:  # a simulation of climb's (a bag's frames are its own)
                energy = _energy_inputs(rec, flat)
                if energy is not None and len(energy[1]) != len(scene[0]):
                    energy = None  # the obstacles recorded are not the config's
                inputs: dict[str, Any] = ({} if energy is None else {"robot_mass_kg": energy[0],
                                                                     "obstacle_masses_kg": energy[1],
                                                                     "power_w": energy[2]})
                row[_DIVERGED_KEY] = impossible(t, rxyz, q, scene[0], slope_deg=scene[1], cfg=cfg, **inputs)
            out = classify(t, rxyz, q, scene[0], length_m=dims["length_m"], width_m=dims["width_m"],
                           slope_deg=scene[1], complete=is_finished(rec), cfg=cfg)
            row["outcome"], row["failure_mode"] = out.outcome, out.failure_mode
            row["outcome_obstacle"] = out.obstacle
            row["t_outcome_s"], row["outcome_reason"] = out.t_outcome_s, out.reason
            s_last = rotate_inverse(normalised(q[-1:]), sxyz[-1:] - rxyz[-1:])[0]
            row["final_sphere_x_robot_m"] = float(s_last[0])
            row["final_sphere_y_robot_m"] = float(s_last[1])
    stab_td = rec.topic("/stability")
    if len(stab_td):
        stab = frames.stability_frame(stab_td)
        rt = region_times(stab, length_m=dims["length_m"], width_m=dims["width_m"], b_m=dims["b_m"])
        row["t_enter_d2_s"], row["t_enter_d1_d2_s"] = rt.t_enter_d2_s, rt.t_enter_d1_d2_s
        row["t_s_negative_s"], row["min_s_rad"] = rt.t_s_negative_s, rt.min_s_rad
        row["flag_disagreements"] = rt.flag_disagreements
        row["t_d2_before_s_negative_s"] = rt.t_d2_before_s_negative_s
        row["s_undefined_share"], row["n_sphere_contact_steps"] = motions.s_undefined(stab)
        row["s_line_support_share"], row["s_ccw_share"] = motions.support_shapes(stab)
    cmd_td = rec.topic("/command")
    if len(cmd_td):
        cmd = frames.command_frame(cmd_td)
        m = cmd.get_column("motion").to_numpy()
        row["motion_switches"] = int((m[1:] != m[:-1]).sum()) if len(m) > 1 else 0
        for k in range(4):
            row[f"share_motion_{k}"] = float((m == k).mean()) if len(m) else None
        if len(stab_td):
            row.update(_motion_columns(rec, cmd, stab, flat, cfg))
    rec_out = row.get("recorder_outcome")
    if rec_out and row["outcome"]:
        ours_climbed = row["outcome"] == "climbed"
        if rec_out in ("climbed", "tipped"):
            row["recorder_disagrees"] = rec_out != row["outcome"]
        else:  # "not_climbed" (or anything else): only climbed-or-not is comparable
            row["recorder_disagrees"] = ours_climbed


def _motion_columns(rec: TrialRecording, cmd: pl.DataFrame, stab: pl.DataFrame,
                    flat: dict[str, Any], cfg: ClassifyConfig) -> dict[str, Any]:
    """climb.analyze.motions' per-motion columns (velocities and loads where recorded)."""
    vel = load = ground = None
    robot_td, contacts_td = rec.topic("/robot/state"), rec.topic("/contacts")
    if len(robot_td):
        vel = frames.velocity_frame(robot_td)
    if len(contacts_td):
        load = frames.sphere_load_frame(contacts_td, cfg.robot_body, cfg.sphere_body)
        ground = frames.ground_contact_frame(contacts_td, cfg.robot_body)
    mass = _coerce(flat.get("robot.mass_kg"), pl.Float64) or float(_DEFAULT_FLAT["robot.mass_kg"])
    radius = (_coerce(flat.get("robot.sprocket_radius_m"), pl.Float64)
              or float(_DEFAULT_FLAT["robot.sprocket_radius_m"]))
    return motions.trial_motion_columns(motions.steps_frame(cmd, stab, vel, load, ground), mass, radius)


def _obstacle_tracks(rec: TrialRecording, t_ns: pl.Series, cfg: ClassifyConfig
                     ) -> tuple[list[ObstacleTrack], float] | None:
    """The obstacles of /obstacles/state aligned with `t_ns`, and the slope; None when the
    recording has no /obstacles/state (schema v1)."""
    td = rec.topic("/obstacles/state")
    if not len(td):
        return None
    df = frames.obstacles_frame(td)
    if not df.height:
        return None
    slope = float(df.get_column("ground_slope_deg")[0])
    bodies = df.get_column("body").unique(maintain_order=True).to_list()
    keys = pl.DataFrame({"t_ns": t_ns})
    t_end = float(cast(int, t_ns.max())) / 1e9
    tracks = []
    for b in bodies:
        d = keys.join(df.filter(pl.col("body") == b).unique(subset="t_ns", keep="first"), on="t_ns", how="left")
        if d.get_column("x_m").null_count():
            raise AnalyzeError(f"/obstacles/state: obstacle {b!r} missing at some /robot/state times")
        win = d.filter(pl.col("t_s") >= t_end - cfg.final_window_s)
        tracks.append(ObstacleTrack(b, d.get_column("shape")[0],
                                    cast(tuple[float, float, float],
                                         tuple(float(d.get_column(c)[0])
                                               for c in ("size_x_m", "size_y_m", "size_z_m"))),
                                    d.select("x_m", "y_m", "z_m").to_numpy(),
                                    d.select("qx", "qy", "qz", "qw").to_numpy(),
                                    float(cast(float, win.get_column("load_n").median()))
                                    if win.height else None))
    return tracks, slope


def _final_load(rec: TrialRecording, cfg: ClassifyConfig, rate_hz: float) -> float | None:
    td = rec.topic("/contacts")
    if not len(td):
        return None
    last = max(1, int(math.ceil(cfg.final_window_s * rate_hz)) + 1)
    loads = frames.sphere_load_n(td, cfg.robot_body, cfg.sphere_body, last=last)
    return float(np.median(loads)) if len(loads) else None


def analyze_file(path: str | Path, cfg: ClassifyConfig = ClassifyConfig()) -> dict[str, Any]:
    """Read `path` once (only `ANALYSIS_TOPICS`) and return its row; never raises for a bad file."""
    try:
        rec = read_trial(path, topics=set(ANALYSIS_TOPICS))
    except ClimbError as exc:  # missing, empty, a folder, not MCAP: as `climb doctor` says
        row = empty_row(path)
        row["status"], row["error"] = NOT_MCAP, str(exc)
        return row
    try:
        row = analyze_recording(rec, cfg)
        row[CONTENT_KEY] = content_digest(rec)
        return row
    except Exception as exc:  # a bug, not bad input: keep the folder going, say so
        row = empty_row(path)
        row["status"] = "error"
        row["error"] = f"analysis failed (internal error, please report): {type(exc).__name__}: " \
                       f"{' '.join(str(exc).split())[:160]}"
        return row


#: Row key (not a column: `analyze.batch.rows_to_frame` keeps only `COLUMNS`) of the
#: digest of what a recording holds (`content_digest`): two files of one trial id with
#: the same digest are copies of one recording (`analyze.batch.one_row_per_trial`).
CONTENT_KEY = "_content_sha256"


def content_digest(rec: TrialRecording) -> str:
    """SHA-256 over the messages analysis read (topic, log times and raw bytes, in order)
    and the ``trial`` metadata: equal for a copy of a file, and for a recovered copy and the
    file it was recovered from (recovery keeps every message's bytes)."""
    import hashlib

    h = hashlib.sha256()
    for topic in sorted(rec.topics):
        td = rec.topics[topic]
        h.update(topic.encode() + b"\0" + np.asarray(td.log_time_ns, dtype=np.int64).tobytes())
        h.update(b"".join(td.data))  # the same digest as one update per message, in one call
    h.update(repr(sorted((rec.metadata.get("trial") or {}).items())).encode())
    return h.hexdigest()


def trial_series(rec: TrialRecording) -> pl.DataFrame:
    """Fig. 11's time series: t_s, p2_x_m, p2_y_m (robot frame), s_rad, motion,
    in_d2, in_d1_d2 (recomputed). Joined on the /stability times."""
    flat = flatten_dotted(rec.config or {})
    dims = _dims(flat)
    stab = frames.stability_frame(rec.topic("/stability"))
    d2, d12 = region_masks(stab, length_m=dims["length_m"], width_m=dims["width_m"], b_m=dims["b_m"])
    out = stab.select("t_ns", "t_s", "p2_x_m", "p2_y_m", "s_rad").with_columns(
        pl.Series("in_d2", d2), pl.Series("in_d1_d2", d12))
    cmd_td = rec.topic("/command")
    if len(cmd_td):
        cmd = frames.command_frame(cmd_td).select("t_ns", "motion")
        out = out.join(cmd, on="t_ns", how="left")
    else:
        out = out.with_columns(pl.lit(None, dtype=pl.Int64).alias("motion"))
    return out


def metrics_text(row: dict[str, Any]) -> str:
    """Human-readable listing of one row (for `climb analyze ONE.mcap`)."""
    lines = []
    for name in COLUMNS:
        if name in CONFIG_COLUMNS or (name in motions.COLUMNS and name.startswith("m")):
            continue
        v = row.get(name)
        if isinstance(v, float):
            # angles: radians, as recorded and named, with degrees beside (the figures' axes)
            v = f"{v:.4g} ({math.degrees(v):.3g} deg)" if name.endswith("_rad") else f"{v:.4g}"
        lines.append(f"{name:28s} {v}")
    for k in motions.MOTIONS:  # the per-motion columns (m{k}_*), one line each
        if not row.get(f"m{k}_n_steps"):
            continue
        parts = []
        for key in ("n_steps", "dx_mm_s", "dy_mm_s", "yaw_rate_rad_s", "icr_x_m", "icr_y_m",
                    "sphere_load_share", "left_slip", "right_slip"):
            v = row.get(f"m{k}_{key}")
            parts.append(f"{key}={v:.4g}" if isinstance(v, float) else f"{key}={v}")
        lines.append(f"{f'motion {k}':28s} " + " ".join(parts))
    return "\n".join(lines)

