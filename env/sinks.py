"""Where an environment's episode is written: always to memory (`MemorySink`, whose
`outcome` classifies it at the end), and also to a recording when `climb.env.RecordTrial`
asks (`Tee`: a `climb.record.recorder.TrialRecorder` beside it).

Both take what `climb.record.runner.EpisodeLog` writes (the API of `TrialRecorder`), so an
environment's episode goes through the same writing code as `climb record`'s trials.

`MemorySink.outcome` is `climb analyze`'s outcome of the same trial: it hands
`climb.analyze.classify.classify` (and `impossible`, the ``diverged`` check) the arrays
`climb.analyze.metrics` builds from the recording's /robot/state and /obstacles/state, taken
from the step records those messages are encoded from (JSON keeps every float exactly).
It does so with numpy alone: polars, which analysis decodes with, must not run in a process
forked after polars started its threads (an async vector env's workers would hang).
tests/env/test_outcome.py checks that it agrees with `climb analyze` of the recording.
"""

from __future__ import annotations

from typing import Any, cast


class MemorySink:
    """Keeps an episode's step records (`climb.record.episode.StepRecord`) and metadata."""

    def __init__(self) -> None:
        self.records: list[Any] = []
        self.metadata: dict[str, dict[str, str]] = {}

    def step(self, rec: Any) -> None:
        self.records.append(rec)

    def write(self, topic: str, log_time_ns: int, obj: dict[str, Any]) -> None:
        pass  # /scene and /events: nothing that analysis reads

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self.metadata[name] = {k: str(v) for k, v in data.items()}

    def add_attachment(self, name: str, media_type: str, data: bytes, log_time_ns: int = 0) -> None:
        pass

    def outcome(self, cfg: Any, reason: str) -> dict[str, Any]:
        """``outcome``, ``failure_mode``, ``t_outcome_s``, ``status`` and ``outcome_reason``
        of the episode (config `cfg`, ended for `reason`), as `climb analyze` gives them."""
        import numpy as np

        from climb.analyze.classify import (DIVERGED, G_M_S2, ClassifyConfig, ObstacleTrack, classify,
                                            impossible, input_power_w)

        ccfg = ClassifyConfig()
        recs = self.records
        none = {"outcome": None, "failure_mode": None, "t_outcome_s": None}
        if reason in ("interrupted", "timeout", "error"):
            stopped = {"error": "failed"}.get(reason, reason)
            return {**none, "status": stopped, "outcome_reason": f"the episode was stopped ({reason}): no outcome"}
        t_ns = np.array([r.t_ns for r in recs], dtype=np.int64)
        t = t_ns.astype(np.float64) / 1e9
        rxyz = np.array([r.origin for r in recs], dtype=np.float64)
        q = np.array([r.q for r in recs], dtype=np.float64)
        t_end = float(t_ns.max()) / 1e9
        win = t >= t_end - ccfg.final_window_s
        tracks = []
        for k, first in enumerate(recs[0].states):
            body = first[0]
            load = np.array([dict(r.obs.obstacle_loads_n).get(body, 0.0) for r in recs])
            tracks.append(ObstacleTrack(body, first[1], cast(tuple[float, float, float], tuple(float(v) for v in first[2])),
                                        np.array([r.states[k][3] for r in recs], dtype=np.float64),
                                        np.array([r.states[k][4] for r in recs], dtype=np.float64),
                                        float(np.median(load[win])) if win.any() else None))
        slope = float(recs[0].slope_deg)
        masses = [o.mass_kg for o in cfg.obstacle_list]
        weight = (cfg.robot.mass_kg + sum(masses)) * G_M_S2
        power = input_power_w(cfg.control.omega_rad_s, cfg.robot.sprocket_radius_m,
                              cfg.robot.max_track_force_n, weight)
        diverged = impossible(t, rxyz, q, tracks, slope_deg=slope, cfg=ccfg, robot_mass_kg=cfg.robot.mass_kg,
                              obstacle_masses_kg=masses, power_w=power)
        if diverged:
            return {**none, "status": DIVERGED, "outcome_reason": f"physically impossible: {diverged}: no outcome"}
        out = classify(t, rxyz, q, tracks, length_m=cfg.robot.length_m, width_m=cfg.robot.width_m,
                       slope_deg=slope, complete=True, cfg=ccfg)
        return {"outcome": out.outcome, "failure_mode": out.failure_mode, "t_outcome_s": out.t_outcome_s,
                "status": "ok", "outcome_reason": out.reason}


class Tee:
    """A `TrialRecorder` and a `MemorySink`, written alike."""

    def __init__(self, recorder: Any, memory: MemorySink) -> None:
        self.recorder, self.memory = recorder, memory

    def step(self, rec: Any) -> None:
        self.recorder.step(rec)
        self.memory.records.append(rec)

    def write(self, topic: str, log_time_ns: int, obj: dict[str, Any]) -> None:
        self.recorder.write(topic, log_time_ns, obj)

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self.recorder.add_metadata(name, data)
        self.memory.add_metadata(name, data)

    def add_attachment(self, name: str, media_type: str, data: bytes, log_time_ns: int = 0) -> None:
        self.recorder.add_attachment(name, media_type, data, log_time_ns)
