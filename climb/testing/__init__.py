"""Synthetic-but-valid trial files, written without physics, for the tests and benchmarks
of every package (as dm_control's ``mujoco/testing``).

- `climb.testing.scenarios`: a recording of any outcome or failure mode from per-step
  arrays (`scenario`, `write_trial`, `truncate_file`, `SCENARIOS`), for analyze/;
- `climb.testing.replay_trial`: a short trial with every topic, variable contact counts
  and missing P2 frames (`write_replay_trial`), for replay/.
"""

from climb.testing.replay_trial import write_replay_trial
from climb.testing.scenarios import (SCENARIOS, SyntheticTrial, rpy_to_quat, scenario,
                                     truncate_file, write_trial)

__all__ = ["SCENARIOS", "SyntheticTrial", "rpy_to_quat", "scenario", "truncate_file",
           "write_replay_trial", "write_trial"]
