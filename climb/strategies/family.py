"""The strategy family `climb tune` searches (`ClimbFamily`); `robust`, its built-in member,
is in climb/strategies/robust.py (so that fixing its parameters leaves this module's code, which a
study's fingerprint hashes, unchanged).

Pure, as the built-ins are: an `Observation` in, a `Command` out, no engine. A family is a
strategy class whose constructor takes the parameters, ``ClimbFamily(config, **params)``
(`FamilyParams` names them, with defaults and ranges, `PARAM_RANGES`); registered as
``family`` it runs with the defaults, ``Cls(config)``, like any strategy. `climb tune`
(tune/, docs/tuning.md) writes one small subclass per candidate that fixes the
parameters, so every candidate is an ordinary strategy file that is recorded, analysed and
replayed like any other.

What the family can express (docs/strategies.md: 113 of 118 benchmark failures are the robot
carried by a sphere near its centre line), as phases of one state machine; motion labels:

====  =========================================================================================
0     no sphere contact (or, without the sphere centre, no P2): both tracks forward
1     steer: the sphere within ``steer_band_m`` of the centre line, its side's (outer) track at
      ``steer_outer`` v and the other (inner) at ``steer_inner`` v, at most ``steer_max_s`` in
      all (``edge_steer`` is outer 1, inner 0.5; the paper's Motion 1 is outer 0, inner -1)
2     at the edge: the sphere ``steer_band_m`` or more out, outer ``edge_outer`` v, inner
      ``edge_inner`` v for at most ``edge_max_s`` (the paper's Motion 2 is outer 1, inner 0;
      ``edge_steer`` drives both forward, 1 and 1)
3     drive over: both tracks forward (after the steering or edge budget, when
      ``use_force_angle`` and S < ``s_over_rad``, held ``m3_hold_s``: the paper's Motion 3,
      or after the time budget ``give_up_s``)
4-7   recovery, when the robot is carried: the sphere (x in the robot frame) has not moved
      ``stuck_dx_m`` rearward within ``stuck_s`` while it is within ``carried_band_m`` of the
      centre line, after ``recover_after_s``, at most ``recoveries`` times: 4 rock
      (``rock_cycles`` forward/backward cycles of ``rock_period_s`` at ``rock_speed`` v), 5
      back off the sphere (both tracks at -``backoff_speed`` v for ``backoff_s``), 6 turn on
      the spot for ``turn_s`` at ``turn_speed`` v (``turn_outward``: the way that moves the
      sphere further toward its side's crawler edge, else the other way), 7 re-approach
      with the sphere under that crawler's edge (outer ``approach_outer`` v, inner
      ``approach_inner`` v for ``approach_s``); then the steering and edge budgets start
      again. The back-off may end early, with the front still on the sphere
      (``backoff_until_x_m``) or once it is off (``backoff_until_release``), and the turn
      once the sphere is under a crawler's edge (``turn_until_y_m``): a partial recovery
      that keeps the sphere under the robot instead of squeezing it out (issue 32)
====  =========================================================================================

A phase of zero duration is skipped. What it reads of `Observation`: ``t_s``,
``sphere_contact``, ``p2_robot``; ``sphere_robot`` (the sphere's centre) only with
``use_sphere_centre`` (as a fallback when P2 is missing, as ``edge_steer`` does; a real
robot senses contacts and tilt more easily than where the sphere's centre is, so a
variant without it can be measured); ``s_rad`` only with ``use_force_angle``
(`fields_used`). With the defaults the family's commands are ``edge_steer``'s
(tests/climb/test_family.py).
"""

from __future__ import annotations

from collections import deque
from dataclasses import asdict, dataclass, fields, replace
from typing import TYPE_CHECKING, Any

from climb.errors import StrategyError
from climb.strategies.contract import Command, Observation

if TYPE_CHECKING:
    from climb.config import TrialConfig

__all__ = ["PARAM_RANGES", "ClimbFamily", "FamilyParams", "check_params", "fields_used"]


