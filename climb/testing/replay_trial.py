"""A synthetic trial file for the replay tests, written through the contract only.

`write_replay_trial(path, n_frames)` writes a finished MCAP with every topic of
`schemas.messages.TOPICS` using `TrialWriter` and the message dataclasses: the robot drives
forward along x, the sphere sits under its right crawler, S falls through zero, P2 moves
into D2, and the controller switches Motion 1 -> 2 -> 3. The number of contacts varies from
frame to frame, and some frames have no P2 (S is null there), so the replay's handling of
variable-length rows and nulls is exercised.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from climb.config import TrialConfig
from climb.trialfile import TrialWriter
from climb.schemas.messages import (SCHEMA_VERSION, BodyState, Command, ContactPoint, Contacts, Pose,
                              Quaternion, Stability, Time, Vector2, Vector3, encode)

RATE_HZ = 60.0
#: Frames (indexes) whose P2 is missing: S, theta and P2 are null there.
NO_P2_FRAMES = frozenset({3, 4})

URDF = """<?xml version="1.0"?>
<robot name="crawler">
  <link name="base">
    <visual><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><box size="0.47 0.33 0.06"/></geometry></visual>
  </link>
  <link name="left_track">
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.04" length="0.165"/></geometry></visual>
  </link>
  <joint name="base_to_left" type="fixed">
    <parent link="base"/><child link="left_track"/><origin xyz="0 0.0825 0.04" rpy="0 0 0"/>
  </joint>
