"""The simulated world in ODE, set up as Gazebo sets ODE up: the only ODE code besides the
binding (`record.ode_binding`).

Same contract as `record.pybullet_world.PybulletWorld` (pybullet), see `record.engines.Engine`; the world
parameters are the `[ode]` section (`climb.config.OdeConfig`, Gazebo's defaults).

The robot (``ode.track_model = "surface_motion"``): one rigid body of the paper's mass
with the inertia of a solid L x W x H box (the URDF's), its origin the centre of mass,
the robot-frame point (0, 0, H/2) (pybullet's base inertial frame); its geoms are those of
the URDF (record/urdf.py): the chassis box, per crawler the belt plate, the lugs on the
outer grouser band and the two end sprockets (cylinders of radius r), all fixed to the
body. The belts do not move: every contact of a belt geom (plate, lug) or a sprocket
carries the surface velocity u of the belt there, relative to the robot (u = -omega r
along the robot's x on the bottom run, u = omega y x (p - c) around a sprocket of centre
c), as Gazebo's tracked-vehicle plugins drive a track (osrf/gazebo
plugins/SimpleTrackedVehiclePlugin.cc): fdir1 is the belt's longitudinal direction in
the contact plane, t = y_robot x n (the robot's x projected on the plane where n is
along y), and motion1 = -u . t, ODE's target velocity of the robot's point relative to
the other body along fdir1, so the belt surface does not slip where friction holds it.
Unlike Gazebo's SimpleTrackedVehiclePlugin, fdir1 is not turned towards a commanded
centre of rotation (its steering-efficiency shortcut): turning comes from the contacts'
friction alone, as in the other engines.

Contacts, as Gazebo's ODEPhysics::Collide builds them: up to `MAX_CONTACTS_PER_PAIR`
points per geom pair from dCollide; surface mode Approx1 (friction limits mu N, a
pyramid) | Mu2 | SoftERP | SoftCFM, soft ERP/CFM from the surfaces' kp, kd (`OdeConfig`);
mu along fdir1 and mu2 across, each the combination (`ode.friction_combination`, Gazebo:
the minimum) of the two surfaces' coefficients. Surfaces: belt geoms mu = robot.friction,
and against the ground mu2 = k robot.friction (k = robot.lateral_friction_ratio; against
obstacles the belt is isotropic, as in the other engines, where Gazebo would give a
surface one mu2 for every contact), sprockets and chassis robot.friction both ways,
ground ground.friction, obstacles their friction; obstacle
rolling friction (m) is ODE's rolling friction rho (torque limit rho N, Bullet's meaning).

Readers: poses are the bodies' (x, y, z, w); contacts are those the last ODE step was
solved with, body A the robot (or the first obstacle), B the other; ``normal_on_b`` is
ODE's contact normal (from B towards A); the forces are the contact joints' feedback on
A, split along the normal and the two friction directions.
Holding an obstacle is a fixed joint to the world; holding the robot vertical is a
slider joint along world z; both use the world's ERP/CFM.
"""

from __future__ import annotations

import ctypes
import math

import numpy as np

from climb.config import ObstacleConfig, TrialConfig
from climb.errors import RecordError
from climb.geometry import ground_quat, quat_mul, quat_rotate, yaw_quat
from climb.record import ode_binding as ode
from climb.record.sense import MIN_FORCE_N, RawContact
from climb.record.urdf import SIDES, RobotGeometry, robot_urdf
from climb.record.bodies import CYLINDER_Q as _CYL_Q
from climb.record.bodies import obstacle_inertia, obstacle_name
from climb.record.engines import Engine

GROUND = "ground"
ROBOT = "robot"
#: dCollide's limit per geom pair (a box on a plane gives its 4 corners).
MAX_CONTACTS_PER_PAIR = 4
#: A geom pair is collided only when its bounds come closer than this (m): far pairs,
#: whose dCollide would find nothing, are skipped (`_candidates`).
NEAR_MARGIN_M = 0.005
#: Robot geom kinds: what moves at a contact's surface.
_CHASSIS, _BELT, _SPROCKET = 0, 1, 2
_COL = ode.contact_columns()


