"""One trial, start to file: the runner owns the loop and the writer.

    config --> world (make_world: pybullet or MuJoCo) --> scene.settle --> loop every control step:
                  readers -> observe (sense.py) -> controller (control.py) -> set_tracks
                  messages_out -> TrialRecorder (/tf, /robot/state, /sphere/state,
                                                 /obstacles/state, /contacts, /contacts/window,
                                                 /stability, /command, /events)
               --> scene.EndCondition --> metadata `trial` --> NAME.mcap

Where the world starts and when it ends is the scene's (record/scene.py); the loop is the
same for every world. The pose at t = 0 is recorded (``start_pose`` metadata). Besides the
scene's end conditions a trial ends at ``duration_s`` of simulated time (``duration``), on
the caller's stop flag (``interrupted``: Ctrl-C / SIGTERM in `climb record`) or past its
time limit (``timeout``: ``wall_limit_s``, record/limits.py, even inside a strategy
step that never returns). ``interrupted`` and ``timeout`` trials did not run their course:
they have no outcome (`climb analyze` gives them their own status). The early stops only
happen with ``stop_early = true`` (default); they are the recorder's opinion, `climb
analyze` classifies from the recorded poses on its own.
"""

from __future__ import annotations

import json
import math
import platform
import time
from pathlib import Path
from typing import Any, Callable

from climb import __version__
from climb.config import TrialConfig
from climb.errors import RecordError, StrategyError
from climb.strategy import LoadedStrategy, Strategy, check_command, load_strategy
from climb.record import messages_out as mo
from climb.record.limits import TrialStop, WallLimit, abandoned_trial, interruptible
from climb.record.limits import pending as stop_pending
from climb.record.provenance import model_sha256
from climb.record.recorder import TrialRecorder
from climb.record.recorder import prestart as prestart_writer
from climb.record.sense import ground_pairs, observe
from climb.record.engine import Engine as World
from climb.record.engine import make_world
from climb.record.scene import EndCondition, StartPerturbation, draw_perturbation, settle
from climb.schemas.messages import SCHEMA_VERSION


def control_substeps(cfg: TrialConfig) -> int:
    """Physics steps per control step (the control period is substeps * timestep)."""
    n = round(1.0 / (cfg.control.rate_hz * cfg.physics.timestep_s))
    if n < 1:
        raise RecordError(f"control.rate_hz = {cfg.control.rate_hz} is faster than the physics "
                          f"(1 / physics.timestep_s = {1 / cfg.physics.timestep_s:.0f} Hz)")
    return n


def _trial_meta(cfg: TrialConfig, period_s: float, loaded: LoadedStrategy,
                world: World | None = None) -> dict[str, str]:
    from importlib.metadata import version

    engine = {} if world is None else {"physics_engine": world.engine_name,
                                       "physics_engine_version": world.engine_version}
    if world is not None and world.engine_name == "mujoco":
        engine["mujoco_version"] = world.engine_version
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
              view: dict[str, Any] | None = None) -> Path:
    """Simulate one trial and write ``out_dir / (cfg.file_stem + ".mcap")``; return its path.

    `should_stop` is polled every control step; when it returns True (or a signal handler
    called `record.limits.request_stop`) the trial ends with termination reason
    ``interrupted`` and the file is still finished and named. Past the time limit
    (``cfg.wall_limit_used_s`` of the process's CPU time, record/limits.py) it ends the same way with reason
    ``timeout``, even inside a strategy's ``step`` that does not return. A stop before
    t = 0 records nothing: `record.limits.TrialStop` is raised (a timeout: `StrategyError`
    for the constructor, `RecordError` for settling).
    `view`: stream the trial live to rerun as well (`record.recorder.TrialRecorder`).

    The strategy (``control.strategy``, see climb/strategy.py) is loaded and constructed
    before anything is simulated or written: a missing file or class, a class without
    ``step`` or a failing constructor raise `StrategyError` and no file is created. A step
    that raises or returns a bad command (`check_command`) stops the trial at that step:
    the ``trial`` metadata gets ``termination_reason = "error"`` and the message, and the
    file keeps its ``.part`` name (never a finished-looking recording); the error is raised.
    """
    out = Path(out_dir) / f"{cfg.file_stem}.mcap"
    loaded = load_strategy(cfg.control.strategy)
    n_sub = control_substeps(cfg)
    with WallLimit(cfg.wall_limit_used_s) as wall:
        lock = _claim(out)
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
        dt = cfg.physics.timestep_s
        period_s = n_sub * dt
        pert = draw_perturbation(cfg)
        wall0 = time.perf_counter()
        prestart_writer()  # the writer process starts while the world is built and settles
        try:
            world_cm = make_world(cfg)
        except BaseException:
            lock.discard()
            raise
        with world_cm as world:
            try:
                with interruptible():
                    settle(world, cfg, pert)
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
                writer, _trial_meta(cfg, period_s, loaded, world), reason))
            try:
                reason, summary = _loop(world, cfg, writer, n_sub, period_s, pert, should_stop,
                                        loaded, controller, wall)
            except StrategyError as exc:
                _finalise_error(writer, cfg, period_s, loaded, str(exc), world)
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
            return writer.close()
        except OSError as exc:
            from climb.errors import TrialFileError
            from climb.outfiles import describe_os_error

            writer.abort()
            raise TrialFileError(f"{writer.part_path}: cannot finish the recording "
                                 f"({describe_os_error(exc)}); the .part file is kept") from exc


