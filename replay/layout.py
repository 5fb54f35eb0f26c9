"""Entity paths of a replay and the default layout, as plain values (no rerun here).

`rerun_io.build_blueprint(default_layout())` turns the layout into a rerun blueprint;
keeping the description pure lets tests check it without rerun or a viewer.

Entity tree (all 3D positions in metres, world frame unless under ``/world/robot``)::

    /world                         z up
    /world/ground                  /scene shapes in frame "world"
    /world/robot                   Transform3D per step (/tf world->robot)
    /world/robot/shapes/...        /scene shapes in frame "robot" (or the URDF's visuals)
    /world/robot/regions/d2        D2 outline on the robot's bottom (static)
    /world/robot/regions/d1        D1 = triangle P1 P4 P3 on the bottom, per step
    /world/robot/regions/p2        P2 on the bottom, coloured by region
    /world/sphere                  Transform3D per step (/tf world->sphere)
    /world/sphere/shapes/...       /scene shapes in frame "sphere"
    /world/contacts/points         every contact point, per step (variable length)
    /world/contacts/normal_force   normal-force arrows (m per N: ReplayOptions.force_scale_m_per_n)
    /world/support/p1|p2|p3        P1, P2, P3 (P2 coloured by region)
    /world/support/triangle        P1 P2 P3 outline
    /world/trajectory/robot|sphere paths of the robot origin O and the sphere centre (static)
    /plots/s/{s,zero}              S (rad) and its zero line
    /plots/theta/{theta_1,theta_2,theta_3}  (rad)
    /plots/p2/{x,y,d2_y_min,d2_y_max}       P2 in the robot frame (m), D2's y bounds
    /plots/tracks/{c_left,c_right}          sprocket commands (rad/s)
    /plots/motion/motion                    Fig. 7's motion number
    /log                           motion switches, /events, analysis, partial-file note
"""

from __future__ import annotations

from dataclasses import dataclass, field

TIMELINE = "sim_time"
"""The one timeline: simulation seconds (a rerun duration), t = 0 when the controller starts."""

WORLD = "/world"
GROUND = "/world/ground"
ROBOT = "/world/robot"
SPHERE = "/world/sphere"
REGION_D1 = "/world/robot/regions/d1"
REGION_D2 = "/world/robot/regions/d2"
REGION_P2 = "/world/robot/regions/p2"
CONTACT_POINTS = "/world/contacts/points"
CONTACT_FORCES = "/world/contacts/normal_force"
SUPPORT_P1 = "/world/support/p1"
SUPPORT_P2 = "/world/support/p2"
SUPPORT_P3 = "/world/support/p3"
SUPPORT_TRIANGLE = "/world/support/triangle"
TRAJECTORY = "/world/trajectory"
LOG = "/log"

PLOT_S = "/plots/s"
PLOT_THETA = "/plots/theta"
PLOT_P2 = "/plots/p2"
PLOT_TRACKS = "/plots/tracks"
PLOT_MOTION = "/plots/motion"

#: Time series entity -> legend label (units in the label).
SERIES: dict[str, str] = {
    f"{PLOT_S}/s": "S (rad)",
    f"{PLOT_S}/zero": "S = 0",
    f"{PLOT_THETA}/theta_1": "theta_1 (rad)",
    f"{PLOT_THETA}/theta_2": "theta_2 (rad)",
    f"{PLOT_THETA}/theta_3": "theta_3 (rad)",
    f"{PLOT_P2}/x": "x_P2 (m)",
    f"{PLOT_P2}/y": "y_P2 (m)",
    f"{PLOT_P2}/d2_y_min": "D2 y min = -W/2 (m)",
    f"{PLOT_P2}/d2_y_max": "D2 y max = -W/2 + b (m)",
    f"{PLOT_TRACKS}/c_left": "c_left (rad/s)",
    f"{PLOT_TRACKS}/c_right": "c_right (rad/s)",
    f"{PLOT_MOTION}/motion": "motion",
}


@dataclass(frozen=True)
class Camera:
    """Initial eye of the 3D view (world frame, m), orbiting `look_target_m`."""

    position_m: tuple[float, float, float]
    look_target_m: tuple[float, float, float]
    tracking_entity: str | None = None


@dataclass(frozen=True)
class ViewSpec:
    """One view: kind is "spatial3d", "timeseries" or "textlog"; origin an entity path."""

    kind: str
    name: str
    origin: str
    camera: Camera | None = None