def _cross(a, b):
    """Row-wise a x b of (n, 3) arrays (either may be one 3-vector)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)


def _wxyz(q) -> ctypes.Array:
    x, y, z, w = q
    return (ode.dReal * 4)(w, x, y, z)


class OdeWorld(Engine):
    """Ground plane, crawler robot and loose obstacles in one ODE world (implements
    `record.engines.Engine`; module docstring)."""

    engine_name = "ode"

    def __init__(self, cfg: TrialConfig) -> None:
        self._ode = lib = ode.load()
        self.engine_version = ode.version()
        self.cfg = cfg
        self.geom = g = RobotGeometry.from_config(cfg.robot)
        if g.track_model != "belt":
            raise RecordError(f"robot.track_model = {g.track_model!r} is not modelled in ODE")
        self.urdf_text = robot_urdf(cfg.robot)
        oc = cfg.ode
        lib.dRandSetSeed(0)  # QuickStep reorders rows with ODE's global generator: same run, same result
        self.world = lib.dWorldCreate()
        lib.dWorldSetGravity(self.world, 0.0, 0.0, -9.81)
        lib.dWorldSetERP(self.world, oc.erp)
        lib.dWorldSetCFM(self.world, oc.cfm)
        lib.dWorldSetQuickStepNumIterations(self.world, oc.iterations)
        lib.dWorldSetQuickStepW(self.world, oc.sor)
        lib.dWorldSetContactMaxCorrectingVel(self.world, oc.contact_max_correcting_vel_m_s)
        lib.dWorldSetContactSurfaceLayer(self.world, oc.contact_surface_layer_m)
        self._stepper = lib.dWorldQuickStep if oc.solver == "quick" else lib.dWorldStep
        self.space = lib.dSimpleSpaceCreate(None)
        self.group = lib.dJointGroupCreate(0)
        n_sub = max(1, math.ceil(cfg.physics.timestep_s / oc.max_step_size_s - 1e-9))
        self._n_sub, self._h = n_sub, cfg.physics.timestep_s / n_sub
        # Gazebo: kp of two surfaces in series, kd summed, then ERP/CFM for the ODE step h.
        kp, kd = oc.contact_kp_n_m / 2.0, 2.0 * oc.contact_kd_n_s_m
        self._soft_erp = self._h * kp / (self._h * kp + kd)
        self._soft_cfm = 1.0 / (self._h * kp + kd)
        self._slope = cfg.ground.slope_deg != 0.0
        self.ground_q = ground_quat(cfg.ground.slope_deg) if self._slope else (0.0, 0.0, 0.0, 1.0)
        nx, ny, nz = quat_rotate(self.ground_q, (0.0, 0.0, 1.0))
        self.ground_geom = lib.dCreatePlane(self.space, nx, ny, nz, 0.0)
        norm = math.sqrt(nx * nx + ny * ny + nz * nz)
        self._ground_nl = (nx / norm, ny / norm, nz / norm)
        self._build_robot()
        self.obstacle_cfgs = cfg.obstacle_list
        self.obstacle_names = [obstacle_name(i) for i in range(len(self.obstacle_cfgs))]
        self.ob_bodies, self.ob_geoms = [], []
        for ob in self.obstacle_cfgs:
            body, geom = self._make_obstacle(ob)
            self.ob_bodies.append(body)
            self.ob_geoms.append(geom)
        self._build_pairs()
        self._omega = {s: 0.0 for s in SIDES}
        self._belt = {s: 0.0 for s in SIDES}
        self._push = (0.0, 0.0)
        self._n = 0  # contacts of the last ODE step
        self._moving_lugs = cfg.ode.track_model == "surface_motion"
        xs = self.geom.lug_positions_x()
        self._x1 = (max(xs) + self.geom.grouser_pitch_m / 2) if xs else 0.0
        if self._moving_lugs:
            self._move_lugs()

    # ----------------------------------------------------------------- construction
    def _body(self, mass_kg: float, inertia: tuple[float, float, float]):
        lib = self._ode
        body = lib.dBodyCreate(self.world)
        m = ode.Mass()
        lib.dMassSetParameters(ctypes.byref(m), mass_kg, 0.0, 0.0, 0.0, *inertia, 0.0, 0.0, 0.0)
        lib.dBodySetMass(body, ctypes.byref(m))
        return body

    def _attach(self, geom, pos, q=None) -> None:
        lib = self._ode
        lib.dGeomSetBody(geom, self.robot)
        lib.dGeomSetOffsetPosition(geom, *pos)
        if q is not None:
            lib.dGeomSetOffsetQuaternion(geom, _wxyz(q))

    def _build_robot(self) -> None:
        """One body, the URDF's collision shapes as geoms (module docstring)."""
        lib, g, rc = self._ode, self.geom, self.cfg.robot
        L, W, H = g.length_m, g.width_m, g.height_m
        m = rc.mass_kg
        self.robot = self._body(m, (m * (W * W + H * H) / 12, m * (L * L + H * H) / 12, m * (L * L + W * W) / 12))
        hz = g.com_height_m
        # geom -> (link name, kind, side, centre in the body frame)
        self._robot_geoms: list[tuple[int, str, int, str, tuple[float, float, float]]] = []
        self._lugs: dict[str, list[list]] = {}  # side -> its lugs
        # Per robot geom: its centre in the body frame and the half extents of a body-axes
        # box holding it (for `_candidates`; a lug's box holds it wherever the belt's travel,
        # within half a pitch of rest, and its taper put it).
        self._geom_offset: list[tuple[float, float, float]] = []
        self._geom_half: list[tuple[float, float, float]] = []
        ch_h = H - g.chassis_bottom_m
        geom = lib.dCreateBox(self.space, L, W, ch_h)
        self._attach(geom, (0.0, 0.0, g.chassis_bottom_m + ch_h / 2 - hz))
        self._robot_geoms.append((geom, "chassis", _CHASSIS, "", (0.0, 0.0, 0.0)))
        self._geom_offset.append((0.0, 0.0, g.chassis_bottom_m + ch_h / 2 - hz))
        self._geom_half.append((L / 2, W / 2, ch_h / 2))
        tp, r = g.plate_thickness_m, g.sprocket_radius_m
        about_x = (-math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))  # cylinder axis (z) onto y
        for side in SIDES:
            s = g.side_sign(side)
            y_c, y_lug = s * W / 4, s * (W / 2 - g.grouser_band_m / 2)
            link = f"{side}_belt"
            geom = lib.dCreateBox(self.space, L, W / 2, tp)
            self._attach(geom, (0.0, y_c, g.grouser_height_m + tp / 2 - hz))
            self._robot_geoms.append((geom, link, _BELT, side, (0.0, 0.0, 0.0)))
            self._geom_offset.append((0.0, y_c, g.grouser_height_m + tp / 2 - hz))
            self._geom_half.append((L / 2, W / 4, tp / 2))
            self._lugs[side] = []
            if g.grouser_height_m > 0:
                for x in g.lug_positions_x():
                    geom = lib.dCreateBox(self.space, g.grouser_thickness_m, g.grouser_band_m, g.grouser_height_m)
                    self._attach(geom, (x, y_lug, g.grouser_height_m / 2 - hz))
                    # [geom, x at rest, y, height in ODE, side]
                    self._lugs[side].append([geom, x, y_lug, g.grouser_height_m, side])
                    self._robot_geoms.append((geom, link, _BELT, side, (0.0, 0.0, 0.0)))
                    self._geom_offset.append((x, y_lug, g.grouser_height_m / 2 - hz))
                    self._geom_half.append(((g.grouser_thickness_m + g.grouser_pitch_m) / 2, g.grouser_band_m / 2,
                                            g.grouser_height_m / 2))
            for wheel, x in (("front_sprocket", L / 2), ("rear_idler", -L / 2)):
                centre = (x, y_c, g.grouser_height_m + r - hz)
                geom = lib.dCreateCylinder(self.space, r, W / 2)
                self._attach(geom, centre, about_x)
                self._robot_geoms.append((geom, f"{side}_{wheel}", _SPROCKET, side, centre))
                self._geom_offset.append(centre)
                self._geom_half.append((r, W / 4, r))

    def _make_obstacle(self, ob: ObstacleConfig):
        lib = self._ode
        body = self._body(ob.mass_kg, tuple(obstacle_inertia(ob)))
        if ob.shape == "sphere":
            geom = lib.dCreateSphere(self.space, ob.radius_m)
        elif ob.shape == "cylinder":
            geom = lib.dCreateCylinder(self.space, ob.radius_m, ob.length_m)
        else:
            geom = lib.dCreateBox(self.space, ob.length_m, ob.width_m, ob.height_m)
        lib.dGeomSetBody(geom, body)
        return body, geom

    def _build_pairs(self) -> None:
        """Every geom pair that may touch, with its bodies and its contact surface."""
        cfg, rc, oc = self.cfg, self.cfg.robot, self.cfg.ode
        combine = min if oc.friction_combination == "min" else (lambda a, b: a * b)
        mu_r, k = rc.friction, rc.lateral_friction_ratio
        ground = (cfg.ground.friction, cfg.ground.friction)
        # (g1, g2, body1, body2, name_a, link_a, name_b, kind, side, centre, mu, mu2, rolling)
        self._robot_pairs, self._other_pairs = [], []
        others = [(self.ground_geom, None, GROUND, ground, None)]
        others += [(geom, body, name, (ob.friction, ob.friction), i)
                   for i, (geom, body, name, ob) in enumerate(zip(self.ob_geoms, self.ob_bodies,
                                                                  self.obstacle_names, self.obstacle_cfgs))]
        for geom_b, body_b, name_b, (mu_b, mu2_b), ob_index in others:
            for geom_a, link, kind, side, centre in self._robot_geoms:
                # The belt's lateral ratio k acts against the ground only (as in the other engines).
                mu_a, mu2_a = (mu_r, k * mu_r) if kind == _BELT and ob_index is None else (mu_r, mu_r)
                self._robot_pairs.append((geom_a, geom_b, self.robot, body_b, ROBOT, link, name_b, kind, side,
                                          centre, combine(mu_a, mu_b), combine(mu2_a, mu2_b), 0.0, ob_index))
        for i, (geom, body, name, ob) in enumerate(zip(self.ob_geoms, self.ob_bodies, self.obstacle_names,
                                                       self.obstacle_cfgs)):
            mu = combine(ob.friction, cfg.ground.friction)
            self._other_pairs.append((geom, self.ground_geom, body, None, name, "base", GROUND, _CHASSIS, "",
                                      (0.0, 0.0, 0.0), mu, mu, ob.rolling_friction, None))
            for j in range(i + 1, len(self.ob_geoms)):
                mu = combine(ob.friction, self.obstacle_cfgs[j].friction)
                self._other_pairs.append((geom, self.ob_geoms[j], body, self.ob_bodies[j], name, "base",
                                          self.obstacle_names[j], _CHASSIS, "", (0.0, 0.0, 0.0), mu, mu, 0.0, None))
        # Robot pairs first (contacts() lists the robot's contacts, then the obstacles').
        self._pairs = self._robot_pairs + self._other_pairs
        cap = MAX_CONTACTS_PER_PAIR * len(self._pairs)
        self._buf = (ode.Contact * cap)()
        self._fb = (ode.JointFeedback * cap)()
        self._rows = np.frombuffer(self._buf, dtype=np.float64).reshape(cap, _COL["width"])
        self._modes = np.frombuffer(self._buf, dtype=np.int32).reshape(cap, 2 * _COL["width"])
        self._fb_rows = np.frombuffer(self._fb, dtype=np.float64).reshape(cap, 16)
        self._stride = ctypes.sizeof(ode.Contact)
        self._base = ctypes.addressof(self._buf)
        self._fb_base = ctypes.addressof(self._fb)
        self._geom_off = ode.Contact.geom.offset
        self._pair_of = np.zeros(cap, dtype=np.int64)
        self._robot_mode = ode.CONTACT_FDIR1 | ode.CONTACT_MOTION1
        if self.cfg.ode.track_model == "surface_motion":
            self._robot_mode |= ode.CONTACT_MOTIONN
        self._collide_list = [(k, p[0], p[1], p[13]) for k, p in enumerate(self._pairs)]
        self._pair_bodies = [(p[2], p[3]) for p in self._pairs]
        # Per pair as arrays, for the vectorised surface set-up.
        self._pair_kind = np.array([p[7] for p in self._pairs])
        self._pair_robot = np.array([p[4] == ROBOT for p in self._pairs])
        self._pair_left = np.array([p[8] == "left" for p in self._pairs])
        self._pair_centre = np.array([p[9] for p in self._pairs], dtype=float).reshape(-1, 3)
        self._pair_mu = np.array([p[10] for p in self._pairs])
        self._pair_mu2 = np.array([p[11] for p in self._pairs])
        self._pair_rho = np.array([p[12] for p in self._pairs])
        self._ob_radius = [ob.footprint_radius_m + ob.rest_height_m for ob in self.obstacle_cfgs]
        g = self.geom
        self._robot_radius = math.hypot(g.length_m / 2 + g.sprocket_radius_m, g.width_m / 2, g.height_m)
        # Every contact's surface but the belt motion (fdir1, motion1, motionN), per pair: the
        # first 15 doubles of a Contact (mode and padding, then the 14 surface doubles).
        n_pairs, n_surf = len(self._pairs), ode.Contact.geom.offset // 8
        surf = np.zeros((n_pairs, n_surf))
        surf[:, _COL["mu"]], surf[:, _COL["mu2"]] = self._pair_mu, self._pair_mu2
        surf[:, _COL["soft_erp"]], surf[:, _COL["soft_cfm"]] = self._soft_erp, self._soft_cfm
        surf[:, _COL["rho"]] = surf[:, _COL["rho2"]] = self._pair_rho
        mode = np.full(n_pairs, ode.CONTACT_APPROX1 | ode.CONTACT_MU2 | ode.CONTACT_SOFT_ERP | ode.CONTACT_SOFT_CFM,
                       dtype=np.int32)
        mode[self._pair_robot] |= self._robot_mode
        mode[self._pair_rho > 0] |= ode.CONTACT_ROLLING
        surf.view(np.int32)[:, _COL["mode_int32"]] = mode
        self._surf = surf
        self._surf_at = [surf[k].ctypes.data for k in range(n_pairs)]  # each pair's template, copied per contact
        self._surf_bytes = 8 * n_surf
        # The bodies' position and rotation, read in place (ODE keeps them in the body).
        lib = self._ode
        self._P = np.ctypeslib.as_array(lib.dBodyGetPosition(self.robot), shape=(3,))
        self._R12 = np.ctypeslib.as_array(lib.dBodyGetRotation(self.robot), shape=(12,))
        self._R = self._R12.reshape(3, 4)[:, :3]
        self._ob_P = [np.ctypeslib.as_array(lib.dBodyGetPosition(b), shape=(3,)) for b in self.ob_bodies]
        # Bounds for `_candidates`: robot geoms as body-axes boxes (centre, half extents) and
        # bounding spheres (lugs at full height), obstacles as bounding spheres.
        off = np.array(self._geom_offset, dtype=float).reshape(-1, 3)
        half = np.array(self._geom_half, dtype=float).reshape(-1, 3)
        geom_r = np.sqrt((half ** 2).sum(axis=1))
        self._ground_m = np.hstack([off, half])  # . (R^T n, -|R^T n|) = a geom's lowest point over the plane
        self._off = off
        ob_r = [ob.radius_m if ob.shape == "sphere"
                else math.hypot(ob.radius_m, ob.length_m / 2) if ob.shape == "cylinder"
                else math.sqrt(ob.length_m ** 2 + ob.width_m ** 2 + ob.height_m ** 2) / 2
                for ob in self.obstacle_cfgs]
        # |off - q|^2 < reach^2  <=>  (off, |off|^2 - reach^2) . (-2 q, 1) < -|q|^2
        self._ob_m = [np.hstack([off, ((off ** 2).sum(axis=1) - (geom_r + r_o + NEAR_MARGIN_M) ** 2)[:, None]])
                      for r_o in ob_r]
        self._n_geoms = len(self._robot_geoms)
        self._far = np.zeros(self._n_geoms, dtype=bool)
        self._other_idx = list(range(len(self._robot_pairs), len(self._pairs)))
        index = {rg[0]: j for j, rg in enumerate(self._robot_geoms)}
        self._lug_at = {index[lug[0]]: lug for lugs in self._lugs.values() for lug in lugs}  # geom index -> lug
        self._dirty: set[int] = set()  # lugs whose ODE geom is not yet where the belt's travel puts them
        self._mv = memoryview(self._buf).cast("B").cast("d")  # the contacts as doubles, for plain float math
        self._width = _COL["width"]
        self._pair_robot_l = self._pair_robot.tolist()
        self._pair_kind_l = self._pair_kind.tolist()
        self._pair_left_l = self._pair_left.tolist()

    def close(self) -> None:
        if getattr(self, "world", None) is not None:
            lib = self._ode
            lib.dJointGroupDestroy(self.group)
            lib.dSpaceDestroy(self.space)
            lib.dWorldDestroy(self.world)
            self.world = None

    def __enter__(self) -> "OdeWorld":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def attachments(self) -> list[tuple[str, str, bytes]]:
        return [("robot.urdf", "application/xml", self.urdf_text.encode())]

    # ----------------------------------------------------------------- placement
    def _set_pose(self, body, pos, q) -> None:
        lib = self._ode
        lib.dBodySetPosition(body, *pos)
        lib.dBodySetQuaternion(body, _wxyz(q))
        lib.dBodySetLinearVel(body, 0.0, 0.0, 0.0)
        lib.dBodySetAngularVel(body, 0.0, 0.0, 0.0)

    def place_robot(self, x_m: float, y_m: float, yaw_rad: float, bottom_z_m: float) -> None:
        """Put the robot level with its frame origin O at (x, y, bottom_z), at rest."""
        com, q = (x_m, y_m, bottom_z_m + self.geom.com_height_m), yaw_quat(yaw_rad)
        if self._slope:  # (x, y, bottom_z) and yaw in the ground's frame
            com, q = quat_rotate(self.ground_q, com), quat_mul(self.ground_q, q)
        self._set_pose(self.robot, com, q)
        self._belt = {s: 0.0 for s in SIDES}
        if self._moving_lugs:
            self._move_lugs()

    def place_obstacle(self, i: int, x_m: float, y_m: float, yaw_rad: float) -> None:
        """Obstacle i at rest on the ground over ground-frame (x, y), turned by yaw (a sphere unturned)."""
        ob = self.obstacle_cfgs[i]
        q = (0.0, 0.0, 0.0, 1.0) if ob.shape == "sphere" else yaw_quat(yaw_rad)
        if ob.shape == "cylinder":
            q = quat_mul(q, _CYL_Q)
        pos = (x_m, y_m, ob.rest_height_m)
        if self._slope:
            q, pos = quat_mul(self.ground_q, q), quat_rotate(self.ground_q, pos)
        self._set_pose(self.ob_bodies[i], pos, q)

    def hold_obstacle(self, i: int):
        """Fix obstacle i to the world where it is (a fixed joint; a handle for `release`)."""
        lib = self._ode
        joint = lib.dJointCreateFixed(self.world, None)
        lib.dJointAttach(joint, self.ob_bodies[i], None)
        lib.dJointSetFixed(joint)
        return joint

    def hold_robot_vertical(self):
        """Let the robot move only along world z (a slider joint; a handle for `release`)."""
        lib = self._ode
        joint = lib.dJointCreateSlider(self.world, None)
        lib.dJointAttach(joint, self.robot, None)
        lib.dJointSetSliderAxis(joint, 0.0, 0.0, 1.0)
        return joint

    def release(self, handle) -> None:
        self._ode.dJointDestroy(handle)

    # ----------------------------------------------------------------- actuation
    def set_tracks(self, c_left_rad_s: float, c_right_rad_s: float) -> None:
        """Sprocket commands (rad/s): the belt surfaces move backward at omega*r."""
        self._omega = {"left": c_left_rad_s, "right": c_right_rad_s}

    def push_robot(self, fx_n: float, fy_n: float) -> None:
        """A horizontal world-frame force at the robot's centre of mass from now on (validation)."""
        self._push = (fx_n, fy_n)

    def step(self) -> None:
        """One physics step (physics.timestep_s): `_n_sub` ODE steps, each with fresh contacts."""
        lib, h = self._ode, self._h
        r, p = self.cfg.robot.sprocket_radius_m, self.geom.grouser_pitch_m
        for _ in range(self._n_sub):
            lib.dJointGroupEmpty(self.group)
            self._collide()
            if self._push != (0.0, 0.0):
                lib.dBodyAddForce(self.robot, self._push[0], self._push[1], 0.0)
            self._stepper(self.world, h)
            for s in SIDES:  # the belt surface's travel, kept within half a pitch of rest
                b = self._belt[s] - self._omega[s] * r * h
                if b > p / 2 or b < -p / 2:
                    b -= math.copysign(p, b)
                self._belt[s] = b
            if self._moving_lugs:
                self._move_lugs()

    def _move_lugs(self) -> None:
        """Lugs at their rest x plus the belt's travel (`_sync_lug`), put in ODE only when
        a pair of theirs is collided (`_collide`)."""
        self._dirty = set(self._lug_at)

    def _sync_lug(self, j: int) -> None:
        """Put lug geom j at its rest x plus the belt's travel; the end lugs taper (height g at
        |x| <= X1 - w, 0 at X1 = n p + p/2, w = ode.lug_taper_m), so that putting the belt
        back by one pitch maps the set of lug shapes onto itself (as MuJoCo's)."""
        lib, g = self._ode, self.geom
        gh, hz = g.grouser_height_m, g.com_height_m
        w = min(self.cfg.ode.lug_taper_m, g.grouser_pitch_m)
        lug = self._lug_at[j]
        geom, x0, y, h_old, side = lug
        x = x0 + self._belt[side]
        h = max(gh * min(1.0, max(0.0, (self._x1 - abs(x)) / w)), 1e-6)
        if h != h_old:
            lib.dGeomBoxSetLengths(geom, g.grouser_thickness_m, g.grouser_band_m, h)
            lug[3] = h
        lib.dGeomSetOffsetPosition(geom, x, y, gh - h / 2 - hz)
        self._dirty.discard(j)

    def _candidates(self) -> list[int]:
        """The pairs that can touch, in `_pairs`' order: a robot geom and the ground when its
        box reaches within NEAR_MARGIN_M of the plane, a robot geom and an obstacle when
        their bounding spheres do (and the obstacle is near the robot), every other pair.
        The skipped pairs are apart, so dCollide would give them no contact."""
        r = self._R12.tolist()
        px, py, pz = self._P.tolist()
        nx, ny, nz = self._ground_nl
        bx, by, bz = nx * r[0] + ny * r[4] + nz * r[8], nx * r[1] + ny * r[5] + nz * r[9], nx * r[2] + ny * r[6] + nz * r[10]
        lowest = self._ground_m @ (bx, by, bz, -abs(bx), -abs(by), -abs(bz))
        masks = [lowest < NEAR_MARGIN_M - (nx * px + ny * py + nz * pz)]
        for i, op in enumerate(self._ob_P):
            ox, oy, oz = op.tolist()
            dx, dy, dz = ox - px, oy - py, oz - pz
            if dx * dx + dy * dy + dz * dz < (self._robot_radius + self._ob_radius[i]) ** 2:
                qx, qy, qz = dx * r[0] + dy * r[4] + dz * r[8], dx * r[1] + dy * r[5] + dz * r[9], dx * r[2] + dy * r[6] + dz * r[10]
                masks.append(self._ob_m[i] @ (-2 * qx, -2 * qy, -2 * qz, 1.0) < -(qx * qx + qy * qy + qz * qz))
            else:
                masks.append(self._far)
        return np.flatnonzero(np.concatenate(masks)).tolist() + self._other_idx

    def _collide(self) -> None:
        """Contact joints for this ODE step (module docstring): dCollide on every pair that
        can touch (`_candidates`), then every contact's surface set at once, then the joints."""
        lib = self._ode
        collide, stride, base, off = lib.dCollide, self._stride, self._base, self._geom_off
        n = 0
        pair_of = self._pair_of
        found = []  # (pair index, contacts)
        pairs, dirty, ng = self._pairs, self._dirty, self._n_geoms
        n_robot = len(self._robot_pairs)
        for k in self._candidates():
            if dirty and k < n_robot and k % ng in dirty:
                self._sync_lug(k % ng)
            pr = pairs[k]
            got = collide(pr[0], pr[1], MAX_CONTACTS_PER_PAIR, base + n * stride + off, stride)
            if got:
                found.append((k, got))
                n += got
        self._n = n
        if n == 0:
            return
        i = 0
        move, surf_at, size, robot_of = ctypes.memmove, self._surf_at, self._surf_bytes, self._pair_robot_l
        any_robot = False
        for k, got in found:
            pair_of[i:i + got] = k
            any_robot = any_robot or robot_of[k]
            for _ in range(got):
                move(base + i * stride, surf_at[k], size)
                i += 1
        if any_robot and not self._belt_motion(n, found):
            pk = pair_of[:n]
            self._belt_motion_np(self._rows[:n], pk, self._pair_robot[pk])
        create, attach, feedback = lib.dJointCreateContact, lib.dJointAttach, lib.dJointSetFeedback
        world, group, fb = self.world, self.group, self._fb_base
        i = 0
        bodies = self._pair_bodies
        for k, got in found:
            b1, b2 = bodies[k]
            for _ in range(got):
                joint = create(world, group, base + i * stride)
                attach(joint, b1, b2)
                feedback(joint, fb + i * 128)
                i += 1

    def _belt_motion(self, n: int, found: list[tuple[int, int]]) -> bool:
        """fdir1 = the belt's direction, motion1 = the belt surface's speed along it, for the
        robot's contacts (module docstring), in plain float math, each operation in
        `_belt_motion_np`'s order (numpy sums three terms as 0 + a + b + c). False, with
        nothing written, when a contact is on a sprocket or its normal is along the robot's
        y: those are left to `_belt_motion_np` (its matrix products are BLAS's)."""
        mv, width, kind_of = self._mv, self._width, self._pair_kind_l
        cn, cf, cm1, cmn = _COL["normal"], _COL["fdir1"], _COL["motion1"], _COL["motionN"]
        rl = self._R12.tolist()
        x0, x1, x2 = rl[0], rl[4], rl[8]
        y0, y1, y2 = rl[1], rl[5], rl[9]
        r = self.cfg.robot.sprocket_radius_m
        a_left, a_right = -(self._omega["left"] * r), -(self._omega["right"] * r)
        robot_of, left_of = self._pair_robot_l, self._pair_left_l
        out = []
        i = 0
        for k, got in found:
            robot, kind = robot_of[k], kind_of[k]
            if robot and kind == _SPROCKET:
                return False
            for _ in range(got):
                b = i * width
                if not robot:
                    out.append((b, 0.0, 0.0, 0.0, 0.0, 0.0))
                    i += 1
                    continue
                n0, n1, n2 = mv[b + cn], mv[b + cn + 1], mv[b + cn + 2]
                t0, t1, t2 = y1 * n2 - y2 * n1, y2 * n0 - y0 * n2, y0 * n1 - y1 * n0
                length = math.sqrt(0.0 + t0 * t0 + t1 * t1 + t2 * t2)
                if length < 1e-6:
                    return False
                t0, t1, t2 = t0 / length, t1 / length, t2 / length
                if kind == _CHASSIS:
                    u0 = u1 = u2 = 0.0
                else:
                    a = a_left if left_of[k] else a_right
                    u0, u1, u2 = a * x0, a * x1, a * x2
                out.append((b, t0, t1, t2, -(0.0 + u0 * t0 + u1 * t1 + u2 * t2),
                            -(0.0 + u0 * n0 + u1 * n1 + u2 * n2)))
                i += 1
        for b, t0, t1, t2, m1, mn in out:
            mv[b + cf], mv[b + cf + 1], mv[b + cf + 2] = t0, t1, t2
            mv[b + cm1], mv[b + cmn] = m1, mn
        return True

    def _belt_motion_np(self, rows, pk, robot) -> None:
        """`_belt_motion` for every contact with numpy (also sprockets and normals along y)."""
        R = self._R
        x_b, y_b = R[:, 0], R[:, 1]
        rp = self._P
        nrm = rows[:, _COL["normal"]:_COL["normal"] + 3]
        t = _cross(y_b, nrm)
        length = np.sqrt((t * t).sum(axis=1))
        flat = length < 1e-6  # normal along the robot's y: the robot's x in the contact plane
        if flat.any():
            xp = x_b - (nrm[flat] @ x_b)[:, None] * nrm[flat]
            t[flat] = xp
            length[flat] = np.linalg.norm(xp, axis=1)
        t /= np.maximum(length, 1e-12)[:, None]
        r = self.cfg.robot.sprocket_radius_m
        omega = np.where(self._pair_left[pk], self._omega["left"], self._omega["right"])
        kind = self._pair_kind[pk]
        u = -(omega * r)[:, None] * x_b[None, :]
        spr = kind == _SPROCKET
        if spr.any():
            centre = rp + self._pair_centre[pk[spr]] @ R.T
            pos = rows[spr, _COL["pos"]:_COL["pos"] + 3]
            u[spr] = omega[spr, None] * _cross(y_b, pos - centre)
        u[kind == _CHASSIS] = 0.0
        motion = -(u * t).sum(axis=1)
        rows[:, _COL["fdir1"]:_COL["fdir1"] + 3] = np.where(robot[:, None], t, 0.0)
        rows[:, _COL["motion1"]] = np.where(robot, motion, 0.0)
        # A lug's face moving towards (or away from) the other body: the normal part of u.
        rows[:, _COL["motionN"]] = np.where(robot, -(u * nrm).sum(axis=1), 0.0)

    # ----------------------------------------------------------------- named readers
    def _pose(self, body):
        lib = self._ode
        q = lib.dBodyGetQuaternion(body)
        return ode.vec3(lib.dBodyGetPosition(body)), (q[1], q[2], q[3], q[0])

    def _velocity(self, body):
        lib = self._ode
        return ode.vec3(lib.dBodyGetLinearVel(body)), ode.vec3(lib.dBodyGetAngularVel(body))

    def robot_com(self):
        """Centre of mass (robot-frame point (0, 0, H/2)) in the world, orientation (x, y, z, w)."""
        return self._pose(self.robot)

    def robot_velocity(self):
        return self._velocity(self.robot)

    def obstacle_pose(self, i: int):
        return self._pose(self.ob_bodies[i])

    def obstacle_velocity(self, i: int):
        return self._velocity(self.ob_bodies[i])

    def _raw(self, only_ground: bool) -> list[RawContact]:
        n = self._n
        if n == 0:
            return []
        rows, pk = self._rows[:n], self._pair_of[:n]
        nrm = rows[:, _COL["normal"]:_COL["normal"] + 3]
        f1 = self._fb_rows[:n, 0:3]
        fn = np.einsum("ij,ij->i", f1, nrm)
        t1 = rows[:, _COL["fdir1"]:_COL["fdir1"] + 3].copy()
        unset = ~self._pair_robot[pk]
        # ODE chose fdir1 itself: any unit vector of the contact plane (not needed for the
        # robot's ground contacts; the other rows do not change theirs)
        if not only_ground and unset.any():
            a = np.where(np.abs(nrm[unset, 0:1]) > 0.7, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
            t = a - np.einsum("ij,ij->i", a, nrm[unset])[:, None] * nrm[unset]
            t1[unset] = t / np.linalg.norm(t, axis=1)[:, None]
        t2 = _cross(nrm, t1)
        fr1 = np.einsum("ij,ij->i", f1, t1)
        fr2 = np.einsum("ij,ij->i", f1, t2)
        pos = rows[:, _COL["pos"]:_COL["pos"] + 3].tolist()
        depth = rows[:, _COL["depth"]].tolist()
        nrm_l, t1_l, t2_l = nrm.tolist(), t1.tolist(), t2.tolist()
        fn_l, fr1_l, fr2_l = fn.tolist(), fr1.tolist(), fr2.tolist()
        pairs = self._pairs
        out = []
        for i, k in enumerate(pk.tolist()):
            pr = pairs[k]
            if only_ground and (pr[4] != ROBOT or pr[6] != GROUND or fn_l[i] <= MIN_FORCE_N):
                continue
            out.append(RawContact(pr[4], pr[5], pr[6], "base", tuple(pos[i]), tuple(nrm_l[i]), -depth[i],
                                  fn_l[i], fr1_l[i], tuple(t1_l[i]), fr2_l[i], tuple(t2_l[i])))
        return out

    def contacts(self) -> list[RawContact]:
        """Every contact of the last ODE step: the robot's (ground, then obstacles), then
        each obstacle's with the ground and with the later obstacles."""
        return self._raw(only_ground=False)

    def ground_contacts(self) -> list[RawContact]:
        """The force-carrying robot–ground contacts, in `contacts()`'s order (``sense.contact_window``)."""
        return self._raw(only_ground=True)

    def belt_positions(self) -> dict[str, float]:
        """Belt travel since placement, within half a lug pitch of rest (the rigid belts of
        the surface-motion model do not move; this is the surface's phase)."""
        return dict(self._belt)

    def ground_points(self) -> list[tuple[tuple[float, float, float], float]]:
        """`ground_contacts` as (point, normal force) pairs (`record.sense.ground_pairs`)."""
        return [(c.position_on_b, c.normal_force_n) for c in self._raw(only_ground=True)]

    def to_world(self, p_ground):
        """A point given in the ground's frame, in the world (identity on level ground)."""
        return quat_rotate(self.ground_q, p_ground) if self._slope else tuple(p_ground)
