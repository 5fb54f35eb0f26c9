"""One trial, start to file: the runner drives an episode with a strategy and records it.

    config --> world (make_world: the engine of physics.engine) --> Episode (record/episode.py):
               settle, then every control step:
                  Reading (record/sensor.py: readers -> observe) -> strategy.step -> Command
                  StepRecord -> TrialRecorder (/tf, /robot/state, /sphere/state,
                                               /obstacles/state, /contacts, /contacts/window,
                                               /stability, /command, /events)
                  advance (the control period's physics steps) -> end conditions (record/scene.py)
               --> metadata `trial` --> NAME.mcap  (`run_trial` returns a `TrialResult`)

Where the world starts and when it ends is the scene's (record/scene.py); the stepping is
the episode's, the same for every world and every driver (`climb.env` drives the same
episode from an agent). The pose at t = 0 is recorded (``start_pose`` metadata). Besides
the scene's end conditions a trial ends at ``duration_s`` of simulated time
(``duration``), on the caller's stop flag (``interrupted``: Ctrl-C / SIGTERM in `climb
record`) or past its time limit (``timeout``: ``wall_limit_s``, record/limits.py, even
inside a strategy step that never returns). ``interrupted`` and ``timeout`` trials did
not run their course: they have no outcome (`climb analyze` gives them their own status).
The early stops only happen with ``stop_early = true`` (default); they are the
recorder's opinion, `climb analyze` classifies from the recorded poses on its own.
"""

from __future__ import annotations

import json
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from climb import __version__
from climb.config import TrialConfig
from climb.engines import engine_spec
from climb.errors import RecordError, StrategyError
from climb.strategies.contract import Strategy, check_command
from climb.strategies.loader import LoadedStrategy, load_strategy
from climb.record import messages_out as mo
from climb.record.engines import Engine, make_world
from climb.record.episode import Episode, control_substeps
from climb.record.limits import TrialStop, WallLimit, abandoned_trial, interruptible
from climb.record.limits import pending as stop_pending
from climb.record.model_hash import model_sha256
from climb.record.recorder import TrialRecorder
from climb.record.recorder import prestart as prestart_writer
from climb.record.scene import StartPerturbation, draw_perturbation
from climb.schemas.messages import SCHEMA_VERSION

__all__ = ["EpisodeLog", "TrialResult", "control_substeps", "record_episode", "run_trial"]


@dataclass(frozen=True)
class TrialResult:
    """What `run_trial` made: the finished file, why the trial ended and its `trial` metadata."""

    path: Path
    reason: str
    """The termination reason (``duration``, ``climbed_over``, ``interrupted``, ...)."""
    metadata: dict[str, str] = field(default_factory=dict)
    """The file's final ``trial`` metadata record."""

    def __fspath__(self) -> str:
        """A result is path-like (its file): ``read_trial(run_trial(cfg, out))`` works."""
        return str(self.path)


def _trial_meta(cfg: TrialConfig, period_s: float, loaded: LoadedStrategy,
                world: Engine | None = None) -> dict[str, str]:
    from importlib.metadata import version

    engine: dict[str, str] = {}
    if world is not None:  # the engine's own version under its name (and older readers' keys)
        spec = engine_spec(world.engine_name)
        engine = {"physics_engine": world.engine_name, "physics_engine_version": world.engine_version}
        engine.update({key: world.engine_version for key in spec.version_keys})
    return {**engine, "config": cfg.canonical_json(), "trial_id": cfg.trial_id, "seed": str(cfg.seed),
            "strategy": cfg.control.strategy, "strategy_reference": loaded.reference,
            "strategy_sha256": loaded.source_sha256, "y0_m": repr(cfg.start.y0_m),
            "strategy_sources": json.dumps(dict(loaded.sources), sort_keys=True),
            "schema_version": SCHEMA_VERSION, "climb_version": __version__,
            "model_sha256": model_sha256(),
            "pybullet_version": version("pybullet"), "mcap_version": version("mcap"),
            "python_version": platform.python_version(), "physics_step_s": repr(cfg.physics.timestep_s),
            "control_rate_hz": repr(1.0 / period_s), "log_rate_hz": repr(1.0 / period_s)}


