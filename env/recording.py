"""`RecordTrial(env, out_dir)`: every episode of `climb/CrossSphere-v0` written as a climb
recording, the one `climb record` writes for the same trial (every topic, the same
metadata, named ``STRATEGY_ENGINE_y±Y_sSEED_TRIALID.mcap``), its path in the last
``info["recording"]``. `climb analyze`, `climb replay` and `climb doctor` read it as any other.

The recording names the policy as its strategy (``control.strategy``, so the trial id and
file name too): a `StrategyPolicy`'s strategy, else `strategy` (a registered name or a
``FILE.py:Class`` reference, e.g. the strategy class that runs the same policy in
`climb sweep`), else ``agent``. The last control step of an episode gets no action; its
/command is the policy's answer to the last observation (as `climb record` records the
strategy's), or without a policy the command in force. An episode left before its end
(`reset`, `close`) is finished with termination reason ``interrupted`` (no outcome), as
Ctrl-C finishes `climb record`'s. A folder that already holds a recording of the same
trial refuses it, as `climb record` does (one line: choose another folder).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym

from climb.env.policy import StrategyPolicy

__all__ = ["RecordTrial"]


class RecordTrial(gym.Wrapper):
    """Write each episode of the wrapped `CrossSphereEnv` to `out_dir` (module docstring).

    Args:
        env: the environment (``gymnasium.make("climb/CrossSphere-v0", ...)``).
        out_dir: the folder of the recordings (created when needed).
        policy: what drives the environment (optional): it names the recordings'
            strategy when it is a `StrategyPolicy` and answers the last observation
            (``policy.act(obs, info)``).
        strategy: the strategy name the recordings carry when `policy` is no
            `StrategyPolicy` (default ``agent``).
    """

    def __init__(self, env: gym.Env, out_dir: str | Path, *, policy: Any = None,
                 strategy: str | None = None) -> None:
        super().__init__(env)
        from climb.env.crosssphere import CrossSphereEnv, EnvError

        base = env.unwrapped
        if not isinstance(base, CrossSphereEnv):
            raise EnvError(f"RecordTrial wraps climb/CrossSphere-v0, not {type(base).__name__}")
        if isinstance(policy, StrategyPolicy):
            strategy = policy.name
        if strategy is not None:
            from climb.strategies.registry import resolve_reference

            base.set_strategy_name(resolve_reference(strategy))
        self.out_dir = Path(out_dir)
        self._base = base
        base.record_to(self.out_dir, final_policy=policy)

    def close(self) -> None:
        try:
            super().close()
        finally:
            self._base.record_to(None)
