"""Topic bytes -> polars DataFrames, column-wise (polars parses the JSON in Rust).

Each decoder takes a `TopicData` (raw JSON bytes + log times) and returns a flat
DataFrame with ``t_ns`` (int, ns) and ``t_s`` (float, s) plus the fields analysis needs,
named with their units. Only the fields listed in the dtypes below are parsed; others are
skipped. A message that does not parse or lacks a required field raises `AnalyzeError`
naming the topic, the message index, its time and the field.
"""

from __future__ import annotations

import json
import math
from typing import cast

import numpy as np
import polars as pl

from climb.errors import AnalyzeError
from climb.trialfile import TopicData

_V2 = pl.Struct({"x": pl.Float64, "y": pl.Float64})
_V3 = pl.Struct({"x": pl.Float64, "y": pl.Float64, "z": pl.Float64})
_Q = pl.Struct({"x": pl.Float64, "y": pl.Float64, "z": pl.Float64, "w": pl.Float64})

BODY_DTYPE = pl.Struct({"pose": pl.Struct({"position": _V3, "orientation": _Q})})
VELOCITY_DTYPE = pl.Struct({"pose": pl.Struct({"orientation": _Q}), "linear_velocity_m_s": _V3,
                            "angular_velocity_rad_s": _V3})
#: A body state's fields both `body_frame` and `velocity_frame` read: its topic is decoded
#: once per recording.
STATE_DTYPE = pl.Struct({"pose": pl.Struct({"position": _V3, "orientation": _Q}),
                         "linear_velocity_m_s": _V3, "angular_velocity_rad_s": _V3})
STABILITY_DTYPE = pl.Struct({"s_rad": pl.Float64, "p1_robot": _V2, "p2_robot": _V2,
                             "p3_robot": _V2, "p_robot": _V2, "in_d2": pl.Boolean,
                             "in_d1_d2": pl.Boolean})
COMMAND_DTYPE = pl.Struct({"motion": pl.Int64, "c_left_rad_s": pl.Float64, "c_right_rad_s": pl.Float64})
CONTACTS_DTYPE = pl.Struct({"contacts": pl.List(pl.Struct({
    "body_a": pl.String, "body_b": pl.String, "normal_force_n": pl.Float64}))})


def _decode(td: TopicData, topic: str, dtype: pl.Struct) -> pl.DataFrame:
    """Parse every message of `td` with `dtype`; one row per message, struct unnested."""
    try:
        series = pl.Series(td.data, dtype=pl.Binary).cast(pl.String).str.json_decode(dtype)
    except Exception as exc:  # polars names no message: find the first bad one ourselves
        raise AnalyzeError(_first_bad_message(td, topic, dtype, exc)) from exc
    return series.struct.unnest()


def _first_bad_message(td: TopicData, topic: str, dtype: pl.Struct, exc: BaseException) -> str:
    """One line naming the first message that breaks (error path only: may be slow)."""
    for i, raw in enumerate(td.data):
        where = f"{topic}: message {i} (t = {td.log_time_ns[i] / 1e9:.3f} s)"
        try:
            value = json.loads(raw)
        except RecursionError:
            return f"{where} is nested too deeply to be a {td.schema_name or 'valid'} message"
        except (ValueError, UnicodeDecodeError) as e:
            return f"{where} is not valid JSON ({' '.join(str(e).split())[:120]})"
        bad = _non_finite(value)
        if bad:
            return f"{where}: non-finite number in {bad} (the simulation blew up?)"
        if not isinstance(value, dict):
            return f"{where} is not a JSON object, does not match {td.schema_name or 'its schema'}"
        try:
            pl.Series([raw], dtype=pl.Binary).cast(pl.String).str.json_decode(dtype)
        except Exception as e:  # noqa: BLE001 - polars raises several types
            text = " ".join(str(e).split()).split(". ")[0][:120]
            return f"{where} does not match {td.schema_name or 'its schema'} ({text})"
    text = " ".join(str(exc).split())[:160]
    return f"{topic}: messages do not match {td.schema_name or 'the schema'} ({text})"


