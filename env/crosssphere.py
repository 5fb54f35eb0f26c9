"""`climb/CrossSphere-v0`: a climb trial as a Gymnasium environment (docs/learning.md).

The environment is climb itself: an episode is a trial of one `TrialConfig` in one of
climb's engines, built with `climb.record.engines.make_world`, settled and stepped by
`climb.record.episode.Episode` (the scene's start, the sensing, the contact window, the
end conditions) and written by `climb.record.runner.EpisodeLog`, the code `climb record`
runs; only who chooses the commands differs (an agent's actions, not a strategy).

- action: ``[c_left_rad_s, c_right_rad_s]``, the two sprocket commands (rad/s), float64,
  in ``[-control.omega_rad_s, control.omega_rad_s]``; an action of another shape, not
  finite or outside the box raises `EnvError`. A `climb.env.policy.CommandAction` (what
  `StrategyPolicy` returns) also carries the strategy's motion label and reason.
- observation: float32, `climb.env.observation.FIELDS` (units there); ``info["observation"]``
  is the full `climb.strategy.Observation`.
- one ``step`` = one control period (``control.rate_hz``); ``terminated`` when an end
  condition of the scene fires (``climbed_over``, ``tipped_over``, the ``stop_rules``
  such as ``riding_steady``; ``info["termination_reason"]``), ``truncated`` at
  ``duration_s``. The last info holds
  ``outcome``, ``failure_mode``, ``t_outcome_s``, ``status`` and ``outcome_reason``:
  `climb analyze`'s classification of the episode (`climb.env.sinks.MemorySink.outcome`).
- ``reset(seed=s)``: the trial of `climb record --seed s`; with ``world=`` (a [random]
  table or an experiment file) world s of it, as `climb sweep` draws it (its trial seed
  is the world's draw). ``reset()`` without a seed draws s from the environment's
  generator: an integer below 2**31 - 1, or below the table's ``samples``.
- reward: ``reward(obs, info) -> float``, by default `progress_reward`.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, cast

import gymnasium as gym
import numpy as np

from climb.config import TrialConfig
from climb.errors import ClimbError
from climb.env import observation as ov
from climb.env.policy import AGENT
from climb.env.sinks import MemorySink, Tee
from climb.strategies.contract import Command

if TYPE_CHECKING:
    from climb.record.recorder import TrialRecorder
    from climb.sweep.experiment import RandomSpec

__all__ = ["CrossSphereEnv", "EnvError", "progress_reward"]

#: The environment's id (registered by ``import climb.env``; Gymnasium 1.x has no entry points).
ENV_ID = "climb/CrossSphere-v0"
#: Trial seeds drawn by an unseeded reset without ``world=``: below this.
SEED_LIMIT = 2**31 - 1
#: Reward per metre of `info` ``sphere_progress_m`` / ``retreat_m``, and for the outcome.
PROGRESS_PER_M = 10.0
OUTCOME_REWARD = {"climbed": 10.0, "tipped": -10.0}


class EnvError(ClimbError, ValueError):
    """A bad action, option or call order of the environment (names the value)."""


def progress_reward(obs: np.ndarray, info: dict[str, Any]) -> float:
    """The default reward: 10 per metre the sphere moves back along the robot
    (``sphere_progress_m``), -10 per metre the robot falls behind where it started
    (``retreat_m``), and at the last step +10 if `climb analyze` says climbed, -10 tipped."""
    r = PROGRESS_PER_M * (info["sphere_progress_m"] - info["retreat_m"])
    return r + OUTCOME_REWARD.get(info.get("outcome") or "", 0.0)


def _overrides(config: dict[str, Any] | None) -> dict[str, Any]:
    from climb.strategies.registry import resolve_reference

    if config is None:
        return {}
    if not isinstance(config, dict):
        raise EnvError(f"config = {config!r}: give a dict of dotted fields, e.g. "
                       "{'physics.engine': 'mujoco', 'start.y0_m': -0.06}")
    out = dict(config)
    if isinstance(out.get("control.strategy"), str):
        out["control.strategy"] = resolve_reference(out["control.strategy"])
    return out


def _load_world(world: Any, overrides: dict[str, Any]) -> tuple[TrialConfig, Any, str]:
    """(base config, [random] spec, source) of ``world=``: a path to an experiment file
    (its [base] and [random]) or a [random] table; validated by climb sweep's code."""
    from climb.config import load_toml
    from climb.errors import SweepError
    from climb.sweep.experiment import experiment_from_dict

    if isinstance(world, (str, Path)):
        source = str(world)
        try:
            data = load_toml(world)
        except ClimbError as exc:
            raise SweepError(str(exc)) from None
        table = data.get("random")
        if not isinstance(table, dict):
            raise SweepError(f"{source}: no [random] table (world= needs an experiment file "
                             "with [random] worlds, or the table itself)")
        # its worlds: [base] and [random] (an experiment file's, or a tuning file's worlds);
        # its [grid] is not used (the environment's config is the grid point)
        data = {k: v for k, v in data.items() if k in ("name", "description", "base", "random")}
    elif isinstance(world, dict):
        source, table, data = "world", world, {"name": "world"}
    else:
        raise EnvError(f"world = {world!r}: give an experiment file's path or its [random] table")
    samples = table.get("samples")
    counted = isinstance(samples, int) and not isinstance(samples, bool) and samples >= 1
    # climb sweep's validation of the file, on its first world only (not all of them); a
    # bad or missing `samples` goes through as it is, for climb sweep's line
    exp = experiment_from_dict({**data, "name": data.get("name", "world"),
                                "random": {**table, "samples": 1 if counted else samples}},
                               source, overrides)
    spec = replace(cast("RandomSpec", exp.random), samples=cast(int, samples))
    if "control.omega_rad_s" in spec.fields:
        raise EnvError(f"{source}: [random] draws control.omega_rad_s, which bounds the action "
                       "space: keep it fixed")
    return exp.base, spec, source


