"""climb: tracked robots crossing loose obstacles, simulated, recorded, analysed, replayed.

Data flow::

    config (TOML/CLI) -> record (pybullet) -> one MCAP per trial
                                   |-> analyze (polars) -> trials.parquet, report.html
                                   |-> replay (rerun)   -> viewer / .rrd / web viewer

`climb` is the ground floor, importing nothing above it: the error root, the validated
configuration, the pure geometry (robot frame, regions D1/D2, Force-Angle stability), the
strategy contract and the built-in strategies, and the MCAP trial file format
(`climb.trialfile`). The packages above: `climb.record`, `climb.analyze`, `climb.replay`,
`climb.sweep`, and `climb.schemas` (the message schemas) beside it.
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