def _non_finite(value, path: str = "") -> str | None:
    if isinstance(value, float) and not math.isfinite(value):
        return path or "value"
    if isinstance(value, dict):
        for k, v in value.items():
            r = _non_finite(v, f"{path}.{k}" if path else k)
            if r:
                return r
    if isinstance(value, list):
        for i, v in enumerate(value):
            r = _non_finite(v, f"{path}[{i}]")
            if r:
                return r
    return None


def _require(df: pl.DataFrame, td: TopicData, topic: str, columns: dict[str, str]) -> None:
    """Every column in `columns` (name -> JSON field path) must be non-null everywhere."""
    for col, field_path in columns.items():
        nulls = df.get_column(col).is_null()
        if nulls.any():
            i = int(cast(int, nulls.arg_max()))  # some null: an index
            raise AnalyzeError(
                f"{topic}: message {i} (t = {td.log_time_ns[i] / 1e9:.3f} s) lacks a value at "
                f"{field_path} (missing, null or wrong type; schema {td.schema_name or '?'})")


def _times(td: TopicData) -> pl.DataFrame:
    t_ns = pl.Series("t_ns", td.log_time_ns, dtype=pl.Int64)
    return pl.DataFrame([t_ns, (t_ns.cast(pl.Float64) / 1e9).alias("t_s")])


def _dedup(df: pl.DataFrame) -> pl.DataFrame:
    """Sort by time; keep the first message of any repeated log time."""
    if df.height and not df.get_column("t_ns").is_sorted():
        df = df.sort("t_ns", maintain_order=True)
    if df.height and df.get_column("t_ns").n_unique() != df.height:
        df = df.unique(subset="t_ns", keep="first", maintain_order=True)
    return df


def _decoded_state(td: TopicData, topic: str) -> pl.DataFrame:
    """A body state topic decoded once (`STATE_DTYPE`) and kept on `td`."""
    key = (topic, len(td))
    cached = td.__dict__.get("_climb_state")
    if cached is not None and cached[0] == key:
        return cached[1]
    raw = _decode(td, topic, STATE_DTYPE)
    td.__dict__["_climb_state"] = (key, raw)
    return raw


def body_frame(td: TopicData, topic: str) -> pl.DataFrame:
    """/robot/state or /sphere/state -> t_ns, t_s, x_m, y_m, z_m, qx, qy, qz, qw (world)."""
    raw = _decoded_state(td, topic)
    pose = raw.get_column("pose").struct
    pos = pose.field("position").struct
    ori = pose.field("orientation").struct
    cols = {"x_m": pos.field("x"), "y_m": pos.field("y"), "z_m": pos.field("z"),
            "qx": ori.field("x"), "qy": ori.field("y"), "qz": ori.field("z"), "qw": ori.field("w")}
    df = pl.DataFrame({k: v.alias(k) for k, v in cols.items()})
    names = {"x_m": "pose.position.x", "y_m": "pose.position.y", "z_m": "pose.position.z",
             "qx": "pose.orientation.x", "qy": "pose.orientation.y",
             "qz": "pose.orientation.z", "qw": "pose.orientation.w"}
    _require(df, td, topic, names)
    _require_finite(df, td, topic, names)
    return _dedup(pl.concat([_times(td), df], how="horizontal"))


def velocity_frame(td: TopicData, topic: str = "/robot/state") -> pl.DataFrame:
    """/robot/state -> t_ns, t_s, qx, qy, qz, qw, vx_m_s, vy_m_s, vz_m_s (the base's
    centre-of-mass velocity), wx_rad_s, wy_rad_s, wz_rad_s (world frame). Not required:
    a message without velocities gives nulls there (callers skip them)."""
    raw = _decoded_state(td, topic)
    ori = raw.get_column("pose").struct.field("orientation").struct
    lin = raw.get_column("linear_velocity_m_s").struct
    ang = raw.get_column("angular_velocity_rad_s").struct
    cols = {"qx": ori.field("x"), "qy": ori.field("y"), "qz": ori.field("z"), "qw": ori.field("w"),
            "vx_m_s": lin.field("x"), "vy_m_s": lin.field("y"), "vz_m_s": lin.field("z"),
            "wx_rad_s": ang.field("x"), "wy_rad_s": ang.field("y"), "wz_rad_s": ang.field("z")}
    df = pl.DataFrame({k: v.alias(k) for k, v in cols.items()})
    return _dedup(pl.concat([_times(td), df], how="horizontal"))


