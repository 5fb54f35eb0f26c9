"""The simulated world in pybullet: the only module that talks to pybullet.

`PybulletWorld` builds ground, robot (URDF from `record.urdf`) and sphere in a private DIRECT
client, and exposes named readers (`robot_com`, `obstacle_pose`, `contacts`, ...) and
actuators (`set_tracks`), plus `step()` which advances the physics and keeps the belts
periodic. It never decides anything: the controller reads an `Observation` built from
these readers and returns a command; `record.runner` owns the loop.

Friction: Bullet combines two bodies' coefficients by multiplying them, so every robot
link gets `robot.friction` and ground and sphere 1.0 by default, giving each robot
contact exactly the paper's 0.85 (Gazebo/ODE, which the paper used, takes the minimum).
The belts may be anisotropic (`robot.lateral_friction_ratio` = mu_lat / mu_long), which
pybullet applies in the link's frame (x = along the track) to every contact of the link;
the ratio models the track against the ground only, so each track link meets only the
ground and its isotropic twin (record/urdf.py, ``*_obstacle_twin``) only the obstacles
(collision filter pairs), and the twin's contacts are reported under the track's name.

Scenarios (docs/scenarios.md): every obstacle of ``cfg.obstacle_list`` is a free body
(sphere, cylinder = GEOM_CYLINDER with its axis turned onto the body's y axis, box), with
its exact inertia. Obstacle 0 keeps the body name "sphere" (the paper's name, so every
v1 reader and the analysis see the first obstacle as before); the others are
"obstacle_1", "obstacle_2", ... An inclined ground (``ground.slope_deg``) is the plane
rotated about world y (`climb.geometry.ground_quat`), gravity stays world -z; placement
(`place_robot`, `place_obstacle`) takes coordinates in the ground's own frame (x
uphill, z its normal), which is the world frame on level ground.
"""

from __future__ import annotations

import functools
import math
import os
import tempfile
from typing import cast
from climb.config import ObstacleConfig, TrialConfig
from climb.errors import RecordError
from climb.geometry import ground_quat, quat_mul, quat_rotate, yaw_quat
from climb.record.bodies import CYLINDER_Q, GROUND, ROBOT, belt_wrap_m, obstacle_inertia, obstacle_name
from climb.record.engines import Engine
from climb.record.sense import MIN_FORCE_N, RawContact
from climb.record.urdf import OBSTACLE_TWIN_SUFFIX, SIDES, RobotGeometry, link_of, robot_urdf

#: One contact from its 12 fields as a tuple (no argument parsing: built per contact point).
_make_contact = functools.partial(tuple.__new__, RawContact)
#: DIRECT clients of closed worlds, kept for the process's next world: connecting costs
#: about 20 ms, a world reset (`_build` starts with resetSimulation) much less, and a
#: world on a reused client steps exactly as one on a new client (every object, setting
#: and cache is rebuilt; tests/record/test_engines.py compares whole trials).
_IDLE_CLIENTS: list[int] = []


