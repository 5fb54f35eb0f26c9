"""climb: tracked robots crossing loose obstacles, simulated, recorded, analysed, replayed.

Data flow::

    config (TOML/CLI) -> record (pybullet, MuJoCo or ODE) -> one MCAP per trial
                                                |-> analyze (polars) -> trials.parquet, report.html
                                                |-> replay (rerun)   -> viewer / .rrd / web viewer

`climb` is the ground floor, importing nothing above it (only `climb.schemas`, the message
schemas): the error root, the validated configuration, the engine registry (names only),
the pure geometry (robot frame, regions D1/D2, Force-Angle stability), the strategies
(`climb.strategies`: the contract, the registry, the built-ins), and the MCAP trial file
format (`climb.trialfile`). The packages above (`climb.record`, `climb.analyze`,
`climb.replay`, `climb.sweep`, `climb.tune`, `climb.ros2`) and what each may import:
docs/development.md.
"""

__version__ = "0.1.0"

from climb.config import TrialConfig, load_config  # noqa: E402
from climb.errors import ClimbError  # noqa: E402
from climb.strategies.contract import Command, Observation  # noqa: E402
from climb.strategies.loader import load_strategy  # noqa: E402
from climb.strategies.registry import register  # noqa: E402
from climb.trialfile import TrialWriter, read_trial  # noqa: E402

__all__ = ["ClimbError", "Command", "Observation", "TrialConfig", "TrialWriter", "__version__",
           "load_config", "load_strategy", "read_trial", "register"]
