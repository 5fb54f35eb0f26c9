"""Everything that touches rerun (rerun-sdk 0.41, pinned): the only module importing it.

- `build_blueprint(layout)`: pure, a `replay.layout.Layout` -> `rerun.blueprint.Blueprint`.
- `write_rrd(data, path)`: a `replay.columns.ReplayData` -> one .rrd file, bulk-logged with
  `send_columns` (one call per entity and component group, never one per frame) on the
  single timeline ``sim_time`` (a duration in simulation seconds). The wall-clock
  ``log_time`` timeline is switched off, and the recording id is derived from the trial,
  so the file does not depend on when it was made. Written to a hidden ``.part`` name and
  renamed when finished.
- `send_grpc(data, url)`: the same data sent to a running rerun gRPC server.
- `viewer_command` / `serve_command`: the argv of the `rerun` CLI (native viewer; web
  viewer + gRPC proxy bound to one address: the Python `serve_grpc`/`serve_web_viewer`
  cannot choose the bind address, the CLI can).
"""

from __future__ import annotations

import math
import os
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from climb.errors import ReplayError
from climb.replay import layout as L
from climb.replay.columns import CONTACT_KINDS, ReplayData
from climb.replay.shapes import Shape

APP_ID = "climb"

#: Contact colours by kind (CONTACT_KINDS order), RGBA 0-255.
CONTACT_RGBA = np.array([[40, 110, 230, 255], [240, 90, 30, 255], [120, 120, 120, 255],
                         [200, 0, 200, 255]], np.uint8)
assert len(CONTACT_RGBA) == len(CONTACT_KINDS)

#: P2 colour by region: neither, D2 only, D1 only, D1 ∩ D2 (the target).
P2_RGBA = np.array([[220, 30, 30, 255], [250, 200, 0, 255], [0, 200, 220, 255],
                    [30, 200, 60, 255]], np.uint8)

TRAJECTORY_RGBA = {"robot": (230, 130, 30), "sphere": (120, 90, 60)}

SERIES_RGBA: dict[str, tuple[int, int, int]] = {
    "s": (230, 60, 40), "zero": (150, 150, 150), "theta_1": (230, 60, 40),
    "theta_2": (40, 140, 230), "theta_3": (150, 150, 150), "x": (40, 140, 230),
    "y": (230, 60, 40), "d2_y_min": (150, 150, 150), "d2_y_max": (250, 170, 0),
    "c_left": (40, 140, 230), "c_right": (230, 60, 40), "motion": (120, 60, 200),
}


@dataclass(frozen=True)
class ReplayOptions:
    force_scale_m_per_n: float = 0.002
    """Length of a normal-force arrow per newton (m/N)."""
    point_radius_m: float = 0.006
    support_radius_m: float = 0.012


# ------------------------------------------------------------------------ blueprint
def _view(spec: L.ViewSpec) -> rrb.View:
    if spec.kind == "spatial3d":
        eye = None
        if spec.camera is not None:
            eye = rrb.EyeControls3D(position=spec.camera.position_m,
                                    look_target=spec.camera.look_target_m,
                                    eye_up=(0.0, 0.0, 1.0),
                                    tracking_entity=spec.camera.tracking_entity)
        return rrb.Spatial3DView(origin=spec.origin, name=spec.name, eye_controls=eye)
    if spec.kind == "timeseries":
        return rrb.TimeSeriesView(origin=spec.origin, name=spec.name)
    if spec.kind == "textlog":
        return rrb.TextLogView(origin=spec.origin, name=spec.name)
    raise ValueError(f"unknown view kind {spec.kind!r}")


def _node(node: L.Split | L.ViewSpec) -> rrb.View | rrb.Container:
    if isinstance(node, L.ViewSpec):
        return _view(node)
    children = [_node(c) for c in node.children]
    if node.direction == "horizontal":
        return rrb.Horizontal(*children, column_shares=list(node.shares) or None)
    return rrb.Vertical(*children, row_shares=list(node.shares) or None)


