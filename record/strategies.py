"""The built-in strategies behind the `climb.strategy` API: each takes ``Cls(config)``.

The decision logic of the paper's strategies lives in `record.control` (pure, tested on
hand-made observations); the classes here only read their parameters from the resolved
`TrialConfig`, so built-ins and user strategies are constructed the same way. The names
are registered in `climb.strategy.BUILTIN`.
"""

from __future__ import annotations

from climb.config import TrialConfig
from record import control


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
