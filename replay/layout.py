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
class ViewSpec:
    """One view: kind is "spatial3d", "timeseries" or "textlog"; origin an entity path."""

    kind: str
    name: str
    origin: str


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


def default_layout() -> Layout:
    """3D view (with the text log under it) beside a column of time-series panels."""
    left = Split("vertical", (ViewSpec("spatial3d", "3D", WORLD),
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
