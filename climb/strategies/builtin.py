"""The built-in strategies, pure: an `Observation` in, a `Command` out. No engine.

Each class takes ``Cls(config)`` (the resolved `TrialConfig`), as a user's strategy does;
its name is in the registry's table (`climb.strategies.registry.BUILTIN`). c_right / c_left are the right / left sprocket angular velocities
(rad/s), v the configured ``control.omega_rad_s``.

- `Baseline` (``baseline``, "without the proposed method"): c_r = c_l = v always.
- `PaperFA` (``fa``): the paper's Fig. 7 exactly as written, evaluated every control step:
    S < 0                      -> Motion 3: c_r = v, c_l = v (drive over)
    P2 not in D2, x_P2 <= L/2  -> Motion 1: c_r = 0, c_l = -v (pivot about P3)
    P2 not in D2, x_P2 >  L/2  -> Motion 1's front guard: c_r = v, c_l = v
    P2 in D2                   -> Motion 2: c_r = v, c_l = 0
  Fig. 7 says nothing for an instant where S cannot be computed (a crawler without
  ground contact, or no sphere contact). We then drive both tracks forward (motion 0,
  the reason names the missing points). The front guard cannot fire while P2 lies on the
  flat bottom (|x_P2| <= L/2 there); it can when the sphere touches the front sprocket,
  whose curve reaches x = L/2 + r. It is kept as written and every firing is counted
  (`guard_fired`, the `front_guard_fired` metadata), so a recording shows whether it did.
- `DwellFA` (``fa_dwell``, ours, not the paper's): the same decisions, but a Motion 1 <-> 2
  switch, or a drop out of Motion 3, is only taken after the current motion has lasted
  ``control.dwell_s``; against the Motion 1/2 chatter on the D2 boundary.
- `EdgeSteer` (``edge_steer``, ours): steer the sphere toward its nearer outer edge, then
  drive over (its docstring; docs/strategies.md, "Our strategy").
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from climb.strategies.contract import Command, Observation

if TYPE_CHECKING:
    from climb.config import TrialConfig


class Baseline:
    """"Without the proposed method": c_r = c_l = v always."""

    def __init__(self, config: TrialConfig) -> None:
        self.v = config.control.omega_rad_s
        self.guard_fired = 0

    def step(self, obs: Observation) -> Command:
        return Command(0, self.v, self.v, "baseline: both tracks forward")


class PaperFA:
    """The paper's Fig. 7, as written."""

    def __init__(self, config: TrialConfig) -> None:
        self.v = config.control.omega_rad_s
        self.half_length_m = config.robot.length_m / 2
        self.guard_fired = 0

    def decide(self, obs: Observation) -> Command:
        v = self.v
        if obs.s_rad is None:
            return Command(0, v, v, "S undefined (no " + ", ".join(obs.missing()) + "): drive forward")
        if obs.s_rad < 0:
            return Command(3, v, v, f"S = {obs.s_rad:.3f} rad < 0: drive over")
        assert obs.p2_robot is not None  # P2 exists when S is defined
        x, y = obs.p2_robot
        if not obs.in_d2:
            if x > self.half_length_m:
                self.guard_fired += 1
                return Command(1, v, v, f"P2 not in D2 and x_P2 = {x:.3f} > L/2: front guard, drive forward")
            return Command(1, -v, 0.0, f"P2 = ({x:.3f}, {y:.3f}) not in D2: pivot (c_l = -v)")
        return Command(2, 0.0, v, f"P2 = ({x:.3f}, {y:.3f}) in D2: c_r = v")

    def step(self, obs: Observation) -> Command:
        return self.decide(obs)


class DwellFA(PaperFA):
    """Fig. 7 with a minimum dwell (``control.dwell_s``) per motion (ours)."""

    def __init__(self, config: TrialConfig) -> None:
        super().__init__(config)
        self.dwell_s = config.control.dwell_s
        self._current: Command | None = None
        self._since_s = 0.0

    def step(self, obs: Observation) -> Command:
        wanted = self.decide(obs)
        cur = self._current
        if cur is None or wanted.motion == cur.motion:
            if cur is None or wanted.motion != cur.motion:
                self._since_s = obs.t_s
            self._current = wanted
            return wanted
        held = obs.t_s - self._since_s
        entering_3 = wanted.motion == 3
        if entering_3 or held >= self.dwell_s or cur.motion == 0:
            self._current, self._since_s = wanted, obs.t_s
            return wanted
        return Command(cur.motion, cur.c_left_rad_s, cur.c_right_rad_s,
                       f"dwell: keep motion {cur.motion} ({held:.2f} s < {self.dwell_s} s); wanted {wanted.motion}")


class EdgeSteer:
    """Ours: steer the sphere toward its nearer outer edge, then drive over (both sides).

    Designed from what the recordings show in this model (docs/strategies.md, "Our
    strategy"): driving both tracks forward is what moves the sphere contact P2 rearward;
    the paper's Motion 1 pivot drags the robot backward because the loose sphere, not
    the pivot crawler, carries most of the weight; and the robot fails when it ends up
    carried by a sphere near its centre line. So the strategy never stops the outer
    track: while P2 is within `BAND_M` of the centre line it drives the track on the
    sphere's side at v and the other at `C_INNER` v, which turns the robot so the sphere
    moves outward (toward the nearer edge: left for y > 0, right for y < 0) while still
    moving rearward; once P2 is `BAND_M` out, or after `STEER_MAX_S` of steering in all,
    both tracks drive forward. The side changes only when P2 is `HYST_M` past the centre
    line on the other side. Reads P2 (or, without it, the sphere centre) and the sphere
    contact only, not S. Constants tuned on data/experiments/benchmark-tune.toml only.
    """

    BAND_M = 0.06
    """|y_P2| (m) from which the sphere counts as out toward the edge."""
    C_INNER = 0.5
    """Inner-track command while steering, as a fraction of v."""
    HYST_M = 0.03
    """P2 must be this far past the centre line before the side changes."""
    STEER_MAX_S = 3.0
    """Total steering time after which the strategy only drives forward."""

    def __init__(self, config: TrialConfig) -> None:
        self.v = config.control.omega_rad_s
        self.side = 0          # +1: left edge, -1: right edge, 0: not chosen yet
        self.steer_s = 0.0
        self.last_t_s: float | None = None
        self.guard_fired = 0

    def step(self, obs: Observation) -> Command:
        v = self.v
        dt = 0.0 if self.last_t_s is None else obs.t_s - self.last_t_s
        self.last_t_s = obs.t_s
        if not obs.sphere_contact:
            return Command(0, v, v, "no sphere contact: drive forward")
        y = obs.p2_robot[1] if obs.p2_robot is not None else obs.sphere_robot[1]
        if self.side == 0:
            self.side = 1 if y > 0 else -1
        elif self.side * y < -self.HYST_M:
            self.side = -self.side
        if self.side * y >= self.BAND_M:
            return Command(3, v, v, f"y_P2 = {y:+.3f} m, out toward the edge: drive over")
        if self.steer_s >= self.STEER_MAX_S:
            return Command(3, v, v, f"steered {self.steer_s:.1f} s: drive over")
        self.steer_s += dt
        inner = self.C_INNER * v
        if self.side > 0:
            return Command(1, v, inner, f"y_P2 = {y:+.3f} m: steer the sphere to the left edge")
        return Command(2, inner, v, f"y_P2 = {y:+.3f} m: steer the sphere to the right edge")