def _require_finite(df: pl.DataFrame, td: TopicData, topic: str, names: dict[str, str]) -> None:
    for col, field_path in names.items():
        bad = ~df.get_column(col).is_finite()
        if bad.any():
            i = int(cast(int, bad.arg_max()))
            raise AnalyzeError(f"{topic}: message {i} (t = {td.log_time_ns[i] / 1e9:.3f} s): "
                               f"non-finite number at {field_path}")


def stability_frame(td: TopicData, topic: str = "/stability") -> pl.DataFrame:
    """/stability -> t_ns, t_s, s_rad, p{1,2,3}_{x,y}_m, p_{x,y}_m (robot frame, NaN when
    missing), flag_in_d2, flag_in_d1_d2 (the recorder's own flags)."""
    raw = _decode(td, topic, STABILITY_DTYPE)
    cols: dict[str, pl.Series] = {"s_rad": raw.get_column("s_rad").fill_nan(None)}
    for name, short in (("p1_robot", "p1"), ("p2_robot", "p2"), ("p3_robot", "p3"),
                        ("p_robot", "p")):
        st = raw.get_column(name).struct
        cols[f"{short}_x_m"] = st.field("x")
        cols[f"{short}_y_m"] = st.field("y")
    for flag in ("in_d2", "in_d1_d2"):
        cols[f"flag_{flag}"] = raw.get_column(flag)
    df = pl.DataFrame({k: v.alias(k) for k, v in cols.items()})
    _require(df, td, topic, {"flag_in_d2": "in_d2", "flag_in_d1_d2": "in_d1_d2"})
    return _dedup(pl.concat([_times(td), df], how="horizontal"))


def command_frame(td: TopicData, topic: str = "/command") -> pl.DataFrame:
    """/command -> t_ns, t_s, motion (0..3)."""
    raw = _decode(td, topic, COMMAND_DTYPE)
    _require(raw, td, topic, {"motion": "motion"})
    return _dedup(pl.concat([_times(td), raw], how="horizontal"))


def check_objects(td: TopicData, topic: str) -> None:
    """Cheap check of every message of a topic that is only partly decoded: each must
    look like one JSON object (``{...}``). Raises AnalyzeError naming the first that does not."""
    if not len(td):
        return
    s = pl.Series(td.data, dtype=pl.Binary)
    bad = ~(s.bin.starts_with(b"{") & s.bin.ends_with(b"}"))
    if bad.any():
        i = int(cast(int, bad.arg_max()))
        raise AnalyzeError(f"{topic}: message {i} (t = {td.log_time_ns[i] / 1e9:.3f} s) is not a "
                           f"JSON object, does not match {td.schema_name or 'its schema'}")


