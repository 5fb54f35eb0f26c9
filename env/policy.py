"""Strategies as policies and policies as strategies.

- `StrategyPolicy(name_or_reference)`: any climb strategy (a built-in name, ``FILE.py:Class``,
  ``module:Class``, an entry point) as a policy of the environment: ``act(obs, info)``
  returns its command as an action (a `CommandAction`, which carries the strategy's motion
  label and reason to the recording). It builds the strategy at each episode's start (the
  reset info holds the episode's config), as `climb record` builds it for every trial.
- `VectorStrategy`: the base of a strategy class that runs a policy of the observation
  vector (`climb.env.observation`) in `climb record` / `climb sweep`: it builds the same
  vector the environment gives and calls ``act_vector``.
- `Agent` (registered as the strategy name ``agent``): what a recording of the
  environment driven by anything else names as its strategy; `climb record` cannot run it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from climb.errors import StrategyError
from climb.strategies.contract import Command, Observation, check_command

__all__ = ["AGENT", "Agent", "CommandAction", "StrategyPolicy", "VectorStrategy"]

#: The strategy name of an episode driven by a policy that is no climb strategy.
AGENT = "agent"


class CommandAction(np.ndarray):
    """An action (float64 ``[c_left_rad_s, c_right_rad_s]``) that also carries the `Command`
    it came from (``.command``): the environment records that command's motion label and
    reason when its speeds are the action's. A wrapper that makes a new array drops it (the
    environment then records motion 0, reason "agent")."""

    command: Command | None

    def __new__(cls, command: Command) -> "CommandAction":
        arr = np.asarray([command.c_left_rad_s, command.c_right_rad_s], dtype=np.float64).view(cls)
        arr.command = command
        return arr

    def __array_finalize__(self, obj: Any) -> None:
        self.command = getattr(obj, "command", None)

    def __reduce__(self):  # pickled (async vector envs): a plain array
        return np.asarray(self).__reduce__()


class StrategyPolicy:
    """A climb strategy as a policy: ``act(obs, info) -> action`` (a `CommandAction`).

    Args:
        name_or_reference: a registered strategy name (``robust``), ``FILE.py:Class``
            (relative to the current folder) or ``package.module:Class``.

    The strategy is loaded at once (a missing file or class: one-line `StrategyError`)
    and built from each episode's config (``info["config"]`` of `reset`, with
    ``control.strategy`` set to this strategy) when an info with a config comes; every
    call steps it on ``info["observation"]``, the full `climb.strategy.Observation`.
    """

    def __init__(self, name_or_reference: str) -> None:
        from climb.strategies.loader import load_strategy
        from climb.strategies.registry import resolve_reference

        self.name = resolve_reference(name_or_reference)
        self.loaded = load_strategy(self.name)
        self.controller: Any = None
        self._limit_rad_s = 0.0

    def __repr__(self) -> str:
        return f"StrategyPolicy({self.name!r})"

    def act(self, obs: Any, info: dict[str, Any]) -> CommandAction:
        cfg = info.get("config")
        if cfg is not None:
            if cfg.control.strategy != self.name:
                cfg = cfg.with_overrides({"control.strategy": self.name})
            self.controller = self.loaded.build(cfg)
            self._limit_rad_s = cfg.control.omega_rad_s
        if self.controller is None:
            raise StrategyError(f"strategy {self.name!r}: act() before an episode started "
                                "(give it the info of reset() first: it holds the episode's config)")
        o: Observation = info["observation"]
        try:
            raw = self.controller.step(o)
        except Exception as exc:
            from climb.strategies.contract import exception_line

            raise StrategyError(f"strategy {self.name!r} at t = {o.t_s:.3f} s: step raised "
                                f"{exception_line(exc)}") from exc
        return CommandAction(check_command(raw, self.name, o.t_s, self._limit_rad_s))


class VectorStrategy:
    """Base of a strategy that runs a policy of the environment's observation vector.

    Subclasses implement ``act_vector(x) -> (c_left_rad_s, c_right_rad_s)`` (x: the float32
    vector of `climb.env.observation.FIELDS`); the speeds are clipped to
    ``control.omega_rad_s`` (as the environment's action space bounds them) and recorded
    as motion `MOTION` with reason `REASON`."""

    MOTION = 0
    REASON = "policy"

    def __init__(self, config: Any) -> None:
        from climb.env.observation import ObservationVector

        self.config = config
        self.omega_rad_s = float(config.control.omega_rad_s)
        self._vector = ObservationVector(config.ground.slope_deg)

    def act_vector(self, x: np.ndarray) -> tuple[float, float]:
        raise NotImplementedError

    def step(self, obs: Observation) -> Command:
        c_l, c_r = self.act_vector(self._vector(obs))
        w = self.omega_rad_s
        c_l = min(max(float(c_l), -w), w)
        c_r = min(max(float(c_r), -w), w)
        return Command(self.MOTION, c_l, c_r, self.REASON)


class Agent:
    """The strategy name ``agent``: an episode of `climb/CrossSphere-v0` driven by a policy
    that is no climb strategy. `climb record` cannot run it (the policy was outside)."""

    def __init__(self, config: Any) -> None:
        raise StrategyError("strategy 'agent' names a policy that drove climb.env "
                            "(climb/CrossSphere-v0); it cannot be run by climb record: run the "
                            "policy in the environment, or give a strategy class")

    def step(self, obs: Observation) -> Command:  # pragma: no cover - never constructed
        raise StrategyError("strategy 'agent' cannot run")
