"""The physics engines behind the recording contract: one registry, `ENGINES`.

Each engine is an `EngineSpec`: its name (``physics.engine``), its config section and when
that section enters the trial id, the checks of the configs it cannot model, how to find
its installed version, and where its world lives (a ``module:Class`` reference that only
`climb.record.engines.make_world` imports). Config (`climb.config`), provenance, reports
and record/ all read this one table, so adding an engine is its world module plus one
`register_engine` call (docs/development.md, "Adding an engine"). This module is on the
ground floor: it names the worlds by reference and imports no engine.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from climb.errors import ConfigError
from climb.typos import did_you_mean

if TYPE_CHECKING:
    from climb.config import TrialConfig

#: When an engine's config section enters the trial id (`climb.config.TrialConfig.canonical_dict`):
#: ``always`` (a section older than the ids), ``changed`` (only its fields that differ from
#: their defaults, whatever the engine), ``selected_or_changed`` (all of it when the engine
#: runs or a field differs, else not at all). Chosen per engine so that no id changes.
SECTION_IN_ID = ("always", "changed", "selected_or_changed")


def _no_check(cfg: "TrialConfig") -> None:
    """An engine that models every valid config."""


@dataclass(frozen=True)
class EngineSpec:
    """One physics engine (module docstring)."""

    name: str
    """``physics.engine``'s value, and the recordings' ``physics_engine`` metadata."""
    label: str
    """How reports write it ("MuJoCo")."""
    world: str
    """``module:Class`` of its world (implements `climb.record.engines.Engine`)."""
    version: Callable[[], str | None]
    """Its installed version, or None when it is not installed (cheap: loads no engine)."""
    install_hint: str
    """What to do when it is not installed (one line)."""
    section: str | None = None
    """The `TrialConfig` field holding its own settings ("ode"), if it has one."""
    section_in_id: str = "always"
    """One of `SECTION_IN_ID`."""
    check: Callable[["TrialConfig"], None] = _no_check
    """Raises `ConfigError` (one line) for a config this engine does not model."""
    version_keys: tuple[str, ...] = ()
    """Older metadata keys that also carry its version (``mujoco_version``), kept for readers."""

    def __post_init__(self) -> None:
        if self.section_in_id not in SECTION_IN_ID:
            raise ValueError(f"EngineSpec {self.name!r}: section_in_id = {self.section_in_id!r}: "
                             f"must be one of {', '.join(SECTION_IN_ID)}")
        if ":" not in self.world:
            raise ValueError(f"EngineSpec {self.name!r}: world = {self.world!r}: expected module:Class")


#: The registered engines, in the order reports list them.
ENGINES: dict[str, EngineSpec] = {}


def register_engine(spec: EngineSpec) -> EngineSpec:
    """Add (or replace) an engine; returns it."""
    ENGINES[spec.name] = spec
    return spec


def engine_spec(name: str) -> EngineSpec:
    """The engine called `name`; `ConfigError` with the closest names otherwise."""
    try:
        return ENGINES[name]
    except (KeyError, TypeError):
        hint = did_you_mean(str(name), list(ENGINES))
        raise ConfigError(f"physics.engine = {name!r}: must be one of {', '.join(ENGINES)}"
                          + (f" ({hint})" if hint else "")) from None


def engine_label(name: str) -> str:
    """The engine's label for reports ("MuJoCo"); an unknown name as it is."""
    spec = ENGINES.get(name)
    return spec.label if spec is not None else str(name)


def installed_version(name: str) -> str:
    """The engine's installed version for a report, or why it is missing."""
    spec = ENGINES.get(name)
    if spec is None:
        return "unknown engine"
    try:
        found = spec.version()
    except Exception:  # a broken installation is reported, not raised
        found = None
    return found if found else f"not installed ({spec.install_hint})"


# ------------------------------------------------------------------ the built-in engines
def _distribution_version(dist: str) -> Callable[[], str | None]:
    def version() -> str | None:
        from importlib.metadata import PackageNotFoundError
        from importlib.metadata import version as dist_version

        try:
            return dist_version(dist)
        except PackageNotFoundError:
            return None
    return version


#: Debian's ODE library (double precision), loaded with ctypes by `climb.record.ode_binding`.
ODE_LIBRARY = "libode.so.8"
ODE_INSTALL_HINT = "install Debian's package with `apt-get install -y libode8`"
_ODE_CHANGELOG = "/usr/share/doc/libode8/changelog.Debian.gz"


def ode_version() -> str | None:
    """ODE's version as Debian packaged it (the library reports only its build
    configuration): from libode8's changelog; "0.16" (the API the binding declares) when
    the library loads but has no changelog; None when it does not load."""
    import ctypes
    import gzip

    try:
        ctypes.CDLL(ODE_LIBRARY)
    except OSError:
        return None
    try:
        with gzip.open(_ODE_CHANGELOG, "rb") as fh:
            first = fh.readline().decode()
        return first.split("(", 1)[1].split(")", 1)[0].split(":")[-1].split("-")[0]
    except (OSError, IndexError, ValueError, EOFError):
        return "0.16"


def _belt_only(engine: str, label: str) -> Callable[["TrialConfig"], None]:
    def check(cfg: "TrialConfig") -> None:
        if cfg.robot.track_model != "belt":
            raise ConfigError(f"robot.track_model = {cfg.robot.track_model!r}: only \"belt\" is "
                              f"modelled in {label} (physics.engine = \"{engine}\"); use pybullet for wheels")
    return check


def _check_mujoco(cfg: "TrialConfig") -> None:
    _belt_only("mujoco", "MuJoCo")(cfg)
    if cfg.mujoco.contact_timeconst_s < 2 * cfg.physics.timestep_s:
        raise ConfigError(f"mujoco.contact_timeconst_s = {cfg.mujoco.contact_timeconst_s!r}: must be "
                          f">= 2 physics.timestep_s = {2 * cfg.physics.timestep_s:.4g} s")


def _check_ode(cfg: "TrialConfig") -> None:
    _belt_only("ode", "ODE")(cfg)
    if cfg.physics.friction_model != "pyramid":
        raise ConfigError(f"physics.friction_model = {cfg.physics.friction_model!r}: ODE's friction "
                          "is a pyramid only (physics.engine = \"ode\"); use \"pyramid\"")


register_engine(EngineSpec(
    name="pybullet", label="pybullet", world="climb.record.pybullet_world:PybulletWorld",
    version=_distribution_version("pybullet"), install_hint="pip install pybullet==3.2.7",
    section="pybullet", section_in_id="changed"))
register_engine(EngineSpec(
    name="mujoco", label="MuJoCo", world="climb.record.mujoco_world:MujocoWorld",
    version=_distribution_version("mujoco"), install_hint="pip install mujoco==4.0.1",
    section="mujoco", section_in_id="always", check=_check_mujoco, version_keys=("mujoco_version",)))
register_engine(EngineSpec(
    name="ode", label="ODE", world="climb.record.ode_world:OdeWorld",
    version=ode_version, install_hint=ODE_INSTALL_HINT,
    section="ode", section_in_id="selected_or_changed", check=_check_ode))
