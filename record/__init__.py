"""record: simulate one trial (pybullet or MuJoCo) and write it as one MCAP file.

Public API: `run_trial` (one trial from a `TrialConfig`), `make_world` / `Engine` (the
physics behind one contract), `observe` / `RawContact` (sensing, pure), `TrialRecorder`
(the writer). Imported on first use: ``import climb.record.sense`` loads no engine.
"""

from climb.lazy import lazy_exports

_HOME = {
    "run_trial": "climb.record.runner",
    "make_world": "climb.record.engine",
    "Engine": "climb.record.engine",
    "observe": "climb.record.sense",
    "RawContact": "climb.record.sense",
    "TrialRecorder": "climb.record.recorder",
}
__all__ = ["Engine", "RawContact", "TrialRecorder", "make_world", "observe", "run_trial"]
__getattr__, __dir__ = lazy_exports(__name__, _HOME)
