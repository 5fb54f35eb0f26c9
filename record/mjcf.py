"""The trial's world as MJCF (MuJoCo's model format), generated from the same
`RobotGeometry` and config as the URDF (record/urdf.py) and ODE's bodies, so every engine
simulates the same robot. Attached to MuJoCo recordings as ``robot.xml``; loads with
``mujoco.MjModel.from_xml_string``. Every modelling decision is explained in
docs/engines.md; in short:

- Bodies as in the URDF: ``chassis`` (free joint, all mass but belts and sprockets,
  inertia of the whole robot as a solid box), ``left_belt`` / ``right_belt`` on slide
  joints along x, each driven at -omega*r (see below) and teleported back one lug pitch by
  the world (record/mujoco_world.py), and four sprockets/idlers on hinge joints driven
  at omega. Each driven joint follows a target position that advances at the commanded
  speed, through a joint equality constraint solved with the contacts (as pybullet's
  velocity motors are constraints in its solver). MuJoCo's velocity actuators were tried
  first: a stiff one clips at the force limit and then chatters (it is only implicit while
  unclipped), a soft one lets the belts lag; both turned the robot far slower than
  pybullet (docs/engines.md). The equality constraints have no force limit
  (robot.max_track_force_n is pybullet's only). The body frame of ``chassis`` is the robot
  frame's point (0, 0, H/2), as the URDF's base inertial frame is in pybullet.
- Collisions only through explicit ``<contact><pair>`` elements (every geom has
  contype = conaffinity = 0). A pair carries its own friction, so MuJoCo's default rule
  (the maximum of the two geoms' coefficients) never applies: each pair gets the product
  of the two configured coefficients, Bullet's rule, so one config gives the same
  coefficients in both engines (robot contacts 0.85, sphere–ground 1.0 by default).
- Lateral/longitudinal anisotropy of the belts (robot.lateral_friction_ratio k): a
  pair's five coefficients are taken along its contact frame, and MuJoCo's contact frame
  is aligned with a geom only for capsule–plane contacts (the first tangent is the
  capsule's axis; box-, cylinder- and sphere–plane frames are fixed in the world, which
  would make the anisotropy turn with the world instead of the robot). So the belts
  touch the ground through capsules: one along y at the foot of each lug (friction
  k mu along its axis, mu across it) and two along x at the edges of each belt plate
  (mu along, k mu across). The lugs and plates are boxes for the sphere, which they
  touch isotropically (sphere–box frames are not aligned with the belt either): the one
  place where MuJoCo's model differs from pybullet's, whose per-link anisotropy also
  lowers the belt's lateral friction against the sphere.
- Obstacle rolling friction (``rolling_friction``, m, as Bullet's): condim 6 on the
  obstacle–ground pair when > 0 (torsional 0, as Bullet's spinningFriction 0).
- Obstacles (docs/scenarios.md; the paper's world is one sphere): every
  obstacle of ``cfg.obstacle_list`` is a free body named as in pybullet ("sphere" for the
  first, then "obstacle_1", ...) with one geom of that name (sphere, cylinder with its
  axis on the body's z, box), its exact inertia, a mocap holder and a weld for the
  settling; pairs with every robot geom the sphere may touch (robot.friction x its
  friction), with the ground and with every other obstacle (products of the
  coefficients, as Bullet). An inclined ground is the plane turned by `ground_quat`.
"""

from __future__ import annotations

from typing import cast
from xml.sax.saxutils import quoteattr

from climb.config import ObstacleConfig, TrialConfig
from climb.geometry import ground_quat
from climb.record.urdf import BELT_MASS_KG, SIDES, WHEEL_MASS_KG, RobotGeometry

CONE = {"pyramid": "pyramidal", "cone": "elliptic"}
SPROCKETS = ("front_sprocket", "rear_idler")


def _v(*xs: float) -> str:
    return " ".join(f"{x:.6g}" for x in xs)


class _Geoms:
    """Collects geoms by role while the bodies are written."""

    def __init__(self) -> None:
        self.ground_long: list[str] = []   # capsules along the track: (mu, k mu)
        self.ground_lat: list[str] = []    # capsules across the track: (k mu, mu)
        self.ground_iso: list[str] = []    # sprockets, chassis
        self.sphere: list[str] = []        # every robot geom the sphere may touch
        self.link: dict[str, str] = {}     # geom name -> link name (as pybullet's)


