"""Turn one control step's state into the recording's JSON messages (pure).

Foxglove messages (/tf, /scene, /events) are built as dicts in Foxglove's published
layout (validated against the vendored schemas in tests); ours from the dataclasses of
`schemas.messages`.
"""

from __future__ import annotations

from typing import Any

import orjson

from climb.geometry import quat_to_rpy
from climb.record.sense import RawContact
from climb.record.urdf import SIDES, RobotGeometry
from climb.strategies.contract import Observation

LOG_INFO = 2
LOG_WARNING = 3


_last_time: list = [None, None]  # (t_ns, its dict): a step's messages share one timestamp


def _time(t_ns: int) -> dict[str, int]:
    """The message timestamp of `t_ns`; the same (unmodified) dict for every message of one
    step, built once."""
    if _last_time[0] == t_ns:
        return _last_time[1]
    d = {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000}
    _last_time[0], _last_time[1] = t_ns, d
    return d


def frame_transform(t_ns: int, child: str, translation, rotation) -> dict[str, Any]:
    return {"timestamp": _time(t_ns), "parent_frame_id": "world", "child_frame_id": child,
            "translation": {"x": translation[0], "y": translation[1], "z": translation[2]},
            "rotation": {"x": rotation[0], "y": rotation[1], "z": rotation[2], "w": rotation[3]}}


def _xyz(p) -> dict[str, float] | None:
    return None if p is None else {"x": p[0], "y": p[1], "z": p[2]}


def _xy(p) -> dict[str, float] | None:
    return None if p is None else {"x": p[0], "y": p[1]}


# The builders below write the dicts of `schemas.messages` directly (the hot path runs
# them every control step); tests/record/test_messages_out.py checks that each equals
# `encode()` of the corresponding dataclass.