def build_blueprint(layout: L.Layout) -> rrb.Blueprint:
    """The rerun blueprint of `layout` (pure: builds a value, sends nothing)."""
    return rrb.Blueprint(
        _node(layout.root),
        rrb.TimePanel(state="collapsed", timeline=layout.timeline),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        auto_views=False,
    )


# ------------------------------------------------------------------------ logging
def _time(t_ns: np.ndarray) -> list[rr.TimeColumn]:
    return [rr.TimeColumn(L.TIMELINE, duration=np.asarray(t_ns, np.int64).astype("timedelta64[ns]"))]


def _frame_paths(data: ReplayData) -> dict[str, str]:
    """Frame name -> entity path, following /tf parents (unknown parents hang off world)."""
    paths = {"world": L.WORLD}

    def path(frame: str, depth: int = 0) -> str:
        if frame in paths:
            return paths[frame]
        pose = data.poses.get(frame)
        parent = pose.parent if pose is not None and depth < 50 else "world"
        paths[frame] = f"{path(parent, depth + 1)}/{_safe(frame)}"
        return paths[frame]

    for frame in data.poses:
        path(frame)
    for shape in data.shapes:
        path(shape.frame)
    return paths


def _log_shapes(rec: rr.RecordingStream, shapes: list[Shape], paths: dict[str, str]) -> None:
    groups: dict[tuple[str, str, str], list[Shape]] = {}
    for s in shapes:
        groups.setdefault((s.frame, s.group, s.kind), []).append(s)
    for (frame, group, kind), items in groups.items():
        base = f"{L.WORLD}/scene" if frame == "world" else f"{paths[frame]}/shapes"
        entity = f"{base}/{_safe(group)}/{kind}"
        centers = [s.center_m for s in items]
        quats = [rr.Quaternion(xyzw=s.rotation_xyzw) for s in items]
        colors = [s.rgba for s in items]
        half = np.asarray([s.size_m for s in items], np.float64) / 2
        solid = rr.components.FillMode.Solid
        arch: rr.Boxes3D | rr.Cylinders3D | rr.Ellipsoids3D
        if kind == "box":
            arch = rr.Boxes3D(centers=centers, half_sizes=half, quaternions=quats, colors=colors,
                              fill_mode=solid)
        elif kind == "cylinder":
            arch = rr.Cylinders3D(centers=centers, lengths=half[:, 2] * 2, radii=half[:, 0],
                                  quaternions=quats, colors=colors, fill_mode=solid)
        else:
            arch = rr.Ellipsoids3D(centers=centers, half_sizes=half, quaternions=quats,
                                   colors=colors, fill_mode=solid)
        rec.log(entity, arch, static=True)


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "_-" else "_" for c in name) or "_"


def _points(rec: rr.RecordingStream, entity: str, t_ns: np.ndarray, xyz: np.ndarray,
            colors: np.ndarray, radius_m: float) -> None:
    """One optional point per step (NaN row = no point at that step)."""
    ok = np.isfinite(xyz).all(axis=1)
    rec.send_columns(entity, indexes=_time(t_ns),
                     columns=rr.Points3D.columns(positions=xyz[ok], colors=colors[ok],
                                                 radii=np.full(int(ok.sum()), radius_m, np.float32)
                                                 ).partition(ok.astype(np.int64)))


def _strips(rec: rr.RecordingStream, entity: str, t_ns: np.ndarray, strips: np.ndarray,
            rgba: tuple[int, int, int, int], radius_m: float) -> None:
    """One optional closed strip per step: strips (n, k, 3), NaN = none at that step."""
    ok = np.isfinite(strips).all(axis=(1, 2))
    kept = strips[ok]
    rec.send_columns(entity, indexes=_time(t_ns),
                     columns=rr.LineStrips3D.columns(
                         strips=list(kept), colors=np.tile(np.array(rgba, np.uint8), (len(kept), 1)),
                         radii=np.full(len(kept), radius_m, np.float32)).partition(ok.astype(np.int64)))