def world_mjcf(cfg: TrialConfig, geom: RobotGeometry | None = None) -> str:
    """MJCF text of ground + robot + obstacles + contact pairs + drive constraints for `cfg`
    (`geom`: the robot's geometry, when the world has built it)."""
    rc, mj, ph = cfg.robot, cfg.mujoco, cfg.physics
    g = geom if geom is not None else RobotGeometry.from_config(rc)
    L, W, H = g.length_m, g.width_m, g.height_m
    hz = g.com_height_m  # chassis body frame = robot frame point (0, 0, H/2)
    m = rc.mass_kg
    chassis_mass = m - 2 * BELT_MASS_KG - 4 * WHEEL_MASS_KG
    ixx, iyy, izz = m * (W * W + H * H) / 12, m * (L * L + H * H) / 12, m * (L * L + W * W) / 12
    ch_h = H - g.chassis_bottom_m
    geoms = _Geoms()
    out = [f'<mujoco model={quoteattr("climb_crawler_world")}>',
           '  <compiler angle="radian" autolimits="true"/>',
           f'  <option timestep="{ph.timestep_s:.10g}" gravity="0 0 -9.81" integrator="{mj.integrator}" '
           f'cone="{CONE[ph.friction_model]}" iterations="{ph.solver_iterations}" impratio="{mj.impratio:.6g}" '
           f'noslip_iterations="{mj.noslip_iterations}"/>',
           f'  <default><geom contype="0" conaffinity="0" condim="3"/>'
           f'<pair condim="3" solref="{mj.contact_timeconst_s:.6g} 1"/></default>',
           '  <worldbody>',
           _ground_geom(cfg),
           f'    <body name="chassis" pos="0 0 {hz + 1.0:.6g}">',
           '      <freejoint name="robot_free"/>',
           f'      <inertial pos="0 0 0" mass="{chassis_mass:.6f}" diaginertia="{_v(ixx, iyy, izz)}"/>',
           f'      <geom name="chassis" type="box" size="{_v(L / 2, W / 2, ch_h / 2)}" '
           f'pos="0 0 {g.chassis_bottom_m + ch_h / 2 - hz:.6g}" rgba="0.85 0.55 0.15 1"/>']
    geoms.ground_iso.append("chassis")
    geoms.sphere.append("chassis")
    geoms.link["chassis"] = "chassis"
    half_w = W / 2
    tp = g.plate_thickness_m
    for side in SIDES:
        s = g.side_sign(side)
        y_c = s * W / 4
        y_lug = s * (half_w - g.grouser_band_m / 2)
        plate_z = g.grouser_height_m + tp / 2 - hz
        link = f"{side}_belt"
        out += [f'      <body name="{link}" pos="0 0 0">',
                f'        <joint name="{link}_joint" type="slide" axis="1 0 0" armature="{mj.belt_armature_kg:.6g}"/>',
                f'        <inertial pos="0 {y_c:.6g} {plate_z:.6g}" mass="{BELT_MASS_KG}" diaginertia="1e-3 5e-3 5e-3"/>',
                f'        <geom name="{link}_plate" type="box" size="{_v(L / 2, W / 4, tp / 2)}" '
                f'pos="0 {y_c:.6g} {plate_z:.6g}" rgba="0.15 0.15 0.15 1"/>']
        geoms.sphere.append(f"{link}_plate")
        geoms.link[f"{link}_plate"] = link
        # The plate's two long edges meet the ground through capsules along x.
        rp = tp / 2
        for tag, y in (("inner", s * rp), ("outer", s * (half_w - rp))):
            name = f"{link}_edge_{tag}"
            out.append(f'        <geom name="{name}" type="capsule" size="{rp:.6g}" '
                       f'fromto="{_v(-(L / 2 - rp), y, plate_z, L / 2 - rp, y, plate_z)}" rgba="0.15 0.15 0.15 1"/>')
            geoms.ground_long.append(name)
            geoms.link[name] = link
        if g.grouser_height_m > 0:
            rl = min(g.grouser_thickness_m, g.grouser_height_m) / 2
            y_half = g.grouser_band_m / 2 - rl
            for i, x in enumerate(g.lug_positions_x()):
                name = f"{link}_lug{i}"
                out.append(f'        <geom name="{name}" type="box" '
                           f'size="{_v(g.grouser_thickness_m / 2, g.grouser_band_m / 2, g.grouser_height_m / 2)}" '
                           f'pos="{_v(x, y_lug, g.grouser_height_m / 2 - hz)}" rgba="0.35 0.35 0.4 1"/>')
                foot = f"{link}_lug{i}_foot"
                out.append(f'        <geom name="{foot}" type="capsule" size="{rl:.6g}" '
                           f'fromto="{_v(x, y_lug - y_half, rl - hz, x, y_lug + y_half, rl - hz)}" '
                           f'rgba="0.35 0.35 0.4 1"/>')
                geoms.sphere.append(name)
                geoms.ground_lat.append(foot)
                geoms.link[name] = geoms.link[foot] = link
        out.append('      </body>')
        r = g.sprocket_radius_m
        z_w = g.grouser_height_m + r - hz
        iw = WHEEL_MASS_KG * r * r / 2
        for wheel, x in zip(SPROCKETS, (L / 2, -L / 2)):
            link = f"{side}_{wheel}"
            out += [f'      <body name="{link}" pos="{_v(x, y_c, z_w)}">',
                    f'        <joint name="{link}_joint" type="hinge" axis="0 1 0"/>',
                    f'        <inertial pos="0 0 0" mass="{WHEEL_MASS_KG}" diaginertia="{_v(iw, iw, iw)}"/>',
                    f'        <geom name="{link}" type="cylinder" size="{_v(r, half_w / 2)}" '
                    f'euler="1.5707963267948966 0 0" rgba="0.15 0.15 0.15 1"/>',
                    '      </body>']
            geoms.ground_iso.append(link)
            geoms.sphere.append(link)
            geoms.link[link] = link
    out.append('    </body>')
    _scenario_bodies(cfg, out, geoms)
    out.append('  </contact>')
    out.append('  <equality>')
    for body in (*obstacle_body_names(cfg), "robot"):
        target = "chassis" if body == "robot" else body
        out.append(f'    <weld name="hold_{body}" body1="{target}" body2="{body}_holder" relpose="0 0 0 1 0 0 0" '
                   f'active="false" solref="{mj.contact_timeconst_s:.6g} 1"/>')
    # The drives: each belt/sprocket joint follows a target position that the world
    # advances at the commanded speed (a joint equality constraint, polycoef[0] = target).
    for joint in drive_joints():
        out.append(f'    <joint name="{joint}_drive" joint1="{joint}_joint" polycoef="0 0 0 0 0" '
                   f'solref="{mj.contact_timeconst_s:.6g} 1"/>')
    out.append('  </equality>')
    out.append('</mujoco>')
    return "\n".join(out) + "\n"


