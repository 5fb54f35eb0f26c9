"""One trial's world, a control step at a time: the loop's roles, as dm_control's.

    physics  the engine's world (record/engines.py: `Engine`; one per trial)
    task     the scene (record/scene.py): the start (`settle`) and the end conditions
    sensor   record/sensor.py: the engine calls sensing needs -> `Reading` (Observation)
    episode  this module: owns the stepping; `start` reads t = 0, `advance(cmd)` applies a
             command for one control period (its physics steps, the contact window
             between them) and reads the next step; both check the end conditions.

Whoever drives an episode decides the commands: `record.runner` asks a strategy and
hands every step's `StepRecord` to the recorder; `climb.env` (Gymnasium) takes them from
an agent. Either way the world, sensing, end conditions and records are these.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from climb.config import TrialConfig
from climb.errors import RecordError
from climb.record.scene import EndConditions, StartPerturbation, settle
from climb.record.sensor import ObstacleState, Quat, Reading, Sensor, Vec3, Window
from climb.record.sense import RawContact
from climb.strategies.contract import Command, Observation

if TYPE_CHECKING:
    from climb.record.engines import Engine


def control_substeps(cfg: TrialConfig) -> int:
    """Physics steps per control step (the control period is substeps * timestep)."""
    n = round(1.0 / (cfg.control.rate_hz * cfg.physics.timestep_s))
    if n < 1:
        raise RecordError(f"control.rate_hz = {cfg.control.rate_hz} is faster than the physics "
                          f"(1 / physics.timestep_s = {1 / cfg.physics.timestep_s:.0f} Hz)")
    return n


@dataclass(frozen=True, slots=True)
class StepRecord:
    """One control step as the recorder writes it (record/recorder.py, record/messages_out.py):
    /contacts/window (when `window` holds steps), /tf, /robot/state, /sphere/state,
    /obstacles/state, /contacts, /stability, /command."""

    t_ns: int
    origin: Vec3
    """The robot frame's origin O (world, m)."""
    q: Quat
    lin: Vec3
    ang: Vec3
    states: list[ObstacleState]
    """Every obstacle's (body, shape, size_m, position, q, lin, ang), the sphere first."""
    contacts: list[RawContact]
    window: Window
    obs: Observation
    cmd: Command
    strategy: str
    """``control.strategy`` as configured (the /command message names it)."""
    slope_deg: float
    """``ground.slope_deg`` (the /obstacles/state message's ground frame)."""


class Episode:
    """One trial's world stepped a control step at a time (module docstring).

    Args:
        world: the trial's world (built from `cfg`; the caller closes it).
        cfg: the trial's config.
        keep_window: keep the contact window's contacts for /contacts/window (a caller that
            records nothing passes False: sensing then reads only (point, force) pairs).
    """

    def __init__(self, world: "Engine", cfg: TrialConfig, *, keep_window: bool = True) -> None:
        self.world, self.cfg = world, cfg
        self.n_sub = control_substeps(cfg)
        self.period_s = self.n_sub * cfg.physics.timestep_s
        self.period_ns = round(self.period_s * 1e9)
        #: The last control step: t = n_steps * period <= duration_s.
        self.n_steps = int(math.floor(cfg.duration_s / self.period_s + 1e-9))
        self.sensor = Sensor(world, cfg, keep_window=keep_window)
        self._end = EndConditions(cfg, self.period_s) if cfg.stop_early else None
        self._strategy, self._slope_deg = cfg.control.strategy, cfg.ground.slope_deg
        self.k = -1
        """The current control step (-1 before `start`)."""
        self.reading: Reading | None = None
        self.ended: str | None = None
        """The end condition that fired at the current step (None: go on)."""

    def settle(self, pert: StartPerturbation) -> None:
        """The scene's start: place, drop and settle (physics only, before t = 0)."""
        settle(self.world, self.cfg, pert)

    def start(self) -> Reading:
        """Read the world at t = 0 (after settling) and check the end conditions."""
        self.k = 0
        return self._read(0)

    @property
    def done(self) -> bool:
        """The current step is the last one of ``duration_s``."""
        return self.k >= self.n_steps

    @property
    def t_ns(self) -> int:
        return self.k * self.period_ns

    def advance(self, cmd: Command) -> Reading:
        """Apply `cmd` for one control period (its physics steps, sampling the contact
        window after each but the last), then read and check the next step."""
        world, sensor = self.world, self.sensor
        world.set_tracks(cmd.c_left_rad_s, cmd.c_right_rad_s)
        sensor.begin_period()
        t_ns, n_sub, period_ns = self.t_ns, self.n_sub, self.period_ns
        for i in range(n_sub):
            world.step()
            if i < n_sub - 1:
                sensor.sample(t_ns + (i + 1) * period_ns // n_sub)
        self.k += 1
        return self._read(self.k * period_ns)

    def _read(self, t_ns: int) -> Reading:
        r = self.reading = self.sensor.read(t_ns)
        if self._end is not None:
            self.ended = self._end.check(r.obs, r.q, r.states)
        return r

    def record(self, cmd: Command) -> StepRecord:
        """The current step with the command chosen for it, for the recorder."""
        r = self.reading
        assert r is not None, "Episode.record before start"
        return StepRecord(r.t_ns, r.obs.frame.origin, r.q, r.lin, r.ang, r.states, r.contacts,
                          r.window, r.obs, cmd, self._strategy, self._slope_deg)