def ground_contact_frame(td: TopicData, robot_body: str, ground_body: str = "ground",
                         topic: str = "/contacts") -> pl.DataFrame:
    """/contacts -> t_ns and, per crawler side (robot-frame y >= 0: left, < 0: right), the
    total robot-ground normal force (``left_load_n``, ``right_load_n``) and the force-weighted
    mean contact point in the robot frame (``left_x_m``, ``left_y_m``, ``left_z_m``, ``right_*``;
    null without contact on that side)."""
    t = pl.DataFrame([pl.Series("t_ns", td.log_time_ns, dtype=pl.Int64)]).with_row_index("msg")
    if not len(td):
        return t.drop("msg")
    pts = _contact_points(td, topic)
    if "body_a" not in pts.columns:
        return t.drop("msg")
    pair = (((pl.col("body_a") == robot_body) & (pl.col("body_b") == ground_body))
            | ((pl.col("body_a") == ground_body) & (pl.col("body_b") == robot_body)))
    g = (pts.filter(pair & (pl.col("normal_force_n") > 0))
         .with_columns(pl.col("position_robot").struct.field("x").alias("px"),
                       pl.col("position_robot").struct.field("y").alias("py"),
                       pl.col("position_robot").struct.field("z").alias("pz"),
                       pl.when(pl.col("position_robot").struct.field("y") >= 0).then(pl.lit("left"))
                       .otherwise(pl.lit("right")).alias("side")))
    f = pl.col("normal_force_n")
    per = (g.group_by("msg", "side")
           .agg(f.sum().alias("load_n"), ((pl.col("px") * f).sum() / f.sum()).alias("x_m"),
                ((pl.col("py") * f).sum() / f.sum()).alias("y_m"),
                ((pl.col("pz") * f).sum() / f.sum()).alias("z_m")))
    out = t
    for side in ("left", "right"):
        part = per.filter(pl.col("side") == side).drop("side").rename(
            {"load_n": f"{side}_load_n", "x_m": f"{side}_x_m", "y_m": f"{side}_y_m", "z_m": f"{side}_z_m"})
        out = out.join(part, on="msg", how="left")
    out = out.with_columns(pl.col("left_load_n").fill_null(0.0), pl.col("right_load_n").fill_null(0.0))
    return _dedup(out.drop("msg"))


#: Every /contacts field the readers below use: the topic is decoded once per recording.
ALL_CONTACTS_DTYPE = pl.Struct({"contacts": pl.List(pl.Struct({
    "body_a": pl.String, "body_b": pl.String, "normal_force_n": pl.Float64,
    "position_robot": _V3, "friction_1_n": pl.Float64, "friction_1_dir": _V3,
    "friction_2_n": pl.Float64, "friction_2_dir": _V3}))})


def _contact_points(td: TopicData, topic: str) -> pl.DataFrame:
    """/contacts decoded once (`ALL_CONTACTS_DTYPE`) and kept on `td`: one row per contact,
    ``msg`` its message's index (every message checked with `check_objects` first)."""
    key = (topic, len(td))
    cached = td.__dict__.get("_climb_contacts")
    if cached is not None and cached[0] == key:
        return cached[1]
    check_objects(td, topic)
    raw = _decode(td, topic, ALL_CONTACTS_DTYPE)
    _require(raw, td, topic, {"contacts": "contacts"})
    pts = raw.with_row_index("msg").explode("contacts").unnest("contacts")
    td.__dict__["_climb_contacts"] = (key, pts)
    return pts


def sphere_load_frame(td: TopicData, robot_body: str, sphere_body: str,
                      topic: str = "/contacts") -> pl.DataFrame:
    """/contacts -> t_ns, sphere_load_n (total robot-sphere normal force, N) and
    sphere_friction_h_n (magnitude of the horizontal (world x, y) part of the summed
    robot-sphere friction forces, N), every message; 0 without robot-sphere contact."""
    t = pl.DataFrame([pl.Series("t_ns", td.log_time_ns, dtype=pl.Int64)]).with_row_index("msg")
    empty = t.with_columns(pl.lit(0.0).alias("sphere_load_n"), pl.lit(0.0).alias("sphere_friction_h_n"))
    if not len(td):
        return empty.drop("msg")
    pts = _contact_points(td, topic)
    if "body_a" not in pts.columns:
        return empty.drop("msg")
    pair = (((pl.col("body_a") == robot_body) & (pl.col("body_b") == sphere_body))
            | ((pl.col("body_a") == sphere_body) & (pl.col("body_b") == robot_body)))
    f1, f2 = pl.col("friction_1_n").fill_null(0.0), pl.col("friction_2_n").fill_null(0.0)
    d1, d2 = pl.col("friction_1_dir").struct, pl.col("friction_2_dir").struct
    per = (pts.filter(pair)
           .with_columns((f1 * d1.field("x").fill_null(0.0) + f2 * d2.field("x").fill_null(0.0)).alias("fx"),
                         (f1 * d1.field("y").fill_null(0.0) + f2 * d2.field("y").fill_null(0.0)).alias("fy"))
           .group_by("msg")
           .agg(pl.col("normal_force_n").fill_null(0.0).sum().alias("sphere_load_n"),
                pl.col("fx").sum(), pl.col("fy").sum())
           .with_columns((pl.col("fx") ** 2 + pl.col("fy") ** 2).sqrt().alias("sphere_friction_h_n"))
           .select("msg", "sphere_load_n", "sphere_friction_h_n"))
    out = t.join(per, on="msg", how="left").with_columns(
        pl.col("sphere_load_n").fill_null(0.0), pl.col("sphere_friction_h_n").fill_null(0.0))
    return _dedup(out.drop("msg"))