@dataclass(frozen=True)
class FamilyParams:
    """The family's parameters (fractions are of v = ``control.omega_rad_s``; a track's
    "outer" is the one on the sphere's side). Defaults: ``edge_steer``'s constants, every
    other behaviour off."""

    use_sphere_centre: bool = True
    """Read the sphere's centre where P2 is missing (False: contacts only)."""
    steer_band_m: float = 0.06
    """|y| of the sphere from which it counts as out toward its edge."""
    steer_outer: float = 1.0
    steer_inner: float = 0.5
    steer_max_s: float = 3.0
    """Total steering time (per approach) after which the robot drives over."""
    hyst_m: float = 0.03
    """The sphere must be this far past the centre line before the side changes."""
    edge_outer: float = 1.0
    edge_inner: float = 1.0
    edge_max_s: float = 3.0
    """Total time at the edge (per approach) after which the robot drives over."""
    use_force_angle: bool = False
    s_over_rad: float = 0.0
    """With ``use_force_angle``: S below this -> drive over (the paper: S < 0)."""
    m3_hold_s: float = 0.5
    """Drive over for at least this long once S fell below ``s_over_rad``."""
    recoveries: int = 0
    """How many recovery manoeuvres (rock, back off, turn, re-approach) at most."""
    stuck_s: float = 1.5
    stuck_dx_m: float = 0.02
    carried_band_m: float = 0.06
    recover_after_s: float = 1.0
    rock_cycles: int = 0
    rock_period_s: float = 0.6
    rock_speed: float = 1.0
    backoff_s: float = 0.6
    backoff_speed: float = 1.0
    backoff_until_x_m: float = 0.0
    """A partial back-off (0: off, the back-off lasts ``backoff_s``): it ends early once the
    sphere, still touching the robot, is this far forward in the robot frame (x of P2 or
    its centre; the front end is at about 0.2 m), so the robot stops with its front on the
    sphere instead of dropping off it and squeezing it out."""
    backoff_until_release: bool = False
    """The back-off ends early once the robot no longer touches the sphere."""
    turn_s: float = 0.5
    turn_speed: float = 1.0
    turn_outward: bool = True
    turn_until_y_m: float = 0.0
    """The turn ends early once the sphere (touching the robot) is at least this far out
    toward its side, |y| of P2 or its centre (0: off, the turn lasts ``turn_s``): the sphere
    pushed under a crawler's edge while the robot keeps contact."""
    approach_s: float = 1.0
    approach_outer: float = 1.0
    """The re-approach's outer track (on the sphere's side), as a fraction of v."""
    approach_inner: float = 0.5
    give_up_s: float = 20.0
    """The time budget: from here on both tracks forward, nothing else."""


#: Every numeric parameter's valid range (inclusive); a tuning file's ranges must lie inside.
PARAM_RANGES: dict[str, tuple[float, float]] = {
    "steer_band_m": (0.0, 0.2), "steer_outer": (-1.0, 1.0), "steer_inner": (-1.0, 1.0),
    "steer_max_s": (0.0, 30.0), "hyst_m": (0.0, 0.2),
    "edge_outer": (-1.0, 1.0), "edge_inner": (-1.0, 1.0), "edge_max_s": (0.0, 30.0),
    "s_over_rad": (-1.0, 1.0), "m3_hold_s": (0.0, 10.0),
    "recoveries": (0, 20), "stuck_s": (0.05, 10.0), "stuck_dx_m": (0.0, 0.2),
    "carried_band_m": (0.0, 0.3), "recover_after_s": (0.0, 30.0),
    "rock_cycles": (0, 20), "rock_period_s": (0.05, 5.0), "rock_speed": (0.0, 1.0),
    "backoff_s": (0.0, 5.0), "backoff_speed": (0.0, 1.0), "backoff_until_x_m": (0.0, 0.5),
    "turn_s": (0.0, 5.0), "turn_speed": (0.0, 1.0), "turn_until_y_m": (0.0, 0.3),
    "approach_s": (0.0, 5.0), "approach_outer": (-1.0, 1.0), "approach_inner": (-1.0, 1.0),
    "give_up_s": (0.0, 1e6),
}


def check_params(p: FamilyParams, where: str = "family") -> FamilyParams:
    """Types and `PARAM_RANGES`; a one-line `StrategyError` naming the parameter."""
    for f in fields(p):
        v = getattr(p, f.name)
        d = f.default
        want = bool if isinstance(d, bool) else int if isinstance(d, int) else float
        ok = (isinstance(v, bool) if want is bool else
              isinstance(v, int) and not isinstance(v, bool) if want is int else
              isinstance(v, (int, float)) and not isinstance(v, bool))
        if not ok:
            raise StrategyError(f"{where}: {f.name} = {v!r}: must be {want.__name__}")
        if f.name in PARAM_RANGES:
            lo, hi = PARAM_RANGES[f.name]
            if not lo <= v <= hi:
                raise StrategyError(f"{where}: {f.name} = {v!r}: outside [{lo}, {hi}]")
    return p


