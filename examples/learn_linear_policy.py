"""The learning baseline of climb/CrossSphere-v0 (docs/learning.md): CMA-ES over the linear
policy of examples/linear_policy.py, trained in the environment on the tuning worlds.

    nice -n 10 python examples/learn_linear_policy.py --minutes 40 --workers 2 --out data/learn
    nice -n 10 climb sweep examples/benchmark-linear.toml --samples 40 --out data/bench-linear --workers 2

Training: each generation draws a batch of (world, engine) pairs from the worlds of
``--worlds`` (default data/experiments/tune.toml: the worlds `robust` was tuned on, never
the benchmark's evaluation worlds) x pybullet, MuJoCo, ODE; every candidate of the
generation runs the same batch (`climb.env.CrossSphereEnv`, ``reset(seed=world)``) and
is scored by its mean return (the environment's default reward, `climb.env.progress_reward`).
CMA-ES is `cmaes` (numpy only; climb's dependency for optuna's sampler). It stops after
``--minutes`` of wall time or ``--generations``; the distribution's mean is the policy,
written into examples/linear_policy.py's WEIGHTS with the budget spent (``--write``).
The log of every generation goes to OUT/generations.jsonl.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import re
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import linear_policy  # noqa: E402  (examples/linear_policy.py: the policy and its weights)

ENGINES = ("pybullet", "mujoco", "ode")
_ENVS: dict = {}
_WORLDS = ""


def _init(worlds: str) -> None:
    global _WORLDS
    _WORLDS = worlds
    try:
        os.nice(0)
    except OSError:
        pass


def episode(task: tuple) -> tuple[float, str | None, float]:
    """Run `params` on world `world` in `engine`: (return, outcome, CPU seconds)."""
    import gymnasium as gym

    import climb.env as cenv

    params, world, engine = task
    c0 = time.process_time()
    env = _ENVS.get(engine)
    if env is None:
        env = _ENVS[engine] = gym.make(cenv.ENV_ID, world=_WORLDS, config={"physics.engine": engine})
    obs, info = env.reset(seed=int(world))
    v = float(env.action_space.high[0])
    total = 0.0
    while True:
        c_l, c_r = linear_policy.commands(params, obs, v)
        obs, r, term, trunc, info = env.step(np.array([c_l, c_r]))
        total += r
        if term or trunc:
            return total, info.get("outcome"), time.process_time() - c0


def _n_worlds(path: str) -> int:
    from climb.config import load_toml

    return int(load_toml(path)["random"]["samples"])


def write_weights(path: Path, params: np.ndarray, meta: dict) -> None:
    """Replace the WEIGHTS block of examples/linear_policy.py."""
    text = path.read_text()
    block = ("# --- weights: written by examples/learn_linear_policy.py (do not edit by hand) ---\n"
             f"WEIGHTS = {json.dumps({'params': [round(float(p), 8) for p in params], 'meta': meta})}\n"
             "# --- end of weights ---")
    new, n = re.subn(r"# --- weights:.*?# --- end of weights ---", lambda m: block, text, flags=re.S)
    if n != 1:
        raise SystemExit(f"{path}: no WEIGHTS block to replace")
    path.write_text(new)


def main(argv: list[str] | None = None) -> int:
    from cmaes import CMA

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default="data/experiments/tune.toml", help="the training worlds ([random])")
    ap.add_argument("--minutes", type=float, default=40.0, help="wall-time budget (min)")
    ap.add_argument("--generations", type=int, default=10**6, help="at most this many generations")
    ap.add_argument("--popsize", type=int, default=12, help="candidates per generation")
    ap.add_argument("--batch", type=int, default=12, help="(world, engine) episodes per candidate")
    ap.add_argument("--sigma", type=float, default=0.3, help="CMA-ES initial step size")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("data/learn"))
    ap.add_argument("--write", type=Path, default=HERE / "linear_policy.py",
                    help="the policy file whose WEIGHTS get the result ('-': none)")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    n_worlds = _n_worlds(args.worlds)
    tasks_all = [(w, e) for w in range(n_worlds) for e in ENGINES]
    rng = np.random.default_rng(args.seed)
    mean0 = np.asarray(linear_policy.WEIGHTS["params"], dtype=np.float64) * 0.0
    mean0[-2:] = 1.5  # start: both tracks forward at tanh(1.5) v, the `baseline`'s drive
    opt = CMA(mean=mean0, sigma=args.sigma, population_size=args.popsize, seed=args.seed)
    log = (args.out / "generations.jsonl").open("w")
    t0, cpu = time.perf_counter(), 0.0
    episodes = 0
    ctx = multiprocessing.get_context("forkserver")
    with ctx.Pool(args.workers, initializer=_init, initargs=(args.worlds,)) as pool:
        gen = 0
        while gen < args.generations and time.perf_counter() - t0 < args.minutes * 60:
            pick = rng.choice(len(tasks_all), size=args.batch, replace=False)
            batch = [tasks_all[i] for i in pick]
            cands = [opt.ask() for _ in range(args.popsize)]
            jobs = [(c, w, e) for c in cands for (w, e) in batch]
            res = pool.map(episode, jobs, chunksize=1)
            episodes += len(res)
            cpu += sum(r[2] for r in res)
            scores = []
            for k, c in enumerate(cands):
                rs = res[k * args.batch:(k + 1) * args.batch]
                scores.append((float(np.mean([r[0] for r in rs])),
                               sum(r[1] == "climbed" for r in rs)))
            opt.tell([(c, -s[0]) for c, s in zip(cands, scores)])
            gen += 1
            rec = {"generation": gen, "episodes": episodes, "wall_s": round(time.perf_counter() - t0, 1),
                   "cpu_s": round(cpu, 1), "mean_return": round(float(np.mean([s[0] for s in scores])), 3),
                   "best_return": round(max(s[0] for s in scores), 3),
                   "climbed_share": round(sum(s[1] for s in scores) / (args.batch * args.popsize), 3)}
            log.write(json.dumps(rec) + "\n")
            log.flush()
            print(json.dumps(rec), flush=True)
    params = np.asarray(opt.mean, dtype=np.float64)
    np.save(args.out / "mean.npy", params)
    meta = {"command": "python examples/learn_linear_policy.py " + " ".join(argv if argv is not None else sys.argv[1:]),
            "worlds": args.worlds, "engines": list(ENGINES), "generations": gen, "episodes": episodes,
            "episode_cpu_s": round(cpu, 1), "wall_s": round(time.perf_counter() - t0, 1),
            "popsize": args.popsize, "batch": args.batch, "sigma0": args.sigma, "seed": args.seed,
            "date": time.strftime("%Y-%m-%d")}
    (args.out / "result.json").write_text(json.dumps({"params": params.tolist(), "meta": meta}, indent=1))
    if str(args.write) != "-":
        write_weights(args.write, params, meta)
        print(f"wrote the weights into {args.write}")
    print(json.dumps(meta))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
