"""Static shapes of the 3D view: from the recorded /scene, or from the attached URDF (pure).

A `Shape` is one box, cylinder or ellipsoid in a named frame ("world", "robot" or
"sphere"): centre (m) and rotation (x, y, z, w) in that frame, full extents (m), RGBA
(0-255). Cylinders follow foxglove's convention: axis along local z, size x/y = diameters,
size z = length.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from climb.geometry import quat_mul, quat_rotate

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]

_IDENTITY: Quat = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Shape:
    frame: str
    group: str
    """The scene entity (or URDF link) it belongs to."""
    kind: str
    """"box", "cylinder" or "ellipsoid"."""
    center_m: Vec3
    rotation_xyzw: Quat
    size_m: Vec3
    rgba: tuple[int, int, int, int]


def _rgba(c: dict | None, default: tuple[int, int, int, int] = (180, 180, 180, 255)) -> tuple[int, int, int, int]:
    if not c:
        return default
    return tuple(max(0, min(255, int(round(float(c.get(k, 1.0)) * 255)))) for k in "rgba")  # type: ignore[return-value]


def _pose(p: dict | None) -> tuple[Vec3, Quat]:
    p = p or {}
    pos = p.get("position") or {}
    q = p.get("orientation") or {}
    return ((float(pos.get("x", 0.0)), float(pos.get("y", 0.0)), float(pos.get("z", 0.0))),
            (float(q.get("x", 0.0)), float(q.get("y", 0.0)), float(q.get("z", 0.0)),
             float(q.get("w", 1.0))))


def _size(s: dict | None) -> Vec3:
    s = s or {}
    return (float(s.get("x", 0.0)), float(s.get("y", 0.0)), float(s.get("z", 0.0)))


def scene_shapes(update: dict) -> list[Shape]:
    """Cubes, cylinders and spheres of a foxglove.SceneUpdate (other primitives ignored)."""
    out: list[Shape] = []
    for ent in update.get("entities") or []:
        frame = ent.get("frame_id") or "world"
        group = str(ent.get("id") or frame)
        for key, kind in (("cubes", "box"), ("cylinders", "cylinder"), ("spheres", "ellipsoid")):
            for prim in ent.get(key) or []:
                center, rot = _pose(prim.get("pose"))
                out.append(Shape(frame, group, kind, center, rot, _size(prim.get("size")),
                                 _rgba(prim.get("color"))))
    return out


# ------------------------------------------------------------------------ URDF
def rpy_to_quat(roll: float, pitch: float, yaw: float) -> Quat:
    """URDF rpy (fixed axes X, Y, Z) -> quaternion (x, y, z, w)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def _origin(el: ET.Element | None) -> tuple[Vec3, Quat]:
    if el is None:
        return (0.0, 0.0, 0.0), _IDENTITY
    xyz = [float(v) for v in (el.get("xyz") or "0 0 0").split()]
    rpy = [float(v) for v in (el.get("rpy") or "0 0 0").split()]
    return (xyz[0], xyz[1], xyz[2]), rpy_to_quat(*rpy)


def _compose(parent: tuple[Vec3, Quat], child: tuple[Vec3, Quat]) -> tuple[Vec3, Quat]:
    (pt, pq), (ct, cq) = parent, child
    r = quat_rotate(pq, ct)
    return (pt[0] + r[0], pt[1] + r[1], pt[2] + r[2]), quat_mul(pq, cq)