def sphere_load_n(td: TopicData, robot_body: str, sphere_body: str,
                  last: int | None = None, topic: str = "/contacts") -> np.ndarray:
    """Total robot-sphere normal force (N) per /contacts message (only the `last` ones
    are decoded; every message is checked with `check_objects`)."""
    check_objects(td, topic)
    if last is not None and last < len(td):
        td = TopicData(td.schema_name, td.log_time_ns[-last:], td.data[-last:])
    if not len(td):
        return np.zeros(0)
    raw = _decode(td, topic, CONTACTS_DTYPE)
    _require(raw, td, topic, {"contacts": "contacts"})
    pts = (raw.with_row_index("msg").explode("contacts").unnest("contacts"))
    if "body_a" not in pts.columns:
        return np.zeros(len(td))
    pair = (((pl.col("body_a") == robot_body) & (pl.col("body_b") == sphere_body))
            | ((pl.col("body_a") == sphere_body) & (pl.col("body_b") == robot_body)))
    per = (pts.group_by("msg").agg(pl.col("normal_force_n").filter(pair).fill_null(0.0).sum())
           .sort("msg"))
    out = np.zeros(len(td))
    out[per.get_column("msg").to_numpy()] = per.get_column("normal_force_n").to_numpy()
    return out


OBSTACLES_DTYPE = pl.Struct({"obstacles": pl.List(pl.Struct({
    "body": pl.String, "shape": pl.String, "size_m": _V3,
    "pose": pl.Struct({"position": _V3, "orientation": _Q}), "robot_load_n": pl.Float64})),
    "ground_slope_deg": pl.Float64})


def obstacles_frame(td: TopicData, topic: str = "/obstacles/state") -> pl.DataFrame:
    """/obstacles/state (schema v2) -> one row per obstacle per message: t_ns, t_s, body,
    shape, size_x_m, size_y_m, size_z_m, x_m, y_m, z_m, qx, qy, qz, qw, load_n,
    ground_slope_deg (world frame)."""
    raw = _decode(td, topic, OBSTACLES_DTYPE)
    _require(raw, td, topic, {"obstacles": "obstacles", "ground_slope_deg": "ground_slope_deg"})
    df = pl.concat([_times(td), raw], how="horizontal").explode("obstacles").unnest("obstacles")
    pose = pl.col("pose")
    df = df.select(
        "t_ns", "t_s", "body", "shape",
        pl.col("size_m").struct.field("x").alias("size_x_m"),
        pl.col("size_m").struct.field("y").alias("size_y_m"),
        pl.col("size_m").struct.field("z").alias("size_z_m"),
        pose.struct.field("position").struct.field("x").alias("x_m"),
        pose.struct.field("position").struct.field("y").alias("y_m"),
        pose.struct.field("position").struct.field("z").alias("z_m"),
        pose.struct.field("orientation").struct.field("x").alias("qx"),
        pose.struct.field("orientation").struct.field("y").alias("qy"),
        pose.struct.field("orientation").struct.field("z").alias("qz"),
        pose.struct.field("orientation").struct.field("w").alias("qw"),
        pl.col("robot_load_n").alias("load_n"), "ground_slope_deg")
    names = {c: c for c in ("body", "shape", "x_m", "y_m", "z_m", "qx", "qy", "qz", "qw")}
    if df.height:
        _require(df, td, topic, names)
    return df.sort("t_ns", maintain_order=True)