def obstacle_body_names(cfg: TrialConfig) -> list[str]:
    """Body (and geom) names of the obstacles, as pybullet names them (record/pybullet_world.py)."""
    return ["sphere" if i == 0 else f"obstacle_{i}" for i in range(len(cfg.obstacle_list))]


def _ground_geom(cfg: TrialConfig) -> str:
    if cfg.ground.slope_deg == 0.0:
        return '    <geom name="ground" type="plane" size="0 0 1" rgba="0.8 0.8 0.8 1"/>'
    x, y, z, w = ground_quat(cfg.ground.slope_deg)
    return (f'    <geom name="ground" type="plane" size="0 0 1" quat="{w:.17g} {x:.17g} {y:.17g} {z:.17g}" '
            'rgba="0.8 0.8 0.8 1"/>')


def _ground_pairs(out: list[str], geoms: "_Geoms", mu_g: float, k: float) -> None:
    for name in geoms.ground_long:
        out.append(f'    <pair geom1="{name}" geom2="ground" friction="{_v(mu_g, k * mu_g, 0, 0, 0)}"/>')
    for name in geoms.ground_lat:
        out.append(f'    <pair geom1="{name}" geom2="ground" friction="{_v(k * mu_g, mu_g, 0, 0, 0)}"/>')
    for name in geoms.ground_iso:
        out.append(f'    <pair geom1="{name}" geom2="ground" friction="{_v(mu_g, mu_g, 0, 0, 0)}"/>')