def run_trial(cfg: TrialConfig, out_dir: str | Path, *, should_stop: Callable[[], bool] | None = None,
              view: dict[str, Any] | None = None, loaded: LoadedStrategy | None = None) -> TrialResult:
    """Simulate one trial and write ``out_dir / (cfg.file_stem + ".mcap")``.

    Returns:
        `TrialResult`: the file's path, the termination reason and the final metadata.

    `should_stop` is polled every control step; when it returns True (or a signal handler
    called `record.limits.request_stop`) the trial ends with termination reason
    ``interrupted`` and the file is still finished and named. Past the time limit
    (``cfg.wall_limit_used_s`` of the process's CPU time, record/limits.py) it ends the same way with reason
    ``timeout``, even inside a strategy's ``step`` that does not return. A stop before
    t = 0 records nothing: `record.limits.TrialStop` is raised (a timeout: `StrategyError`
    for the constructor, `RecordError` for settling).
    `view`: stream the trial live to rerun as well (`record.recorder.TrialRecorder`).
    `loaded`: the strategy already loaded (`climb.strategy.load_strategy` of
    ``control.strategy``), else it is loaded here.

    The strategy (``control.strategy``, see climb/strategy.py) is loaded and constructed
    before anything is simulated or written: a missing file or class, a class without
    ``step`` or a failing constructor raise `StrategyError` and no file is created. A step
    that raises or returns a bad command (`check_command`) stops the trial at that step:
    the ``trial`` metadata gets ``termination_reason = "error"`` and the message, and the
    file keeps its ``.part`` name (never a finished-looking recording); the error is raised.
    """
    out = Path(out_dir) / f"{cfg.file_stem}.mcap"
    if loaded is None:
        loaded = load_strategy(cfg.control.strategy)
    control_substeps(cfg)  # a rate the physics cannot run: one line before anything is built
    with WallLimit(cfg.wall_limit_used_s) as wall:
        lock = claim_output(out)
        wall.on_abandon(lambda reason: lock.discard())  # a strategy that never returns: limits.py
        try:
            with interruptible():
                controller = loaded.build(cfg)
        except TrialStop as stop:
            lock.discard()
            if stop.reason == "timeout":
                raise StrategyError(f"strategy {cfg.control.strategy!r}: its constructor did not "
                                    f"return within the trial's time limit "
                                    f"({wall.limit_s:g} s, wall_limit_s); nothing recorded") from None
            raise
        except BaseException:
            lock.discard()
            raise
        pert = draw_perturbation(cfg)
        wall0 = time.perf_counter()
        prestart_writer()  # the writer process starts while the world is built and settles
        try:
            world_cm = make_world(cfg)
        except BaseException:
            lock.discard()
            raise
        with world_cm as world:
            episode = Episode(world, cfg)
            try:
                with interruptible():
                    episode.settle(pert)
            except TrialStop as stop:
                lock.discard()
                if stop.reason == "timeout":
                    raise RecordError(f"settling did not finish within the trial's time "
                                      f"limit ({wall.limit_s:g} s, wall_limit_s); nothing "
                                      "recorded") from None
                raise
            except BaseException:
                lock.discard()
                raise
            writer = TrialRecorder(out, view=view, lock=lock)
            wall.on_abandon(lambda reason: abandoned_trial(
                writer, _trial_meta(cfg, episode.period_s, loaded, world), reason))
            try:
                reason, summary = record_episode(episode, writer, loaded, controller, pert,
                                                 should_stop=should_stop, wall=wall)
            except StrategyError as exc:
                _finalise_error(writer, cfg, episode.period_s, loaded, str(exc), world)
                raise
            except OSError as exc:  # a full disk while writing inline: one line, .part kept
                from climb.errors import TrialFileError
                from climb.outfiles import describe_os_error

                writer.abort()
                raise TrialFileError(f"{writer.part_path}: cannot write the recording "
                                     f"({describe_os_error(exc)}); the .part file is kept") from exc
            except BaseException:
                writer.abort()
                raise
        meta = dict(summary.pop("trial_config"))
        meta.update(termination_reason=reason, wall_time_s=f"{time.perf_counter() - wall0:.3f}",
                    **summary)
        try:
            writer.add_metadata("trial", meta)
            path = writer.close()
        except OSError as exc:
            from climb.errors import TrialFileError
            from climb.outfiles import describe_os_error

            writer.abort()
            raise TrialFileError(f"{writer.part_path}: cannot finish the recording "
                                 f"({describe_os_error(exc)}); the .part file is kept") from exc
        return TrialResult(Path(path), reason, {k: str(v) for k, v in meta.items()})


def claim_output(out: Path):
    """Take the trial's lock (climb/locks.py) before anything is built; refuse at once if
    another process records this trial or its finished file is already there."""
    from climb.locks import PartLock
    from climb.trialfile import PART_SUFFIX

    if out.exists():
        raise RecordError(f"{out}: a recording of this trial (same trial id) is already there; "
                          "it is kept: delete it to record the trial again, or choose another --out")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RecordError(f"{out.parent}: cannot create the output folder ({exc.strerror or exc})") from exc
    lock = PartLock(out.with_name(out.name + PART_SUFFIX))
    if out.exists():  # finished by another process between the check and the lock
        lock.release()
        raise RecordError(f"{out}: a recording of this trial (same trial id) was just finished "
                          "by another process; it is kept")
    return lock


def _finalise_error(writer: TrialRecorder, cfg: TrialConfig, period_s: float,
                    loaded: LoadedStrategy, message: str, world: Engine) -> None:
    """The strategy failed mid-trial: say so in the file, keep it a ``.part``."""
    try:
        meta = _trial_meta(cfg, period_s, loaded, world)
        meta.update(termination_reason="error", error=message)
        writer.add_metadata("trial", meta)
    finally:
        writer.abort()


