"""A small ctypes binding to the Open Dynamics Engine (Debian's libode8, ODE 0.16, double
precision): only what `record.ode_world` uses. No other module loads libode.

It also loads climb's ODE step (record/ode_step.c, built by setup.py into
``climb.record._ode_step``; `load_step`, `StepWorld`), which runs an ODE step's contacts,
surfaces and solver in one call through the function addresses of this binding; without
it `load_step` raises `RecordError` with one line (`STEP_MISSING`).

`load()` opens the library once, checks that it is the double-precision build (``dReal``
is ``c_double`` here) and declares the argument and result types of every function used.
Without the library it raises `RecordError` with a one-line message naming the Debian
package (`MISSING`).

Struct layouts are those of ``/usr/include/ode/contact.h`` and ``common.h`` of ODE 0.16
(``dSurfaceParameters`` has rho, rho2, rhoN since 0.13, which older bindings omit).
"""

from __future__ import annotations

import ctypes
import importlib.util
import typing
from ctypes import POINTER, Structure, c_double, c_int, c_int32, c_int64, c_uint, c_void_p

from climb.engines import ODE_INSTALL_HINT, ODE_LIBRARY, ode_version
from climb.errors import RecordError

LIBRARY = ODE_LIBRARY
MISSING = f"physics.engine = \"ode\" needs the ODE library ({ODE_LIBRARY}): {ODE_INSTALL_HINT}"

dReal = c_double
dVector3 = dReal * 4

# Contact surface mode flags (ode/contact.h).
CONTACT_MU2 = 0x001
CONTACT_FDIR1 = 0x002
CONTACT_SOFT_ERP = 0x008
CONTACT_SOFT_CFM = 0x010
CONTACT_MOTION1 = 0x020
CONTACT_MOTIONN = 0x080
CONTACT_ROLLING = 0x400
CONTACT_APPROX1 = 0x7000


class SurfaceParameters(Structure):
    _fields_ = [("mode", c_int), ("mu", dReal), ("mu2", dReal), ("rho", dReal), ("rho2", dReal),
                ("rhoN", dReal), ("bounce", dReal), ("bounce_vel", dReal), ("soft_erp", dReal),
                ("soft_cfm", dReal), ("motion1", dReal), ("motion2", dReal), ("motionN", dReal),
                ("slip1", dReal), ("slip2", dReal)]


class ContactGeom(Structure):
    _fields_ = [("pos", dVector3), ("normal", dVector3), ("depth", dReal), ("g1", c_void_p),
                ("g2", c_void_p), ("side1", c_int), ("side2", c_int)]


class Contact(Structure):
    _fields_ = [("surface", SurfaceParameters), ("geom", ContactGeom), ("fdir1", dVector3)]


class JointFeedback(Structure):
    _fields_ = [("f1", dVector3), ("t1", dVector3), ("f2", dVector3), ("t2", dVector3)]


class Mass(Structure):
    _fields_ = [("mass", dReal), ("c", dVector3), ("I", dReal * 12)]


