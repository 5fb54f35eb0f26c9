"""The built-in strategies behind the `climb.strategy` API: each takes ``Cls(config)``.

The decision logic of the paper's strategies lives in `record.control` (pure, tested on
hand-made observations); the classes here only read their parameters from the resolved
`TrialConfig`, so built-ins and user strategies are constructed the same way. The names
are registered in `climb.strategy.BUILTIN`.
"""

from __future__ import annotations

from climb.config import TrialConfig
from climb.record import control


class Baseline(control.Baseline):
    """"Without the proposed method": c_r = c_l = v always."""

    def __init__(self, config: TrialConfig) -> None:
        super().__init__(config.control.omega_rad_s, config.robot.length_m)


class PaperFA(control.PaperFA):
    """The paper's Fig. 7, as written."""

    def __init__(self, config: TrialConfig) -> None:
        super().__init__(config.control.omega_rad_s, config.robot.length_m)


class DwellFA(control.DwellFA):
    """Fig. 7 with a minimum dwell (``control.dwell_s``) per motion (ours)."""

    def __init__(self, config: TrialConfig) -> None:
        super().__init__(config.control.omega_rad_s, config.robot.length_m, config.control.dwell_s)


class EdgeSteer:
    """Ours: steer the sphere toward its nearer outer edge, then drive over (both sides).

    Designed from what the recordings show in this model (docs/strategies.md, "Our
    strategy"): driving both tracks forward is what moves the sphere contact P2 rearward
    (the baseline climbs 2 of 3 random worlds); the paper's Motion 1 pivot drags the robot
    backward because the loose sphere, not the pivot crawler, carries most of the weight;
    and the robot fails when it ends up carried by a sphere near its centre line. So the
    strategy never stops the outer track: while P2 is within `BAND_M` of the centre line
    it drives the track on the sphere's side at v and the other at `C_INNER` v, which turns
    the robot so the sphere moves outward (toward the nearer edge: left for y > 0, right
    for y < 0) while still moving rearward; once P2 is `BAND_M` out, or after `STEER_MAX_S`
    of steering in all, both tracks drive forward. The side changes only when P2 is
    `HYST_M` past the centre line on the other side. Reads P2 (or, without it, the sphere
    centre) and the sphere contact only, not S. Constants tuned on
    data/experiments/benchmark-tune.toml only.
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

    def step(self, obs) -> control.Command:
        v = self.v
        dt = 0.0 if self.last_t_s is None else obs.t_s - self.last_t_s
        self.last_t_s = obs.t_s
        if not obs.sphere_contact:
            return control.Command(0, v, v, "no sphere contact: drive forward")
        y = obs.p2_robot[1] if obs.p2_robot is not None else obs.sphere_robot[1]
        if self.side == 0:
            self.side = 1 if y > 0 else -1
        elif self.side * y < -self.HYST_M:
            self.side = -self.side
        if self.side * y >= self.BAND_M:
            return control.Command(3, v, v, f"y_P2 = {y:+.3f} m, out toward the edge: drive over")
        if self.steer_s >= self.STEER_MAX_S:
            return control.Command(3, v, v, f"steered {self.steer_s:.1f} s: drive over")
        self.steer_s += dt
        inner = self.C_INNER * v
        if self.side > 0:
            return control.Command(1, v, inner, f"y_P2 = {y:+.3f} m: steer the sphere to the left edge")
        return control.Command(2, inner, v, f"y_P2 = {y:+.3f} m: steer the sphere to the right edge")
