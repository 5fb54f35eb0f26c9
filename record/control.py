"""Controllers, pure: an `Observation` in, a `Command` out. No pybullet.

c_right / c_left are the right / left sprocket angular velocities (rad/s), v the
configured ``control.omega_rad_s``.

- `Baseline` ("without the proposed method"): c_r = c_l = v always.
- `PaperFA`: the paper's Fig. 7 exactly as written, evaluated every control step:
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
- `DwellFA` (ours, not the paper's): the same decisions, but a Motion 1 <-> 2 switch, or a
  drop out of Motion 3, is only taken after the current motion has lasted
  ``control.dwell_s``; against the Motion 1/2 chatter on the D2 boundary.
"""

from __future__ import annotations

from dataclasses import dataclass

from climb.config import ControlConfig
from climb.record.sense import Observation


@dataclass(frozen=True, slots=True)
class Command:
    motion: int
    c_left_rad_s: float
    c_right_rad_s: float
    reason: str


class Baseline:
    name = "baseline"

    def __init__(self, v_rad_s: float, length_m: float) -> None:
        self.v = v_rad_s
        self.guard_fired = 0

    def step(self, obs: Observation) -> Command:
        return Command(0, self.v, self.v, "baseline: both tracks forward")


class PaperFA:
    """Paper Fig. 7, as written."""

    name = "fa"

    def __init__(self, v_rad_s: float, length_m: float) -> None:
        self.v = v_rad_s
        self.half_length_m = length_m / 2
        self.guard_fired = 0

    def decide(self, obs: Observation) -> Command:
        v = self.v
        if obs.s_rad is None:
            return Command(0, v, v, "S undefined (no " + ", ".join(obs.missing()) + "): drive forward")
        if obs.s_rad < 0:
            return Command(3, v, v, f"S = {obs.s_rad:.3f} rad < 0: drive over")
        x, y = obs.p2_robot  # P2 exists when S is defined
        if not obs.in_d2:
            if x > self.half_length_m:
                self.guard_fired += 1
                return Command(1, v, v, f"P2 not in D2 and x_P2 = {x:.3f} > L/2: front guard, drive forward")
            return Command(1, -v, 0.0, f"P2 = ({x:.3f}, {y:.3f}) not in D2: pivot (c_l = -v)")
        return Command(2, 0.0, v, f"P2 = ({x:.3f}, {y:.3f}) in D2: c_r = v")

    def step(self, obs: Observation) -> Command:
        return self.decide(obs)


class DwellFA(PaperFA):
    """Fig. 7 with a minimum dwell time per motion (ours)."""

    name = "fa_dwell"

    def __init__(self, v_rad_s: float, length_m: float, dwell_s: float) -> None:
        super().__init__(v_rad_s, length_m)
        self.dwell_s = dwell_s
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


def make_controller(cc: ControlConfig, length_m: float):
    if cc.strategy == "baseline":
        return Baseline(cc.omega_rad_s, length_m)
    if cc.strategy == "fa":
        return PaperFA(cc.omega_rad_s, length_m)
    if cc.strategy == "fa_dwell":
        return DwellFA(cc.omega_rad_s, length_m, cc.dwell_s)
    raise ValueError(cc.strategy)  # config validation makes this unreachable
