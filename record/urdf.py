"""The crawler robot as a URDF, generated from `RobotConfig` (so other tools can load it).

Geometry (robot frame: origin O on the bottom plane under the centre of mass, x forward,
y left, z up; the bottom plane is the plane of the grouser tips, which rests on flat
ground):

- ``chassis`` (base link): a box L x W over the belts, from z = g + t_p to the top
  (g = grouser height, t_p = belt plate thickness). Carries all mass but the belts and
  sprockets; its inertial origin is the robot's centre of mass at (0, 0, H/2).
- ``left_belt`` / ``right_belt``: one per crawler, each W/2 wide, side by side over the
  whole width (no belly). A flat plate (the smooth track surface at z = g) plus plate-like
  lugs (grousers) of height g on the outer `grouser_band_m` of the crawler only, at
  `grouser_pitch_m`. Each belt sits on a prismatic joint along x; the recorder drives it
  at -omega*r (the track surface moves backward relative to the robot at the sprocket's
  surface speed) and resets it by exactly one pitch each time it has moved one pitch, so
  the lug pattern is periodic and the belt never runs away (the moving-belt model of the
  Gazebo continuous-track plugin).
- ``*_front_sprocket`` / ``*_rear_idler``: cylinders of the sprocket radius r at
  x = +-L/2, tangent to the belt surface, on revolute joints about y driven at omega, so
  the track wraps the ends with the right surface speed.
- ``left_belt_obstacle_twin`` / ``right_belt_obstacle_twin`` (and a twin per road wheel
  for track_model = "wheels"): the same collision shapes as the belt, on a fixed joint to
  it, half its mass, no visual. pybullet's anisotropic friction (the belt's lateral ratio
  k) is a property of a whole link, but k models the track against the ground only;
  against an obstacle the belt is isotropic (robot.friction x obstacle friction, as in
  MuJoCo). So the world (record/pybullet_world.py) lets the ground meet only the belt link
  (anisotropic) and obstacles only its twin (isotropic), by collision filter pairs, and
  reports the twin's contacts under the belt's name (`link_of`).
"""

from __future__ import annotations

from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

from climb.config import RobotConfig

BELT_PLATE_THICKNESS_M = 0.01
BELT_MASS_KG = 0.3
WHEEL_MASS_KG = 0.2
SIDES = ("left", "right")
#: Suffix of the link that carries a track link's collision shapes for obstacles (above).
OBSTACLE_TWIN_SUFFIX = "_obstacle_twin"


def link_of(name: str) -> str:
    """The link whose name a contact reports: a twin's contacts count as its track link's."""
    return name[:-len(OBSTACLE_TWIN_SUFFIX)] if name.endswith(OBSTACLE_TWIN_SUFFIX) else name