def _shape(ob: ObstacleConfig) -> str:
    if ob.shape == "sphere":
        return f'type="sphere" size="{ob.radius_m:.6g}"'
    if ob.shape == "cylinder":
        return f'type="cylinder" size="{_v(cast(float, ob.radius_m), cast(float, ob.length_m) / 2)}"'
    a, b, c = cast(tuple[float, float, float], (ob.length_m, ob.width_m, ob.height_m))
    return f'type="box" size="{_v(a / 2, b / 2, c / 2)}"'


def _scenario_bodies(cfg: TrialConfig, out: list[str], geoms: "_Geoms") -> None:
    """Obstacle bodies, holders, and every contact pair of a scenario (module docstring)."""
    from climb.record.bodies import obstacle_inertia

    rc = cfg.robot
    obstacles = cfg.obstacle_list
    names = obstacle_body_names(cfg)
    for name, ob in zip(names, obstacles):
        out += [f'    <body name="{name}" pos="0 0 {ob.rest_height_m:.6g}">',
                f'      <freejoint name="{name}_free"/>',
                f'      <inertial pos="0 0 0" mass="{ob.mass_kg:.6f}" diaginertia="{_v(*obstacle_inertia(ob))}"/>',
                f'      <geom name="{name}" {_shape(ob)} rgba="0.5 0.45 0.4 1"/>',
                '    </body>',
                f'    <body name="{name}_holder" mocap="true" pos="0 0 -1"/>']
    out += ['    <body name="robot_holder" mocap="true" pos="0 0 -1"/>', '  </worldbody>']
    mu_g = rc.friction * cfg.ground.friction
    out.append('  <contact>')
    _ground_pairs(out, geoms, mu_g, rc.lateral_friction_ratio)
    for name, ob in zip(names, obstacles):
        mu_s = rc.friction * ob.friction
        for robot_geom in geoms.sphere:
            out.append(f'    <pair geom1="{robot_geom}" geom2="{name}" friction="{_v(mu_s, mu_s, 0, 0, 0)}"/>')
    for i, (name, ob) in enumerate(zip(names, obstacles)):
        mu = ob.friction * cfg.ground.friction
        if ob.rolling_friction > 0:
            rf = ob.rolling_friction
            out.append(f'    <pair geom1="{name}" geom2="ground" condim="6" friction="{_v(mu, mu, 0, rf, rf)}"/>')
        else:
            out.append(f'    <pair geom1="{name}" geom2="ground" friction="{_v(mu, mu, 0, 0, 0)}"/>')
        for other, ob2 in zip(names[i + 1:], obstacles[i + 1:]):
            mu2 = ob.friction * ob2.friction
            out.append(f'    <pair geom1="{name}" geom2="{other}" friction="{_v(mu2, mu2, 0, 0, 0)}"/>')


def drive_joints() -> list[str]:
    """The driven joints (without the ``_joint`` suffix): belts, then sprockets/idlers."""
    return [f"{side}_belt" for side in SIDES] + [f"{side}_{w}" for side in SIDES for w in SPROCKETS]


def geom_links(cfg: TrialConfig, geom: RobotGeometry | None = None) -> dict[str, str]:
    """Geom name -> link name (as pybullet names the URDF's links) for the robot's geoms
    (`geom`: the robot's geometry, when the world has built it)."""
    # Regenerate the bookkeeping without the text (cheap; one call per world).
    rc = cfg.robot
    g = geom if geom is not None else RobotGeometry.from_config(rc)
    links = {"chassis": "chassis"}
    for side in SIDES:
        link = f"{side}_belt"
        links[f"{link}_plate"] = link
        links[f"{link}_edge_inner"] = links[f"{link}_edge_outer"] = link
        if g.grouser_height_m > 0:
            for i, _ in enumerate(g.lug_positions_x()):
                links[f"{link}_lug{i}"] = links[f"{link}_lug{i}_foot"] = link
        for wheel in SPROCKETS:
            links[f"{side}_{wheel}"] = f"{side}_{wheel}"
    return links
