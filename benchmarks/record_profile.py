"""Where a control step's time goes: per-stage microseconds on one recorded trial.

    python benchmarks/record_profile.py [--cpu] [--engine pybullet] [--duration 20] [--y0 -0.1425]

Re-runs the loop of `record.runner.record_episode` stage by stage on the default config (fa,
60 Hz) and times each stage with perf_counter: reading poses and velocities, reading
the contact set (`World.contacts`), the contact window (the force-carrying ground
contacts after each earlier physics step of the control period, ``sense.contact_window``:
`World.ground_points`, counted apart from the physics), sensing (`record.sense.observe`), the controller,
building the seven per-step dicts (`record.messages_out`), encoding them (orjson),
writing them with mcap's writer (`climb.trialfile.TrialWriter.write` minus the encoding),
handing the step over to the writer process (`record.recorder.TrialRecorder.step`, with
its batched pipe writes), and the physics (set_tracks + the physics steps). Prints one
line per stage: total ms and µs per control step. Single run: noisy on a busy machine;
``--cpu`` times the stages with the process's CPU time instead.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import orjson  # noqa: E402

from climb.config import TrialConfig  # noqa: E402
from climb.trialfile import TrialWriter  # noqa: E402
from climb.record import messages_out as mo  # noqa: E402
from climb.record.recorder import TrialRecorder  # noqa: E402
from climb.record.episode import StepRecord, control_substeps  # noqa: E402
from climb.record.scene import draw_perturbation, settle  # noqa: E402
from climb.record.sense import observe  # noqa: E402
from climb.record.engines import make_world  # noqa: E402
from climb.strategies.loader import load_strategy  # noqa: E402

STAGES = ("read poses", "read contacts", "contact window", "sense", "control", "build dicts", "encode (orjson)",
          "mcap add_message", "hand-over (process)", "physics")


def window_reader(w):
    """(read the window after one physics step, observe's keyword for it): the world's
    (point, force) pairs (``recent_ground``), or for code from before them its
    ``ground_contacts`` (``recent_contacts``), as the runner of that code does."""
    import inspect

    if "recent_ground" in inspect.signature(observe).parameters:
        return w.ground_points, "recent_ground"
    return w.ground_contacts, "recent_contacts"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--y0", type=float, default=-0.1425)
    ap.add_argument("--engine", default="pybullet", choices=("pybullet", "mujoco", "ode"))
    ap.add_argument("--floor", action="store_true",
                    help="instead: the engine's own calls that sensing needs (poses, velocities, the "
                         "contact set once and the robot's contacts after each earlier physics step), "
                         "with nothing done with their results, against the physics (pybullet, mujoco)")
    ap.add_argument("--cpu", action="store_true",
                    help="time each stage with process CPU time instead of wall time (less "
                         "sensitive to other load; the writer process's own CPU is not counted)")
    args = ap.parse_args()
    cfg = TrialConfig().with_overrides({"control.strategy": "fa", "start.y0_m": args.y0,
                                        "duration_s": args.duration, "stop_early": False,
                                        "physics.engine": args.engine})
    n_sub = control_substeps(cfg)
    if args.floor:
        return floor(cfg, n_sub, time.process_time if args.cpu else time.perf_counter)
    period_ns = round(n_sub * cfg.physics.timestep_s * 1e9)
    acc = dict.fromkeys(STAGES, 0.0)
    pc = time.process_time if args.cpu else time.perf_counter
    with tempfile.TemporaryDirectory() as tmp, make_world(cfg) as w:
        settle(w, cfg, draw_perturbation(cfg))
        writer = TrialWriter(Path(tmp) / "a.mcap")
        handover = TrialRecorder(Path(tmp) / "b.mcap", writer="process")
        geom, rc, cc = w.geom, cfg.robot, cfg.control
        ctrl = load_strategy(cc.strategy).build(cfg)
        n = int(cfg.duration_s * 1e9 // period_ns) + 1
        window, window_kw = window_reader(w)
        recent: list = []
        held = {} if cc.missing_point == "hold" else None
        sphere_size = cfg.obstacle_list[0].size_m
        for k in range(n):
            t_ns = k * period_ns
            t0 = pc()
            com, q = w.robot_com()
            lin, ang = w.robot_velocity()
            s_pos, s_q = w.obstacle_pose(0)
            s_lin, s_ang = w.obstacle_velocity(0)
            t1 = pc()
            contacts = w.contacts()
            t2 = pc()
            obs = observe(t_ns * 1e-9, contacts, com, q, s_pos, com_height_m=geom.com_height_m,
                          length_m=rc.length_m, width_m=rc.width_m, region_b_m=cc.region_b_m,
                          held=held, ground_points=cfg.sense.ground_points, **{window_kw: recent})
            t3 = pc()
            cmd = ctrl.step(obs)
            t4 = pc()
            o = obs.frame.origin
            states = [("sphere", "sphere", sphere_size, s_pos, s_q, s_lin, s_ang)]
            msgs = [("/tf", mo.frame_transform(t_ns, "robot", o, q)),
                    ("/tf", mo.frame_transform(t_ns, "sphere", s_pos, s_q)),
                    ("/robot/state", mo.body_state(t_ns, "robot", o, q, lin, ang)),
                    ("/sphere/state", mo.body_state(t_ns, "sphere", s_pos, s_q, s_lin, s_ang)),
                    ("/obstacles/state", mo.obstacle_states_msg(t_ns, states, obs, 0.0)),
                    ("/contacts", mo.contacts_msg(t_ns, contacts, obs)),
                    ("/stability", mo.stability_msg(t_ns, obs)),
                    ("/command", mo.command_msg(t_ns, "fa", cmd))]
            t5 = pc()
            for _, m in msgs:
                orjson.dumps(m)
            t6 = pc()
            if hasattr(writer, "write_many"):  # one control step's messages at once, as the recorder
                writer.write_many(t_ns, msgs)
            else:  # code from before write_many
                for topic, m in msgs:
                    writer.write(topic, t_ns, m)
            t7 = pc()
            handover.step(StepRecord(t_ns, o, q, lin, ang, states, contacts, [], obs, cmd, "fa", 0.0))
            t8 = pc()
            w.set_tracks(cmd.c_left_rad_s, cmd.c_right_rad_s)
            recent = []
            tw = 0.0
            for i in range(n_sub):
                w.step()
                if i < n_sub - 1:
                    tw0 = pc()
                    recent += window()
                    tw += pc() - tw0
            t9 = pc()
            for stage, dt in zip(STAGES, (t1 - t0, t2 - t1, tw, t3 - t2, t4 - t3, t5 - t4, t6 - t5,
                                          (t7 - t6) - (t6 - t5), t8 - t7, t9 - t8 - tw)):
                acc[stage] += dt
        writer.close()
        handover.close()
    import os

    print(f"{args.engine}: {n} control steps of {n_sub} physics steps ({cfg.control.rate_hz:g} Hz), "
          f"{'CPU' if args.cpu else 'wall'} time, load average {os.getloadavg()[0]:.2f}")
    phys = acc["physics"]
    for stage, total in acc.items():
        print(f"{stage:22s} {total * 1e3:8.1f} ms  {total / n * 1e6:7.1f} us/step  "
              f"{100 * total / phys:6.1f} % of physics")
    loop = sum(acc[k] for k in STAGES[:5])
    rec = sum(acc[k] for k in ("build dicts", "encode (orjson)", "mcap add_message"))
    print(f"{'closed loop (stages 1-5)':22s} {loop / n * 1e6:7.1f} us/step  {100 * loop / phys:6.1f} % of physics")
    print(f"{'recording inline':22s} {rec / n * 1e6:7.1f} us/step  {100 * rec / phys:6.1f} % of physics")


def floor(cfg, n_sub: int, pc) -> None:
    """The engine calls alone (see --floor), interleaved with the physics steps of a recorded
    trial's commands replayed open-loop, each timed apart."""
    import os

    from climb.record.runner import run_trial
    from climb.trialfile import read_trial

    with tempfile.TemporaryDirectory() as tmp:
        path = run_trial(cfg, tmp).path
        commands = [(c["c_left_rad_s"], c["c_right_rad_s"]) for c in read_trial(path).topic("/command").decoded()]
    reads = phys = 0.0
    with make_world(cfg) as w:
        settle(w, cfg, draw_perturbation(cfg))
        if cfg.physics.engine == "pybullet":
            p, c, robot, sphere, ground = w._p, w.client, w.robot_id, w.obstacle_ids[0], w.ground_id

            def now() -> None:
                p.getBasePositionAndOrientation(robot, physicsClientId=c)
                p.getBaseVelocity(robot, physicsClientId=c)
                p.getBasePositionAndOrientation(sphere, physicsClientId=c)
                p.getBaseVelocity(sphere, physicsClientId=c)
                p.getContactPoints(bodyA=robot, physicsClientId=c)
                p.getContactPoints(bodyA=sphere, bodyB=ground, physicsClientId=c)

            def window() -> None:
                p.getContactPoints(bodyA=robot, physicsClientId=c)
        else:
            d, m, f = w.data, w.model, w._force
            mj = w._mj

            def window() -> None:
                for i in range(d.ncon):
                    mj.mj_contactForce(m, d, i, f)
                d.contact.geom[:d.ncon].tolist()

            def now() -> None:
                d.qpos[:14].tolist()
                d.qvel[:12].tolist()
                d.contact.pos[:d.ncon].tolist()
                d.contact.frame[:d.ncon].tolist()
                window()
        for cl, cr in commands[:-1]:
            t0 = pc()
            now()
            t1 = pc()
            win = 0.0
            w.set_tracks(cl, cr)
            for i in range(n_sub):
                w.step()
                if i < n_sub - 1:
                    t2 = pc()
                    window()
                    win += pc() - t2
            phys += pc() - t1 - win
            reads += t1 - t0 + win
    n = len(commands) - 1
    print(f"{cfg.physics.engine}: engine calls for sensing alone, {n} control steps, load average "
          f"{os.getloadavg()[0]:.2f}")
    print(f"  engine reads  {reads / n * 1e6:7.1f} us/step")
    print(f"  physics       {phys / n * 1e6:7.1f} us/step")
    print(f"  reads / physics {100 * reads / phys:5.1f} %")


if __name__ == "__main__":
    main()
