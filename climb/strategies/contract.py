"""The strategy contract: what a climbing strategy sees (`Observation`), what it returns
(`Command`), the `Strategy` protocol and the check every returned command passes.

A strategy is a class. The recorder constructs it once per trial as ``Cls(config)``
(the fully resolved `climb.config.TrialConfig`) and calls ``step(obs) -> Command`` once
per control step (``control.rate_hz``), starting at t = 0::

    from climb.strategy import Command, Observation

    class Cautious:
        def __init__(self, config):
            self.v = config.control.omega_rad_s          # the configured v (rad/s)

        def step(self, obs: Observation) -> Command:
            if obs.s_rad is not None and obs.s_rad < 0:  # tipping onto the ground
                return Command(3, self.v, self.v, "S < 0: drive over")
            return Command(1, -self.v, 0.0, "pivot")

``Command(motion, c_left_rad_s, c_right_rad_s, reason)``: an integer motion label (the
paper's 1/2/3, 0 = fallback; any int is allowed and recorded), the left / right sprocket
angular velocities (rad/s, finite, at most ``control.omega_rad_s`` in magnitude) and a
one-line reason written to the recording's /events when the motion changes.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from climb.config.sections import CRAWLER_MEAN
from climb.errors import StrategyError
from climb.geometry import RobotFrame, Vec2, Vec3

__all__ = ["Command", "Observation", "RobotFrame", "Strategy", "check_command", "exception_line"]


# ----------------------------------------------------------------- the contract
@dataclass(frozen=True, slots=True)
class Command:
    """What a strategy returns: the motion label (the paper's 1/2/3, 0 = fallback; any int
    is recorded), the left / right sprocket angular velocities (rad/s) and a one-line
    reason (written to /events when the motion changes)."""

    motion: int
    c_left_rad_s: float
    c_right_rad_s: float
    reason: str


@dataclass(frozen=True, slots=True)
class Observation:
    """What the controller may read at one control step (world frame unless ``_robot``)."""

    t_s: float
    frame: RobotFrame
    com: Vec3
    p1: Vec3 | None
    p2: Vec3 | None
    p3: Vec3 | None
    p1_robot: Vec2 | None
    p2_robot: Vec2 | None
    p3_robot: Vec2 | None
    p_robot: Vec2 | None
    s_rad: float | None
    theta_rad: tuple[float, ...]
    in_d2: bool
    in_d1: bool
    tilt_rad: float
    sphere_robot: Vec3
    """Sphere centre in the robot frame."""
    sphere_contact: bool
    ground_points: str = CRAWLER_MEAN
    """The rule that chose P1 and P3 (``sense.ground_points``, one of `GROUND_POINTS`)."""
    support_case: str | None = None
    """support_hull only: ``hull_vertex`` | ``inside_ground_hull`` | ``line_support`` |
    ``no_ground_contact`` | ``no_sphere_contact`` (`climb.geometry.support_hull_neighbours`)."""
    p2_body: str | None = None
    """The obstacle P2 comes from (the most-loaded one), None without obstacle contact."""
    obstacle_loads_n: tuple[tuple[str, float], ...] = ()
    """(obstacle, total robot–obstacle normal force) for each obstacle touching the robot."""
    left_on_ground: bool = False
    """A force-carrying ground contact at robot-frame y >= 0 (left crawler side)."""
    right_on_ground: bool = False
    """A force-carrying ground contact at robot-frame y < 0 (right crawler side)."""

    @property
    def in_d1_d2(self) -> bool:
        return self.in_d1 and self.in_d2

    def missing(self) -> list[str]:
        return [n for n, v in (("P1", self.p1), ("P2", self.p2), ("P3", self.p3)) if v is None]


@runtime_checkable
class Strategy(Protocol):
    """What the recorder needs of a strategy class's instances."""

    def step(self, obs: Observation) -> Command: ...


def exception_line(exc: BaseException) -> str:
    tb = inspect.trace()[-1] if inspect.trace() else None
    where = f" at {Path(tb.filename).name}:{tb.lineno}" if tb else ""
    text = str(exc).splitlines()[0] if str(exc) else ""
    return f"{type(exc).__name__}: {text}{where}" if text else f"{type(exc).__name__}{where}"


def check_command(cmd: Any, name: str, t_s: float, limit_rad_s: float) -> Command:
    """The command a step returned, checked: a `Command` (or an object with its four
    fields) with an int motion, finite speeds within +-`limit_rad_s` (with 1e-9 relative
    slack) and a str reason. Raises a one-line `StrategyError` naming the strategy."""
    if (type(cmd) is Command and type(cmd.motion) is int and type(cmd.reason) is str
            and type(cmd.c_left_rad_s) is float and type(cmd.c_right_rad_s) is float
            and abs(cmd.c_left_rad_s) <= limit_rad_s and abs(cmd.c_right_rad_s) <= limit_rad_s):
        return cmd  # the common case, every control step: nothing to convert or report
    where = f"strategy {name!r} at t = {t_s:.3f} s"
    try:
        motion, c_l, c_r, reason = cmd.motion, cmd.c_left_rad_s, cmd.c_right_rad_s, cmd.reason
    except AttributeError:
        raise StrategyError(f"{where}: step returned {type(cmd).__name__}, expected "
                            f"climb.strategy.Command(motion, c_left_rad_s, c_right_rad_s, reason)") from None
    if isinstance(motion, bool) or not isinstance(motion, int):
        raise StrategyError(f"{where}: Command.motion = {motion!r}: must be an int")
    tol = limit_rad_s * (1 + 1e-9)
    for field_name, v in (("c_left_rad_s", c_l), ("c_right_rad_s", c_r)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise StrategyError(f"{where}: Command.{field_name} = {v!r}: must be a finite number")
        if abs(v) > tol:
            raise StrategyError(f"{where}: Command.{field_name} = {v!r} exceeds the configured "
                                f"limit |c| <= control.omega_rad_s = {limit_rad_s}")
    if not isinstance(reason, str):
        raise StrategyError(f"{where}: Command.reason = {reason!r}: must be a str")
    if type(cmd) is Command and isinstance(c_l, float) and isinstance(c_r, float):
        return cmd
    return Command(int(motion), float(c_l), float(c_r), reason)
