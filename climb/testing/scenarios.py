"""Synthetic-but-valid trial recordings of any outcome, written without physics.

Every package's tests can build a recording of any outcome in milliseconds::

    from climb.testing import scenario, write_trial
    trial = scenario("climbed")                  # arrays of a plausible fa trial
    path = write_trial(tmp_path / "a.mcap", trial)
    rec = climb.trialfile.read_trial(path)       # reads like a real recording

`SyntheticTrial` holds per-step arrays (numpy, one row per control step); `write_trial`
turns them into exactly the topics and metadata the recorder writes (climb.schemas.messages),
through `climb.trialfile.TrialWriter`. `scenario(kind)` builds the arrays for one outcome
or failure mode; tests tweak the arrays (e.g. move the sphere 1 mm) for borderline cases.

Stable API (other packages import it): `SyntheticTrial`, `scenario`, `write_trial`,
`truncate_file`, `SCENARIOS`. New keyword arguments may be added, with defaults.

Conventions: positions in m (world frame unless ``_robot``), angles in rad, ``t_s`` in s
from t = 0; a missing point (no contact) is NaN in the arrays and ``null`` in the file.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from climb import __version__ as CLIMB_VERSION
from climb.config import TrialConfig
from climb.geometry import in_d1, in_d2
from climb.trialfile import TrialWriter
from climb.schemas.messages import SCHEMA_VERSION

#: Kinds `scenario` knows: the outcome (or slid failure mode) the arrays act out.
SCENARIOS = ("climbed", "tipped", "slid_sideways", "riding_sphere", "sphere_ahead", "stalled")

ROBOT_BODY = "robot"
SPHERE_BODY = "sphere"
GROUND_BODY = "ground"


@dataclass
class SyntheticTrial:
    """Per-control-step arrays of one trial (n steps). NaN = point missing.

    t_s (n,) s; robot_xyz (n, 3) m: world position of the robot frame origin O;
    robot_rpy (n, 3) rad: roll, pitch, yaw of the robot frame; sphere_xyz (n, 3) m:
    sphere centre (world); p1_robot / p2_robot / p3_robot / p_robot (n, 2) m: the
    sensed points in the robot frame; s_rad (n,) Force-Angle S; motion (n,) int 0..3;
    sphere_load_n (n,) N: normal force of the robot-sphere contact (0 = no contact);
    flags: optional (n, 2) bool overriding the recorded (in_d2, in_d1_d2) flags
    (default: computed with climb.geometry, i.e. consistent).
    """

    t_s: np.ndarray
    robot_xyz: np.ndarray
    robot_rpy: np.ndarray
    sphere_xyz: np.ndarray
    p1_robot: np.ndarray
    p2_robot: np.ndarray
    p3_robot: np.ndarray
    p_robot: np.ndarray
    s_rad: np.ndarray
    motion: np.ndarray
    sphere_load_n: np.ndarray
    config: TrialConfig = field(default_factory=TrialConfig)
    flags: np.ndarray | None = None

    @property
    def n(self) -> int:
        return len(self.t_s)

    def copy(self) -> "SyntheticTrial":
        arrays: dict[str, Any] = {k: np.array(v, copy=True) for k, v in vars(self).items()
                                  if isinstance(v, np.ndarray)}
        return replace(self, **arrays)


# ------------------------------------------------------------------ maths helpers
def rpy_to_quat(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """ZYX (pybullet getQuaternionFromEuler) -> (x, y, z, w)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def _rot(q: tuple[float, float, float, float]) -> np.ndarray:
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _ramp(t: np.ndarray, t0: float, t1: float, a: float, b: float) -> np.ndarray:
    """a before t0, b after t1, linear between."""
    f = np.clip((t - t0) / max(t1 - t0, 1e-9), 0.0, 1.0)
    return a + (b - a) * f


