"""The simulated world in MuJoCo: the only module that talks to MuJoCo.

Same contract as `record.pybullet_world.PybulletWorld` (pybullet), see `record.engines.Engine`: the model
is the MJCF of `record.mjcf.world_mjcf` (the same geometry and config as the URDF);
readers return world-frame poses with (x, y, z, w) quaternions and the contact set as
`RawContact` lists with the URDF's link names.

Notes on the mapping:
- The robot's pose is that of the ``chassis`` body frame, the robot-frame point
  (0, 0, H/2), as pybullet's base inertial frame; velocities are world-frame linear
  velocity of that point and world-frame angular velocity (as pybullet's getBaseVelocity).
- Poses are read from ``qpos`` (the state after the step); contacts and their forces are
  those MuJoCo computed during the step, as pybullet's getContactPoints after a step.
- ``normal_on_b`` points from B towards A, as pybullet's contactNormalOnB; A is the robot
  (or the sphere, for sphere–ground contacts). MuJoCo reports the contact point midway
  between the two surfaces; it is used as ``position_on_b`` (the penetration is below
  a millimetre).
- Holding an obstacle (settling) and holding the robot vertical (belt validation) are weld
  constraints to mocap bodies (pybullet: a fixed and a prismatic constraint); for the
  vertical hold the mocap body follows the robot's height before every step, so the weld
  holds x, y and the orientation and (up to one step's lag) not z.
- Belts are teleported back by one lug pitch when they pass half a pitch, as in pybullet.
"""

from __future__ import annotations

import functools
import math
from typing import Any

from climb.config import TrialConfig
from climb.errors import RecordError
from climb.geometry import ground_quat, quat_mul, quat_rotate, yaw_quat
from climb.record.mjcf import SPROCKETS, drive_joints, geom_links, obstacle_body_names, world_mjcf
from climb.record.bodies import CYLINDER_Q, GROUND, ROBOT, belt_wrap_m
from climb.record.bodies import obstacle_rank as _rank
from climb.record.engines import Engine
from climb.record.sense import MIN_FORCE_N, RawContact

from climb.record.urdf import SIDES, RobotGeometry, robot_urdf

#: One contact from its 12 fields as a tuple (no argument parsing: built per contact point).
_make_contact = functools.partial(tuple.__new__, RawContact)


def _rotate_wxyz(q, v) -> tuple[float, float, float]:
    w, x, y, z = (float(c) for c in q)
    vx, vy, vz = v
    # v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
    cx, cy, cz = y * vz - z * vy, z * vx - x * vz, x * vy - y * vx
    cx2, cy2, cz2 = y * cz - z * cy, z * cx - x * cz, x * cy - y * cx
    return (vx + 2 * (w * cx + cx2), vy + 2 * (w * cy + cy2), vz + 2 * (w * cz + cz2))


