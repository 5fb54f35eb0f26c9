"""Outcome of a trial from the recorded poses (and robot–obstacle contact forces) alone,
the same rule for every world (the paper's is one sphere on level ground).

Never reads the recorder's own opinion (`trial` metadata ``termination_reason`` /
``recorder_outcome``); `analyze.metrics` only compares against it afterwards.

Definitions (thresholds are the fields of `ClassifyConfig`; docs/analyze.md, "Outcome
classification", and docs/scenarios.md). Everything is first put in the ground's frame
(x uphill, z its normal; the world's on level ground): the robot's tilt is the angle
between its z axis and the ground's normal (covers roll and pitch), z_O the height of
the robot frame origin (on its bottom plane) above the ground, and each obstacle's centre
s = (s_x, s_y) is taken in the robot frame. An obstacle is *in the path* when at the first
sample it overlaps the band the robot sweeps driving straight (|s_y| <= W/2 + its
footprint radius; if none does, all count). It is *behind* when its front, s_x + e_x (e_x
its half-extent along the robot's x), is at least its rest height + ``rear_margin_m``
behind the rear edge -L/2 (for a sphere: s_x < -L/2 - ``rear_margin_m``).

- **tipped**: tilt > ``tip_angle_rad`` at some sample; t_outcome = the first such sample.
- **climbed**: every obstacle in the path behind, tilt < ``upright_tilt_rad`` and z_O <
  ``on_ground_z_m`` (back on the ground, upright), holding for ``hold_s`` or until the
  recording ends, *and* the robot not more than ``carried_back_m`` behind where it started
  (its origin's displacement along its start heading, at the start of that run).
  t_outcome = the first sample of that run. Whichever of climbed / tipped comes first wins.
- **carried_back**: not climbed or tipped, but such a run happened with the robot more than
  ``carried_back_m`` behind its start: the obstacle ends behind the robot only because the
  robot rode it backward (the paper's Fig. 1 slide; on a slope it rolls downhill with the
  robot on it). t_outcome = the first sample of the first such run.
- **slid**: none of these, in a recording that ended properly (a truncated one that shows
  none of them gets outcome None: undecided). ``failure_mode`` says how, judged on the
  *deciding obstacle* (`Outcome.obstacle`: of the path obstacles not behind at the end,
  the one carrying the most robot load over the final ``final_window_s``; ties: the
  first), from medians over that window (the names keep the sphere's wording):

  ===================  ====================================================================
  ``riding_sphere``    the obstacle still under the footprint (|s_x| <= L/2, |s_y| <= W/2)
                       and carrying weight (robot–obstacle normal force >= ``riding_load_n``)
                       or holding the robot up (z_O > ``raised_z_m``): high-centred
  ``sphere_ahead``     it is in front (s_x > L/2): the robot slid back off it
  ``slid_sideways``    it left by a side (|s_y| > W/2)
                       (ahead vs sideways at a front corner: the larger excess decides)
  ``stalled``          none of these, and the robot moved < ``stall_travel_m`` in the last
                       ``stall_window_s``
  ``other``            none of the above (e.g. the obstacle behind but the robot not level)
  ===================  ====================================================================

  t_outcome = when the failure was decided: for a failure that happened, the start of
  the final run of that condition (when the obstacle left by the side or the front for
  good; for ``stalled`` when the robot last was ``stall_travel_m`` from where it ended);
  for ``riding_sphere`` and ``other``, which only the end of the trial decides (the robot
  still on the obstacle at the time limit), the end of the recording (the start of the
  final run would be t = 0 for a robot that rode the sphere all along: a failure at the
  start, which it was not).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from climb import geometry
from climb.geometry import ground_quat

OUTCOMES = ("climbed", "carried_back", "slid", "tipped")
#: The status of a trial whose poses no physical world allows (`impossible`): no outcome,
#: in no rate, counted apart (as a timed-out trial is).
DIVERGED = "diverged"
#: Standard gravity (m/s^2), for the potential energy of `impossible`.
G_M_S2 = 9.80665
FAILURE_MODES = ("riding_sphere", "sphere_ahead", "slid_sideways", "stalled", "other")


@dataclass(frozen=True)
class ClassifyConfig:
    """Thresholds of the outcome classification (SI units in the names)."""

    tip_angle_rad: float = math.radians(60.0)
    """Tilt (robot z vs the ground's normal) beyond which the robot has tipped over. The
    paper's climbing postures stay below ~25 deg (side-tilt onto the other crawler)."""
    upright_tilt_rad: float = math.radians(10.0)
    """Tilt below which the robot counts as upright (level on flat ground)."""
    ground_z_m: float = 0.0
    """Height of the ground plane (along its normal, through the world origin)."""
    on_ground_z_m: float = 0.02
    """z_O - ground below this: the robot's bottom is on the ground."""
    rear_margin_m: float = 0.02
    """A sphere's centre must be this far behind the rear edge (-L/2) to count as behind
    (any obstacle: its front, this plus its rest height)."""
    hold_s: float = 0.25
    """The climbed condition must hold this long (or until the recording ends)."""
    riding_load_n: float = 20.0
    """Robot–obstacle normal force at or above which the obstacle carries the robot
    (~10 % of the paper robot's 192 N weight)."""
    raised_z_m: float = 0.02
    """z_O - ground above this with the obstacle under the footprint: high-centred."""
    final_window_s: float = 0.5
    """Failure modes are judged on the medians over the final window."""
    stall_window_s: float = 2.0
    """Window of the stalled test."""
    stall_travel_m: float = 0.02
    """Robot displacement (XY) below which it made no progress over `stall_window_s`."""
    robot_body: str = "robot"
    """Body name of the robot in /contacts."""
    sphere_body: str = "sphere"
    """Body name of the sphere (obstacle 0) in /contacts."""
    carried_back_m: float = 0.1
    """A robot more than this behind its start (along its start heading) has not climbed
    over, whatever lies behind it: it was carried back with the obstacle
    (``carried_back``). 0.1 m = the paper's sphere's diameter and the height of every
    obstacle of the study: conveying an obstacle under a robot that holds its ground moves
    the robot back less than that."""

    max_depth_m: float = 0.05
    """A body further below the ground than this is no trajectory of the world
    (`impossible`): the robot frame origin O (on its bottom plane), or an obstacle's
    centre more than its largest half-extent plus this. The ground is a rigid plane whose
    contacts give a few mm (the paper's robot sinks 0.7 mm into pybullet's and MuJoCo's)."""
    energy_margin_j: float = 20.0
    """The mechanical energy of robot and obstacles (kinetic from the poses' finite
    differences, plus potential) may rise over any stretch of time by at most what the
    belts can put in (`input_power_w`) times its length plus this margin; more is energy
    from nowhere (`impossible`). The 162 reference recordings of the paper's trials (three
    engines) come to 0 J beyond the bound; the largest rise of their energy at all is 8.6 J
    (the robot climbing onto the sphere)."""

    def __post_init__(self) -> None:
        for name in ("tip_angle_rad", "upright_tilt_rad", "on_ground_z_m", "hold_s",
                     "final_window_s", "stall_window_s", "stall_travel_m", "max_depth_m",
                     "energy_margin_j"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"ClassifyConfig.{name} = {v!r}: must be a number > 0")


@dataclass(frozen=True)
class Outcome:
    """The classification of one trial."""

    outcome: str | None
    """One of OUTCOMES, None when it cannot be decided."""
    failure_mode: str | None
    """One of FAILURE_MODES when outcome == "slid", else None."""
    t_outcome_s: float | None
    reason: str
    """One line: why this label (values that decided it)."""
    obstacle: str | None = None
    """Body name of the deciding obstacle when outcome == "slid", else None."""


@dataclass(frozen=True)
class ObstacleTrack:
    """One obstacle's samples (aligned with the robot's)."""

    body: str
    shape: str
    size_m: tuple[float, float, float]
    """Full extents in the body frame (a cylinder's axis = body z)."""
    xyz: np.ndarray
    q: np.ndarray
    final_load_n: float | None = None
    """Median robot–obstacle normal force over the final window (None: not recorded, then
    ``riding_sphere`` relies on z_O alone)."""

    @classmethod
    def sphere(cls, xyz: np.ndarray, radius_m: float, final_load_n: float | None = None,
               q: np.ndarray | None = None, body: str = "sphere") -> "ObstacleTrack":
        """A sphere's track (its orientation does not matter: identity if not given)."""
        if q is None:
            q = np.tile([0.0, 0.0, 0.0, 1.0], (len(xyz), 1))
        d = 2.0 * radius_m
        return cls(body, "sphere", (d, d, d), xyz, q, final_load_n)

    @property
    def rest_height_m(self) -> float:
        return self.size_m[2] / 2 if self.shape == "box" else self.size_m[0] / 2

    @property
    def footprint_radius_m(self) -> float:
        if self.shape == "sphere":
            return self.size_m[0] / 2
        if self.shape == "cylinder":
            return math.hypot(self.size_m[0] / 2, self.size_m[2] / 2)
        return math.hypot(self.size_m[0] / 2, self.size_m[1] / 2)


# ------------------------------------------------------------------- pose maths
# climb.geometry's quaternion functions, applied column-wise to (n, 4) / (n, 3) arrays: written
# for floats, numpy's elementwise operators carry them over to columns, which their float
# annotations cannot say (so typed Any here).
quat_conj: Any = geometry.quat_conj
quat_mul: Any = geometry.quat_mul
quat_rotate: Any = geometry.quat_rotate


def _cols(a: np.ndarray) -> tuple[np.ndarray, ...]:
    return tuple(a.T)


def quat_mul_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products a * b of quaternion rows (n, 4) = (x, y, z, w)."""
    return np.stack(quat_mul(_cols(a), _cols(b)), axis=1)


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (n, 3) by unit quaternions q (n, 4) = (x, y, z, w)."""
    return np.stack(np.broadcast_arrays(*quat_rotate(_cols(q), _cols(v))), axis=1)


def rotate_inverse(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (n, 3) by the inverse of unit quaternions q (n, 4) = (x, y, z, w)."""
    return np.stack(np.broadcast_arrays(*quat_rotate(quat_conj(_cols(q)), _cols(v))), axis=1)


def tilt_rad(q: np.ndarray) -> np.ndarray:
    """Angle (rad) between the body z axis and world z, for quaternions q (n, 4)."""
    zz = quat_rotate(_cols(q), (0.0, 0.0, 1.0))[2]
    return np.arccos(np.clip(zz, -1.0, 1.0))


def roll_pitch_rad(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Roll and pitch (rad), ZYX convention (`climb.geometry.quat_to_rpy`, column-wise)."""
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    return roll, pitch


def normalised(q: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(q, axis=1, keepdims=True)
    return q / np.where(n > 0, n, 1.0)


def half_extent_x(robot_q: np.ndarray, ob: ObstacleTrack) -> np.ndarray:
    """Half the obstacle's extent along the robot's x axis at each sample."""
    if ob.shape == "sphere":
        return np.full(len(robot_q), ob.size_m[0] / 2)
    rel = quat_mul_rows(np.asarray(quat_conj(_cols(robot_q))).T, normalised(ob.q))
    n = len(rel)
    cols = [rotate(rel, np.tile(np.eye(3)[k], (n, 1)))[:, 0] for k in range(3)]
    if ob.shape == "cylinder":
        ax = cols[2]
        return np.abs(ax) * ob.size_m[2] / 2 + ob.size_m[0] / 2 * np.sqrt(np.clip(1 - ax * ax, 0, 1))
    return sum(np.abs(cols[k]) * ob.size_m[k] / 2 for k in range(3))


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Inclusive (start, end) index pairs of the True runs of `mask`."""
    if not mask.any():
        return []
    m = np.concatenate([[False], mask, [False]]).astype(np.int8)
    d = np.diff(m)
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1) - 1
    return list(zip(starts.tolist(), ends.tolist()))


def _final_run_start(mask: np.ndarray) -> int | None:
    """Index where the run of True that reaches the last sample starts (None if last is False)."""
    if not len(mask) or not mask[-1]:
        return None
    false = np.flatnonzero(~mask)
    return int(false[-1] + 1) if len(false) else 0


def _in_ground_frame(slope_deg: float, robot_xyz: np.ndarray, q: np.ndarray,
                     obstacles: list[ObstacleTrack]) -> tuple[np.ndarray, np.ndarray, list[ObstacleTrack]]:
    """Robot and obstacle poses in the ground's frame (unchanged on level ground)."""
    if not slope_deg:
        return robot_xyz, q, obstacles
    g = np.tile(ground_quat(slope_deg), (len(q), 1))
    g_inv: np.ndarray = np.asarray(quat_conj(_cols(g))).T
    obstacles = [ObstacleTrack(o.body, o.shape, o.size_m, rotate_inverse(g, o.xyz),
                               quat_mul_rows(g_inv, normalised(o.q)), o.final_load_n) for o in obstacles]
    return rotate_inverse(g, robot_xyz), quat_mul_rows(g_inv, q), obstacles


# ------------------------------------------------------------------- plausibility
def input_power_w(omega_rad_s: float, sprocket_radius_m: float, max_track_force_n: float,
                  weight_n: float) -> float:
    """An upper bound (W) on the power the belts can put into the world: both belts at
    their force limit, plus friction as large as three times the total weight (the largest
    friction coefficient climb accepts), all at the commanded belt speed omega r."""
    return abs(omega_rad_s) * sprocket_radius_m * (2.0 * max_track_force_n + 3.0 * weight_n)


def energy_rise_j(t_s: np.ndarray, xyz: list[np.ndarray], masses_kg: list[float],
                  power_w: float) -> tuple[float, float, float]:
    """The largest rise of mechanical energy over any stretch of time beyond what
    `power_w` can put in over it: max over t1 <= t2 of E(t2) - E(t1) - P (t2 - t1), with
    E = sum m (g z + |v|^2 / 2) (world positions, v from central differences). Returns
    (that excess in J, t1, t2)."""
    n = len(t_s)
    e = np.zeros(n)
    dt = np.gradient(t_s) if n > 1 else np.ones(n)
    dt = np.where(dt > 0, dt, np.inf)
    for pos, m in zip(xyz, masses_kg):
        v = np.gradient(pos, axis=0) / dt[:, None] if n > 1 else np.zeros_like(pos)
        e += m * (G_M_S2 * pos[:, 2] + 0.5 * np.einsum("ij,ij->i", v, v))
    f = e - power_w * t_s
    low = np.minimum.accumulate(f)
    rise = f - low
    i2 = int(np.argmax(rise))
    i1 = int(np.argmin(f[: i2 + 1]))
    return float(rise[i2]), float(t_s[i1]), float(t_s[i2])


def impossible(t_s: np.ndarray, robot_xyz: np.ndarray, robot_q: np.ndarray,
               obstacles: list[ObstacleTrack], *, slope_deg: float = 0.0,
               robot_mass_kg: float | None = None, obstacle_masses_kg: list[float] | None = None,
               power_w: float | None = None, cfg: ClassifyConfig = ClassifyConfig()) -> str | None:
    """Why these poses are no trajectory of a physical world (one line), else None: a
    body far below the ground (`ClassifyConfig.max_depth_m`), non-finite poses, or (given
    the masses and the belts' power bound) energy rising faster than the belts can put it
    in (`ClassifyConfig.energy_margin_j`). Such a recording is a simulation that diverged:
    status `DIVERGED`, no outcome."""
    if not (np.isfinite(robot_xyz).all() and np.isfinite(robot_q).all()
            and all(np.isfinite(o.xyz).all() for o in obstacles)):
        return "a pose is not a finite number: the simulation diverged"
    rxyz, _q, ground_obs = _in_ground_frame(slope_deg, robot_xyz, normalised(robot_q), obstacles)
    bodies = [("the robot", -(rxyz[:, 2] - cfg.ground_z_m))]
    bodies += [(f"obstacle {o.body}", -(o.xyz[:, 2] - cfg.ground_z_m) - max(o.size_m) / 2)
               for o in ground_obs]
    for name, depth in bodies:
        below = depth > cfg.max_depth_m
        if below.any():
            i = int(np.argmax(below))
            return (f"{name} sinks more than {cfg.max_depth_m:g} m below the ground from t = "
                    f"{t_s[i]:.3f} s ({float(depth.max()):.3g} m at the deepest): the "
                    "simulation diverged")
    if robot_mass_kg is not None and obstacle_masses_kg is not None and power_w is not None:
        excess, t1, t2 = energy_rise_j(t_s, [robot_xyz] + [o.xyz for o in obstacles],
                                       [robot_mass_kg] + list(obstacle_masses_kg), power_w)
        if excess > cfg.energy_margin_j:
            return (f"the energy of robot and obstacles rises by {excess:.0f} J more than the "
                    f"belts can put in from t = {t1:.3f} to {t2:.3f} s (at most {power_w:.0f} "
                    "W): energy from nowhere, the simulation diverged")
    return None


# ------------------------------------------------------------------- classification
def classify(t_s: np.ndarray, robot_xyz: np.ndarray, robot_q: np.ndarray,
             obstacles: list[ObstacleTrack], *, length_m: float, width_m: float,
             complete: bool, slope_deg: float = 0.0,
             cfg: ClassifyConfig = ClassifyConfig()) -> Outcome:
    """Classify one trial (module docstring) from aligned samples (n rows; t in s, world
    positions in m, quaternions (x, y, z, w)); `slope_deg`: the ground's inclination.
    complete: the recording ended properly (a truncated one cannot be labelled slid or
    carried_back)."""
    n = len(t_s)
    if n < 2:
        return Outcome(None, None, None, f"only {n} pose sample(s): nothing to classify")
    if not obstacles:
        raise ValueError("classify: no obstacle tracks")
    rxyz, q, obstacles = _in_ground_frame(slope_deg, robot_xyz, normalised(robot_q), obstacles)
    half_l, half_w = length_m / 2, width_m / 2
    tilt = tilt_rad(q)
    z_o = rxyz[:, 2] - cfg.ground_z_m
    rel = [rotate_inverse(q, o.xyz - rxyz) for o in obstacles]
    in_path = [abs(r[0, 1]) <= half_w + o.footprint_radius_m for r, o in zip(rel, obstacles)]
    if not any(in_path):
        in_path = [True] * len(obstacles)
    behind = [r[:, 0] + (half_extent_x(q, o) - o.rest_height_m) < -half_l - cfg.rear_margin_m
              for r, o in zip(rel, obstacles)]
    all_behind = np.ones(n, dtype=bool)
    for behind_k, on in zip(behind, in_path):
        if on:
            all_behind &= behind_k

    t_tip = None
    tipped = tilt > cfg.tip_angle_rad
    if tipped.any():
        i = int(np.argmax(tipped))
        t_tip = (float(t_s[i]), f"tilt {math.degrees(tilt[i]):.1f} deg > "
                                f"{math.degrees(cfg.tip_angle_rad):.1f} deg at t = {t_s[i]:.3f} s")
    t_climb = t_carried = None
    cond = all_behind & (tilt < cfg.upright_tilt_rad) & (z_o < cfg.on_ground_z_m)
    n_path = sum(in_path)
    fwd0 = rotate(q[:1], np.array([[1.0, 0.0, 0.0]]))[0, :2]
    fwd0 = fwd0 / max(float(np.hypot(*fwd0)), 1e-12)
    progress = (rxyz[:, :2] - rxyz[0, :2]) @ fwd0
    for a, b in _runs(cond):
        if b == n - 1 or t_s[b] - t_s[a] >= cfg.hold_s - 1e-9:
            if progress[a] < -cfg.carried_back_m:
                if t_carried is None:
                    t_carried = (float(t_s[a]), f"all {n_path} obstacle(s) in the path behind the rear "
                                                f"at t = {t_s[a]:.3f} s, but the robot is "
                                                f"{-progress[a]:.3f} m behind its start: carried back")
                continue
            t_climb = (float(t_s[a]), f"all {n_path} obstacle(s) in the path behind the rear, robot "
                                      f"level on the ground {progress[a]:+.3f} m from its start "
                                      f"from t = {t_s[a]:.3f} s")
            break
    if t_tip and (not t_climb or t_tip[0] <= t_climb[0]):
        return Outcome("tipped", None, t_tip[0], t_tip[1])
    if t_climb:
        return Outcome("climbed", None, t_climb[0], t_climb[1])
    t_end = float(t_s[-1])
    if not complete:
        return Outcome(None, None, None, f"recording ends at t = {t_end:.3f} s (incomplete) "
                                         "before the robot climbed or tipped: undecided")
    if t_carried:
        return Outcome("carried_back", None, t_carried[0], t_carried[1])

    win = t_s >= t_end - cfg.final_window_s
    cands = [k for k in range(len(obstacles)) if in_path[k] and not behind[k][win].all()]
    if not cands:
        cands = [k for k in range(len(obstacles)) if in_path[k]]
    k = max(cands, key=lambda j: (obstacles[j].final_load_n or 0.0, -j))
    ob, r = obstacles[k], rel[k]
    sx, sy = r[:, 0], r[:, 1]
    fx, fy = float(np.median(sx[win])), float(np.median(sy[win]))
    fz = float(np.median(z_o[win]))
    where = f"{ob.body} ({ob.shape}) final (x, y) = ({fx:+.3f}, {fy:+.3f}) m, z_O = {fz:.3f} m"
    load_n = ob.final_load_n
    loaded = load_n is not None and load_n >= cfg.riding_load_n
    if abs(fx) <= half_l and abs(fy) <= half_w and (loaded or fz > cfg.raised_z_m):
        load = "n/a" if load_n is None else f"{load_n:.0f} N"
        return Outcome("slid", "riding_sphere", t_end,
                       f"{where}, load {load}: high-centred at the end (t = {t_end:.3f} s)", ob.body)
    ex_front, ex_side = fx - half_l, abs(fy) - half_w
    if ex_front > 0 and ex_front >= ex_side:
        return _slid("sphere_ahead", t_s, sx > half_l, f"{where}: obstacle in front", ob.body)
    if ex_side > 0:
        return _slid("slid_sideways", t_s, np.abs(sy) > half_w, f"{where}: obstacle beside", ob.body)
    d = np.hypot(rxyz[:, 0] - rxyz[-1, 0], rxyz[:, 1] - rxyz[-1, 1])
    recent = t_s >= t_end - cfg.stall_window_s
    if float(d[recent].max()) < cfg.stall_travel_m:
        return _slid("stalled", t_s, d < cfg.stall_travel_m,
                     f"{where}: robot moved < {cfg.stall_travel_m} m in the last "
                     f"{cfg.stall_window_s} s", ob.body)
    return Outcome("slid", "other", t_end, f"{where}: none of the failure patterns", ob.body)


def _slid(mode: str, t_s: np.ndarray, mask: np.ndarray, reason: str, body: str) -> Outcome:
    i = _final_run_start(mask)
    t = float(t_s[i]) if i is not None else float(t_s[-1])
    return Outcome("slid", mode, t, reason, body)
