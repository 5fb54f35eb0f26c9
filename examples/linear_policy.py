"""A learned policy as a climb strategy: `climb record --strategy examples/linear_policy.py:LinearPolicy`.

The policy of climb/CrossSphere-v0's learning baseline (docs/learning.md): the two
sprocket commands are ``v * tanh(W f + b)``, v = ``control.omega_rad_s``, f the
`FEATURES` of the environment's observation vector (`climb.env.observation.FIELDS`),
each divided by its scale. `climb.env.VectorStrategy` builds the same vector from each
step's Observation that the environment gives the agent, so the policy runs here as it
ran in training.

`WEIGHTS` below is written by examples/learn_linear_policy.py (its command, budget and
result are recorded with it); the weights live in this file so that the strategy's
fingerprint (`strategy_sha256`) changes when they do.
"""

from __future__ import annotations

import numpy as np

from climb.env import VectorStrategy
from climb.env.observation import NAMES

#: The inputs (observation fields) and the scale each is divided by (order 1 after it).
FEATURES: tuple[tuple[str, float], ...] = (
    ("t_s", 20.0), ("y_m", 0.1), ("yaw_rad", 0.3), ("vx_m_s", 0.3), ("tilt_rad", 0.3),
    ("sphere_x_m", 0.3), ("sphere_y_m", 0.1), ("sphere_contact", 1.0),
    ("p2_x_m", 0.3), ("p2_y_m", 0.1), ("s_rad", 0.3), ("has_s", 1.0), ("obstacle_load_n", 50.0),
)
INDEX = np.array([NAMES.index(name) for name, _ in FEATURES])
SCALE = np.array([scale for _, scale in FEATURES], dtype=np.float64)
N_IN = len(FEATURES)
N_PARAMS = 2 * N_IN + 2

# --- weights: written by examples/learn_linear_policy.py (do not edit by hand) ---
WEIGHTS = {"params": [-0.5247466, 1.697136, 0.43301223, -0.9468514, -1.12443899, -0.90340051, 3.55572953, 1.96222961, -0.41843399, -4.57650256, 1.5455687, 0.73311774, -0.77570436, 1.76832973, -0.20846597, -1.06491844, -0.45945768, -1.24107396, 0.43335566, -1.36797089, -0.50720033, 2.43128821, 2.21772412, 3.0478206, 0.63729361, 1.13339872, 1.46965511, 2.47031006], "meta": {"command": "python examples/learn_linear_policy.py --minutes 45 --popsize 12 --batch 9 --sigma 0.5 --workers 2 --out data/learn", "worlds": "data/experiments/tune.toml", "engines": ["pybullet", "mujoco", "ode"], "generations": 31, "episodes": 3348, "episode_cpu_s": 1364.5, "wall_s": 2746.5, "popsize": 12, "batch": 9, "sigma0": 0.5, "seed": 0, "date": "2026-12-24"}}
# --- end of weights ---


def unpack(params) -> tuple[np.ndarray, np.ndarray]:
    """(W 2 x N_IN, b 2) from the flat parameter vector."""
    p = np.asarray(params, dtype=np.float64)
    if p.shape != (N_PARAMS,):
        raise ValueError(f"linear policy: {p.shape[0]} parameters, expected {N_PARAMS}")
    return p[:2 * N_IN].reshape(2, N_IN), p[2 * N_IN:]


def commands(params, x: np.ndarray, v: float) -> tuple[float, float]:
    """The two sprocket commands (rad/s) for observation vector `x` at speed limit `v`."""
    w, b = unpack(params)
    u = np.tanh(w @ (np.asarray(x, dtype=np.float64)[INDEX] / SCALE) + b)
    return float(v * u[0]), float(v * u[1])


class LinearPolicy(VectorStrategy):
    """The learned linear policy (module docstring), motion label 0."""

    REASON = "linear policy (examples/linear_policy.py)"

    def __init__(self, config) -> None:
        super().__init__(config)
        self.params = np.asarray(WEIGHTS["params"], dtype=np.float64)
        unpack(self.params)  # the shape, checked once

    def act_vector(self, x: np.ndarray) -> tuple[float, float]:
        return commands(self.params, x, self.omega_rad_s)
