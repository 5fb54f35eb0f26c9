"""record: simulate one trial (pybullet, MuJoCo or ODE) and write it as one MCAP file.

Public API: `run_trial` (one trial from a `TrialConfig` -> `TrialResult`), `make_world` /
`Engine` / `check_engine` (the physics behind one contract and its checker), `Episode` /
`StepRecord` (a trial stepped a control step at a time), `observe` / `RawContact` (sensing, pure), `TrialRecorder`
(the writer). Imported on first use: ``import climb.record.sense`` loads no engine.
"""

from typing import TYPE_CHECKING

from climb.lazy import lazy_exports

_HOME = {
    "run_trial": "climb.record.runner",
    "TrialResult": "climb.record.runner",
    "make_world": "climb.record.engines",
    "check_engine": "climb.record.engines",
    "Engine": "climb.record.engines",
    "Episode": "climb.record.episode",
    "StepRecord": "climb.record.episode",
    "observe": "climb.record.sense",
    "RawContact": "climb.record.sense",
    "TrialRecorder": "climb.record.recorder",
}
__all__ = ["Engine", "Episode", "RawContact", "StepRecord", "TrialRecorder", "TrialResult", "check_engine",
           "make_world", "observe", "run_trial"]
if TYPE_CHECKING:  # the checker sees the names themselves, so a misspelt one fails lint
    from climb.record.engines import Engine, check_engine, make_world
    from climb.record.episode import Episode, StepRecord
    from climb.record.recorder import TrialRecorder
    from climb.record.runner import TrialResult, run_trial
    from climb.record.sense import RawContact, observe
else:
    __getattr__, __dir__ = lazy_exports(__name__, _HOME)