@dataclass(frozen=True)
class Split:
    """A container: "horizontal" or "vertical", children with relative shares."""

    direction: str
    children: tuple["Split | ViewSpec", ...]
    shares: tuple[float, ...] = field(default=())


@dataclass(frozen=True)
class Layout:
    root: Split
    timeline: str = TIMELINE


#: Direction from the scene centre to the eye: behind, to the right, above (unit-free).
EYE_DIRECTION = (-0.6, -0.75, 0.5)
#: Closest the eye comes to the scene centre (m): the robot is 0.47 m long.
MIN_EYE_DISTANCE_M = 1.3


def camera_for(bounds_m: tuple[tuple[float, float, float], tuple[float, float, float]] | None) -> Camera:
    """An eye on the box `bounds_m` = (min xyz, max xyz) the robot travels through (world, m):
    looking at its centre from behind-right and above, far enough to see all of it."""
    lo, hi = bounds_m or ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    centre = tuple((a + b) / 2 for a, b in zip(lo, hi))
    extent = max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2])
    dist = max(MIN_EYE_DISTANCE_M, 1.1 * extent + 0.5)
    norm = sum(c * c for c in EYE_DIRECTION) ** 0.5
    eye = tuple(c + dist * d / norm for c, d in zip(centre, EYE_DIRECTION))
    return Camera(eye, centre)  # type: ignore[arg-type]


#: Eye distance (m) from the robot–sphere midpoint at the start: the 0.47 m robot and the
#: 0.1 m sphere fill the middle of the 3D view.
START_EYE_DISTANCE_M = 1.2


@dataclass(frozen=True)
class StartPose:
    """Where the trial starts (world, m): robot origin O, robot heading, sphere centre."""

    robot_origin_m: tuple[float, float, float]
    robot_yaw_rad: float
    sphere_center_m: tuple[float, float, float]


def camera_for_start(start: StartPose, follow: bool = True) -> Camera:
    """An eye on the robot and the sphere at t = 0, from behind-right and above in the
    robot's own heading (`EYE_DIRECTION` turned by the start yaw), `START_EYE_DISTANCE_M`
    from the midpoint of robot origin and sphere centre, so the tip onto the right crawler
    is seen without zooming. With `follow`, the eye tracks the robot entity as it moves."""
    import math

    o, c = start.robot_origin_m, start.sphere_center_m
    target = ((o[0] + c[0]) / 2, (o[1] + c[1]) / 2, (o[2] + c[2]) / 2)
    cy, sy = math.cos(start.robot_yaw_rad), math.sin(start.robot_yaw_rad)
    dx, dy, dz = EYE_DIRECTION
    d = (cy * dx - sy * dy, sy * dx + cy * dy, dz)
    norm = sum(v * v for v in d) ** 0.5
    eye = tuple(t + START_EYE_DISTANCE_M * v / norm for t, v in zip(target, d))
    return Camera(eye, target, ROBOT if follow else None)  # type: ignore[arg-type]


def default_layout(robot_bounds_m: tuple[tuple[float, float, float], tuple[float, float, float]]
                   | None = None, *, start: StartPose | None = None) -> Layout:
    """3D view (with the text log under it) beside a column of time-series panels.

    The 3D eye: on the robot and the sphere at the start, following the robot
    (`camera_for_start`) when `start` is known; else framing `robot_bounds_m` = (min xyz,
    max xyz) of the robot's recorded positions (world, m; see `camera_for`).
    """
    camera = camera_for_start(start) if start is not None else camera_for(robot_bounds_m)
    left = Split("vertical", (ViewSpec("spatial3d", "3D", WORLD, camera),
                              ViewSpec("textlog", "Log", LOG)), (4.0, 1.0))
    right = Split("vertical", (
        ViewSpec("timeseries", "S (Force-Angle stability)", PLOT_S),
        ViewSpec("timeseries", "theta_i", PLOT_THETA),
        ViewSpec("timeseries", "P2 in robot frame, D2 bounds", PLOT_P2),
        ViewSpec("timeseries", "Sprocket commands", PLOT_TRACKS),
        ViewSpec("timeseries", "Motion", PLOT_MOTION),
    ))
    return Layout(Split("horizontal", (left, right), (3.0, 2.0)))


def views(node: Split | ViewSpec) -> list[ViewSpec]:
    """Every view of a layout tree, depth first."""
    if isinstance(node, ViewSpec):
        return [node]
    out: list[ViewSpec] = []
    for child in node.children:
        out.extend(views(child))
    return out