class PybulletWorld(Engine):
    """Ground plane, crawler robot and loose obstacles in one pybullet DIRECT client
    (implements `record.engines.Engine`)."""

    engine_name = "pybullet"

    def __init__(self, cfg: TrialConfig) -> None:
        import pybullet as p
        from importlib.metadata import version

        self._p = p
        self.engine_version = version("pybullet")
        self.cfg = cfg
        self.geom = RobotGeometry.from_config(cfg.robot)
        self.urdf_text = robot_urdf(cfg.robot, self.geom)
        self.client = None
        while _IDLE_CLIENTS and self.client is None:
            c = _IDLE_CLIENTS.pop()
            if p.isConnected(physicsClientId=c):
                self.client = c
        if self.client is None:
            try:
                self.client = p.connect(p.DIRECT)
            except p.error as exc:  # pragma: no cover - pybullet could not start
                raise RecordError(f"pybullet could not start a DIRECT client: {exc}") from exc
        try:
            self._build()
        except BaseException:
            self.close()
            raise

    # ----------------------------------------------------------------- construction
    def _build(self) -> None:
        p, c, cfg = self._p, self.client, self.cfg
        ph = cfg.physics
        p.resetSimulation(physicsClientId=c)
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        p.setPhysicsEngineParameter(fixedTimeStep=ph.timestep_s, numSolverIterations=ph.solver_iterations,
                                    enableConeFriction=1 if ph.friction_model == "cone" else 0,
                                    deterministicOverlappingPairs=1, physicsClientId=c)
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=c)
        self._slope = cfg.ground.slope_deg != 0.0
        self.ground_q = ground_quat(cfg.ground.slope_deg) if self._slope else (0.0, 0.0, 0.0, 1.0)
        if self._slope:
            self.ground_id = p.createMultiBody(0, plane, baseOrientation=self.ground_q, physicsClientId=c)
        else:
            self.ground_id = p.createMultiBody(0, plane, physicsClientId=c)
        p.changeDynamics(self.ground_id, -1, lateralFriction=cfg.ground.friction,
                         restitution=0.0, physicsClientId=c)

        fd, path = tempfile.mkstemp(suffix=".urdf", prefix="climb_robot_")
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(self.urdf_text)
            self.robot_id = p.loadURDF(path, basePosition=[0, 0, 1], useFixedBase=False,
                                       flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c)
        finally:
            os.unlink(path)
        self.link_names: dict[int, str] = {-1: "chassis"}
        self.belt_joints: dict[str, int] = {}
        self.wheel_joints: dict[str, list[int]] = {s: [] for s in SIDES}
        self._twins: dict[int, str] = {}  # obstacle twin link -> its track link's name
        for j in range(p.getNumJoints(self.robot_id, physicsClientId=c)):
            info = p.getJointInfo(self.robot_id, j, physicsClientId=c)
            name = info[12].decode()
            self.link_names[j] = link_of(name)
            if name.endswith(OBSTACLE_TWIN_SUFFIX):
                self._twins[j] = link_of(name)
                continue
            side = name.split("_")[0]
            if name.endswith("_belt"):
                self.belt_joints[side] = j
            elif "sprocket" in name or "idler" in name or "road_wheel" in name:
                self.wheel_joints[side].append(j)
        rc = cfg.robot
        for link in self.link_names:
            p.changeDynamics(self.robot_id, link, lateralFriction=rc.friction, rollingFriction=0.0,
                             spinningFriction=0.0, restitution=0.0, physicsClientId=c)
        # The ground-contact links of the tracks get the lateral/longitudinal ratio (in the
        # link frame: x along the track; a road wheel spins about its y axis, which keeps y lateral).
        # Their twins (same shapes) stay isotropic; the filters below pick which one meets what.
        track_links = [j for j, name in self.link_names.items()
                       if j not in self._twins and (name.endswith("_belt") or "road_wheel" in name)]
        for j in track_links:
            p.changeDynamics(self.robot_id, j, anisotropicFriction=[1.0, rc.lateral_friction_ratio, 1.0],
                             physicsClientId=c)
        # Mass check: the URDF's masses add up to the paper's.
        total = sum(p.getDynamicsInfo(self.robot_id, link, physicsClientId=c)[0] for link in self.link_names)
        if abs(total - rc.mass_kg) > 1e-6:  # pragma: no cover - guards the URDF generator
            raise RecordError(f"robot mass {total} kg != robot.mass_kg {rc.mass_kg}")

        self.obstacle_cfgs = cfg.obstacle_list
        self.obstacle_ids: list[int] = []
        for ob in self.obstacle_cfgs:
            self.obstacle_ids.append(self._make_obstacle(ob))
        for j in self._twins:  # the ground meets the track links, obstacles their twins
            p.setCollisionFilterPair(self.robot_id, self.ground_id, j, -1, 0, physicsClientId=c)
        for body in self.obstacle_ids:
            for j in track_links:
                p.setCollisionFilterPair(self.robot_id, body, j, -1, 0, physicsClientId=c)
        p.changeDynamics(self.robot_id, -1, linearDamping=0.0, angularDamping=0.0, physicsClientId=c)
        k = cfg.pybullet.contact_stiffness_n_m
        if k > 0:  # soft contacts (config docstring): Bullet puts two bodies' springs in series
            # and adds their dampers, so each body gets 2 k and d / 2 and every pair k and d.
            d = 2.0 * math.sqrt(k * rc.mass_kg)
            bodies = [(self.robot_id, j) for j in self.link_names] + [(self.ground_id, -1)]
            for body, link in bodies + [(b, -1) for b in self.obstacle_ids]:
                p.changeDynamics(body, link, contactStiffness=2.0 * k, contactDamping=d / 2.0, physicsClientId=c)
        self.body_names = {self.ground_id: GROUND, self.robot_id: ROBOT}
        self.obstacle_names = [obstacle_name(i) for i in range(len(self.obstacle_ids))]
        self.body_names.update(zip(self.obstacle_ids, self.obstacle_names))
        self._heads: dict[tuple, tuple[str, str, str, str]] = {}  # names of contact pairs (`_head`)
        self._push = (0.0, 0.0)
        self._belt_list = list(self.belt_joints.values())  # `step` reads both belts in one call
        self._track_plan: list | None = None  # `set_tracks`' joints, built at its first call
        self.set_tracks(0.0, 0.0)

    def _make_obstacle(self, ob: ObstacleConfig) -> int:
        p, c = self._p, self.client
        rgba = [0.5, 0.45, 0.4, 1]
        if ob.shape == "sphere":
            shape = p.createCollisionShape(p.GEOM_SPHERE, radius=ob.radius_m, physicsClientId=c)
            vis = p.createVisualShape(p.GEOM_SPHERE, radius=ob.radius_m, rgbaColor=rgba, physicsClientId=c)
            body = p.createMultiBody(ob.mass_kg, shape, vis, basePosition=[0, 0, ob.radius_m], physicsClientId=c)
        else:
            if ob.shape == "cylinder":
                shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=ob.radius_m, height=ob.length_m,
                                               physicsClientId=c)
            else:
                a, b, h = cast(tuple[float, float, float], (ob.length_m, ob.width_m, ob.height_m))
                half = [a / 2, b / 2, h / 2]
                shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
            body = p.createMultiBody(ob.mass_kg, shape, -1, basePosition=[0, 0, ob.rest_height_m],
                                     physicsClientId=c)
        p.changeDynamics(body, -1, lateralFriction=ob.friction, rollingFriction=ob.rolling_friction,
                         spinningFriction=0.0, restitution=0.0, localInertiaDiagonal=obstacle_inertia(ob),
                         linearDamping=0.0, angularDamping=0.0, physicsClientId=c)
        return body

    def to_world(self, p_ground: tuple[float, float, float]) -> tuple[float, float, float]:
        """A point given in the ground's frame, in the world (identity on level ground)."""
        if self._slope:
            return quat_rotate(self.ground_q, p_ground)
        return cast(tuple[float, float, float], tuple(p_ground))

    def close(self) -> None:
        if self.client is not None:
            c, self.client = self.client, None
            try:  # emptied now (a closed world holds nothing), kept for the next world
                self._p.resetSimulation(physicsClientId=c)
                if not _IDLE_CLIENTS:
                    _IDLE_CLIENTS.append(c)
                    return
                self._p.disconnect(physicsClientId=c)
            except self._p.error:  # pragma: no cover
                pass

    def __enter__(self) -> "PybulletWorld":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ----------------------------------------------------------------- placement
    def place_robot(self, x_m: float, y_m: float, yaw_rad: float, bottom_z_m: float) -> None:
        """Put the robot level with its frame origin O at (x, y, bottom_z), at rest."""
        p, c = self._p, self.client
        q = p.getQuaternionFromEuler([0, 0, yaw_rad])
        com = (x_m, y_m, bottom_z_m + self.geom.com_height_m)
        if self._slope:  # (x, y, bottom_z) and yaw are in the ground's frame
            q = quat_mul(self.ground_q, q)
            com = self.to_world(com)
        p.resetBasePositionAndOrientation(self.robot_id, com, q, physicsClientId=c)
        p.resetBaseVelocity(self.robot_id, [0, 0, 0], [0, 0, 0], physicsClientId=c)
        for j in self.link_names:
            if j >= 0 and j not in self._twins:
                p.resetJointState(self.robot_id, j, 0.0, 0.0, physicsClientId=c)

    def place_obstacle(self, i: int, x_m: float, y_m: float, yaw_rad: float) -> None:
        """Obstacle i resting on the ground, centre over ground-frame (x, y), turned by yaw
        about the ground normal (a sphere is placed unturned), at rest."""
        p, c = self._p, self.client
        ob, body = self.obstacle_cfgs[i], self.obstacle_ids[i]
        pos = (x_m, y_m, ob.rest_height_m)
        if ob.shape == "sphere":
            q: tuple[float, float, float, float] = (0, 0, 0, 1)
        else:
            q = yaw_quat(yaw_rad)
            if ob.shape == "cylinder":
                q = quat_mul(q, CYLINDER_Q)
        if self._slope:
            q = quat_mul(self.ground_q, q)
            pos = self.to_world(pos)
        p.resetBasePositionAndOrientation(body, pos, q, physicsClientId=c)
        p.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=c)

    def hold_obstacle(self, i: int) -> int:
        """Fix obstacle i to the world where it is (a constraint id for `release`)."""
        p, c = self._p, self.client
        body = self.obstacle_ids[i]
        pos, q = p.getBasePositionAndOrientation(body, physicsClientId=c)
        if self.obstacle_cfgs[i].shape == "sphere" and not self._slope:
            return p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], pos,
                                      physicsClientId=c)
        return p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], pos,
                                  childFrameOrientation=q, physicsClientId=c)

    def hold_robot_vertical(self) -> int:
        """Let the robot's base move only along world z (a prismatic constraint id for `release`)."""
        p, c = self._p, self.client
        com, _ = self.robot_com()
        return p.createConstraint(self.robot_id, -1, -1, -1, p.JOINT_PRISMATIC, [0, 0, 1], [0, 0, 0], com,
                                  physicsClientId=c)

    def release(self, constraint_id: int) -> None:
        self._p.removeConstraint(constraint_id, physicsClientId=self.client)

    def attachments(self) -> list[tuple[str, str, bytes]]:
        return [("robot.urdf", "application/xml", self.urdf_text.encode())]

    # ----------------------------------------------------------------- actuation
    def set_tracks(self, c_left_rad_s: float, c_right_rad_s: float) -> None:
        """Sprocket commands (rad/s): belts slide backward at omega*r, end wheels spin at omega."""
        p, rc = self._p, self.cfg.robot
        r = rc.sprocket_radius_m
        plan = self._track_plan
        if plan is None:  # joints and forces, once: (joint, side, is the belt) each
            plan = []
            forces = []
            for k, side in enumerate(("left", "right")):
                if side in self.belt_joints:
                    plan.append((self.belt_joints[side], k, True))
                    forces.append(rc.max_track_force_n)
                for j in self.wheel_joints[side]:
                    plan.append((j, k, False))
                    forces.append(rc.max_track_force_n * r)
            self._track_plan = plan
            self._track_joints = [j for j, _, _ in plan]
            self._track_forces = forces
        omegas = (c_left_rad_s, c_right_rad_s)
        targets = [-omegas[k] * r if belt else omegas[k] for _, k, belt in plan]
        p.setJointMotorControlArray(self.robot_id, self._track_joints, p.VELOCITY_CONTROL,
                                    targetVelocities=targets, forces=self._track_forces,
                                    physicsClientId=self.client)

    def push_robot(self, fx_n: float, fy_n: float) -> None:
        """Apply a horizontal world-frame force at the robot's base centre of mass from now
        on (validation only; 0, 0 removes it)."""
        self._push = (fx_n, fy_n)

    def step(self) -> None:
        """One physics step, then keep each belt within half a grouser pitch of rest."""
        p, c = self._p, self.client
        if self._push != (0.0, 0.0):
            com, _ = p.getBasePositionAndOrientation(self.robot_id, physicsClientId=c)
            p.applyExternalForce(self.robot_id, -1, [self._push[0], self._push[1], 0.0], com, p.WORLD_FRAME,
                                 physicsClientId=c)
        p.stepSimulation(physicsClientId=c)
        belts = self._belt_list
        if not belts:
            return
        pitch = self.geom.grouser_pitch_m
        for j, (q, qd, *_) in zip(belts, p.getJointStates(self.robot_id, belts, physicsClientId=c)):
            shift = belt_wrap_m(q, pitch)
            if shift:
                p.resetJointState(self.robot_id, j, q - shift, qd, physicsClientId=c)

    # ----------------------------------------------------------------- named readers
    def robot_com(self) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """Centre of mass (world) and orientation (x, y, z, w) of the robot."""
        pos, q = self._p.getBasePositionAndOrientation(self.robot_id, physicsClientId=self.client)
        return pos, q

    def robot_velocity(self):
        return self._p.getBaseVelocity(self.robot_id, physicsClientId=self.client)

    def obstacle_pose(self, i: int):
        return self._p.getBasePositionAndOrientation(self.obstacle_ids[i], physicsClientId=self.client)

    def obstacle_velocity(self, i: int):
        return self._p.getBaseVelocity(self.obstacle_ids[i], physicsClientId=self.client)

    def contacts(self) -> list[RawContact]:
        """Every contact of the robot (with ground and obstacles), of each obstacle with the
        ground and between obstacles (the default world: robot's, then sphere–ground)."""
        p, c = self._p, self.client
        make, heads = _make_contact, self._heads
        # the robot's contacts: body A is the robot; a point's last 8 fields are RawContact's
        out = [make((heads.get((k[2], k[3])) or self._head(k)) + k[6:])
               for k in p.getContactPoints(bodyA=self.robot_id, physicsClientId=c)]
        ids = self.obstacle_ids
        if ids:
            raw: list = []
            for i, body in enumerate(ids):
                raw += p.getContactPoints(bodyA=body, bodyB=self.ground_id, physicsClientId=c)
                for other in ids[i + 1:]:
                    raw += p.getContactPoints(bodyA=body, bodyB=other, physicsClientId=c)
            out += [make((heads.get((k[1], k[2], None)) or self._head(k, robot=False)) + k[6:])
                    for k in raw]
        return out

    def _head(self, k, robot: bool = True) -> tuple[str, str, str, str]:
        """(body_a, link_a, body_b, link_b) of a pybullet contact point, kept per body/link
        pair (`contacts`): the names as before, built once."""
        names, links = self.body_names, self.link_names
        a, b = k[1], k[2]
        la = links.get(k[3], str(k[3])) if a == self.robot_id else "base"
        lb = links.get(k[4], str(k[4])) if b == self.robot_id else "base"
        head = (names.get(a, str(a)), la, names.get(b, str(b)), lb)
        if robot and a == self.robot_id and b != self.robot_id:
            self._heads[(b, k[3])] = head
        elif not robot and a != self.robot_id and b != self.robot_id:
            self._heads[(a, b, None)] = head
        return head

    def ground_contacts(self) -> list[RawContact]:
        """The force-carrying robot–ground contacts, in `contacts()`'s order: all that sensing
        reads of a control period's earlier physics steps (``sense.contact_window``), without
        building the rest of the contact set after every physics step."""
        ground, make, heads = self.ground_id, _make_contact, self._heads
        return [make((heads.get((ground, k[3])) or self._head(k)) + k[6:])
                for k in self._p.getContactPoints(bodyA=self.robot_id, physicsClientId=self.client)
                if k[2] == ground and k[9] > MIN_FORCE_N]

    def ground_points(self) -> list[tuple[tuple[float, float, float], float]]:
        """`ground_contacts` as (point on the ground, normal force) pairs, all sensing reads
        of them (`record.sense.observe`'s ``recent_ground``), without building contacts."""
        ground = self.ground_id
        return [(k[6], k[9]) for k in self._p.getContactPoints(bodyA=self.robot_id, physicsClientId=self.client)
                if k[2] == ground and k[9] > MIN_FORCE_N]