def fields_used(p: FamilyParams) -> list[str]:
    """The `Observation` fields a member of the family reads with parameters `p`."""
    out = ["t_s", "sphere_contact", "p2_robot"]
    if p.use_sphere_centre:
        out.append("sphere_robot")
    if p.use_force_angle:
        out.append("s_rad")
    return out


class ClimbFamily:
    """The family `climb tune` searches (module docstring); ``ClimbFamily(config, **params)``."""

    Params = FamilyParams
    PARAMS = FamilyParams()
    """The parameters ``Cls(config)`` runs with (subclasses fix their own)."""

    def __init__(self, config: TrialConfig, params: FamilyParams | None = None,
                 **overrides: Any) -> None:
        base = params if params is not None else type(self).PARAMS
        unknown = sorted(set(overrides) - {f.name for f in fields(base)})
        if unknown:
            raise StrategyError(f"{type(self).__name__}: unknown parameter(s) {', '.join(unknown)}")
        self.p = check_params(replace(base, **overrides), type(self).__name__)
        self.v = config.control.omega_rad_s
        self.guard_fired = 0
        self.side = 0                    # +1: the sphere's side is the left, -1 the right
        self.steer_s = 0.0
        self.edge_s = 0.0
        self.last_t_s: float | None = None
        self.hold_until_s = -1.0         # Motion 3 hold (S branch)
        self.recoveries_done = 0
        self.window: deque[tuple[float, float]] = deque()   # (t, x of the sphere)
        self.plan: list[tuple[int, float, float, float, str]] = []  # (motion, until, cl, cr, why)

    @property
    def params(self) -> dict[str, Any]:
        return asdict(self.p)

    # ------------------------------------------------------------- sensing
    def sphere_xy(self, obs: Observation) -> tuple[float, float] | None:
        """The sphere's position in the robot frame: P2, else (``use_sphere_centre``) the
        sphere's centre, else None."""
        if obs.p2_robot is not None:
            return float(obs.p2_robot[0]), float(obs.p2_robot[1])
        if self.p.use_sphere_centre:
            return float(obs.sphere_robot[0]), float(obs.sphere_robot[1])
        return None

    def carried(self, t: float, x: float, y: float) -> bool:
        """The sphere has not moved ``stuck_dx_m`` rearward over the last ``stuck_s`` while
        near the centre line (and a recovery is still allowed)."""
        p = self.p
        if self.recoveries_done >= p.recoveries or t < p.recover_after_s:
            return False
        if abs(y) >= p.carried_band_m:
            self.window.clear()
            return False
        self.window.append((t, x))
        while len(self.window) > 1 and t - self.window[1][0] >= p.stuck_s:
            self.window.popleft()
        t0, x0 = self.window[0]
        return t - t0 >= p.stuck_s and x0 - x < p.stuck_dx_m

    # ------------------------------------------------------------- recovery
    def start_recovery(self, t: float) -> None:
        p, v, s = self.p, self.v, self.side or 1
        self.recoveries_done += 1
        self.window.clear()
        plan: list[tuple[int, float, float, float, str]] = []
        at = t
        half = p.rock_period_s / 2
        for i in range(p.rock_cycles):
            at += half
            plan.append((4, at, p.rock_speed * v, p.rock_speed * v, f"rock {i + 1}: forward"))
            at += half
            plan.append((4, at, -p.rock_speed * v, -p.rock_speed * v, f"rock {i + 1}: backward"))
        if p.backoff_s > 0:
            at += p.backoff_s
            plan.append((5, at, -p.backoff_speed * v, -p.backoff_speed * v, "back off the sphere"))
        if p.turn_s > 0:
            # Turning the robot one way moves the sphere, seen from it, the other way:
            # outward (toward the sphere's side) is a turn away from that side.
            d = -s if p.turn_outward else s          # yaw direction, +1 counter-clockwise
            at += p.turn_s
            plan.append((6, at, -d * p.turn_speed * v, d * p.turn_speed * v,
                         f"turn {'right' if d < 0 else 'left'} on the spot"))
        if p.approach_s > 0:
            at += p.approach_s
            outer, inner = p.approach_outer * v, p.approach_inner * v
            cl, cr = (outer, inner) if s > 0 else (inner, outer)
            plan.append((7, at, cl, cr, f"re-approach, the sphere under the {'left' if s > 0 else 'right'} edge"))
        self.plan = plan

    def _phase_done(self, obs: Observation) -> bool:
        """The back-off or the turn under way has reached its goal before its time
        (``backoff_until_x_m``, ``backoff_until_release``, ``turn_until_y_m``)."""
        p, motion = self.p, self.plan[0][0]
        if motion == 5:
            if p.backoff_until_release and not obs.sphere_contact:
                return True
            if p.backoff_until_x_m > 0 and obs.sphere_contact:
                xy = self.sphere_xy(obs)
                return xy is not None and xy[0] >= p.backoff_until_x_m
        elif motion == 6 and p.turn_until_y_m > 0 and obs.sphere_contact:
            xy = self.sphere_xy(obs)
            return xy is not None and abs(xy[1]) >= p.turn_until_y_m
        return False

    def _end_phase(self, t: float) -> None:
        """Move the plan forward so that its current phase ends now (`step` then pops it as
        any phase whose time is up); the phases after it keep their durations."""
        (motion, until, cl, cr, why), rest = self.plan[0], self.plan[1:]
        early = until - t
        self.plan = [(motion, t, cl, cr, why)] + [(m, u - early, a, b, w) for m, u, a, b, w in rest]

    # ------------------------------------------------------------- the step
    def step(self, obs: Observation) -> Command:
        p, v, t = self.p, self.v, obs.t_s
        dt = 0.0 if self.last_t_s is None else t - self.last_t_s
        self.last_t_s = t
        if t >= p.give_up_s:
            return Command(3, v, v, f"t = {t:.1f} s >= give_up_s: drive forward")
        if self.plan and self._phase_done(obs):
            self._end_phase(t)
        while self.plan and t >= self.plan[0][1]:
            self.plan.pop(0)
            if not self.plan:   # the recovery is over: new steering and edge budgets
                self.steer_s = self.edge_s = 0.0
        if self.plan:
            motion, _, cl, cr, why = self.plan[0]
            return Command(motion, cl, cr, f"recovery {self.recoveries_done}: {why}")
        if t < self.hold_until_s:
            return Command(3, v, v, "S fell below s_over_rad: drive over (held)")
        if p.use_force_angle and obs.s_rad is not None and obs.s_rad < p.s_over_rad:
            self.hold_until_s = t + p.m3_hold_s
            return Command(3, v, v, f"S = {obs.s_rad:.3f} rad < {p.s_over_rad:.3f}: drive over")
        if not obs.sphere_contact:
            return Command(0, v, v, "no sphere contact: drive forward")
        xy = self.sphere_xy(obs)
        if xy is None:
            return Command(0, v, v, "no P2: drive forward")
        x, y = xy
        if self.side == 0:
            self.side = 1 if y > 0 else -1
        elif self.side * y < -p.hyst_m:
            self.side = -self.side
        if self.carried(t, x, y):
            self.start_recovery(t)
            if self.plan:
                motion, _, cl, cr, why = self.plan[0]
                return Command(motion, cl, cr, f"carried (x = {x:+.3f} m): recovery "
                                               f"{self.recoveries_done}: {why}")
        side_name = "left" if self.side > 0 else "right"
        if self.side * y >= p.steer_band_m:
            if self.edge_s >= p.edge_max_s:
                return Command(3, v, v, f"y = {y:+.3f} m at the {side_name} edge "
                                        f"{self.edge_s:.1f} s: drive over")
            self.edge_s += dt
            return self._split(2, p.edge_outer, p.edge_inner,
                               f"y = {y:+.3f} m, out toward the {side_name} edge")
        if self.steer_s >= p.steer_max_s:
            return Command(3, v, v, f"steered {self.steer_s:.1f} s: drive over")
        self.steer_s += dt
        return self._split(1, p.steer_outer, p.steer_inner,
                           f"y = {y:+.3f} m: steer the sphere to the {side_name} edge")

    def _split(self, motion: int, outer: float, inner: float, why: str) -> Command:
        o, i = outer * self.v, inner * self.v
        return Command(motion, o, i, why) if self.side > 0 else Command(motion, i, o, why)