# ------------------------------------------------------------------------ scenarios
def scenario(kind: str, *, duration_s: float = 8.0, rate_hz: float = 60.0,
             config: TrialConfig | None = None, yaw_rad: float = 0.3,
             origin_xy: tuple[float, float] = (1.0, -0.5)) -> SyntheticTrial:
    """Arrays of a trial that acts out `kind` (one of `SCENARIOS`).

    The robot frame starts at `origin_xy` heading `yaw_rad` (world), so tests exercise the
    world -> robot transform. Every kind starts riding on the sphere at x = 0.15 m,
    y = y0 (robot frame). "climbed" follows the paper's Fig. 11: P2 enters D2 at 4.5 s,
    S < 0 from 5.2 s, the sphere passes behind the rear at ~6.2 s, the robot is level
    on the ground from ~6.5 s (so it needs duration_s >= 7 to reach its outcome).
    """
    if kind not in SCENARIOS:
        raise ValueError(f"unknown scenario {kind!r} (known: {', '.join(SCENARIOS)})")
    cfg = config or TrialConfig()
    L, W, R = cfg.robot.length_m, cfg.robot.width_m, cfg.sphere.radius_m
    b = cfg.control.region_b_m
    n = int(round(duration_s * rate_hz)) + 1
    t = np.arange(n) / rate_hz
    # sphere position in the robot frame (x, y) and robot attitude / lift over time
    sx = np.full(n, 0.15)
    sy = np.full(n, cfg.start.y0_m)
    roll = np.zeros(n)
    pitch = np.full(n, -0.12)   # nose up while riding the sphere
    lift = np.full(n, 0.05)     # O above the ground while riding
    fwd = 0.05 * t              # robot progress along its heading (m)
    load = np.full(n, 60.0)
    motion = np.ones(n, dtype=np.int64)
    p2x = sx.copy()
    p2y = sy.copy()
    s = np.full(n, 0.3)
    weight = cfg.robot.mass_kg * 9.81
    if kind == "climbed":
        p2y = np.where(t < 4.5, _ramp(t, 0.0, 4.5, -0.02, -W / 2 + b + 0.004),
                       _ramp(t, 4.5, 5.2, -W / 2 + b - 0.002, -0.15))
        p2x = _ramp(t, 4.5, 6.2, 0.15, -L / 2)
        s = np.where(t < 4.5, 0.3, _ramp(t, 4.5, 5.2, 0.2, -0.001))
        s = np.where(t >= 5.2, _ramp(t, 5.2, 6.2, -0.01, -0.2), s)
        motion = np.where(t < 4.5, 1, np.where(t < 5.2, 2, 3))
        sx = _ramp(t, 5.2, 6.2, 0.15, -L / 2 - R - 0.02)
        sx = np.where(t > 6.2, -L / 2 - R - 0.02 - 0.15 * (t - 6.2), sx)
        sy = np.where(t < 4.5, p2y, _ramp(t, 4.5, 5.2, -W / 2 + b - 0.002, -0.15))
        roll = np.where(t < 5.2, _ramp(t, 0, 5.2, 0.0, 0.3), _ramp(t, 5.2, 6.5, 0.3, 0.0))
        pitch = _ramp(t, 5.2, 6.5, -0.12, 0.0)
        lift = _ramp(t, 5.2, 6.5, 0.05, 0.0)
        load = np.where(t < 6.2, 60.0, 0.0)
        fwd = np.where(t < 5.2, 0.02 * t, 0.104 + 0.12 * (t - 5.2))
    elif kind == "tipped":
        roll = _ramp(t, 3.0, 4.0, 0.0, 1.6)
        lift = _ramp(t, 3.0, 4.0, 0.05, 0.15)
        load = np.where(t < 3.5, 60.0, 0.0)
        sx = _ramp(t, 3.0, 4.0, 0.15, 0.25)
        sy = _ramp(t, 3.0, 4.0, cfg.start.y0_m, -W / 2 - 0.1)
        motion = np.where(t < 3.0, 1, 3)
    elif kind == "slid_sideways":
        sy = _ramp(t, 2.0, 4.0, cfg.start.y0_m, -W / 2 - R - 0.05)
        sx = _ramp(t, 2.0, 4.0, 0.15, 0.05)
        pitch = _ramp(t, 2.0, 4.0, -0.12, 0.0)
        lift = _ramp(t, 2.0, 4.0, 0.05, 0.0)
        load = np.where(t < 3.5, 60.0, 0.0)
        motion = np.where(t < 4.0, 1, 3)
    elif kind == "riding_sphere":
        sy = _ramp(t, 0.0, 3.0, cfg.start.y0_m, 0.0)
        sx = _ramp(t, 0.0, 8.0, 0.15, -0.05)
        pitch = np.full(n, -0.02)
        load = np.full(n, 0.9 * weight)
        motion = np.full(n, 3)
        fwd = 0.01 * t
    elif kind == "sphere_ahead":
        sx = _ramp(t, 1.0, 3.0, 0.15, L / 2 + R + 0.05)
        pitch = _ramp(t, 1.0, 3.0, -0.12, 0.0)
        lift = _ramp(t, 1.0, 3.0, 0.05, 0.0)
        load = np.where(t < 2.5, 60.0, 0.0)
        fwd = _ramp(t, 1.0, 3.0, 0.0, -0.25)
        motion = np.full(n, 3)
    elif kind == "stalled":
        # sphere wedged under the front edge, robot level, not carrying it, not moving
        sx = np.full(n, L / 2 - 0.01)
        sy = np.full(n, -0.05)
        pitch = np.zeros(n)
        lift = np.full(n, 0.004)
        load = np.full(n, 5.0)
        fwd = np.minimum(0.05 * t, 0.05)
        motion = np.where((np.arange(n) // 7) % 2 == 0, 1, 2)
    if kind != "climbed":
        p2x, p2y = sx.copy(), sy.copy()
        off = (np.abs(sx) > L / 2) | (np.abs(sy) > W / 2) | (load <= 0)
        p2x[off] = np.nan
        p2y[off] = np.nan
    yaw = np.full(n, yaw_rad)
    ox = origin_xy[0] + fwd * math.cos(yaw_rad)
    oy = origin_xy[1] + fwd * math.sin(yaw_rad)
    robot_xyz = np.column_stack([ox, oy, lift])
    robot_rpy = np.column_stack([roll, pitch, yaw])
    sphere_xyz = np.empty((n, 3))
    for i in range(n):
        rot = _rot(rpy_to_quat(*robot_rpy[i]))
        local = np.array([sx[i], sy[i], 0.0])
        w = robot_xyz[i] + rot @ local
        sphere_xyz[i] = (w[0], w[1], R)  # the sphere stays on the ground
    p1 = np.tile([0.0, W / 4], (n, 1))
    p3 = np.tile([-0.1, -W / 4], (n, 1))
    p = np.tile([0.0, 0.0], (n, 1))
    p2 = np.column_stack([p2x, p2y])
    s = np.where(np.isnan(p2x), np.nan, s)
    return SyntheticTrial(t_s=t, robot_xyz=robot_xyz, robot_rpy=robot_rpy,
                          sphere_xyz=sphere_xyz, p1_robot=p1, p2_robot=p2, p3_robot=p3,
                          p_robot=p, s_rad=s, motion=motion.astype(np.int64),
                          sphere_load_n=np.asarray(load, dtype=float), config=cfg)


# -------------------------------------------------------------------------- writing
def _t(t_ns: int) -> dict:
    return {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000}


def _v3(v: Sequence[float]) -> dict:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def _v2(v: Sequence[float]) -> dict | None:
    if not (math.isfinite(v[0]) and math.isfinite(v[1])):
        return None
    return {"x": float(v[0]), "y": float(v[1])}


def _num(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _contact(a: str, la: str, b: str, lb: str, pw, pr, force: float) -> dict:
    return {"body_a": a, "link_a": la, "body_b": b, "link_b": lb,
            "position_world": _v3(pw), "position_robot": _v3(pr),
            "normal_world": {"x": 0.0, "y": 0.0, "z": 1.0}, "normal_force_n": float(force),
            "friction_1_n": 0.1 * force, "friction_1_dir": {"x": 1.0, "y": 0.0, "z": 0.0},
            "friction_2_n": 0.05 * force, "friction_2_dir": {"x": 0.0, "y": 1.0, "z": 0.0},
            "distance_m": -0.0005}


def _body_state(t_ns: int, body: str, xyz, q, rpy) -> dict:
    return {"timestamp": _t(t_ns), "body": body, "frame_id": "world",
            "pose": {"position": _v3(xyz), "orientation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]}},
            "linear_velocity_m_s": {"x": 0.0, "y": 0.0, "z": 0.0},
            "angular_velocity_rad_s": {"x": 0.0, "y": 0.0, "z": 0.0},
            "roll_rad": float(rpy[0]), "pitch_rad": float(rpy[1]), "yaw_rad": float(rpy[2])}


def synthetic_trial_id(trial: SyntheticTrial, *options) -> str:
    """The trial id a synthetic recording carries: 12 hex digits of a hash of its config,
    its arrays and `write_trial`'s options. Not the config's own id (a synthetic trial is
    not what that config records), so that two different synthetic trials never claim one
    trial id (analysis counts a trial id once) while the same one written twice does."""
    import hashlib

    h = hashlib.sha256(trial.config.canonical_json().encode())
    for f in ("t_s", "robot_xyz", "robot_rpy", "sphere_xyz", "p2_robot", "s_rad", "motion",
              "sphere_load_n"):
        h.update(np.ascontiguousarray(getattr(trial, f)).tobytes())
    h.update(repr(options).encode())
    return h.hexdigest()[:12]


def write_trial(path: str | Path, trial: SyntheticTrial, *,
                ground_points_per_side: int = 2,
                termination_reason: str = "duration",
                recorder_outcome: str | None = None,
                omit_topics: Sequence[str] = (),
                metadata: bool = True,
                extra_messages: Sequence[tuple[str, int, bytes]] = (),
                metadata_over: Mapping[str, str] | None = None) -> Path:
    """Write `trial` as a finished trial MCAP at `path` (returns it) via TrialWriter.

    ground_points_per_side: robot-ground contact points per crawler per step (the
    recorder sees ~4-10; use ~9 for realistic /contacts sizes of ~20 points).
    termination_reason / recorder_outcome: what the `trial` metadata claims (analyze
    must not trust it). omit_topics: topics to leave out entirely. metadata=False writes
    neither ``trial_config`` nor ``trial``. extra_messages: raw (topic, log_time_ns,
    bytes) appended after the regular messages, e.g. a message that breaks its schema.
    metadata_over: keys laid over both metadata records, e.g. the config's own
    ``trial_id`` and the provenance hashes, so that a sweep test's stand-in trial is
    resumed as a recorder's would be (tests/sweep/sweep_fakes.py `outcome_trial`).
    """
    cfg = trial.config
    L, W, b = cfg.robot.length_m, cfg.robot.width_m, cfg.control.region_b_m
    meta = {"config": json.dumps(cfg.to_dict(), sort_keys=True),
            "trial_id": synthetic_trial_id(trial, termination_reason, recorder_outcome,
                                           omit_topics, extra_messages),
            "seed": str(cfg.seed), "strategy": cfg.control.strategy,
            "y0_m": repr(cfg.start.y0_m), "schema_version": SCHEMA_VERSION,
            "climb_version": CLIMB_VERSION, "pybullet_version": "synthetic",
            "physics_step_s": repr(cfg.physics.timestep_s),
            "control_rate_hz": repr(cfg.control.rate_hz), "log_rate_hz": repr(cfg.control.rate_hz)}
    meta.update(metadata_over or {})
    skip = set(omit_topics)
    out = Path(path)
    with TrialWriter(out) as w:
        if metadata:
            w.add_metadata("trial_config", meta)
        w.add_attachment("robot.urdf", "application/xml", b"<robot name='synthetic'/>")
        prev_motion = None
        for i in range(trial.n):
            t_ns = int(round(float(trial.t_s[i]) * 1e9))
            rpy = trial.robot_rpy[i]
            q = rpy_to_quat(*rpy)
            rxyz = trial.robot_xyz[i]
            sxyz = trial.sphere_xyz[i]
            if i == 0 and "/scene" not in skip:
                w.write("/scene", t_ns, {"deletions": [], "entities": []})
            if "/tf" not in skip:
                w.write("/tf", t_ns, {"timestamp": _t(t_ns), "parent_frame_id": "world",
                                      "child_frame_id": "robot", "translation": _v3(rxyz),
                                      "rotation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]}})
            if "/robot/state" not in skip:
                w.write("/robot/state", t_ns, _body_state(t_ns, ROBOT_BODY, rxyz, q, rpy))
            if "/sphere/state" not in skip:
                w.write("/sphere/state", t_ns,
                        _body_state(t_ns, SPHERE_BODY, sxyz, (0.0, 0.0, 0.0, 1.0), (0, 0, 0)))
            p1, p2, p3, pp = (trial.p1_robot[i], trial.p2_robot[i], trial.p3_robot[i],
                              trial.p_robot[i])
            if "/contacts" not in skip:
                rot = _rot(q)
                pts = []
                for side, yy in (("left", W / 4), ("right", -W / 4)):
                    for k in range(ground_points_per_side):
                        pr = (-L / 2 + L * (k + 0.5) / ground_points_per_side, yy, 0.0)
                        pw = rxyz + rot @ np.array(pr)
                        pts.append(_contact(ROBOT_BODY, f"{side}_belt", GROUND_BODY, "base",
                                            pw, pr, 80.0 / ground_points_per_side))
                load = float(trial.sphere_load_n[i])
                if load > 0:
                    pr2 = (float(p2[0]) if math.isfinite(p2[0]) else 0.0,
                           float(p2[1]) if math.isfinite(p2[1]) else 0.0, 0.0)
                    pts.append(_contact(ROBOT_BODY, "right_belt", SPHERE_BODY, "base",
                                        rxyz + rot @ np.array(pr2), pr2, load))
                pts.append(_contact(SPHERE_BODY, "base", GROUND_BODY, "base",
                                    (sxyz[0], sxyz[1], 0.0), (0.0, 0.0, 0.0), 15.0 + load))
                w.write("/contacts", t_ns, {"timestamp": _t(t_ns), "contacts": pts})
            if "/stability" not in skip:
                have = all(math.isfinite(v) for v in (*p1, *p2, *p3, *pp))
                if trial.flags is not None:
                    f_d2, f_d12 = bool(trial.flags[i][0]), bool(trial.flags[i][1])
                    f_d1 = f_d12
                else:
                    f_d2 = have and in_d2(float(p2[0]), float(p2[1]), L, W, b)
                    f_d1 = have and in_d1((p2[0], p2[1]), (p1[0], p1[1]), (pp[0], pp[1]),
                                          (p3[0], p3[1]), W)
                    f_d12 = f_d1 and f_d2
                s = float(trial.s_rad[i])
                w.write("/stability", t_ns, {
                    "timestamp": _t(t_ns), "s_rad": _num(s),
                    "theta_rad": [s, s + 0.1, 1.0] if math.isfinite(s) else [],
                    "p1": None, "p2": None, "p3": None, "com": None,
                    "p1_robot": _v2(p1), "p2_robot": _v2(p2), "p3_robot": _v2(p3),
                    "p_robot": _v2(pp), "in_d2": bool(f_d2), "in_d1": bool(f_d1),
                    "in_d1_d2": bool(f_d12)})
            m = int(trial.motion[i])
            if "/command" not in skip:
                v = cfg.control.omega_rad_s
                cl, cr = {0: (v, v), 1: (-v, 0.0), 2: (0.0, v), 3: (v, v)}.get(m, (v, v))
                w.write("/command", t_ns, {"timestamp": _t(t_ns), "strategy": cfg.control.strategy,
                                           "motion": m, "c_left_rad_s": cl, "c_right_rad_s": cr,
                                           "reason": f"motion {m}"})
            if m != prev_motion and "/events" not in skip:
                w.write("/events", t_ns, {"timestamp": _t(t_ns), "level": 2,
                                          "message": f"motion {prev_motion} -> {m}",
                                          "name": "controller", "file": "", "line": 0})
            prev_motion = m
        for topic, t_ns, data in extra_messages:  # raw bytes: bypass the writer's encoder
            w.write_encoded(t_ns, [(topic, data)])
        if metadata:
            final = dict(meta, termination_reason=termination_reason,
                         start_pose=json.dumps({"x": float(trial.robot_xyz[0][0]),
                                                "y": float(trial.robot_xyz[0][1])}),
                         sim_duration_s=repr(float(trial.t_s[-1])),
                         recorder_outcome=recorder_outcome or "")
            w.add_metadata("trial", final)
    return out


def truncate_file(path: str | Path, keep_fraction: float = 0.6) -> Path:
    """Cut a finished recording to `keep_fraction` of its bytes (a crashed writer)."""
    p = Path(path)
    data = p.read_bytes()
    p.write_bytes(data[: max(16, int(len(data) * keep_fraction))])
    return p
