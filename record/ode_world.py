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

Stepping: Python builds the world, then each physics step's ODE steps run in one call to
climb's compiled step (record/ode_step.c, through `ode.load_step`): dJointGroupEmpty, the
culling of pairs that cannot touch, dCollide on the others in pair order, each contact's
surface from its pair's template, the belt motion, the lugs moved to the belt's travel,
the contact joints with their feedback, the push, dWorldQuickStep (or dWorldStep) and the
belts' travel; the readers are one call too (`climb_ode_read`). The per-pair Python loop
it replaced (16d7abf: dozens of ctypes crossings per ODE step) was most of an ODE trial;
now the non-solver part of an ODE step is at most 2.5 µs and dWorldQuickStep's 17 µs
are nearly all of the physics (docs/engines.md). Every value handed to ODE or returned by a reader is
16d7abf's to the bit (the C follows that code's float operations in order, without fused
multiply-adds; `_belt_motion_np` stays as the numpy fallback for a machine whose BLAS
differs, `_numpy_rows_ok`), so every ODE recording is message-identical to 16d7abf's
(tests/record/test_ode_step.py; benchmarks/same_messages.py on the 54 paper trials).
C rather than numba (not a dependency: a large wheel and a JIT warm-up in every sweep
worker) or dSpaceCollide2 over small spaces (its callback is per near pair, in Python or
in C anyway, and it reports pairs in the space's order, so the contact order and the
results would change): a small C file built by setuptools with gcc, ODE's functions
handed over from the ctypes binding so that it builds without ODE.
"""

from __future__ import annotations

import ctypes
import functools
import math
from typing import Any, cast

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
#: whose dCollide would find nothing, are skipped (record/ode_step.c's `candidates`).
NEAR_MARGIN_M = 0.005
#: Robot geom kinds: what moves at a contact's surface.
_CHASSIS, _BELT, _SPROCKET = 0, 1, 2
_COL = ode.contact_columns()
#: One contact from its 12 fields as a tuple (no argument parsing: built per contact point).
_make_contact = functools.partial(tuple.__new__, RawContact)


def _cross(a, b):
    """Row-wise a x b of (n, 3) arrays (either may be one 3-vector)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)


def _wxyz(q) -> ctypes.Array:
    x, y, z, w = q
    return (ode.dReal * 4)(w, x, y, z)


#: The most rows of `_belt_motion_np`'s matrix products record/ode_step.c does itself
#: (at most its MAX_CHECKED_ROWS, 64): 4 sprockets x 4 contacts on the ground and one
#: obstacle; flat rows (a normal along the robot's y) did not occur in the paper's trials.
CHECK_ROWS = 32
_rows_ok: tuple[int, int] | None = None


def _numpy_rows_ok(step_lib) -> tuple[int, int]:
    """`rows_matching_numpy` of record/ode_step.c's products, once per process."""
    global _rows_ok
    if _rows_ok is None:
        _rows_ok = (rows_matching_numpy(step_lib.climb_ode_mm, "mm"), rows_matching_numpy(step_lib.climb_ode_mv, "mv"))
    return _rows_ok