class EpisodeLog:
    """`record_episode`'s writing, a step at a time, for a driver of its own (`climb.env`):
    constructing it writes the start (the ``trial_config`` metadata, the attachments,
    /scene); `step` writes one control step (its topics, the /events start and motion
    lines); `finish` the /events end line, and returns the summary for the final
    ``trial`` metadata (its "trial_config" entry is the metadata written at the start)."""

    def __init__(self, episode: Episode, writer: TrialRecorder, loaded: LoadedStrategy,
                 pert: StartPerturbation) -> None:
        world, cfg = episode.world, episode.cfg
        self.episode, self.writer, self.pert = episode, writer, pert
        self.meta = _trial_meta(cfg, episode.period_s, loaded, world)
        writer.add_metadata("trial_config", self.meta)
        for name, media_type, data in world.attachments():
            writer.add_attachment(name, media_type, data)
        writer.write("/scene", 0, mo.scene_update(0, world.geom, cfg.sphere.radius_m, cfg.control.region_b_m,
                                                  episode.sensor.shapes, world.ground_q))
        self.strategy = cfg.control.strategy
        self.last_motion: int | None = None
        self.switches = 0
        self.start_pose: dict[str, Any] | None = None

    def step(self, reading: Any, cmd: Any) -> None:
        """The current step (`reading`, the episode's) with the command chosen for it."""
        t_ns, obs, write = reading.t_ns, reading.obs, self.writer.write
        if self.start_pose is None:
            s_pos, pert = reading.states[0][3], self.pert
            self.start_pose = {"robot_origin_m": list(obs.frame.origin), "robot_orientation_xyzw": list(reading.q),
                               "sphere_center_m": list(s_pos), "sphere_robot_m": list(obs.sphere_robot),
                               "dx0_m": pert.dx_m, "dyaw_rad": pert.dyaw_rad}
            write("/events", t_ns, mo.log_msg(t_ns, f"start: sphere at robot-frame ({obs.sphere_robot[0]:.4f}, "
                                                    f"{obs.sphere_robot[1]:.4f}) m; strategy {self.strategy}"))
        self.writer.step(self.episode.record(cmd))  # /contacts/window, /tf, the states, /contacts, /stability, /command
        if cmd.motion != self.last_motion:
            if self.last_motion is not None:
                self.switches += 1
            write("/events", t_ns, mo.log_msg(t_ns, f"motion {self.last_motion} -> {cmd.motion}: {cmd.reason}"))
            self.last_motion = cmd.motion

    def finish(self, reason: str, t_end_ns: int, guard_fired: Any = 0) -> dict[str, Any]:
        """The end line at `t_end_ns` (the last step's time); the summary."""
        cfg = self.episode.cfg
        self.writer.write("/events", t_end_ns, mo.log_msg(t_end_ns, f"end: {reason} at t = {t_end_ns * 1e-9:.3f} s"))
        recorder_outcome = {"climbed_over": "climbed", "tipped_over": "tipped",
                            "interrupted": "none", "timeout": "none"}.get(reason, "not_climbed")
        return {"trial_config": self.meta, "start_pose": json.dumps(self.start_pose),
                "sim_duration_s": f"{t_end_ns * 1e-9:.6f}",
                "wall_limit_s": f"{cfg.wall_limit_used_s:g}",
                "recorder_outcome": recorder_outcome, "motion_switches": str(self.switches),
                "front_guard_fired": str(guard_fired)}


def record_episode(episode: Episode, writer: TrialRecorder, loaded: LoadedStrategy,
                   controller: Strategy, pert: StartPerturbation, *,
                   should_stop: Callable[[], bool] | None = None, wall: WallLimit | None = None
                   ) -> tuple[str, dict[str, Any]]:
    """Drive a settled `episode` with a strategy from t = 0 and write every step (`EpisodeLog`);
    return the termination reason and the summary for the final `trial` metadata (its
    "trial_config" entry is the metadata written at the start)."""
    cfg = episode.cfg
    log = EpisodeLog(episode, writer, loaded, pert)
    strategy = cfg.control.strategy
    limit_rad_s = cfg.control.omega_rad_s
    reason = "duration"
    log_step = log.step
    reading = episode.start()
    while True:
        obs = reading.obs
        try:
            with interruptible():  # a step that never returns is stopped (record/limits.py)
                raw_cmd = controller.step(obs)
        except TrialStop as stop:
            reason = stop.reason
            break
        except Exception as exc:
            from climb.strategies.contract import exception_line

            raise StrategyError(f"strategy {strategy!r} at t = {obs.t_s:.3f} s: step raised "
                                f"{exception_line(exc)}") from exc
        cmd = check_command(raw_cmd, strategy, obs.t_s, limit_rad_s)
        log_step(reading, cmd)
        # ---- end conditions
        if (should_stop is not None and should_stop()) or stop_pending() == "interrupted":
            reason = "interrupted"
            break
        if wall is not None and wall.expired():
            reason = "timeout"
            break
        if episode.ended is not None:
            reason = episode.ended
            break
        if episode.done:
            break
        reading = episode.advance(cmd)
    return reason, log.finish(reason, reading.t_ns, getattr(controller, "guard_fired", 0))