@dataclass(frozen=True)
class RobotGeometry:
    """Derived dimensions shared by the URDF, the world and the /scene shapes."""

    length_m: float
    width_m: float
    height_m: float
    grouser_height_m: float
    plate_thickness_m: float
    sprocket_radius_m: float
    grouser_band_m: float
    grouser_pitch_m: float
    grouser_thickness_m: float
    com_height_m: float
    track_model: str = "belt"
    road_wheels: int = 8

    @classmethod
    def from_config(cls, rc: RobotConfig) -> "RobotGeometry":
        return cls(rc.length_m, rc.width_m, rc.height_m, rc.grouser_height_m,
                   BELT_PLATE_THICKNESS_M, rc.sprocket_radius_m, rc.grouser_band_m,
                   rc.grouser_pitch_m, rc.grouser_thickness_m, rc.height_m / 2,
                   rc.track_model, rc.road_wheels)

    @property
    def chassis_bottom_m(self) -> float:
        if self.track_model == "wheels":
            return self.sprocket_radius_m  # the axle height: wheels below, chassis above
        return self.grouser_height_m + self.plate_thickness_m

    def road_wheel_positions_x(self) -> list[float]:
        """Wheel centres along x (track_model = "wheels"): the row spans the bottom's length."""
        r, n = self.sprocket_radius_m, self.road_wheels
        span = self.length_m - 2 * r
        return [-self.length_m / 2 + r + i * span / (n - 1) for i in range(n)]

    def lug_positions_x(self) -> list[float]:
        """Lug centres along x (belt at rest), within the bottom's length."""
        p, half = self.grouser_pitch_m, self.length_m / 2 - self.grouser_thickness_m / 2
        n = int(half // p)
        return [k * p for k in range(-n, n + 1)]

    def side_sign(self, side: str) -> float:
        return 1.0 if side == "left" else -1.0


def _box(size: tuple[float, float, float], xyz: tuple[float, float, float]) -> str:
    return (f'<collision><origin xyz="{xyz[0]:.6f} {xyz[1]:.6f} {xyz[2]:.6f}"/>'
            f'<geometry><box size="{size[0]:.6f} {size[1]:.6f} {size[2]:.6f}"/></geometry></collision>')


def _visual_box(size, xyz, material: str) -> str:
    return (f'<visual><origin xyz="{xyz[0]:.6f} {xyz[1]:.6f} {xyz[2]:.6f}"/>'
            f'<geometry><box size="{size[0]:.6f} {size[1]:.6f} {size[2]:.6f}"/></geometry>'
            f'<material name="{material}"/></visual>')


def _inertial(mass: float, xyz: tuple[float, float, float], ixx: float, iyy: float, izz: float) -> str:
    return (f'<inertial><origin xyz="{xyz[0]:.6f} {xyz[1]:.6f} {xyz[2]:.6f}"/><mass value="{mass:.6f}"/>'
            f'<inertia ixx="{ixx:.8f}" ixy="0" ixz="0" iyy="{iyy:.8f}" iyz="0" izz="{izz:.8f}"/></inertial>')


def robot_urdf(rc: RobotConfig, geom: RobotGeometry | None = None) -> str:
    """The robot's URDF text. Mass and inertia are explicit (URDF defaults are not the paper's).
    `geom`: ``RobotGeometry.from_config(rc)``, when the caller (a world) has built it."""
    g = geom if geom is not None else RobotGeometry.from_config(rc)
    L, W, H = g.length_m, g.width_m, g.height_m
    if g.track_model == "wheels":
        chassis_mass = rc.mass_kg - 2 * g.road_wheels * WHEEL_MASS_KG
    else:
        chassis_mass = rc.mass_kg - 2 * BELT_MASS_KG - 4 * WHEEL_MASS_KG
    # Inertia of the whole robot as a solid box L x W x H (the belts and wheels are light
    # and symmetric), so the rigid-body behaviour is that of the paper's 19.53 kg robot.
    m = rc.mass_kg
    ixx, iyy, izz = m * (W * W + H * H) / 12, m * (L * L + H * H) / 12, m * (L * L + W * W) / 12
    ch_h = H - g.chassis_bottom_m
    parts = ['<?xml version="1.0"?>', f'<robot name={quoteattr("climb_crawler")}>',
             '<material name="body"><color rgba="0.85 0.55 0.15 1"/></material>',
             '<material name="belt"><color rgba="0.15 0.15 0.15 1"/></material>',
             '<material name="grouser"><color rgba="0.35 0.35 0.4 1"/></material>',
             '<link name="chassis">',
             _inertial(chassis_mass, (0, 0, g.com_height_m), ixx, iyy, izz),
             _visual_box((L, W, ch_h), (0, 0, g.chassis_bottom_m + ch_h / 2), "body"),
             _box((L, W, ch_h), (0, 0, g.chassis_bottom_m + ch_h / 2)),
             '</link>']
    half_w = W / 2
    if g.track_model == "wheels":
        parts += _road_wheels(g, rc.max_track_force_n)
        parts.append('</robot>')
        return "\n".join(parts) + "\n"
    for side in SIDES:
        s = g.side_sign(side)
        y_c = s * W / 4
        y_lug = s * (half_w - g.grouser_band_m / 2)
        plate_z = g.grouser_height_m + g.plate_thickness_m / 2
        half_mass = _inertial(BELT_MASS_KG / 2, (0, y_c, plate_z), 0.5e-3, 2.5e-3, 2.5e-3)
        belt = [f'<link name="{side}_belt">', half_mass,
                _visual_box((L, half_w, g.plate_thickness_m), (0, y_c, plate_z), "belt")]
        collisions = [_box((L, half_w, g.plate_thickness_m), (0, y_c, plate_z))]
        if g.grouser_height_m > 0:
            for x in g.lug_positions_x():
                size = (g.grouser_thickness_m, g.grouser_band_m, g.grouser_height_m)
                xyz = (x, y_lug, g.grouser_height_m / 2)
                belt.append(_visual_box(size, xyz, "grouser"))
                collisions.append(_box(size, xyz))
        belt += collisions
        belt.append('</link>')
        parts += belt
        parts.append(f'<joint name="{side}_belt_joint" type="prismatic"><parent link="chassis"/>'
                     f'<child link="{side}_belt"/><origin xyz="0 0 0"/><axis xyz="1 0 0"/>'
                     f'<limit lower="-1" upper="1" effort="{rc.max_track_force_n}" velocity="10"/></joint>')
        parts += _obstacle_twin(f"{side}_belt", half_mass, collisions)
        r = g.sprocket_radius_m
        z_w = g.grouser_height_m + r
        for name, x in (("front_sprocket", L / 2), ("rear_idler", -L / 2)):
            link = f"{side}_{name}"
            iw = WHEEL_MASS_KG * r * r / 2
            parts += [f'<link name="{link}">',
                      _inertial(WHEEL_MASS_KG, (0, 0, 0), iw, iw, iw),
                      f'<visual><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="{r:.6f}" '
                      f'length="{half_w:.6f}"/></geometry><material name="belt"/></visual>',
                      f'<collision><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="{r:.6f}" '
                      f'length="{half_w:.6f}"/></geometry></collision>',
                      '</link>',
                      f'<joint name="{link}_joint" type="continuous"><parent link="chassis"/>'
                      f'<child link="{link}"/><origin xyz="{x:.6f} {y_c:.6f} {z_w:.6f}"/>'
                      f'<axis xyz="0 1 0"/><limit effort="{rc.max_track_force_n * r:.4f}" velocity="50"/></joint>']
    parts.append('</robot>')
    return "\n".join(parts) + "\n"


def _obstacle_twin(link: str, inertial: str, collisions: list[str]) -> list[str]:
    """The twin of a track link (module docstring): its collision shapes, fixed to it."""
    twin = link + OBSTACLE_TWIN_SUFFIX
    return [f'<link name="{twin}">', inertial, *collisions, '</link>',
            f'<joint name="{twin}_joint" type="fixed"><parent link="{link}"/><child link="{twin}"/>'
            '<origin xyz="0 0 0"/></joint>']


def _wheel_link(link: str, r: float, width: float, xyz: tuple[float, float, float], effort: float) -> list[str]:
    iw = WHEEL_MASS_KG * r * r / 4
    half_mass = _inertial(WHEEL_MASS_KG / 2, (0, 0, 0), iw, iw, iw)
    collision = (f'<collision><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="{r:.6f}" '
                 f'length="{width:.6f}"/></geometry></collision>')
    return [f'<link name="{link}">', half_mass,
            f'<visual><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="{r:.6f}" '
            f'length="{width:.6f}"/></geometry><material name="belt"/></visual>',
            collision,
            '</link>',
            f'<joint name="{link}_joint" type="continuous"><parent link="chassis"/>'
            f'<child link="{link}"/><origin xyz="{xyz[0]:.6f} {xyz[1]:.6f} {xyz[2]:.6f}"/>'
            f'<axis xyz="0 1 0"/><limit effort="{effort:.4f}" velocity="50"/></joint>',
            *_obstacle_twin(link, half_mass, [collision])]


def _road_wheels(g: RobotGeometry, max_force_n: float) -> list[str]:
    """track_model = "wheels": each crawler a row of wheels of the sprocket radius, their
    bottoms on the bottom plane, each W/2 wide; driven at omega (surface speed omega*r)."""
    out: list[str] = []
    r = g.sprocket_radius_m
    for side in SIDES:
        y = g.side_sign(side) * g.width_m / 4
        for i, x in enumerate(g.road_wheel_positions_x()):
            out += _wheel_link(f"{side}_road_wheel_{i}", r, g.width_m / 2, (x, y, r), max_force_n * r)
    return out