class MujocoWorld(Engine):
    """Ground plane, crawler robot and loose obstacles in one MuJoCo model (implements
    `record.engines.Engine`)."""

    engine_name = "mujoco"

    def __init__(self, cfg: TrialConfig) -> None:
        import mujoco

        self._mj = mujoco
        self.engine_version = mujoco.__version__
        self.cfg = cfg
        self.geom = RobotGeometry.from_config(cfg.robot)
        if self.geom.track_model != "belt":
            raise RecordError(f"robot.track_model = {self.geom.track_model!r} is not modelled in MuJoCo")
        self.urdf_text = robot_urdf(cfg.robot, self.geom)  # the geometry built once per world
        self.mjcf_text = world_mjcf(cfg, self.geom)
        try:
            self.model = mujoco.MjModel.from_xml_string(self.mjcf_text)
        except ValueError as exc:  # pragma: no cover - guards the MJCF generator
            raise RecordError(f"MuJoCo rejected the generated MJCF: {exc}") from exc
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.obstacle_cfgs = cfg.obstacle_list
        self.obstacle_names = obstacle_body_names(cfg)
        total = sum(float(m.body_mass[b]) for b in range(m.nbody)) - sum(
            float(m.body_mass[self._body(n)]) for n in self.obstacle_names)
        if abs(total - cfg.robot.mass_kg) > 1e-6:  # pragma: no cover - guards the MJCF generator
            raise RecordError(f"robot mass {total} kg != robot.mass_kg {cfg.robot.mass_kg}")
        self._robot_q = int(m.jnt_qposadr[self._joint("robot_free")])
        self._robot_v = int(m.jnt_dofadr[self._joint("robot_free")])
        self._ob_q = [int(m.jnt_qposadr[self._joint(f"{n}_free")]) for n in self.obstacle_names]
        self._ob_v = [int(m.jnt_dofadr[self._joint(f"{n}_free")]) for n in self.obstacle_names]
        self._slope = cfg.ground.slope_deg != 0.0
        self.ground_q = ground_quat(cfg.ground.slope_deg) if self._slope else (0.0, 0.0, 0.0, 1.0)
        self._belt_q = {s: int(m.jnt_qposadr[self._joint(f"{s}_belt_joint")]) for s in SIDES}
        self._hinge_q = [int(m.jnt_qposadr[self._joint(f"{s}_{w}_joint")]) for s in SIDES for w in SPROCKETS]
        # Driven joints (belts, sprockets): commanded speed, target position, its constraint.
        import numpy as np

        self._joints = drive_joints()
        self._drive_eq = np.array([self._id(mujoco.mjtObj.mjOBJ_EQUALITY, f"{j}_drive") for j in self._joints])
        self._speed = np.zeros(len(self._joints))  # per driven joint, in `_joints`' order
        self._target = np.zeros(len(self._joints))
        self._belt_j = {s: self._joints.index(f"{s}_belt") for s in SIDES}
        self._wheel_j = {s: [self._joints.index(f"{s}_{w}") for w in SPROCKETS] for s in SIDES}
        links = geom_links(cfg, self.geom)
        # geom id -> (body name, link name)
        self._geom_owner: dict[int, tuple[str, str]] = {}
        for gid in range(m.ngeom):
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, gid) or ""
            if name == "ground":
                self._geom_owner[gid] = (GROUND, "base")
            elif name in self.obstacle_names:
                self._geom_owner[gid] = (name, "base")
            else:
                self._geom_owner[gid] = (ROBOT, links.get(name, name))
        self._np = np
        self._force = np.zeros(6)
        # geom id -> 1 robot, 2 ground, 0 obstacle (`ground_points` filters the contact arrays)
        self._geom_kind = [1 if self._geom_owner[g][0] == ROBOT else 2 if self._geom_owner[g][0] == GROUND
                           else 0 for g in range(m.ngeom)]
        self._setup_lug_taper()
        held = (*self.obstacle_names, "robot")
        self._hold_eq = {k: self._id(mujoco.mjtObj.mjOBJ_EQUALITY, f"hold_{k}") for k in held}
        self._mocap = {k: int(m.body_mocapid[self._body(f"{k}_holder")]) for k in held}
        self._hold_q = {**dict(zip(self.obstacle_names, self._ob_q)), "robot": self._robot_q}
        self.set_tracks(0.0, 0.0)

    # ----------------------------------------------------------------- lug taper
    def _setup_lug_taper(self) -> None:
        """The end lugs taper (height g at |x| <= X1 - w, 0 at X1 = n p + p/2, the position
        where the teleport exchanges a lug; w = mujoco.lug_taper_m), so that the teleport
        by one pitch maps the set of lug shapes onto itself (see docs/engines.md: without it
        a full-height lug appears inside a sphere at the front)."""
        np, m, g = self._np, self.model, self.geom
        self._taper: list[tuple[int, Any, Any, Any, Any]] = []  # (belt qpos address, xs, boxes, feet, (hz, g))
        self._taper_moving: list[tuple[int, float, int, int]] = []
        # the same for both sides at once (`_apply_taper`)
        self._taper_all: tuple[float, float, float, float, float] | None = None
        xs = g.lug_positions_x()
        if g.grouser_height_m <= 0 or not xs:
            return
        self._x1 = max(xs) + g.grouser_pitch_m / 2
        hz, gh = g.com_height_m, g.grouser_height_m
        self._rl = min(g.grouser_thickness_m, g.grouser_height_m) / 2
        for side in SIDES:
            boxes = [self._id(self._mj.mjtObj.mjOBJ_GEOM, f"{side}_belt_lug{i}") for i in range(len(xs))]
            feet = [self._id(self._mj.mjtObj.mjOBJ_GEOM, f"{side}_belt_lug{i}_foot") for i in range(len(xs))]
            self._taper.append((self._belt_q[side], np.array(xs), np.array(boxes), np.array(feet), (hz, gh)))
        self._apply_taper()

    def _apply_taper(self) -> None:
        """Both sides' lugs at their taper for the belts' travel (it runs after every physics
        step). Only a lug that can reach the taper zone can change: with the travel kept
        within half a pitch, those are the outermost lugs of each end (`_taper_moving`); the
        others keep full height, set once. Every lug gets the same operations as one array
        pass over all of them would give it (numpy's elementwise float operations are
        Python's), so the same geometry."""
        if not self._taper:
            return
        if self._taper_all is None:
            self._taper_all = self._taper_plan()
        m, qpos = self.model, self.data.qpos
        size, pos = m.geom_size, m.geom_pos
        x1, w, gh, hz, rl = self._taper_all
        for qa, x, box, foot in self._taper_moving:
            s = (x1 - abs(x + float(qpos[qa]))) / w
            s = min(max(s, 0.0), 1.0)
            h = max(gh * s, 1e-6)
            size[box, 2] = h / 2
            pos[box, 2] = gh - h / 2 - hz
            pos[foot, 2] = gh - h + rl - hz

    def _taper_plan(self) -> tuple[float, float, float, float, float]:
        """Full height for the lugs that never reach the taper zone (set once, as the array
        pass sets them); the others, (belt qpos address, rest x, box, foot) each, are
        `_taper_moving`. Returns (X1, w, g, hz, foot offset)."""
        np, m = self._np, self.model
        w = min(self.cfg.mujoco.lug_taper_m, self.geom.grouser_pitch_m)
        hz, gh = self._taper[0][4]
        half_pitch = self.geom.grouser_pitch_m / 2
        self._taper_moving = []
        for qa, xs, boxes, feet, _ in self._taper:
            for x, box, foot in zip(xs.tolist(), boxes.tolist(), feet.tolist()):
                if abs(x) + half_pitch > self._x1 - w - 1e-9:  # can enter the taper zone
                    self._taper_moving.append((qa, x, box, foot))
                    continue
                s = np.minimum(np.maximum((self._x1 - np.abs(np.array([x]) + 0.0)) / w, 0.0), 1.0)
                assert s[0] == 1.0  # inside by more than rounding: full height for any travel
                h = float(np.maximum(gh * s, 1e-6)[0])
                m.geom_size[box, 2] = h / 2
                m.geom_pos[box, 2] = gh - h / 2 - hz
                m.geom_pos[foot, 2] = gh - h + self._rl - hz
        return self._x1, w, gh, hz, self._rl

    # ----------------------------------------------------------------- ids
    def _id(self, kind, name: str) -> int:
        i = self._mj.mj_name2id(self.model, kind, name)
        if i < 0:  # pragma: no cover - guards the MJCF generator
            raise RecordError(f"MJCF has no {name!r}")
        return i

    def _body(self, name: str) -> int:
        return self._id(self._mj.mjtObj.mjOBJ_BODY, name)

    def _joint(self, name: str) -> int:
        return self._id(self._mj.mjtObj.mjOBJ_JOINT, name)

    def close(self) -> None:
        self.data = None

    def __enter__(self) -> "MujocoWorld":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def attachments(self) -> list[tuple[str, str, bytes]]:
        return [("robot.urdf", "application/xml", self.urdf_text.encode()),
                ("robot.xml", "application/xml", self.mjcf_text.encode())]

    # ----------------------------------------------------------------- placement
    def place_robot(self, x_m: float, y_m: float, yaw_rad: float, bottom_z_m: float) -> None:
        """Put the robot level with its frame origin O at (x, y, bottom_z), at rest."""
        d, a = self.data, self._robot_q
        if self._slope:  # (x, y, bottom_z) and yaw in the ground's frame
            com = quat_rotate(self.ground_q, (x_m, y_m, bottom_z_m + self.geom.com_height_m))
            qx, qy, qz, qw = quat_mul(self.ground_q, yaw_quat(yaw_rad))
            d.qpos[a:a + 3] = com
            d.qpos[a + 3:a + 7] = (qw, qx, qy, qz)
        else:
            d.qpos[a:a + 3] = (x_m, y_m, bottom_z_m + self.geom.com_height_m)
            d.qpos[a + 3:a + 7] = (math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2))
        d.qvel[self._robot_v:self._robot_v + 6] = 0.0
        for q in (*self._belt_q.values(), *self._hinge_q):
            d.qpos[q] = 0.0
        self._target[:] = 0.0
        if self._taper:
            self._apply_taper()
        d.qvel[:] = 0.0
        d.qacc_warmstart[:] = 0.0

    def _hold(self, kind: str) -> str:
        """Activate the weld of `kind` (an obstacle's body name or "robot") to its mocap holder, placed
        at the body's current pose."""
        d, m = self.data, self.model
        a = self._hold_q[kind]
        mocap = self._mocap[kind]
        d.mocap_pos[mocap] = d.qpos[a:a + 3]
        d.mocap_quat[mocap] = d.qpos[a + 3:a + 7]
        d.eq_active[self._hold_eq[kind]] = 1
        return kind

    def hold_robot_vertical(self) -> str:
        """Let the robot move only along world z: a weld to a mocap body that follows the
        robot's height every step (a handle for `release`)."""
        return self._hold("robot")

    def release(self, handle: str) -> None:
        self.data.eq_active[self._hold_eq[handle]] = 0

    # ----------------------------------------------------------------- actuation
    def set_tracks(self, c_left_rad_s: float, c_right_rad_s: float) -> None:
        """Sprocket commands (rad/s): belts slide backward at omega*r, end wheels spin at omega."""
        r = self.cfg.robot.sprocket_radius_m
        for side, omega in (("left", c_left_rad_s), ("right", c_right_rad_s)):
            self._speed[self._belt_j[side]] = -omega * r
            self._speed[self._wheel_j[side]] = omega


    def push_robot(self, fx_n: float, fy_n: float) -> None:
        """Apply a horizontal world-frame force at the robot's chassis frame from now on
        (validation only; 0, 0 removes it)."""
        self.data.xfrc_applied[self._body("chassis"), 0:3] = (fx_n, fy_n, 0.0)

    def step(self) -> None:
        """One physics step, then keep each belt within half a grouser pitch of rest."""
        target = self._target
        target += self._speed * self.model.opt.timestep  # each joint's target, as one array
        self.model.eq_data[self._drive_eq, 0] = target
        d = self.data
        if d.eq_active[self._hold_eq["robot"]]:
            d.mocap_pos[self._mocap["robot"], 2] = d.qpos[self._robot_q + 2]
        self._mj.mj_step(self.model, d)
        pitch = self.geom.grouser_pitch_m
        qpos = self.data.qpos
        for s, a in self._belt_q.items():
            q = qpos[a]
            shift = belt_wrap_m(q, pitch)
            if shift:
                qpos[a] = q - shift
                self._target[self._belt_j[s]] -= shift
        if self._taper:
            self._apply_taper()

    # ----------------------------------------------------------------- named readers
    def _pose(self, a: int):
        x, y, z, qw, qx, qy, qz = self.data.qpos[a:a + 7].tolist()  # one read, Python floats
        return (x, y, z), (qx, qy, qz, qw)

    def _velocity(self, a: int, v: int):
        d = self.data
        vx, vy, vz, wx, wy, wz = d.qvel[v:v + 6].tolist()
        return (vx, vy, vz), _rotate_wxyz(d.qpos[a + 3:a + 7].tolist(), (wx, wy, wz))

    def robot_com(self):
        """Chassis frame (robot-frame point (0, 0, H/2)) in the world, orientation (x, y, z, w)."""
        return self._pose(self._robot_q)

    def robot_velocity(self):
        return self._velocity(self._robot_q, self._robot_v)

    # Scenarios (docs/scenarios.md): obstacle i is body self.obstacle_names[i] ("sphere" first).
    def place_obstacle(self, i: int, x_m: float, y_m: float, yaw_rad: float) -> None:
        """Obstacle i at rest on the ground over ground-frame (x, y), turned by yaw (a sphere unturned)."""
        ob, a, v = self.obstacle_cfgs[i], self._ob_q[i], self._ob_v[i]
        q = (0.0, 0.0, 0.0, 1.0) if ob.shape == "sphere" else yaw_quat(yaw_rad)
        if ob.shape == "cylinder":
            q = quat_mul(q, CYLINDER_Q)
        pos = (x_m, y_m, ob.rest_height_m)
        if self._slope:
            q = quat_mul(self.ground_q, q)
            pos = quat_rotate(self.ground_q, pos)
        d = self.data
        d.qpos[a:a + 3] = pos
        d.qpos[a + 3:a + 7] = (q[3], q[0], q[1], q[2])
        d.qvel[v:v + 6] = 0.0

    def hold_obstacle(self, i: int) -> str:
        return self._hold(self.obstacle_names[i])

    def obstacle_pose(self, i: int):
        return self._pose(self._ob_q[i])

    def obstacle_velocity(self, i: int):
        return self._velocity(self._ob_q[i], self._ob_v[i])

    def _forces(self, rows) -> tuple[list[float], list[float], list[float]]:
        """(normal, friction 1, friction 2) of the contact rows `rows` in their contact
        frames (`mujoco.mj_contactForce`, one call per row: cheaper than any array pass
        over the few contacts of a step)."""
        m, d, f = self.model, self.data, self._force
        contact_force = self._mj.mj_contactForce
        f0s: list[float] = []
        f1s: list[float] = []
        f2s: list[float] = []
        tolist = f.tolist
        for i in rows:
            contact_force(m, d, i, f)
            a, b, c, *_ = tolist()
            f0s.append(a)
            f1s.append(b)
            f2s.append(c)
        return f0s, f1s, f2s

    def _ground_rows(self) -> list[int]:
        """The contact rows between a robot geom and the ground (either geom order)."""
        kind = self._geom_kind  # 1 robot, 2 ground, 0 obstacle
        return [i for i, (g1, g2) in enumerate(self.data.contact.geom[:self.data.ncon].tolist())
                if kind[g1] + kind[g2] == 3]

    def ground_contacts(self) -> list[RawContact]:
        """The force-carrying robot–ground contacts, in `contacts()`'s order
        (``sense.contact_window``; MuJoCo reads its contact arrays at once, so this filters)."""
        if self.data.ncon == 0:
            return []
        rows = self._ground_rows()
        if not rows:
            return []
        forces = self._forces(rows)
        keep = [j for j, f0 in enumerate(forces[0]) if abs(f0) > MIN_FORCE_N]
        if not keep:
            return []
        return self._contact_rows([rows[j] for j in keep],
                                  tuple([forces[c][j] for j in keep] for c in range(3)))

    def ground_points(self) -> list[tuple[tuple[float, float, float], float]]:
        """`ground_contacts` as (point, normal force) pairs, all sensing reads of them
        (`record.sense.observe`'s ``recent_ground``): the contact arrays filtered to the
        robot–ground pairs at once, the forces read only for those."""
        if self.data.ncon == 0:
            return []
        rows = self._ground_rows()
        if not rows:
            return []
        pos = self.data.contact.pos
        out = []
        for i, f0 in zip(rows, self._forces(rows)[0]):
            fn = abs(f0)
            if fn > MIN_FORCE_N:
                out.append((tuple(pos[i].tolist()), fn))
        return out

    def contacts(self) -> list[RawContact]:
        """Every contact of the robot (with ground and obstacles), of each obstacle with the
        ground and between obstacles."""
        return self._contact_rows(range(self.data.ncon))

    def _contact_rows(self, rows, forces=None) -> list[RawContact]:
        """The contacts of MuJoCo's contact rows `rows` (indices into ``data.contact``);
        `forces`: their `_forces` if already read."""
        d = self.data
        if d.ncon == 0 or not rows:
            return []
        n = d.ncon
        con = d.contact  # struct of arrays: one read per field (as lists: cheaper than an index)
        geoms = con.geom[:n].tolist()
        frames = con.frame[:n].tolist()
        pos = con.pos[:n].tolist()
        dist = con.dist[:n].tolist()
        if not isinstance(rows, range):
            geoms, frames = [geoms[i] for i in rows], [frames[i] for i in rows]
            pos, dist = [pos[i] for i in rows], [dist[i] for i in rows]
        owner = self._geom_owner
        f0s, f1s, f2s = forces if forces is not None else self._forces(rows)
        make = _make_contact
        out = []
        for (g1, g2), fr, p, dd, f0, f1, f2 in zip(geoms, frames, pos, dist, f0s, f1s, f2s):
            (b1, l1), (b2, l2) = owner[g1], owner[g2]
            t1 = (fr[3], fr[4], fr[5])
            t2 = (fr[6], fr[7], fr[8])
            if b1 == ROBOT or (b2 == GROUND and b1 != GROUND) or (
                    b1 != GROUND and b2 != ROBOT and _rank(b1) < _rank(b2)):
                # A = geom1, B = geom2: the normal on B towards A is minus MuJoCo's (geom1 -> geom2)
                out.append(make((b1, l1, b2, l2, tuple(p), (-fr[0], -fr[1], -fr[2]), dd, abs(f0), f1, t1, f2, t2)))
            else:
                out.append(make((b2, l2, b1, l1, tuple(p), (fr[0], fr[1], fr[2]), dd, abs(f0), f1, t1, f2, t2)))
        return out

    def to_world(self, p_ground):
        """A point given in the ground's frame, in the world (identity on level ground)."""
        return quat_rotate(self.ground_q, p_ground) if self._slope else tuple(p_ground)
