"""`robust`: the built-in member of the strategy family `ClimbFamily` (climb/family.py)
that a `climb tune` study chose; its own module, so that the family's code, which a study's
fingerprint hashes, stays the same when the winner's parameters are written here."""

from __future__ import annotations

from climb.family import ClimbFamily, FamilyParams
from climb.strategy import register

__all__ = ["Robust"]


@register("robust", builtin=True)
class Robust(ClimbFamily):
    """A member of the family `ClimbFamily` (climb/family.py), PLACEHOLDER until a study is
    run: its parameters are the family's defaults (`FamilyParams()`, ``edge_steer``'s
    constants with every other behaviour off), so today it drives as ``edge_steer`` does.
    The study that will fill them in is ``climb tune data/experiments/tune.toml`` (issue
    23); its winner's parameters go here, with the tuning file and the study (its
    ``study.db`` and commit) named in this docstring."""

    PARAMS = FamilyParams()
