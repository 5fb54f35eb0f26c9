"""climb: tracked robots crossing loose obstacles, simulated, recorded, analysed, replayed.

Data flow::

    config (TOML/CLI) -> record (pybullet) -> one MCAP per trial
                                   |-> analyze (polars) -> trials.parquet, report.html
                                   |-> replay (rerun)   -> viewer / .rrd / web viewer

`climb` holds what every side shares: the error root, the validated configuration,
the pure geometry (robot frame, regions D1/D2, Force-Angle stability) and the MCAP
trial file format (`climb.trialfile`).
"""

__version__ = "0.1.0"

# The built-in strategies register themselves on import (as Gymnasium's environments do).
from climb import builtin_strategies as _builtin_strategies  # noqa: E402,F401