def _scalars(rec: rr.RecordingStream, entity: str, t_ns: np.ndarray, values: np.ndarray,
             step: bool = False) -> None:
    key = entity.rsplit("/", 1)[1]
    rec.log(entity, rr.SeriesLines(names=L.SERIES.get(entity, key), colors=SERIES_RGBA.get(key),
                                   widths=2.0 if key not in ("zero", "d2_y_min", "d2_y_max") else 1.0,
                                   interpolation_mode="StepAfter" if step else None), static=True)
    rec.send_columns(entity, indexes=_time(t_ns),
                     columns=rr.Scalars.columns(scalars=np.asarray(values, np.float64)))


def _closed(tri: np.ndarray) -> np.ndarray:
    """(n, 3, 2) triangles in the bottom plane -> (n, 4, 3) closed strips at z = 0."""
    n = tri.shape[0]
    out = np.zeros((n, 4, 3))
    out[:, :3, :2] = tri
    out[:, 3, :2] = tri[:, 0]
    return out


def log_replay(rec: rr.RecordingStream, data: ReplayData, opts: ReplayOptions = ReplayOptions()) -> None:
    """Log every entity of `data` to `rec` (static shapes, then columns per entity)."""
    paths = _frame_paths(data)
    _log_static(rec, data, paths)
    _log_trajectories(rec, {f: p.translation_m for f, p in data.poses.items()}, paths,
                      data.strategy)
    _log_temporal(rec, data, paths, opts)