def urdf_shapes(urdf: bytes | str, frame: str = "robot") -> list[Shape]:
    """Visual boxes, cylinders and spheres of every link, posed at joint values 0.

    The root link's frame is taken as `frame`. Meshes are skipped. Returns [] for a
    document that is not a URDF.
    """
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError:
        return []
    materials: dict[str, tuple[int, int, int, int]] = {}
    for mat in root.findall("material"):
        col = mat.find("color")
        name = mat.get("name")
        if col is not None and name:
            materials[name] = _urdf_rgba(col.get("rgba"))
    parent_of: dict[str, tuple[str, tuple[Vec3, Quat]]] = {}
    for joint in root.findall("joint"):
        p, c = joint.find("parent"), joint.find("child")
        if p is not None and c is not None:
            parent_of[c.get("link", "")] = (p.get("link", ""), _origin(joint.find("origin")))

    def link_pose(name: str, depth: int = 0) -> tuple[Vec3, Quat]:
        if name not in parent_of or depth > 100:
            return (0.0, 0.0, 0.0), _IDENTITY
        parent, origin = parent_of[name]
        return _compose(link_pose(parent, depth + 1), origin)

    out: list[Shape] = []
    for link in root.findall("link"):
        name = link.get("name", "")
        pose = link_pose(name)
        for vis in link.findall("visual"):
            geom = vis.find("geometry")
            if geom is None:
                continue
            center, rot = _compose(pose, _origin(vis.find("origin")))
            rgba = (150, 150, 160, 255)
            material = vis.find("material")
            if material is not None:
                col = material.find("color")
                rgba = (_urdf_rgba(col.get("rgba")) if col is not None
                        else materials.get(material.get("name", ""), rgba))
            box, cyl, sph = geom.find("box"), geom.find("cylinder"), geom.find("sphere")
            if box is not None:
                sx, sy, sz = (float(v) for v in (box.get("size") or "0 0 0").split())
                out.append(Shape(frame, name, "box", center, rot, (sx, sy, sz), rgba))
            elif cyl is not None:
                r, length = float(cyl.get("radius", 0)), float(cyl.get("length", 0))
                out.append(Shape(frame, name, "cylinder", center, rot, (2 * r, 2 * r, length), rgba))
            elif sph is not None:
                r = float(sph.get("radius", 0))
                out.append(Shape(frame, name, "ellipsoid", center, rot, (2 * r, 2 * r, 2 * r), rgba))
    return out


def _urdf_rgba(text: str | None) -> tuple[int, int, int, int]:
    vals = [float(v) for v in (text or "0.6 0.6 0.6 1").split()] + [1.0] * 4
    return tuple(max(0, min(255, int(round(v * 255)))) for v in vals[:4])  # type: ignore[return-value]


def config_shapes(config: dict | None, *, robot: bool = True) -> list[Shape]:
    """Fallback when the file has no /scene: ground, sphere (and the robot's bounding box
    if `robot`) from the resolved config (TrialConfig defaults where missing)."""
    from climb.config import TrialConfig

    d = TrialConfig()
    r = (config or {}).get("robot") or {}
    s = (config or {}).get("sphere") or {}
    length = float(r.get("length_m", d.robot.length_m))
    width = float(r.get("width_m", d.robot.width_m))
    height = float(r.get("height_m", d.robot.height_m))
    radius = float(s.get("radius_m", d.sphere.radius_m))
    out = [Shape("world", "ground", "box", (0.0, 0.0, -0.005), _IDENTITY, (6.0, 6.0, 0.01),
                 (200, 200, 190, 255))]
    obstacles = (config or {}).get("obstacles") or []
    if not obstacles:
        out.append(Shape("sphere", "sphere", "ellipsoid", (0.0, 0.0, 0.0), _IDENTITY,
                         (2 * radius, 2 * radius, 2 * radius), (140, 110, 80, 255)))
    for i, ob in enumerate(obstacles):  # a scenario (docs/scenarios.md): frames as the recorder names them
        name = "sphere" if i == 0 else f"obstacle_{i}"
        shape = ob.get("shape", "sphere")
        try:
            if shape == "sphere":
                dd = 2 * float(ob["radius_m"])
                out.append(Shape(name, name, "ellipsoid", (0.0, 0.0, 0.0), _IDENTITY, (dd, dd, dd), (140, 110, 80, 255)))
            elif shape == "cylinder":
                dd = 2 * float(ob["radius_m"])
                out.append(Shape(name, name, "cylinder", (0.0, 0.0, 0.0), _IDENTITY,
                                 (dd, dd, float(ob["length_m"])), (140, 110, 80, 255)))
            else:
                out.append(Shape(name, name, "box", (0.0, 0.0, 0.0), _IDENTITY,
                                 (float(ob["length_m"]), float(ob["width_m"]), float(ob["height_m"])),
                                 (140, 110, 80, 255)))
        except (KeyError, TypeError, ValueError):
            continue
    if robot:
        out.append(Shape("robot", "robot", "box", (0.0, 0.0, height / 2), _IDENTITY,
                         (length, width, height), (230, 130, 30, 255)))
    return out
