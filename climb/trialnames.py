"""File names of trial recordings, and the trial id read back from a name.

A recording made today is named ``STRATEGY_ENGINE_y+0.0000_sSEED_TRIALID.mcap`` (e.g.
``fa_ode_y-0.0425_s0_c848de6f36d3.mcap``): the engine is in the name, so a folder holding
pybullet, MuJoCo and ODE trials of the same offset shows which is which. Recordings made
before issue 33 are named without it (``fa_y-0.0425_s0_c848de6f36d3.mcap``) and keep
working everywhere a name is matched: both forms end in the trial id (12 hex digits of the
resolved config's hash, the same for both names of a trial), and that is what resume,
stale detection and the comparison tools match on (`trial_id_of`).
"""

from __future__ import annotations

import re

#: A trial id: 12 lowercase hex digits (`climb.config.TrialConfig.trial_id`).
TRIAL_ID = re.compile(r"[0-9a-f]{12}")
#: What may follow a recording's stem: the finished file, a recording in progress, one
#: put aside by a sweep (``.stale``/``.invalid``) or recovered by ``climb doctor``.
_SUFFIXES = (".mcap.part", ".mcap.stale", ".mcap.invalid", ".recovered.mcap", ".mcap")


def stem(strategy: str, engine: str, y0_m: float, seed: int, trial_id: str) -> str:
    """Today's stem: ``fa_ode_y-0.0425_s0_c848de6f36d3`` (`strategy`: a label safe in
    file names, `climb.strategy.strategy_label`)."""
    return f"{strategy}_{engine}_y{y0_m:+.4f}_s{seed}_{trial_id}"


def legacy_stem(strategy: str, y0_m: float, seed: int, trial_id: str) -> str:
    """The stem before issue 33, without the engine: ``fa_y-0.0425_s0_c848de6f36d3``."""
    return f"{strategy}_y{y0_m:+.4f}_s{seed}_{trial_id}"


def trial_id_of(name: str) -> str | None:
    """The trial id a recording's file name ends in (either form, any of the suffixes a
    recording's file takes), or None for a name that is not a trial's."""
    base = name.rsplit("/", 1)[-1]
    for suffix in _SUFFIXES:
        if base.endswith(suffix):
            base = base[: -len(suffix)]
            break
    head, sep, tail = base.rpartition("_")
    return tail if sep and head and TRIAL_ID.fullmatch(tail) else None