def body_state(t_ns: int, body: str, position, q, lin, ang) -> dict[str, Any]:
    roll, pitch, yaw = quat_to_rpy(q)
    return {"timestamp": _time(t_ns), "body": body, "frame_id": "world",
            "pose": {"position": None if position is None else {"x": position[0], "y": position[1], "z": position[2]},
                     "orientation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]}},
            "linear_velocity_m_s": None if lin is None else {"x": lin[0], "y": lin[1], "z": lin[2]},
            "angular_velocity_rad_s": None if ang is None else {"x": ang[0], "y": ang[1], "z": ang[2]},
            "roll_rad": roll, "pitch_rad": pitch, "yaw_rad": yaw}


def contacts_msg(t_ns: int, contacts: list[RawContact], obs: Observation) -> dict[str, Any]:
    """/contacts: every contact of the control step (robot frame: the step's)."""
    return contacts_in_frame(t_ns, contacts, obs.frame)


def contacts_in_frame(t_ns: int, contacts: list[RawContact], frame) -> dict[str, Any]:
    """climb.Contacts of `contacts`, their robot-frame positions in `frame` (a
    `climb.geometry.RobotFrame`). The robot-frame position is `RobotFrame.to_robot`
    written out (the same float operations), the per-contact dicts built in one
    expression: this runs for every contact of every control step."""
    ox, oy, oz = frame.origin
    qx, qy, qz, qw = frame.q_inv
    pts: list[dict[str, Any]] = []
    append = pts.append
    for c in contacts:
        body_a, link_a, body_b, link_b, p, n, dist, fn, f1, d1, f2, d2 = c
        px, py, pz = p
        vx, vy, vz = px - ox, py - oy, pz - oz
        tx = 2.0 * (qy * vz - qz * vy)
        ty = 2.0 * (qz * vx - qx * vz)
        tz = 2.0 * (qx * vy - qy * vx)
        append({"body_a": body_a, "link_a": link_a, "body_b": body_b, "link_b": link_b,
                "position_world": {"x": px, "y": py, "z": pz},
                "position_robot": {"x": vx + qw * tx + (qy * tz - qz * ty), "y": vy + qw * ty + (qz * tx - qx * tz),
                                   "z": vz + qw * tz + (qx * ty - qy * tx)},
                "normal_world": {"x": n[0], "y": n[1], "z": n[2]}, "normal_force_n": fn,
                "friction_1_n": f1, "friction_1_dir": {"x": d1[0], "y": d1[1], "z": d1[2]},
                "friction_2_n": f2, "friction_2_dir": {"x": d2[0], "y": d2[1], "z": d2[2]},
                "distance_m": dist})
    return {"timestamp": _time(t_ns), "contacts": pts}


def contact_window_msg(t_ns: int, steps: list[tuple[int, list[RawContact]]]) -> dict[str, Any]:
    """/contacts/window of the control step at `t_ns`: (physics step t_ns, its force-carrying
    robot-ground contacts) of each earlier physics step of the control period (the dicts
    in one expression per contact: it runs for every ground contact of every window)."""
    out = []
    for ts, cs in steps:
        pts: list[dict[str, Any]] = []
        append = pts.append
        for c in cs:  # a RawContact, or the writer process's row of these four fields
            p, n = c.position_on_b, c.normal_on_b
            append({"link": c.link_a, "position_world": {"x": p[0], "y": p[1], "z": p[2]},
                    "normal_world": {"x": n[0], "y": n[1], "z": n[2]}, "normal_force_n": c.normal_force_n})
        out.append({"timestamp": {"sec": ts // 1_000_000_000, "nsec": ts % 1_000_000_000}, "contacts": pts})
    return {"timestamp": _time(t_ns), "steps": out}


def stability_msg(t_ns: int, obs: Observation) -> dict[str, Any]:
    return {"timestamp": _time(t_ns), "s_rad": obs.s_rad, "theta_rad": list(obs.theta_rad),
            "p1": _xyz(obs.p1), "p2": _xyz(obs.p2), "p3": _xyz(obs.p3), "com": _xyz(obs.com),
            "p1_robot": _xy(obs.p1_robot), "p2_robot": _xy(obs.p2_robot), "p3_robot": _xy(obs.p3_robot),
            "p_robot": _xy(obs.p_robot), "in_d2": obs.in_d2, "in_d1": obs.in_d1, "in_d1_d2": obs.in_d1_d2}


def obstacle_states_msg(t_ns: int, obstacles: list[tuple[str, str, tuple[float, float, float], tuple, tuple,
                                                         tuple, tuple]], obs: Observation,
                        slope_deg: float) -> dict[str, Any]:
    """/obstacles/state from (body, shape, size, position, q, lin, ang) of every obstacle."""
    loads = dict(obs.obstacle_loads_n)
    out = []
    for body, shape, size, pos, q, lin, ang in obstacles:
        out.append({"body": body, "shape": shape, "size_m": _xyz(size),
                    "pose": {"position": _xyz(pos), "orientation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]}},
                    "linear_velocity_m_s": _xyz(lin), "angular_velocity_rad_s": _xyz(ang),
                    "robot_load_n": loads.get(body, 0.0), "supports_p2": obs.p2_body == body})
    return {"timestamp": _time(t_ns), "obstacles": out, "ground_slope_deg": slope_deg}


def command_msg(t_ns: int, strategy: str, cmd) -> dict[str, Any]:
    return {"timestamp": _time(t_ns), "strategy": strategy, "motion": cmd.motion,
            "c_left_rad_s": cmd.c_left_rad_s, "c_right_rad_s": cmd.c_right_rad_s, "reason": cmd.reason}


def log_msg(t_ns: int, message: str, level: int = LOG_INFO, name: str = "climb.record") -> dict[str, Any]:
    return {"timestamp": _time(t_ns), "level": level, "message": message, "name": name, "file": "", "line": 0}


# ------------------------------------------------------------------------ one control step
try:  # the same bytes from C (record/msgjson.c), when it was built
    from climb.record import _msgjson
except ImportError:  # pragma: no cover - a build without a C compiler
    _msgjson = None  # type: ignore[assignment]


def step_messages(rec) -> list[tuple[str, dict[str, Any]]]:
    """A `record.episode.StepRecord`'s messages, in the order they are written:
    /contacts/window (when the record holds the period's earlier physics steps), /tf
    (robot, sphere, every other obstacle), /robot/state, /sphere/state, /obstacles/state,
    /contacts, /stability, /command."""
    t_ns, states, obs = rec.t_ns, rec.states, rec.obs
    msgs = []
    if rec.window:
        msgs.append(("/contacts/window", contact_window_msg(t_ns, rec.window)))
    _, _, _, s_pos, s_q, s_lin, s_ang = states[0]  # obstacle 0: the sphere
    origin, q = rec.origin, rec.q
    msgs += [("/tf", frame_transform(t_ns, "robot", origin, q)),
             ("/tf", frame_transform(t_ns, "sphere", s_pos, s_q))]
    for st in states[1:]:  # the other obstacles (body, shape, size, position, q, ...)
        msgs.append(("/tf", frame_transform(t_ns, st[0], st[3], st[4])))
    msgs += [("/robot/state", body_state(t_ns, "robot", origin, q, rec.lin, rec.ang)),
             ("/sphere/state", body_state(t_ns, "sphere", s_pos, s_q, s_lin, s_ang)),
             ("/obstacles/state", obstacle_states_msg(t_ns, states, obs, rec.slope_deg)),
             ("/contacts", contacts_msg(t_ns, rec.contacts, obs)),
             ("/stability", stability_msg(t_ns, obs)),
             ("/command", command_msg(t_ns, rec.strategy, rec.cmd))]
    return msgs


def encode_step(rec, *, fast: bool = True) -> list[tuple[str, bytes]]:
    """`step_messages` as JSON bytes (orjson's): from record/msgjson.c when built (the same
    bytes without the dicts; tests/record/test_msgjson.py), else from the dicts. A step
    holding a value the C path does not write (not an exact float, int, bool, str or None)
    takes the dicts' path, so orjson decides about it as it always did."""
    if fast and _msgjson is not None:
        try:
            return _msgjson.step(rec)
        except TypeError:
            pass
    return [(topic, orjson.dumps(obj)) for topic, obj in step_messages(rec)]


# ------------------------------------------------------------------------ /scene
_IDENTITY = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
_ROT_X_90 = {"x": 0.7071067811865476, "y": 0.0, "z": 0.0, "w": 0.7071067811865476}


def _pose(x, y, z, q=_IDENTITY):
    return {"position": {"x": x, "y": y, "z": z}, "orientation": dict(q)}


def _color(r, g, b, a=1.0):
    return {"r": r, "g": g, "b": b, "a": a}


def _cube(x, y, z, sx, sy, sz, color):
    return {"pose": _pose(x, y, z), "size": {"x": sx, "y": sy, "z": sz}, "color": color}


def _entity(t_ns: int, frame_id: str, entity_id: str, **prims) -> dict[str, Any]:
    ent = {"timestamp": _time(t_ns), "frame_id": frame_id, "id": entity_id, "lifetime": {"sec": 0, "nsec": 0},
           "frame_locked": True, "metadata": [], "arrows": [], "cubes": [], "spheres": [], "cylinders": [],
           "lines": [], "triangles": [], "texts": [], "models": []}
    ent.update(prims)
    return ent


def scene_update(t_ns: int, geom: RobotGeometry, sphere_radius_m: float, region_b_m: float,
                 obstacles: list[tuple[str, str, tuple[float, float, float]]] | None = None,
                 ground_q=None) -> dict[str, Any]:
    """Ground, robot (chassis, belts, grouser bands, sprockets, region D2) and obstacle shapes.

    Robot shapes are in frame "robot" (origin O), each obstacle in its own /tf frame (its
    body name: "sphere" for obstacle 0, then "obstacle_1", ...); all are frame-locked, so
    Foxglove's 3D panel moves them with /tf. Lugs are drawn at rest. `obstacles` =
    (body, shape, full extents in the body frame) each, default the paper's sphere; the
    ground is drawn as a thin slab with the plane's orientation `ground_q`.
    """
    L, W = geom.length_m, geom.width_m
    body = _color(0.85, 0.55, 0.15)
    belt = _color(0.15, 0.15, 0.15)
    lug = _color(0.35, 0.35, 0.4)
    ch_h = geom.height_m - geom.chassis_bottom_m
    cubes = [_cube(0, 0, geom.chassis_bottom_m + ch_h / 2, L, W, ch_h, body)]
    cylinders = []
    r = geom.sprocket_radius_m
    for side in SIDES:
        s = geom.side_sign(side)
        if geom.track_model == "wheels":
            for x in geom.road_wheel_positions_x():
                cylinders.append({"pose": _pose(x, s * W / 4, r, _ROT_X_90),
                                  "size": {"x": 2 * r, "y": 2 * r, "z": W / 2}, "bottom_scale": 1.0,
                                  "top_scale": 1.0, "color": belt})
            continue
        cubes.append(_cube(0, s * W / 4, geom.grouser_height_m + geom.plate_thickness_m / 2, L, W / 2,
                           geom.plate_thickness_m, belt))
        for x in geom.lug_positions_x():
            cubes.append(_cube(x, s * (W / 2 - geom.grouser_band_m / 2), geom.grouser_height_m / 2,
                               geom.grouser_thickness_m, geom.grouser_band_m, geom.grouser_height_m, lug))
        for x in (L / 2, -L / 2):
            cylinders.append({"pose": _pose(x, s * W / 4, geom.grouser_height_m + r, _ROT_X_90),
                              "size": {"x": 2 * r, "y": 2 * r, "z": W / 2}, "bottom_scale": 1.0,
                              "top_scale": 1.0, "color": belt})
    d2 = _cube(0, -W / 2 + region_b_m / 2, 0.0005, L, region_b_m, 0.001, _color(0.1, 0.8, 0.3, 0.5))
    if ground_q is None or tuple(ground_q) == (0.0, 0.0, 0.0, 1.0):
        ground = _cube(0, 0, -0.005, 20.0, 20.0, 0.01, _color(0.6, 0.6, 0.6))
    else:  # the slab's top face in the inclined plane through the origin
        from climb.geometry import quat_rotate
        c = quat_rotate(tuple(ground_q), (0.0, 0.0, -0.005))
        gq = {"x": ground_q[0], "y": ground_q[1], "z": ground_q[2], "w": ground_q[3]}
        ground = {"pose": _pose(c[0], c[1], c[2], gq), "size": {"x": 20.0, "y": 20.0, "z": 0.01},
                  "color": _color(0.6, 0.6, 0.6)}
    if obstacles is None:
        d = 2 * sphere_radius_m
        obstacles = [("sphere", "sphere", (d, d, d))]
    rock = _color(0.55, 0.45, 0.35)
    ground_ent = _entity(t_ns, "world", "ground", cubes=[ground])
    ground_ent["frame_locked"] = False
    entities = [ground_ent, _entity(t_ns, "robot", "robot", cubes=cubes, cylinders=cylinders),
                _entity(t_ns, "robot", "region_d2", cubes=[d2])]
    for name, shape, size in obstacles:
        prim = {"pose": _pose(0, 0, 0), "size": {"x": size[0], "y": size[1], "z": size[2]}, "color": rock}
        if shape == "sphere":
            entities.append(_entity(t_ns, name, name, spheres=[prim]))
        elif shape == "cylinder":
            prim.update(bottom_scale=1.0, top_scale=1.0)
            entities.append(_entity(t_ns, name, name, cylinders=[prim]))
        else:
            entities.append(_entity(t_ns, name, name, cubes=[prim]))
    return {"deletions": [], "entities": entities}