#: name -> (result type, argument types). Ids (world, space, body, geom, joint, group) are
#: opaque pointers (c_void_p).
_P = c_void_p
_D = dReal
_SIGNATURES: dict[str, tuple[object, list[object]]] = {
    "dInitODE2": (c_int, [c_uint]),
    "dCheckConfiguration": (c_int, [ctypes.c_char_p]),
    "dGetConfiguration": (ctypes.c_char_p, []),
    "dRandSetSeed": (None, [ctypes.c_ulong]),
    "dWorldCreate": (_P, []),
    "dWorldDestroy": (None, [_P]),
    "dWorldSetGravity": (None, [_P, _D, _D, _D]),
    "dWorldSetERP": (None, [_P, _D]),
    "dWorldSetCFM": (None, [_P, _D]),
    "dWorldSetQuickStepNumIterations": (None, [_P, c_int]),
    "dWorldSetQuickStepW": (None, [_P, _D]),
    "dWorldSetContactMaxCorrectingVel": (None, [_P, _D]),
    "dWorldSetContactSurfaceLayer": (None, [_P, _D]),
    "dWorldQuickStep": (c_int, [_P, _D]),
    "dWorldStep": (c_int, [_P, _D]),
    "dSimpleSpaceCreate": (_P, [_P]),
    "dSpaceDestroy": (None, [_P]),
    "dCollide": (c_int, [_P, _P, c_int, c_void_p, c_int]),
    "dJointGroupCreate": (_P, [c_int]),
    "dJointGroupDestroy": (None, [_P]),
    "dJointGroupEmpty": (None, [_P]),
    "dJointCreateContact": (_P, [_P, _P, c_void_p]),
    "dJointCreateFixed": (_P, [_P, _P]),
    "dJointSetFixed": (None, [_P]),
    "dJointCreateSlider": (_P, [_P, _P]),
    "dJointSetSliderAxis": (None, [_P, _D, _D, _D]),
    "dJointAttach": (None, [_P, _P, _P]),
    "dJointSetFeedback": (None, [_P, c_void_p]),
    "dJointDestroy": (None, [_P]),
    "dBodyCreate": (_P, [_P]),
    "dBodySetMass": (None, [_P, POINTER(Mass)]),
    "dMassSetParameters": (None, [POINTER(Mass), _D, _D, _D, _D, _D, _D, _D, _D, _D, _D]),
    "dBodySetPosition": (None, [_P, _D, _D, _D]),
    "dBodySetQuaternion": (None, [_P, POINTER(dReal)]),
    "dBodySetLinearVel": (None, [_P, _D, _D, _D]),
    "dBodySetAngularVel": (None, [_P, _D, _D, _D]),
    "dBodyGetPosition": (POINTER(dReal), [_P]),
    "dBodyGetQuaternion": (POINTER(dReal), [_P]),
    "dBodyGetRotation": (POINTER(dReal), [_P]),
    "dBodyGetLinearVel": (POINTER(dReal), [_P]),
    "dBodyGetAngularVel": (POINTER(dReal), [_P]),
    "dBodyAddForce": (None, [_P, _D, _D, _D]),
    "dCreatePlane": (_P, [_P, _D, _D, _D, _D]),
    "dCreateBox": (_P, [_P, _D, _D, _D]),
    "dCreateSphere": (_P, [_P, _D]),
    "dCreateCylinder": (_P, [_P, _D, _D]),
    "dGeomSetBody": (None, [_P, _P]),
    "dGeomSetOffsetPosition": (None, [_P, _D, _D, _D]),
    "dGeomBoxSetLengths": (None, [_P, _D, _D, _D]),
    "dGeomSetOffsetQuaternion": (None, [_P, POINTER(dReal)]),
    "dGeomGetPosition": (POINTER(dReal), [_P]),
}

_lib: ctypes.CDLL | None = None
_step_lib: ctypes.CDLL | None = None

STEP_MODULE = "climb.record._ode_step"
STEP_MISSING = ("physics.engine = \"ode\" needs climb's compiled ODE step (record/ode_step.c), which is not "
                "built: install a C compiler (`apt-get install -y gcc`), then reinstall climb (`make install`)")


def available() -> bool:
    """Whether libode.so.8 can be loaded (for skipping tests without it)."""
    try:
        load()
    except RecordError:
        return False
    return True


def load() -> ctypes.CDLL:
    """The initialised library with typed functions (see module docstring)."""
    global _lib
    if _lib is not None:
        return _lib
    try:
        lib = ctypes.CDLL(LIBRARY)
    except OSError as exc:
        raise RecordError(MISSING) from exc
    for name, (res, args) in _SIGNATURES.items():
        fn = getattr(lib, name)
        fn.restype = res
        fn.argtypes = args
    if lib.dInitODE2(0) != 1:  # pragma: no cover - a broken installation
        raise RecordError("ODE (libode.so.8) failed to initialise (dInitODE2)")
    if lib.dCheckConfiguration(b"ODE_double_precision") != 1:  # pragma: no cover
        raise RecordError(f"libode.so.8 is not the double-precision build ({lib.dGetConfiguration()!r}); "
                          "install Debian's libode8")
    _lib = lib
    return lib


def version() -> str:
    """ODE's version as Debian packaged it (`climb.engines.ode_version`; "0.16", the API
    this binding declares, when unknown)."""
    return ode_version() or "0.16"


