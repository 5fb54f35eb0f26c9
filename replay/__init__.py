"""replay: one trial file in rerun (native viewer, .rrd file or web viewer).

Public API (imported on first use): `load_replay` (MCAP -> `ReplayData`), `log_replay`,
`write_rrd`, `build_blueprint`, `ReplayOptions`, `LiveView` (the recorder's live view).
"""

from typing import TYPE_CHECKING

from climb.lazy import lazy_exports

_HOME = {
    "load_replay": "climb.replay.load",
    "ReplayData": "climb.replay.columns",
    "log_replay": "climb.replay.rerun_io",
    "write_rrd": "climb.replay.rerun_io",
    "build_blueprint": "climb.replay.rerun_io",
    "ReplayOptions": "climb.replay.rerun_io",
    "LiveView": "climb.replay.live",
}
__all__ = ["LiveView", "ReplayData", "ReplayOptions", "build_blueprint", "load_replay",
           "log_replay", "write_rrd"]
if TYPE_CHECKING:  # the checker sees the names themselves, so a misspelt one fails lint
    from climb.replay.columns import ReplayData
    from climb.replay.live import LiveView
    from climb.replay.load import load_replay
    from climb.replay.rerun_io import ReplayOptions, build_blueprint, log_replay, write_rrd
else:
    __getattr__, __dir__ = lazy_exports(__name__, _HOME)
