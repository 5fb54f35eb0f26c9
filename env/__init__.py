"""climb.env: climb's trial as a Gymnasium environment, ``climb/CrossSphere-v0`` (docs/learning.md).

``import climb.env`` registers the environment (``gymnasium.make("climb/CrossSphere-v0",
config={...}, world=...)``; without the import, ``gymnasium.make("climb.env:climb/CrossSphere-v0")``
imports it first) and the strategy name ``agent`` (`Agent`). Public API:
`CrossSphereEnv` (the environment), `RecordTrial` (a wrapper writing each episode as a
climb recording), `StrategyPolicy` (any climb strategy as a policy), `VectorStrategy` (a
policy of the observation vector as a climb strategy), `progress_reward` (the default
reward), `observation` (the vector's fields and units), `EnvError`.
"""

from __future__ import annotations

import gymnasium

from climb.env.crosssphere import ENV_ID, CrossSphereEnv, EnvError, progress_reward
from climb.env.policy import AGENT, Agent, CommandAction, StrategyPolicy, VectorStrategy
from climb.env.recording import RecordTrial
from climb.strategies.registry import register as _register_strategy

__all__ = ["AGENT", "ENV_ID", "Agent", "CommandAction", "CrossSphereEnv", "EnvError", "RecordTrial",
           "StrategyPolicy", "VectorStrategy", "progress_reward"]

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="climb.env.crosssphere:CrossSphereEnv")
_register_strategy(AGENT)(Agent)