</robot>
"""


def _v3(x: float, y: float, z: float) -> Vector3:
    return Vector3(x, y, z)


def _color(r: float, g: float, b: float, a: float = 1.0) -> dict:
    return {"r": r, "g": g, "b": b, "a": a}


def _pose(x: float, y: float, z: float) -> dict:
    return {"position": {"x": x, "y": y, "z": z}, "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}}


def scene_update(cfg: TrialConfig) -> dict:
    """/scene: ground (world), robot body, two crawlers, grouser bands (robot), sphere."""
    r = cfg.robot
    ts = {"sec": 0, "nsec": 0}
    life = {"sec": 0, "nsec": 0}

    def entity(frame: str, ident: str, **prims) -> dict:
        out = {"timestamp": ts, "frame_id": frame, "id": ident, "lifetime": life,
               "frame_locked": frame != "world", "metadata": [], "arrows": [], "cubes": [],
               "spheres": [], "cylinders": [], "lines": [], "triangles": [], "texts": [],
               "models": []}
        out.update(prims)
        return out

    half_w = r.width_m / 2
    crawlers = [{"pose": _pose(0.0, side * half_w / 2, r.sprocket_radius_m + r.grouser_height_m),
                 "size": {"x": r.length_m, "y": half_w, "z": 2 * r.sprocket_radius_m},
                 "color": _color(0.2, 0.2, 0.2)} for side in (1, -1)]
    grousers = [{"pose": _pose(-r.length_m / 2 + (i + 0.5) * r.grouser_pitch_m,
                               side * (half_w - r.grouser_band_m / 2), r.grouser_height_m / 2),
                 "size": {"x": r.grouser_thickness_m, "y": r.grouser_band_m, "z": r.grouser_height_m},
                 "color": _color(0.6, 0.6, 0.6)}
                for side in (1, -1) for i in range(int(r.length_m / r.grouser_pitch_m))]
    body = [{"pose": _pose(0.0, 0.0, r.height_m - 0.01),
             "size": {"x": r.length_m, "y": r.width_m, "z": 0.02}, "color": _color(0.9, 0.5, 0.1)}]
    wheels = [{"pose": {"position": {"x": x, "y": side * half_w / 2, "z": r.sprocket_radius_m},
                        "orientation": {"x": 0.7071068, "y": 0, "z": 0, "w": 0.7071068}},
               "size": {"x": 2 * r.sprocket_radius_m, "y": 2 * r.sprocket_radius_m, "z": half_w},
               "bottom_scale": 1.0, "top_scale": 1.0, "color": _color(0.3, 0.3, 0.3)}
              for side in (1, -1) for x in (-r.length_m / 2, r.length_m / 2)]
    sphere = [{"pose": _pose(0, 0, 0), "size": {"x": 2 * cfg.sphere.radius_m,
                                               "y": 2 * cfg.sphere.radius_m, "z": 2 * cfg.sphere.radius_m},
               "color": _color(0.5, 0.4, 0.3)}]
    ground = [{"pose": _pose(0, 0, -0.005), "size": {"x": 4.0, "y": 4.0, "z": 0.01},
               "color": _color(0.8, 0.8, 0.75)}]
    return {"deletions": [], "entities": [
        entity("world", "ground", cubes=ground),
        entity("robot", "robot", cubes=body + crawlers + grousers, cylinders=wheels),
        entity("sphere", "sphere", spheres=sphere),
    ]}


def _tf(t: Time, child: str, x: float, y: float, z: float) -> dict:
    return {"timestamp": encode(t), "parent_frame_id": "world", "child_frame_id": child,
            "translation": {"x": x, "y": y, "z": z}, "rotation": {"x": 0, "y": 0, "z": 0, "w": 1}}


def _contact(a: str, b: str, x: float, y: float, z: float, force_n: float) -> ContactPoint:
    return ContactPoint(body_a=a, link_a="base", body_b=b, link_b="base",
                        position_world=_v3(x, y, z), position_robot=_v3(x, y, 0.0),
                        normal_world=_v3(0.0, 0.0, 1.0), normal_force_n=force_n,
                        friction_1_n=0.0, friction_1_dir=_v3(1, 0, 0), friction_2_n=0.0,
                        friction_2_dir=_v3(0, 1, 0), distance_m=-0.0001)


def frame_messages(i: int, n: int, cfg: TrialConfig) -> dict[str, Any]:
    """Every per-step message of frame `i` of `n` (JSON-ready dicts by topic)."""
    t_ns = int(round(i * 1e9 / RATE_HZ))
    t = Time.from_ns(t_ns)
    u = i / max(n - 1, 1)
    rx = 0.1 * i / RATE_HZ
    rz = 0.0
    sx, sy, sz = rx + 0.15 - 0.1 * u, -0.05 - 0.09 * u, cfg.sphere.radius_m
    q = Quaternion(0.0, 0.0, 0.0, 1.0)
    state = BodyState(timestamp=t, body="robot", frame_id="world",
                      pose=Pose(_v3(rx, 0.0, rz), q), linear_velocity_m_s=_v3(0.1, 0, 0),
                      angular_velocity_rad_s=_v3(0, 0, 0), roll_rad=0.0, pitch_rad=0.0, yaw_rad=0.0)
    sphere = BodyState(timestamp=t, body="sphere", frame_id="world",
                       pose=Pose(_v3(sx, sy, sz), q), linear_velocity_m_s=_v3(0, 0, 0),
                       angular_velocity_rad_s=_v3(0, 0, 0), roll_rad=0.0, pitch_rad=0.0, yaw_rad=0.0)
    has_p2 = i not in NO_P2_FRAMES
    contacts = [_contact("robot", "ground", rx - 0.2, 0.12, 0.0, 60.0),
                _contact("robot", "ground", rx - 0.2, -0.12, 0.0, 60.0)]
    contacts += [_contact("robot", "ground", rx - 0.1, 0.12, 0.0, 30.0)] * (i % 3)
    if has_p2:
        contacts.append(_contact("robot", "sphere", sx, sy, 2 * sz, 70.0))
        contacts.append(_contact("sphere", "ground", sx, sy, 0.0, 85.0))
    s = 0.3 - 0.4 * u
    p2_robot = Vector2(sx - rx, sy) if has_p2 else None
    stab = Stability(
        timestamp=t, s_rad=s if has_p2 else None,
        theta_rad=[s, s + 0.1, 1.0] if has_p2 else [],
        p1=_v3(rx - 0.2, 0.12, 0.0), p2=_v3(sx, sy, 2 * sz) if has_p2 else None,
        p3=_v3(rx - 0.2, -0.12, 0.0), com=_v3(rx, 0.0, 0.06),
        p1_robot=Vector2(-0.2, 0.12), p2_robot=p2_robot, p3_robot=Vector2(-0.2, -0.12),
        p_robot=Vector2(0.0, 0.0),
        in_d2=bool(has_p2 and sy <= -cfg.robot.width_m / 2 + cfg.control.region_b_m),
        in_d1=bool(has_p2 and s <= 0), in_d1_d2=False)
    stab.in_d1_d2 = stab.in_d1 and stab.in_d2
    motion = 3 if s < 0 else (2 if stab.in_d2 else 1)
    c = {1: (-3.0, 0.0), 2: (0.0, 3.0), 3: (3.0, 3.0)}[motion]
    cmd = Command(timestamp=t, strategy="fa", motion=motion, c_left_rad_s=c[0], c_right_rad_s=c[1],
                  reason=f"motion {motion}")
    return {
        "/tf": [_tf(t, "robot", rx, 0.0, rz), _tf(t, "sphere", sx, sy, sz)],
        "/robot/state": [encode(state)], "/sphere/state": [encode(sphere)],
        "/contacts": [encode(Contacts(timestamp=t, contacts=contacts))],
        "/stability": [encode(stab)], "/command": [encode(cmd)],
        "_motion": motion, "_t_ns": t_ns,
    }


def _log(t_ns: int, level: int, text: str) -> dict:
    return {"timestamp": encode(Time.from_ns(t_ns)), "level": level, "message": text,
            "name": "climb.record", "file": "", "line": 0}


def write_replay_trial(path: Path, n_frames: int = 120, *, cfg: TrialConfig | None = None,
                finish: bool = True) -> Path:
    """Write a synthetic trial of `n_frames` control steps; returns the file written.

    finish=False leaves the writer unfinished (no footer: a crashed recorder's file).
    """
    cfg = cfg or TrialConfig()
    meta = {"config": json.dumps(cfg.to_dict()), "trial_id": cfg.trial_id, "seed": str(cfg.seed),
            "strategy": cfg.control.strategy, "y0_m": str(cfg.start.y0_m),
            "schema_version": SCHEMA_VERSION, "climb_version": "0.1.0",
            "pybullet_version": "synthetic", "physics_step_s": str(cfg.physics.timestep_s),
            "control_rate_hz": str(RATE_HZ), "log_rate_hz": str(RATE_HZ)}
    w = TrialWriter(path, chunk_size=4096)
    w.add_metadata("trial_config", meta)
    w.add_attachment("robot.urdf", "application/xml", URDF.encode())
    w.write("/scene", 0, scene_update(cfg))
    w.write("/events", 0, _log(0, 2, "start: strategy fa"))
    last_motion = None
    t_ns = 0
    for i in range(n_frames):
        msgs = frame_messages(i, n_frames, cfg)
        t_ns = msgs["_t_ns"]
        for topic, items in msgs.items():
            if topic.startswith("_"):
                continue
            for item in items:
                w.write(topic, t_ns, item)
        if msgs["_motion"] != last_motion:
            w.write("/events", t_ns, _log(t_ns, 2, f"motion {last_motion} -> {msgs['_motion']}"))
            last_motion = msgs["_motion"]
    if not finish:
        w.flush()
        w._fh.flush()
        return w.part_path
    w.write("/events", t_ns, _log(t_ns, 2, "end: duration"))
    w.add_metadata("trial", {**meta, "termination_reason": "duration",
                             "start_pose": json.dumps({"x": 0, "y": 0, "z": 0}),
                             "sim_duration_s": str(t_ns / 1e9), "recorder_outcome": "climbed_over"})
    return w.close()