class CrossSphereEnv(gym.Env):
    """climb's trial as a Gymnasium environment (module docstring; docs/learning.md).

    Args:
        config: dotted config fields, as ``climb record --set`` takes them
            (``{"physics.engine": "mujoco", "duration_s": 6.0}``); a bad key or value
            raises the same one-line `ConfigError` (``config: ...``).
        world: an experiment file's path or a [random] table: ``reset(seed=i)`` runs its
            world i (`climb sweep`'s draw, in this config's engine; the file's [base]
            applies before `config`, its [grid] is not used).
        reward: ``reward(obs, info) -> float`` (default `progress_reward`).
    """

    metadata = {"render_modes": []}

    def __init__(self, config: dict[str, Any] | None = None, world: Any = None,
                 reward: Callable[[np.ndarray, dict[str, Any]], float] | None = None,
                 render_mode: str | None = None) -> None:
        if render_mode is not None:
            raise EnvError(f"render_mode = {render_mode!r}: the environment does not render "
                           "(replay a recording: climb.env.RecordTrial, then climb replay)")
        overrides = _overrides(config)
        overrides.setdefault("control.strategy", AGENT)
        self._random = None
        self._world_source = ""
        if world is None:
            self._base = TrialConfig().with_overrides(overrides, source="config")
        else:
            self._base, self._random, self._world_source = _load_world(world, overrides)
        self._reward = reward if reward is not None else progress_reward
        if not callable(self._reward):
            raise EnvError(f"reward = {reward!r}: give a callable reward(obs, info) -> float")
        w = self._base.control.omega_rad_s
        self.action_space = gym.spaces.Box(-w, w, shape=(2,), dtype=np.float64)
        self.observation_space = gym.spaces.Box(ov.LOW, ov.HIGH, dtype=np.float32)
        self._loaded: dict[str, Any] = {}
        self._record_dir: Path | None = None
        self._final_policy: Any = None
        self._recorder: Any = None
        self._world: Any = None
        self._episode: Any = None
        self._log: Any = None
        self._memory: Any = None
        self._reading: Any = None
        self._vector: Any = None
        self._over = True
        self.trial_config: TrialConfig | None = None
        """The current episode's config (None before the first reset)."""

    # ------------------------------------------------------------------ configuration
    @property
    def base_config(self) -> TrialConfig:
        """The config every episode starts from (before the seed and the world draw)."""
        return self._base

    def set_strategy_name(self, name: str) -> None:
        """Name the policy in the episodes' configs (``control.strategy``, hence trial ids,
        file names and the recordings' metadata) from the next reset on."""
        self._base = self._base.with_overrides({"control.strategy": name}, source="strategy")

    def record_to(self, out_dir: str | Path | None, final_policy: Any = None) -> None:
        """Write every episode from the next reset on as a recording in `out_dir` (None:
        stop); `final_policy` answers the last observation, which no action follows."""
        self._record_dir = None if out_dir is None else Path(out_dir)
        self._final_policy = final_policy

    def episode_config(self, seed: int) -> TrialConfig:
        """The trial of ``reset(seed=seed)``: the seed's (`climb record --seed`), or with
        ``world=`` world `seed` of the table (`climb sweep`'s)."""
        if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise EnvError(f"seed = {seed!r}: give an integer >= 0")
        if self._random is None:
            return self._base.with_overrides({"seed": int(seed)}, source="seed")
        from climb.sweep.experiment import world_config

        return world_config(self._base, self._random, int(seed), self._world_source)

    # ------------------------------------------------------------------ the loop
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if options:
            raise EnvError(f"options = {options!r}: the environment takes none (choose the "
                           "trial with seed=, the worlds with world=)")
        self._end("interrupted")
        if seed is None:
            high = self._random.samples if self._random is not None else SEED_LIMIT
            seed = int(self.np_random.integers(0, high))
        cfg = self.episode_config(seed)
        self._begin(cfg)
        r = self._reading
        vec = self._vector(r.obs)
        self._last_vec = vec
        info = {"observation": r.obs, "t_s": r.obs.t_s, "step": 0, "config": cfg,
                "trial_id": cfg.trial_id, "seed": cfg.seed,
                "world": seed if self._random is not None else None}
        return vec.copy(), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._episode is None or self._over:
            raise EnvError("step() without an episode: call reset() first (after the end of an "
                           "episode too)")
        episode = self._episode
        cmd = self._command(action)
        self._log.step(self._reading, cmd)
        prev = self._reading.obs
        advanced = episode.ended is None and not episode.done
        if advanced:
            self._reading = episode.advance(cmd)
            vec = self._last_vec = self._vector(self._reading.obs)
        else:  # the episode ended at this very step (t = 0, or duration_s shorter than a period)
            vec = self._last_vec
        obs = self._reading.obs
        terminated = episode.ended is not None
        truncated = not terminated and episode.done
        info: dict[str, Any] = {"observation": obs, "t_s": obs.t_s, "step": episode.k,
                                "termination_reason": episode.ended or ("duration" if truncated else None)}
        info.update(self._progress(prev, obs))
        if terminated or truncated:
            last = cmd
            if advanced and self._final_policy is not None:
                last = self._command(self._final_policy.act(vec.copy(), dict(info)))
            if advanced:
                self._log.step(self._reading, last)
            info.update(self._finish(info["termination_reason"]))
        reward = float(self._reward(vec, info))
        return vec.copy(), reward, terminated, truncated, info

    def close(self) -> None:
        self._end("interrupted")
        super().close()

    # ------------------------------------------------------------------ internals
    def _strategy(self, name: str) -> Any:
        loaded = self._loaded.get(name)
        if loaded is None:
            from climb.strategies.loader import load_strategy

            loaded = self._loaded[name] = load_strategy(name)
        return loaded

    def _begin(self, cfg: TrialConfig) -> None:
        from climb.record.engines import make_world
        from climb.record.episode import Episode
        from climb.record.runner import EpisodeLog
        from climb.record.scene import draw_perturbation

        loaded = self._strategy(cfg.control.strategy)
        self.trial_config = cfg
        self._wall0 = time.perf_counter()
        pert = draw_perturbation(cfg)
        # as run_trial: the trial's lock first, the writer once the world has settled
        record_dir = self._record_dir
        lock = self._claim(record_dir / f"{cfg.file_stem}.mcap") if record_dir is not None else None
        recorder = None
        try:
            world = self._world = make_world(cfg)
            episode = Episode(world, cfg, keep_window=lock is not None)
            episode.settle(pert)
            if lock is not None:
                from climb.record.recorder import TrialRecorder

                recorder = TrialRecorder(cast(Path, record_dir) / f"{cfg.file_stem}.mcap", lock=lock)
            self._memory = MemorySink()
            writer = self._memory if recorder is None else Tee(recorder, self._memory)
            self._log = EpisodeLog(episode, cast("TrialRecorder", writer), loaded, pert)  # its write/add_* calls
            self._reading = episode.start()
        except BaseException:
            if recorder is not None:
                recorder.abort()
            elif lock is not None:
                lock.discard()
            self._close_world()
            raise
        self._recorder = recorder
        self._episode, self._over = episode, False
        self._vector = ov.ObservationVector(cfg.ground.slope_deg)
        rc = cfg.robot
        self._behind_x_m = -(rc.length_m / 2 + rc.sprocket_radius_m + cfg.obstacle_list[0].footprint_radius_m)
        frame = self._reading.obs.frame
        fx, fy, _ = _heading(frame.q, cfg.ground.slope_deg)
        self._start_xy, self._start_dir = self._ground_xy(frame.origin, cfg), (fx, fy)

    def _claim(self, path: Path) -> Any:
        """The trial's lock in the recording folder (`climb.record.runner`'s: one line when
        the folder holds this trial already)."""
        from climb.record.runner import claim_output

        return claim_output(path)

    def _command(self, action: Any) -> Command:
        carried = getattr(action, "command", None)
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise EnvError(f"action {action!r}: expected [c_left_rad_s, c_right_rad_s], "
                           "two numbers") from None
        if a.shape != (2,):
            raise EnvError(f"action of shape {a.shape}: expected shape (2,), "
                           "[c_left_rad_s, c_right_rad_s]")
        w = self._base.control.omega_rad_s
        if not (np.isfinite(a).all() and (np.abs(a) <= w * (1 + 1e-9)).all()):
            raise EnvError(f"action {a.tolist()}: outside the action space: each sprocket "
                           f"command finite and within +-control.omega_rad_s = {w:g} rad/s")
        c_l, c_r = float(a[0]), float(a[1])
        if (isinstance(carried, Command) and carried.c_left_rad_s == c_l
                and carried.c_right_rad_s == c_r):
            return carried
        return Command(0, c_l, c_r, AGENT)

    def _ground_xy(self, p, cfg: TrialConfig) -> tuple[float, float]:
        if cfg.ground.slope_deg:
            from climb.geometry import ground_quat, quat_conj, quat_rotate

            p = quat_rotate(quat_conj(ground_quat(cfg.ground.slope_deg)), p)
        return p[0], p[1]

    def _advance_m(self, obs: Any) -> float:
        x, y = self._ground_xy(obs.frame.origin, cast(TrialConfig, self.trial_config))
        return (x - self._start_xy[0]) * self._start_dir[0] + (y - self._start_xy[1]) * self._start_dir[1]

    def _progress(self, prev: Any, obs: Any) -> dict[str, float]:
        b = self._behind_x_m
        progress = max(prev.sphere_robot[0], b) - max(obs.sphere_robot[0], b)
        adv_prev, adv = self._advance_m(prev), self._advance_m(obs)
        return {"sphere_progress_m": progress, "advance_m": adv,
                "retreat_m": max(0.0, -adv) - max(0.0, -adv_prev)}

    def _finish(self, reason: str) -> dict[str, Any]:
        """End the episode with `reason`: the end line, the final metadata, the file
        closed (when recording), the world closed; the outcome from the messages."""
        self._over = True
        guard = getattr(getattr(self._final_policy, "controller", None), "guard_fired", 0)
        try:
            summary = self._log.finish(reason, self._reading.t_ns, guard)
            meta = dict(summary.pop("trial_config"))
            meta.update(termination_reason=reason, wall_time_s=f"{time.perf_counter() - self._wall0:.3f}",
                        **summary)
            out: dict[str, Any] = {}
            cfg = self.trial_config
            if self._recorder is not None and reason == "interrupted" and not self._memory.records:
                recorder, self._recorder = self._recorder, None  # left before its first step:
                Path(recorder.abort()).unlink(missing_ok=True)    # nothing worth a file
            elif self._recorder is not None:
                recorder, self._recorder = self._recorder, None
                try:
                    recorder.add_metadata("trial", meta)
                    out["recording"] = Path(recorder.close())
                except BaseException:
                    recorder.abort()
                    raise
            else:
                self._memory.add_metadata("trial", meta)
            if reason != "interrupted":
                out.update(self._memory.outcome(cfg, reason))
            return out
        finally:
            self._memory = None
            self._close_world()

    def _end(self, reason: str) -> None:
        """Abandon the episode in progress, if any (`reset` or `close` before its end): its
        recording is finished with termination reason `reason` (no outcome)."""
        if self._episode is not None and not self._over:
            self._finish(reason)
        self._close_world()

    def _close_world(self) -> None:
        world, self._world = self._world, None
        self._episode = None
        if world is not None:
            world.close()


def _heading(q, slope_deg: float) -> tuple[float, float, float]:
    """The robot's x axis in the ground's frame."""
    from climb.geometry import ground_quat, quat_conj, quat_mul, quat_rotate

    if slope_deg:
        q = quat_mul(quat_conj(ground_quat(slope_deg)), q)
    fx, fy, fz = quat_rotate(q, (1.0, 0.0, 0.0))
    n = math.hypot(fx, fy) or 1.0
    return fx / n, fy / n, fz