def _log_static(rec: rr.RecordingStream, data: ReplayData, paths: dict[str, str]) -> None:
    """What does not change over the trial: axes, shapes, D2 and the bottom outline."""
    rec.log(L.WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    _log_shapes(rec, data.shapes, paths)
    robot = paths.get("robot", L.ROBOT)
    d2_path = L.REGION_D2.replace(L.ROBOT, robot)
    # D2 on the robot's bottom: static, it does not depend on the contacts.
    dims = data.dims
    x0, x1 = -dims.length_m / 2, dims.length_m / 2
    y0, y1 = -dims.width_m / 2, -dims.width_m / 2 + dims.region_b_m
    z = 0.001
    rec.log(d2_path, rr.LineStrips3D([[[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z], [x0, y0, z]]],
                                     colors=[(250, 170, 0)], radii=0.004, labels="D2"), static=True)
    outline = [[x0, -dims.width_m / 2, z], [x1, -dims.width_m / 2, z], [x1, dims.width_m / 2, z],
               [x0, dims.width_m / 2, z], [x0, -dims.width_m / 2, z]]
    rec.log(f"{robot}/regions/bottom", rr.LineStrips3D([outline], colors=[(90, 90, 90)], radii=0.002),
            static=True)


def trajectory_rgb(frame: str, strategy: str = "") -> tuple[int, int, int]:
    """The robot's path in its strategy's colour (the reports' palette, `climb.palette`);
    other frames in their fixed colours."""
    if frame == "robot" and strategy:
        from climb.palette import rgb255, strategy_colour

        return rgb255(strategy_colour(strategy))
    return TRAJECTORY_RGBA.get(frame, (90, 90, 90))


def _log_trajectories(rec: rr.RecordingStream, translations: dict[str, np.ndarray],
                      paths: dict[str, str], strategy: str = "") -> None:
    """The path of each child of /world so far (static: one strip, replaced when re-logged)."""
    for frame, xyz in translations.items():
        if frame in paths and paths[frame].count("/") == 2 and len(xyz) > 1:  # children of /world
            path = xyz[np.isfinite(xyz).all(axis=1)]
            rec.log(f"{L.TRAJECTORY}/{_safe(frame)}",
                    rr.LineStrips3D([path], colors=[trajectory_rgb(frame, strategy)],
                                    radii=0.003), static=True)


def _log_temporal(rec: rr.RecordingStream, data: ReplayData, paths: dict[str, str],
                  opts: ReplayOptions) -> None:
    """The per-step columns of `data` (all of a trial, or one live batch of it)."""
    for frame, pose in data.poses.items():
        rec.send_columns(paths[frame], indexes=_time(pose.t_ns),
                         columns=rr.Transform3D.columns(translation=pose.translation_m,
                                                        quaternion=pose.rotation_xyzw))
    robot = paths.get("robot", L.ROBOT)
    d1_path = L.REGION_D1.replace(L.ROBOT, robot)
    p2r_path = L.REGION_P2.replace(L.ROBOT, robot)
    dims = data.dims
    y0, y1 = -dims.width_m / 2, -dims.width_m / 2 + dims.region_b_m

    # Contacts: variable number per step.
    c = data.contacts
    if len(c.t_ns):
        colors = CONTACT_RGBA[c.kind] if len(c.kind) else np.zeros((0, 4), np.uint8)
        rec.send_columns(L.CONTACT_POINTS, indexes=_time(c.t_ns),
                         columns=rr.Points3D.columns(positions=c.position_m, colors=colors,
                                                     radii=np.full(len(c.kind), opts.point_radius_m, np.float32)
                                                     ).partition(c.lengths))
        vectors = c.normal * (c.normal_force_n * opts.force_scale_m_per_n)[:, None]
        rec.send_columns(L.CONTACT_FORCES, indexes=_time(c.t_ns),
                         columns=rr.Arrows3D.columns(origins=c.position_m, vectors=vectors,
                                                     colors=colors).partition(c.lengths))

    # Stability: P1 P2 P3, the support triangle, D1, P2 coloured by region, the series.
    st = data.stability
    t = st.t_ns
    if len(t):
        region = st.in_d2.astype(np.int64) + 2 * st.in_d1.astype(np.int64)
        p2_colors = P2_RGBA[region]
        n = len(t)
        _points(rec, L.SUPPORT_P1, t, st.p1_m, np.tile(CONTACT_RGBA[0], (n, 1)), opts.support_radius_m)
        _points(rec, L.SUPPORT_P3, t, st.p3_m, np.tile(CONTACT_RGBA[0], (n, 1)), opts.support_radius_m)
        _points(rec, L.SUPPORT_P2, t, st.p2_m, p2_colors, opts.support_radius_m)
        tri = np.stack([st.p1_m, st.p2_m, st.p3_m, st.p1_m], axis=1)
        _strips(rec, L.SUPPORT_TRIANGLE, t, tri, (20, 160, 60, 255), 0.004)
        _strips(rec, d1_path, t, _closed(st.d1_robot_m), (0, 200, 220, 255), 0.004)
        p2_bottom = np.column_stack([st.p2_robot_m, np.full(n, 0.002)])
        _points(rec, p2r_path, t, p2_bottom, p2_colors, opts.support_radius_m)

        _scalars(rec, f"{L.PLOT_S}/s", t, st.s_rad)
        _scalars(rec, f"{L.PLOT_S}/zero", t, np.zeros(n))
        for i in range(3):
            _scalars(rec, f"{L.PLOT_THETA}/theta_{i + 1}", t, st.theta_rad[:, i])
        _scalars(rec, f"{L.PLOT_P2}/x", t, st.p2_robot_m[:, 0])
        _scalars(rec, f"{L.PLOT_P2}/y", t, st.p2_robot_m[:, 1])
        _scalars(rec, f"{L.PLOT_P2}/d2_y_min", t, np.full(n, y0))
        _scalars(rec, f"{L.PLOT_P2}/d2_y_max", t, np.full(n, y1))

    cmd = data.command
    if len(cmd.t_ns):
        _scalars(rec, f"{L.PLOT_TRACKS}/c_left", cmd.t_ns, cmd.c_left_rad_s, step=True)
        _scalars(rec, f"{L.PLOT_TRACKS}/c_right", cmd.t_ns, cmd.c_right_rad_s, step=True)
        _scalars(rec, f"{L.PLOT_MOTION}/motion", cmd.t_ns, cmd.motion.astype(np.float64), step=True)

    if data.log:
        rec.send_columns(L.LOG, indexes=_time(np.array([e.t_ns for e in data.log], np.int64)),
                         columns=rr.TextLog.columns(text=[e.text for e in data.log],
                                                    level=[e.level for e in data.log]))


def start_pose(data: ReplayData) -> L.StartPose | None:
    """Robot origin, heading and sphere centre at the first recorded step (world), if any."""
    robot, sphere = data.poses.get("robot"), data.poses.get("sphere")
    if robot is None or sphere is None or not len(robot.t_ns) or not len(sphere.t_ns):
        return None
    o, q, c = robot.translation_m[0], robot.rotation_xyzw[0], sphere.translation_m[0]
    if not (np.isfinite(o).all() and np.isfinite(q).all() and np.isfinite(c).all()):
        return None
    x, y, z, w = map(float, q)
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return L.StartPose(tuple(map(float, o)), yaw, tuple(map(float, c)))  # type: ignore[arg-type]


def data_layout(data: ReplayData) -> L.Layout:
    """The default layout, its 3D eye on the robot and sphere at the start (following the
    robot); without a start pose, framing where the robot goes."""
    start = start_pose(data)
    if start is not None:
        return L.default_layout(start=start)
    robot = data.poses.get("robot")
    if robot is None or not len(robot.t_ns):
        return L.default_layout()
    xyz = robot.translation_m[np.isfinite(robot.translation_m).all(axis=1)]
    if not len(xyz):
        return L.default_layout()
    lo, hi = xyz.min(axis=0), xyz.max(axis=0)
    return L.default_layout((tuple(map(float, lo)), tuple(map(float, hi))))  # type: ignore[arg-type]


def new_recording(data: ReplayData) -> rr.RecordingStream:
    """A recording stream named after the trial, without the wall-clock log_time timeline."""
    rec = rr.RecordingStream(APP_ID, recording_id=data.title.replace(" ", "-"))
    rec.set_log_time_enabled(False)
    return rec


def write_rrd(data: ReplayData, path: str | Path, opts: ReplayOptions = ReplayOptions()) -> Path:
    """Write `data` with the default blueprint to `path` (.rrd); returns the path.

    Written under a short hidden temporary name beside it (climb/outfiles.py, so any
    name the file system takes works) and renamed once the file is complete.
    """
    from climb.outfiles import write_output

    def write(part: Path) -> None:
        rec = new_recording(data)
        rec.save(part, default_blueprint=build_blueprint(data_layout(data)))
        log_replay(rec, data, opts)
        rec.flush()
        rec.disconnect()
        if part.stat().st_size == 0:
            raise OSError(28, "nothing was written (is the disk full?)")

    return write_output(Path(path), write, what="the rerun recording", error=ReplayError)


def send_grpc(data: ReplayData, url: str, opts: ReplayOptions = ReplayOptions()) -> None:
    """Send `data` with the default blueprint to a running rerun gRPC server at `url`
    (``rerun+http://HOST:PORT/proxy``); the server keeps it for viewers that connect later."""
    rec = new_recording(data)
    try:
        rec.connect_grpc(url, default_blueprint=build_blueprint(data_layout(data)))
        log_replay(rec, data, opts)
        rec.flush()
    finally:
        rec.disconnect()


class LiveStream:
    """A trial streamed to rerun while it is recorded (``climb record --view``): the same
    recording id, blueprint and entities as `write_rrd`, sent batch by batch.

    `target`: ``{"save": PATH}`` (a .rrd file, written as a hidden ``.part`` and renamed
    by `close`) or ``{"url": URL}`` (a running viewer or ``rerun --serve-web``'s gRPC
    proxy). `first` is the first batch: its start pose places the 3D eye.
    """

    def __init__(self, target: dict, first: ReplayData, opts: ReplayOptions = ReplayOptions()) -> None:
        self.opts = opts
        self.rec = new_recording(first)
        blueprint = build_blueprint(data_layout(first))
        self._save: tuple[Path, Path] | None = None
        if target.get("save"):
            out = Path(target["save"])
            part = out.with_name(f".{out.name}.part")
            out.parent.mkdir(parents=True, exist_ok=True)
            self._save = (part, out)
            self.rec.save(part, default_blueprint=blueprint)
        elif target.get("url"):
            self.rec.connect_grpc(target["url"], default_blueprint=blueprint)
        else:
            raise ReplayError(f"live view: no target in {target!r} (save or url)")
        self._paths = _frame_paths(first)
        _log_static(self.rec, first, self._paths)
        self._trail: dict[str, list[np.ndarray]] = {}

    def send(self, batch: ReplayData) -> None:
        """Log one batch of steps (and the paths so far)."""
        for frame in batch.poses:
            if frame not in self._paths:
                self._paths.update(_frame_paths(batch))
        _log_temporal(self.rec, batch, self._paths, self.opts)
        for frame, pose in batch.poses.items():
            self._trail.setdefault(frame, []).append(pose.translation_m)
        _log_trajectories(self.rec, {f: np.concatenate(v) for f, v in self._trail.items()}, self._paths,
                          batch.strategy)
        self.rec.flush()

    def close(self) -> None:
        self.rec.flush()
        self.rec.disconnect()
        if self._save is not None:
            os.replace(*self._save)


# ------------------------------------------------------------------------ viewers
def rerun_executable() -> str:
    """The `rerun` CLI of this environment (next to the Python running us), else on PATH."""
    here = Path(sys.executable).with_name("rerun")
    if here.exists():
        return str(here)
    found = shutil.which("rerun")
    if found is None:
        raise ReplayError("the `rerun` command is not installed: pip install rerun-sdk==0.41.0")
    return found


def viewer_command(rrd: Path) -> list[str]:
    """Open `rrd` in the native rerun viewer (its own gRPC port on loopback only)."""
    return [rerun_executable(), str(rrd), "--bind", "127.0.0.1"]


def rerun_binary() -> str:
    """The viewer binary itself (rerun-sdk's `rerun` command is a Python wrapper that starts
    it as a child): a server started this way dies with its parent (climb/procs.py)."""
    try:
        import rerun_cli

        binary = Path(rerun_cli.__file__).with_name("rerun")
        if binary.is_file() and os.access(binary, os.X_OK):
            return str(binary)
    except ImportError:
        pass
    return rerun_executable()


def serve_command(*, bind: str, web_port: int, grpc_port: int) -> list[str]:
    """A web viewer on `web_port` and a gRPC proxy on `grpc_port`, both bound to `bind`.

    No file argument: rerun 0.41 serving a file (``rerun FILE.rrd --serve-web``) keeps
    one core busy forever after loading it; an empty proxy fed by `send_grpc` idles.
    """
    return [rerun_binary(), "--serve-web", "--bind", bind,
            "--web-viewer-port", str(web_port), "--port", str(grpc_port)]


def grpc_url(*, host: str, grpc_port: int) -> str:
    return f"rerun+http://{host}:{grpc_port}/proxy"


def viewer_url(*, host: str, web_port: int, grpc_port: int) -> str:
    """The URL a browser opens to see what `serve_command` serves (WebGL renderer)."""
    from urllib.parse import quote

    proxy = quote(grpc_url(host=host, grpc_port=grpc_port), safe="")
    return f"http://{host}:{web_port}/?url={proxy}&renderer=webgl"