def _ground_points(world: World) -> Callable[[], list]:
    """The world's ``ground_points`` (the force-carrying robot–ground contacts as (point,
    force) pairs), or the same from its ``ground_contacts`` for a world without it."""
    fast = getattr(world, "ground_points", None)
    if fast is not None:
        return fast
    from climb.record.sense import ground_pairs

    return lambda: ground_pairs(world.ground_contacts())


def _claim(out: Path):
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
                    loaded: LoadedStrategy, message: str, world: World) -> None:
    """The strategy failed mid-trial: say so in the file, keep it a ``.part``."""
    try:
        meta = _trial_meta(cfg, period_s, loaded, world)
        meta.update(termination_reason="error", error=message)
        writer.add_metadata("trial", meta)
    finally:
        writer.abort()


def _loop(world: World, cfg: TrialConfig, writer: TrialRecorder, n_sub: int, period_s: float,
          pert: StartPerturbation, should_stop: Callable[[], bool] | None,
          loaded: LoadedStrategy, controller: Strategy, wall: WallLimit | None = None
          ) -> tuple[str, dict[str, Any]]:
    """Write the trial from t = 0; return the termination reason and the summary for the
    final `trial` metadata (its "trial_config" entry is the metadata written at the start)."""
    geom = world.geom
    rc, cc = cfg.robot, cfg.control
    meta = _trial_meta(cfg, period_s, loaded, world)
    writer.add_metadata("trial_config", meta)
    for name, media_type, data in world.attachments():
        writer.add_attachment(name, media_type, data)
    strategy = cc.strategy
    limit_rad_s = cc.omega_rad_s
    obstacles = cfg.obstacle_list
    names = list(world.obstacle_names)
    shapes = [(n, ob.shape, ob.size_m) for n, ob in zip(names, obstacles)]
    writer.write("/scene", 0, mo.scene_update(0, geom, cfg.sphere.radius_m, cc.region_b_m, shapes,
                                              world.ground_q))
    slope_deg = cfg.ground.slope_deg
    end = EndCondition(cfg, period_s)
    n_steps = int(math.floor(cfg.duration_s / period_s + 1e-9))
    period_ns = round(period_s * 1e9)
    last_motion: int | None = None
    switches = 0
    reason = "duration"
    start_pose = None
    t_end_ns = 0
    write, step = writer.write, writer.step
    obstacle_pose, obstacle_velocity = world.obstacle_pose, world.obstacle_velocity
    held: dict | None = {} if cc.missing_point == "hold" else None
    window = cfg.sense.contact_window == "control_period"
    # The contact window (sense.contact_window): sensing reads the (point, force) pairs of the
    # earlier physics steps' force-carrying ground contacts; a recorder that keeps them
    # (/contacts/window) gets the contacts themselves, (physics step t_ns, contacts) each.
    records_window = window and getattr(writer, "records_window", True)
    ground_points = _ground_points(world)
    recent: list = []  # (point, force) pairs
    recent_steps: list = []  # (t_ns, contacts), for /contacts/window
    for k in range(n_steps + 1):
        t_ns = k * period_ns
        t_end_ns = t_ns
        com, q = world.robot_com()
        lin, ang = world.robot_velocity()
        states = [(*shape, *obstacle_pose(i), *obstacle_velocity(i)) for i, shape in enumerate(shapes)]
        _, _, _, s_pos, s_q, s_lin, s_ang = states[0]  # obstacle 0: /sphere/state
        contacts = world.contacts()
        obs = observe(t_ns * 1e-9, contacts, com, q, s_pos, com_height_m=geom.com_height_m,
                      length_m=rc.length_m, width_m=rc.width_m, region_b_m=cc.region_b_m, held=held,
                      ground_points=cfg.sense.ground_points, recent_ground=recent)
        try:
            with interruptible():  # a step that never returns is stopped (record/limits.py)
                raw_cmd = controller.step(obs)
        except TrialStop as stop:
            reason = stop.reason
            break
        except Exception as exc:
            from climb.strategy import exception_line

            raise StrategyError(f"strategy {strategy!r} at t = {obs.t_s:.3f} s: step raised "
                                f"{exception_line(exc)}") from exc
        cmd = check_command(raw_cmd, strategy, obs.t_s, limit_rad_s)
        origin = obs.frame.origin
        if start_pose is None:
            start_pose = {"robot_origin_m": list(origin), "robot_orientation_xyzw": list(q),
                          "sphere_center_m": list(s_pos), "sphere_robot_m": list(obs.sphere_robot),
                          "dx0_m": pert.dx_m, "dyaw_rad": pert.dyaw_rad}
            write("/events", t_ns, mo.log_msg(t_ns, f"start: sphere at robot-frame ({obs.sphere_robot[0]:.4f}, "
                                                    f"{obs.sphere_robot[1]:.4f}) m; strategy {strategy}"))
        # /tf (robot, sphere, other obstacles), /robot/state, /sphere/state, /obstacles/state,
        # /contacts, /stability, /command (built by record.messages_out in the writer
        # process, see record/recorder.py)
        if recent_steps:  # what this step's sensing read of the earlier physics steps
            writer.window(t_ns, recent_steps)
        step(t_ns, origin, q, lin, ang, s_pos, s_q, s_lin, s_ang, contacts, obs, strategy, cmd,
             states, slope_deg)
        if cmd.motion != last_motion:
            if last_motion is not None:
                switches += 1
            write("/events", t_ns, mo.log_msg(t_ns, f"motion {last_motion} -> {cmd.motion}: {cmd.reason}"))
            last_motion = cmd.motion
        # ---- end conditions
        if (should_stop is not None and should_stop()) or stop_pending() == "interrupted":
            reason = "interrupted"
            break
        if wall is not None and wall.expired():
            reason = "timeout"
            break
        if cfg.stop_early:
            ended = end.check(obs, q, states)
            if ended is not None:
                reason = ended
                break
        if k == n_steps:
            break
        world.set_tracks(cmd.c_left_rad_s, cmd.c_right_rad_s)
        recent = []
        recent_steps = []
        for i in range(n_sub):
            world.step()
            if window and i < n_sub - 1:
                if records_window:
                    ground = world.ground_contacts()
                    recent += ground_pairs(ground)  # all that sensing reads of these steps
                    recent_steps.append((t_ns + (i + 1) * period_ns // n_sub, ground))
                else:
                    recent += ground_points()
    write("/events", t_end_ns, mo.log_msg(t_end_ns, f"end: {reason} at t = {t_end_ns * 1e-9:.3f} s"))
    recorder_outcome = {"climbed_over": "climbed", "tipped_over": "tipped",
                        "interrupted": "none", "timeout": "none"}.get(reason, "not_climbed")
    return reason, {"trial_config": meta, "start_pose": json.dumps(start_pose), "sim_duration_s": f"{t_end_ns * 1e-9:.6f}",
                    "wall_limit_s": f"{cfg.wall_limit_used_s:g}",
                    "recorder_outcome": recorder_outcome, "motion_switches": str(switches),
                    "front_guard_fired": str(getattr(controller, "guard_fired", 0))}
