"""A small ctypes binding to the Open Dynamics Engine (Debian's libode8, ODE 0.16, double
precision): only what `record.ode_world` uses. No other module loads libode.

`load()` opens the library once, checks that it is the double-precision build (``dReal``
is ``c_double`` here) and declares the argument and result types of every function used.
Without the library it raises `RecordError` with a one-line message naming the Debian
package (`MISSING`).

Struct layouts are those of ``/usr/include/ode/contact.h`` and ``common.h`` of ODE 0.16
(``dSurfaceParameters`` has rho, rho2, rhoN since 0.13, which older bindings omit).
"""

from __future__ import annotations

import ctypes
from ctypes import POINTER, Structure, c_double, c_int, c_uint, c_void_p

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
            for name, _ in SurfaceParameters._fields_ if name != "mode"}
    cols.update(pos=(geom + ContactGeom.pos.offset) // 8, normal=(geom + ContactGeom.normal.offset) // 8,
                depth=(geom + ContactGeom.depth.offset) // 8, g1=(geom + ContactGeom.g1.offset) // 8,
                g2=(geom + ContactGeom.g2.offset) // 8, fdir1=Contact.fdir1.offset // 8,
                mode_int32=(surf + SurfaceParameters.mode.offset) // 4, width=ctypes.sizeof(Contact) // 8)
    return cols


def vec3(ptr) -> tuple[float, float, float]:
    return (ptr[0], ptr[1], ptr[2])
