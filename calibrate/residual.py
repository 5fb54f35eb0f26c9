"""The residual between a recorded and a simulated run (pure: arrays in, arrays out).

A run is a `Track`: the robot's centre (x, y) and heading and the sphere's centre (x, y)
at its control steps, and optionally whether the robot touches the sphere. Both runs are
put in their own robot frame at t = 0 (origin the robot's centre, x axis its heading then),
so a bag recorded in any world frame, and a simulation that settled a millimetre away,
compare from the same start. Both are resampled linearly (heading unwrapped) on a common
clock, every ``sample_dt_s`` from 0 to ``horizon_s`` (or the recording's end, if shorter);
a simulation shorter than that holds its last sample.

The residual is, per sample, the robot's position error (x, y), its heading error times
``heading_arm_m`` (the displacement it gives there), weighted by ``robot_weight``, and the
sphere's position error (x, y) weighted by ``sphere_weight``, each soft-capped as
``cap tanh(e / cap)``; with ``contact_weight_m`` > 0, a sample where one run has contact and
the other not adds that much. The objective is the root mean square over every component
of every recording (m). Why it is well posed for contact-rich, partly chaotic runs:
docs/calibration.md, "The residual".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from climb.calibrate.space import Objective


@dataclass(frozen=True)
class Track:
    """One run's poses at its control steps (world frame as recorded)."""

    t_s: np.ndarray
    robot_xy: np.ndarray
    """(n, 2): the robot's centre (m)."""
    robot_yaw: np.ndarray
    """(n,): its heading (rad)."""
    sphere_xy: np.ndarray
    """(n, 2): the sphere's centre (m)."""
    contact: np.ndarray | None = None
    """(n,) bool: the robot touches the sphere (None: not read)."""

    def __post_init__(self) -> None:
        n = len(self.t_s)
        if n < 1 or self.robot_xy.shape != (n, 2) or self.robot_yaw.shape != (n,) or self.sphere_xy.shape != (n, 2):
            raise ValueError("a Track needs n >= 1 samples of t, robot (x, y), heading and sphere (x, y)")

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    def in_start_frame(self) -> "Track":
        """The same run in the robot's frame at its first sample (origin its centre, x
        along its heading), time from 0, the heading unwrapped from 0."""
        c, s = math.cos(float(self.robot_yaw[0])), math.sin(float(self.robot_yaw[0]))
        rot = np.array([[c, s], [-s, c]])
        o = self.robot_xy[0]
        yaw = np.unwrap(self.robot_yaw)
        return Track(self.t_s - self.t_s[0], (self.robot_xy - o) @ rot.T, yaw - yaw[0],
                     (self.sphere_xy - o) @ rot.T, self.contact)


def clock(data: Track, objective: Objective) -> np.ndarray:
    """The common clock: every ``sample_dt_s`` from 0 to the horizon (or the data's end)."""
    end = min(objective.horizon_s, data.duration_s)
    n = int(math.floor(end / objective.sample_dt_s + 1e-9))
    return np.arange(n + 1) * objective.sample_dt_s


def resample(track: Track, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """(robot xy, heading, sphere xy, contact) of a start-frame track at `times` (linear;
    held at the ends; contact: the sample at or before)."""
    t = track.t_s
    rx = np.interp(times, t, track.robot_xy[:, 0])
    ry = np.interp(times, t, track.robot_xy[:, 1])
    yaw = np.interp(times, t, track.robot_yaw)
    sx = np.interp(times, t, track.sphere_xy[:, 0])
    sy = np.interp(times, t, track.sphere_xy[:, 1])
    contact = None
    if track.contact is not None:
        idx = np.clip(np.searchsorted(t, times + 1e-9, side="right") - 1, 0, len(t) - 1)
        contact = track.contact[idx]
    return np.stack([rx, ry], axis=1), yaw, np.stack([sx, sy], axis=1), contact


def residual_vector(data: Track, sim: Track, objective: Objective) -> np.ndarray:
    """The residual of one recording (module docstring): five components per sample
    (robot x, y, heading, sphere x, y), then the contact mismatches when weighted."""
    d, s = data.in_start_frame(), sim.in_start_frame()
    times = clock(d, objective)
    dr, dyaw, ds, dc = resample(d, times)
    sr, syaw, ss, sc = resample(s, times)
    cap, wr, ws = objective.cap_m, objective.robot_weight, objective.sphere_weight
    err = np.concatenate([wr * (sr - dr), wr * objective.heading_arm_m * (syaw - dyaw)[:, None],
                          ws * (ss - ds)], axis=1)
    out = cap * np.tanh(err / cap)
    parts = [out.ravel()]
    if objective.contact_weight_m > 0 and dc is not None and sc is not None:
        parts.append(objective.contact_weight_m * (dc != sc).astype(float))
    return np.concatenate(parts)


def rms_m(residuals: list[np.ndarray]) -> float:
    """The objective: root mean square of every component of every recording (m)."""
    r = np.concatenate(residuals) if residuals else np.zeros(0)
    return float(np.sqrt(np.mean(r * r))) if r.size else math.nan


def sse(residual: np.ndarray) -> tuple[float, int]:
    """(sum of squares, number of components) of one recording's residual (the bootstrap
    over recordings resamples these)."""
    return float(np.dot(residual, residual)), int(residual.size)