def contact_columns() -> dict[str, int]:
    """Column of each `Contact` field in a float64 view of a `Contact` array (rows of
    sizeof(Contact) / 8 doubles): lets the world set and read all contacts at once with
    numpy (numpy cannot convert these nested ctypes structures itself)."""
    geom, surf = Contact.geom.offset, Contact.surface.offset
    cols = {name: (surf + getattr(SurfaceParameters, name).offset) // 8
            for name, *_ in SurfaceParameters._fields_ if name != "mode"}
    cols.update(pos=(geom + ContactGeom.pos.offset) // 8, normal=(geom + ContactGeom.normal.offset) // 8,
                depth=(geom + ContactGeom.depth.offset) // 8, g1=(geom + ContactGeom.g1.offset) // 8,
                g2=(geom + ContactGeom.g2.offset) // 8, fdir1=Contact.fdir1.offset // 8,
                mode_int32=(surf + SurfaceParameters.mode.offset) // 4, width=ctypes.sizeof(Contact) // 8)
    return cols


def vec3(ptr) -> tuple[float, float, float]:
    return (ptr[0], ptr[1], ptr[2])


# ------------------------------------------------------------------------ climb's ODE step
class StepApi(Structure):
    """The ODE functions record/ode_step.c calls (its ``OdeApi``): their addresses."""

    _fields_ = [(name, c_void_p) for name in (
        "joint_group_empty", "collide", "joint_create_contact", "joint_attach", "joint_set_feedback",
        "body_add_force", "stepper", "geom_set_offset_position", "geom_box_set_lengths")]


_VP, _I32, _D3 = c_void_p, c_int32, c_double * 3


class StepWorld(Structure):
    """record/ode_step.c's ``World``, field by field (comments there): the constants the
    world fills in once, pointers to its numpy arrays, and the step's state and outputs."""

    _fields_ = [("api", StepApi), ("world", _VP), ("group", _VP), ("robot", _VP), ("robot_pos", _VP),
                ("robot_rot", _VP), ("n_sub", _I32), ("n_pairs", _I32), ("n_robot_pairs", _I32), ("n_geoms", _I32),
                ("n_obstacles", _I32), ("n_lugs", _I32), ("h", c_double),
                ("pair_geom1", _VP), ("pair_geom2", _VP), ("pair_body1", _VP), ("pair_body2", _VP),
                ("pair_kind", _VP), ("pair_robot", _VP), ("pair_left", _VP), ("pair_ground", _VP), ("pair_centre", _VP),
                ("surface", _VP),
                ("surface_doubles", _I32), ("ground_normal", _D3), ("near_margin", c_double),
                ("ground_m", _VP), ("obstacle_pos", _VP), ("obstacle_reach2", _VP), ("obstacle_m", _VP),
                ("geom_lug", _VP), ("lug_geom", _VP), ("lug_x0", _VP), ("lug_y", _VP), ("lug_h", _VP),
                ("lug_left", _VP), ("lug_dirty", _VP), ("grouser_h", c_double), ("com_h", c_double),
                ("taper_w", c_double), ("lug_x1", c_double), ("lug_thickness", c_double), ("lug_band", c_double),
                ("moving_lugs", _I32), ("pushing", _I32), ("belt", c_double * 2), ("omega", c_double * 2),
                ("sprocket_r", c_double), ("pitch", c_double), ("push", c_double * 2),
                ("mm_rows_ok", _I32), ("mv_rows_ok", _I32), ("cull", _I32),
                ("contacts", _VP), ("feedback", _VP), ("pair_of", _VP), ("n_contacts", _I32), ("pending", _I32),
                ("candidate", _VP), ("flat", _VP)]


#: record/ode_step.c's functions: name -> (result type, argument types).
_STEP_SIGNATURES: dict[str, tuple[object, list[object]]] = {
    "climb_ode_steps": (c_int32, [POINTER(StepWorld), c_int32]),
    "climb_ode_collide": (c_int32, [POINTER(StepWorld)]),
    "climb_ode_advance": (None, [POINTER(StepWorld)]),
    "climb_ode_mm": (None, [c_void_p, c_void_p, c_void_p, c_int32]),
    "climb_ode_mv": (None, [c_void_p, c_void_p, c_void_p, c_int32]),
    "climb_ode_read": (c_int32, [POINTER(StepWorld), c_int32, c_double, c_void_p, c_void_p]),
    "climb_ode_layout": (c_int64, [c_int32]),
}


def step_path() -> str | None:
    """Where the compiled ODE step is (None when it was not built)."""
    spec = importlib.util.find_spec(STEP_MODULE)
    return spec.origin if spec is not None and spec.origin else None


def load_step() -> ctypes.CDLL:
    """record/ode_step.c, with typed functions and its struct layouts checked against this
    binding's (a stale build fails here, with one line, rather than in a step)."""
    global _step_lib
    if _step_lib is not None:
        return _step_lib
    path = step_path()
    if path is None:
        raise RecordError(STEP_MISSING)
    try:
        lib = ctypes.CDLL(path)
    except OSError as exc:
        raise RecordError(f"{STEP_MISSING} ({exc})") from exc
    for name, (res, args) in _STEP_SIGNATURES.items():
        fn = getattr(lib, name, None)
        if fn is None:
            raise RecordError(f"{path}: no {name} (a stale build): reinstall climb (`make install`)")
        fn.restype = res
        fn.argtypes = args
    expect = [ctypes.sizeof(Contact), Contact.geom.offset, Contact.fdir1.offset, ctypes.sizeof(JointFeedback),
              ctypes.sizeof(StepWorld), StepWorld.contacts.offset, StepWorld.flat.offset, ContactGeom.g1.offset]
    got = [lib.climb_ode_layout(i) for i in range(len(expect))]
    if got != expect:
        raise RecordError(f"{path}: its struct layouts {got} are not the binding's {expect} (a stale build): "
                          "reinstall climb (`make install`)")
    _step_lib = lib
    return lib


def address(fn) -> int:
    """A ctypes function's address (for `StepApi`)."""
    return typing.cast(int, ctypes.cast(fn, c_void_p).value)