def rows_matching_numpy(fn, which: str) -> int:
    """Up to how many rows (at most CHECK_ROWS) ``fn(a, r12, out, m)`` (record/ode_step.c's
    `climb_ode_mm` / `climb_ode_mv`, addresses of float64 arrays) gives numpy's ``A @ R.T``
    ("mm") / ``A @ R[:, 0]`` ("mv"), the two matrix products of `_belt_motion_np` (R the
    robot's rotation viewed in ODE's 3 x 4 matrix), bit for bit on this machine: numpy
    hands them to its BLAS, whose kernels (and their fused multiply-adds) depend on the CPU
    (on x86-64 with AVX2, formulas with fused multiply-adds, found by comparing candidates
    with numpy on millions of random inputs: record/ode_step.c). Random cases, at least 48
    rows per row count (about 5 ms); a step with more rows than this leaves its belt motion
    to numpy (`OdeWorld.step`)."""
    rng = np.random.default_rng(0)
    ok = 0
    for m in range(1, CHECK_ROWS + 1):
        for _ in range(max(4, 48 // m)):
            r12 = rng.uniform(-1.0, 1.0, 12)
            rot = r12.reshape(3, 4)[:, :3]
            a = rng.standard_normal((m, 3)) * 0.1
            ref = a @ rot.T if which == "mm" else a @ rot[:, 0]
            out = np.empty_like(ref)
            fn(a.ctypes.data, r12.ctypes.data, out.ctypes.data, m)
            if not (out.view(np.int64) == ref.view(np.int64)).all():
                return ok
        ok = m
    return ok


class OdeWorld(Engine):
    """Ground plane, crawler robot and loose obstacles in one ODE world (implements
    `record.engines.Engine`; module docstring)."""

    engine_name = "ode"

    def __init__(self, cfg: TrialConfig) -> None:
        self._ode = lib = ode.load()
        self._step_lib = ode.load_step()
        self.engine_version = ode.version()
        self.cfg = cfg
        self.geom = g = RobotGeometry.from_config(cfg.robot)
        if g.track_model != "belt":
            raise RecordError(f"robot.track_model = {g.track_model!r} is not modelled in ODE")
        self.urdf_text = robot_urdf(cfg.robot, g)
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
        self._moving_lugs = cfg.ode.track_model == "surface_motion"
        xs = self.geom.lug_positions_x()
        self._x1 = (max(xs) + self.geom.grouser_pitch_m / 2) if xs else 0.0
        self._build_step()

    # ----------------------------------------------------------------- construction
    def _body(self, mass_kg: float, inertia: tuple[float, ...]):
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
        # box holding it (for the culling; a lug's box holds it wherever the belt's travel,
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
        self._robot_pairs: list[tuple[Any, ...]] = []
        self._other_pairs: list[tuple[Any, ...]] = []
        others: list[tuple[Any, Any, str, tuple[float, float], int | None]] = [
            (self.ground_geom, None, GROUND, ground, None)]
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
        # ctypes arrays are buffers; numpy's stubs do not list them
        self._rows = np.frombuffer(self._buf, dtype=np.float64).reshape(cap, _COL["width"])  # type: ignore[call-overload]
        self._pair_of = np.zeros(cap, dtype=np.int64)  # each contact's pair
        self._robot_mode = ode.CONTACT_FDIR1 | ode.CONTACT_MOTION1
        if self.cfg.ode.track_model == "surface_motion":
            self._robot_mode |= ode.CONTACT_MOTIONN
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
        self._surf = surf  # each pair's template, copied per contact
        # The bodies' position and rotation, read in place (ODE keeps them in the body).
        lib = self._ode
        self._P = np.ctypeslib.as_array(lib.dBodyGetPosition(self.robot), shape=(3,))
        self._R12 = np.ctypeslib.as_array(lib.dBodyGetRotation(self.robot), shape=(12,))
        self._R = self._R12.reshape(3, 4)[:, :3]
        self._ob_P = [np.ctypeslib.as_array(lib.dBodyGetPosition(b), shape=(3,)) for b in self.ob_bodies]
        # Bounds for the culling (record/ode_step.c's `candidates`): robot geoms as body-axes
        # boxes (centre, half extents) and bounding spheres (lugs at full height), obstacles
        # as bounding spheres.
        off = np.array(self._geom_offset, dtype=float).reshape(-1, 3)
        half = np.array(self._geom_half, dtype=float).reshape(-1, 3)
        geom_r = np.sqrt((half ** 2).sum(axis=1))
        self._ground_m = np.hstack([off, half])  # . (R^T n, -|R^T n|) = a geom's lowest point over the plane
        ob_r = [cast(float, ob.radius_m) if ob.shape == "sphere"
                else math.hypot(cast(float, ob.radius_m), cast(float, ob.length_m) / 2)
                if ob.shape == "cylinder"
                else math.sqrt(cast(float, ob.length_m) ** 2 + cast(float, ob.width_m) ** 2
                               + cast(float, ob.height_m) ** 2) / 2
                for ob in self.obstacle_cfgs]
        # |off - q|^2 < reach^2  <=>  (off, |off|^2 - reach^2) . (-2 q, 1) < -|q|^2
        self._ob_m = [np.hstack([off, ((off ** 2).sum(axis=1) - (geom_r + r_o + NEAR_MARGIN_M) ** 2)[:, None]])
                      for r_o in ob_r]
        self._n_geoms = len(self._robot_geoms)

    def _build_step(self) -> None:
        """record/ode_step.c's ``World`` for this world (`ode.StepWorld`): the ODE functions'
        addresses, the pairs, bounds and lugs as arrays (kept alive in ``_keep``), and the
        state it steps: the belts' travel, the lugs' heights and which lugs are stale."""
        lib, g, cfg = self._ode, self.geom, self.cfg
        st = self._st = ode.StepWorld()
        for field, fn in (("joint_group_empty", lib.dJointGroupEmpty), ("collide", lib.dCollide),
                          ("joint_create_contact", lib.dJointCreateContact), ("joint_attach", lib.dJointAttach),
                          ("joint_set_feedback", lib.dJointSetFeedback), ("body_add_force", lib.dBodyAddForce),
                          ("stepper", self._stepper), ("geom_set_offset_position", lib.dGeomSetOffsetPosition),
                          ("geom_box_set_lengths", lib.dGeomBoxSetLengths)):
            setattr(st.api, field, ode.address(fn))
        keep: list = []

        def ptr(values, dtype=None) -> int:
            arr = ((ctypes.c_void_p * max(1, len(values)))(*values) if dtype is None
                   else np.ascontiguousarray(values, dtype=dtype))
            keep.append(arr)
            return (ctypes.addressof(cast(ctypes.Array, arr)) if dtype is None
                    else cast(np.ndarray, arr).ctypes.data)

        pairs, ng = self._pairs, self._n_geoms
        st.world, st.group, st.robot = self.world, self.group, self.robot
        st.robot_pos, st.robot_rot = self._P.ctypes.data, self._R12.ctypes.data
        st.n_sub, st.h = self._n_sub, self._h
        st.n_pairs, st.n_robot_pairs, st.n_geoms = len(pairs), len(self._robot_pairs), ng
        st.pair_geom1, st.pair_geom2 = ptr([p[0] for p in pairs]), ptr([p[1] for p in pairs])
        st.pair_body1, st.pair_body2 = ptr([p[2] for p in pairs]), ptr([p[3] for p in pairs])
        st.pair_kind = ptr(self._pair_kind, np.int32)
        st.pair_robot, st.pair_left = ptr(self._pair_robot, np.int32), ptr(self._pair_left, np.int32)
        st.pair_ground = ptr([p[4] == ROBOT and p[6] == GROUND for p in pairs], np.int32)
        st.pair_centre, st.surface = ptr(self._pair_centre, np.float64), ptr(self._surf, np.float64)
        st.surface_doubles = self._surf.shape[1]
        st.ground_normal[:] = self._ground_nl
        st.near_margin = NEAR_MARGIN_M
        st.ground_m = ptr(self._ground_m, np.float64)
        n_ob = st.n_obstacles = len(self.ob_bodies)
        st.obstacle_pos = ptr([p.ctypes.data for p in self._ob_P])
        st.obstacle_reach2 = ptr([(self._robot_radius + r) ** 2 for r in self._ob_radius], np.float64)
        st.obstacle_m = ptr(np.stack(self._ob_m) if n_ob else np.zeros((0, ng, 4)), np.float64)
        # the lugs, in geom order; geom -> lug index (-1: not a lug)
        index = {rg[0]: j for j, rg in enumerate(self._robot_geoms)}
        lugs = sorted((lug for side in SIDES for lug in self._lugs[side]), key=lambda lug: index[lug[0]])
        geom_lug = np.full(ng, -1, dtype=np.int32)
        for i, lug in enumerate(lugs):
            geom_lug[index[lug[0]]] = i
        st.n_lugs = len(lugs)
        st.geom_lug, st.lug_geom = ptr(geom_lug, np.int32), ptr([lug[0] for lug in lugs])
        st.lug_x0, st.lug_y = ptr([lug[1] for lug in lugs], np.float64), ptr([lug[2] for lug in lugs], np.float64)
        st.lug_left = ptr([lug[4] == "left" for lug in lugs], np.int32)
        self._lug_h = np.array([lug[3] for lug in lugs], dtype=np.float64)  # the heights ODE has
        self._lug_dirty = np.full(len(lugs), int(self._moving_lugs), dtype=np.uint8)
        st.lug_h, st.lug_dirty = self._lug_h.ctypes.data, self._lug_dirty.ctypes.data
        st.grouser_h, st.com_h = g.grouser_height_m, g.com_height_m
        st.taper_w, st.lug_x1 = min(cfg.ode.lug_taper_m, g.grouser_pitch_m), self._x1
        st.lug_thickness, st.lug_band = g.grouser_thickness_m, g.grouser_band_m
        st.moving_lugs = int(self._moving_lugs)
        st.sprocket_r, st.pitch = cfg.robot.sprocket_radius_m, g.grouser_pitch_m
        st.mm_rows_ok, st.mv_rows_ok = _numpy_rows_ok(self._step_lib)
        st.contacts, st.feedback = ctypes.addressof(self._buf), ctypes.addressof(self._fb)
        st.pair_of, st.cull = self._pair_of.ctypes.data, 1
        st.candidate, st.flat = ptr(np.zeros(len(pairs)), np.uint8), ptr(np.zeros(len(self._pair_of)), np.uint8)
        self._keep = keep
        self._st_p = ctypes.pointer(st)
        self._steps, self._advance = self._step_lib.climb_ode_steps, self._step_lib.climb_ode_advance
        # the readers' output: 16 doubles and the pair per contact (`climb_ode_read`)
        self._read_out = np.zeros((len(self._pair_of), 16))
        self._read_pair = np.zeros(len(self._pair_of), dtype=np.int64)
        self._read_args = (self._read_out.ctypes.data, self._read_pair.ctypes.data)
        self._read = self._step_lib.climb_ode_read
        self._heads = [(p[4], p[5], p[6], "base") for p in pairs]  # RawContact's names per pair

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
        self._st.belt[:] = (0.0, 0.0)
        self._lug_dirty[:] = int(self._moving_lugs)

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
        self._st.omega[:] = (c_left_rad_s, c_right_rad_s)

    def push_robot(self, fx_n: float, fy_n: float) -> None:
        """A horizontal world-frame force at the robot's centre of mass from now on (validation)."""
        self._st.push[:] = (fx_n, fy_n)
        self._st.pushing = int((fx_n, fy_n) != (0.0, 0.0))

    def step(self) -> None:
        """One physics step (physics.timestep_s): `_n_sub` ODE steps, each with fresh contacts,
        in one call to record/ode_step.c (`climb_ode_steps`: dJointGroupEmpty, dCollide on
        the pairs that can touch, the surfaces, the belt motion, the lugs, the contact joints,
        the push, the solver, the belts' travel). A step whose belt motion it leaves to numpy
        (more sprocket or flat rows than `_numpy_rows_ok` checked) is finished here."""
        steps, p, n = self._steps, self._st_p, self._n_sub
        done = steps(p, n)
        while done < n:
            k = self._st.n_contacts
            pk = self._pair_of[:k]
            self._belt_motion_np(self._rows[:k], pk, self._pair_robot[pk])
            self._advance(p)
            done += 1 + steps(p, n - done - 1)

    def _belt_motion_np(self, rows, pk, robot) -> None:
        """fdir1, motion1, motionN of every contact with numpy, as 16d7abf computed them when a
        contact was on a sprocket or had its normal along the robot's y (record/ode_step.c's
        `belt_motion` gives the same bits; this is its fallback and its test oracle)."""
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
        omega = np.where(self._pair_left[pk], self._st.omega[0], self._st.omega[1])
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

    def _read_rows(self, only_ground: bool) -> tuple[list[int], list[list[float]]]:
        """(pair, 16 values) per contact of the last ODE step (record/ode_step.c's
        `climb_ode_read`: position, normal, distance, normal force, the two friction forces
        and directions, with 16d7abf's numpy arithmetic to the bit)."""
        m = self._read(self._st_p, int(only_ground), MIN_FORCE_N, *self._read_args)
        return self._read_pair[:m].tolist(), self._read_out[:m].tolist()

    def _raw(self, only_ground: bool) -> list[RawContact]:
        make, heads = _make_contact, self._heads
        pairs, rows = self._read_rows(only_ground)
        return [make((*heads[k], (v[0], v[1], v[2]), (v[3], v[4], v[5]), v[6], v[7], v[8], (v[9], v[10], v[11]),
                      v[12], (v[13], v[14], v[15]))) for k, v in zip(pairs, rows)]

    def contacts(self) -> list[RawContact]:
        """Every contact of the last ODE step: the robot's (ground, then obstacles), then
        each obstacle's with the ground and with the later obstacles."""
        return self._raw(only_ground=False)

    def ground_contacts(self) -> list[RawContact]:
        """The force-carrying robot–ground contacts, in `contacts()`'s order (``sense.contact_window``)."""
        return self._raw(only_ground=True)

    def ground_points(self) -> list[tuple[tuple[float, float, float], float]]:
        """`ground_contacts` as (point on the ground, normal force) pairs, all sensing reads
        of them (`record.sense.observe`'s ``recent_ground``), without building contacts."""
        return [((v[0], v[1], v[2]), v[7]) for v in self._read_rows(True)[1]]

    def to_world(self, p_ground):
        """A point given in the ground's frame, in the world (identity on level ground)."""
        return quat_rotate(self.ground_q, p_ground) if self._slope else tuple(p_ground)
