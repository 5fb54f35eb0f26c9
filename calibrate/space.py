"""The calibration's space file: the model's fixed fields, the fields to fit and their
ranges, and the objective's settings (the format: docs/calibration.md, "The space file").

    name = "ground"                      # optional: names the study (default: the file's stem)
    [base]                               # the fixed fields: TOML layout or "section.field" keys
    physics.engine = "mujoco"
    "robot.friction" = 0.85
    [space]                              # the fitted fields, the experiment files' syntax
    "ground.friction" = { uniform = [0.5, 1.5] }
    "mujoco.contact_timeconst_s" = { loguniform = [0.005, 0.04] }   # log_uniform works too
    "control.rate_hz" = { choice = [30.0, 60.0] }                    # optuna only
    [objective]                          # optional: the residual's settings (`Objective`)
    horizon_s = 6.0

``load_space(path)`` validates everything before anything runs: an unknown key, field,
distribution or value is one `CalibrateError` line naming the file and the field, with the
closest names for a typo; a range the model cannot take (either end outside the field's
physical bounds, climb/config/sections.py) is refused the same way, and so is a field of
another engine's section (``mujoco.*`` fitted in pybullet would fit nothing).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from climb.config import TrialConfig, field_paths, field_value, load_toml
from climb.config.catalog import did_you_mean, unknown_field_message
from climb.config.fields import flatten_dotted, type_hints
from climb.engines import ENGINES
from climb.errors import CalibrateError, ConfigError

TOP_LEVEL_KEYS = ("name", "description", "base", "space", "objective")
#: Distributions of a fitted field: the experiment files' names (``log_uniform`` is read as
#: ``loguniform``).
KINDS = ("uniform", "loguniform", "choice")
ALIASES = {"log_uniform": "loguniform"}


@dataclass(frozen=True)
class Objective:
    """The residual's settings (docs/calibration.md, "The residual")."""

    horizon_s: float = 6.0
    """Compare the first `horizon_s` of each recording (from t = 0): a short horizon keeps
    the residual a continuous function of the fields in runs whose later part is chaotic
    (a sphere that rolls off one way or the other)."""
    sample_dt_s: float = 0.1
    """The common clock: both trajectories are resampled (linearly) every `sample_dt_s`."""
    cap_m: float = 0.15
    """Soft cap of each error (m): e -> cap tanh(e / cap), so a stretch where the runs have
    parted for good adds a bounded amount instead of growing with time."""
    robot_weight: float = 1.0
    """Weight of the robot's position (x, y) and heading errors."""
    sphere_weight: float = 1.0
    """Weight of the sphere's position (x, y) errors."""
    heading_arm_m: float = 0.0
    """The heading error is counted as the displacement it gives at this distance from the
    robot's centre (m); 0 = half the robot's length (robot.length_m / 2)."""
    contact_weight_m: float = 0.0
    """Optional contact events: each sample where one run has robot–sphere contact and the
    other has none adds this error (m); 0 = off (not smooth: optuna only)."""

    def __post_init__(self) -> None:
        for name in ("horizon_s", "sample_dt_s", "cap_m"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ConfigError(f"[objective] {name} = {v!r}: must be a number > 0")
        for name in ("robot_weight", "sphere_weight", "heading_arm_m", "contact_weight_m"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ConfigError(f"[objective] {name} = {v!r}: must be a number >= 0")
        if self.robot_weight == 0 and self.sphere_weight == 0:
            raise ConfigError("[objective] robot_weight and sphere_weight are both 0: nothing to compare")
        if self.sample_dt_s > self.horizon_s:
            raise ConfigError(f"[objective] sample_dt_s = {self.sample_dt_s!r} is longer than "
                              f"horizon_s = {self.horizon_s!r}")


OBJECTIVE_KEYS = tuple(f.name for f in fields(Objective))


@dataclass(frozen=True)
class FittedField:
    """One fitted field: ``kind`` uniform | loguniform (low, high) | choice (values)."""

    path: str
    kind: str
    values: tuple[Any, ...]

    @property
    def low(self) -> float:
        return float(self.values[0])

    @property
    def high(self) -> float:
        return float(self.values[-1])

    @property
    def continuous(self) -> bool:
        return self.kind != "choice"

    def contains(self, v: Any) -> bool:
        if self.kind == "choice":
            return any(v == c and type(v) is type(c) for c in self.values)
        return isinstance(v, (int, float)) and not isinstance(v, bool) and self.low <= v <= self.high

    def to_unit(self, v: float) -> float:
        """[low, high] -> [0, 1] (in the logarithm for loguniform): the least-squares
        search's coordinates."""
        if self.kind == "loguniform":
            return (math.log(v) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        return (v - self.low) / (self.high - self.low)

    def from_unit(self, u: float) -> float:
        u = min(max(float(u), 0.0), 1.0)
        if self.kind == "loguniform":
            return math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low)))
        return self.low + u * (self.high - self.low)

    def text(self) -> str:
        if self.kind == "choice":
            return "choice " + ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in self.values)
        return f"{self.kind} [{self.low:g}, {self.high:g}]"


@dataclass(frozen=True)
class CalibrationSpace:
    """A validated space file: the model (`base`), the fitted fields and the objective."""

    name: str
    source: str
    base: TrialConfig
    fields: tuple[FittedField, ...]
    objective: Objective = field(default_factory=Objective)
    description: str = ""
    base_table: dict[str, Any] = field(default_factory=dict)
    """[base] as read, with the command line's --config and --set laid over it (dotted)."""

    @property
    def paths(self) -> list[str]:
        return [f.path for f in self.fields]

    @property
    def engine(self) -> str:
        return self.base.physics.engine

    def base_values(self) -> dict[str, Any]:
        """The fitted fields' values in the base model (the default, uncalibrated model)."""
        return {f.path: field_value(self.base, f.path) for f in self.fields}

    def model(self, values: dict[str, Any]) -> TrialConfig:
        """The base model with `values` (field -> value) set."""
        try:
            return self.base.with_overrides(values, source=self.source)
        except ConfigError as exc:
            raise CalibrateError(str(exc)) from None

    def fingerprint(self) -> str:
        """What makes two calibrations comparable (a resume checks it): the base model, the
        fields and their ranges, the objective."""
        doc = {"base": self.base.canonical_json(), "fields": [(f.path, f.kind, list(f.values)) for f in self.fields],
               "objective": {k: getattr(self.objective, k) for k in OBJECTIVE_KEYS}}
        return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _base(table: Any, source: str, overrides: dict[str, Any], config: TrialConfig | None) -> TrialConfig:
    if not isinstance(table, dict):
        raise CalibrateError(f"{source}: [base] must be a table of fields (TOML layout or \"section.field\" keys)")
    nested = {k: v for k, v in table.items() if "." not in k}
    dotted = {k: v for k, v in table.items() if "." in k}
    try:
        start = config if config is not None else TrialConfig()
        cfg = start.with_overrides(flatten_dotted(nested), source=f"{source} [base]") if nested else start
        if dotted:
            cfg = cfg.with_overrides(dotted, source=f"{source} [base]")
        if overrides:
            cfg = cfg.with_overrides(overrides, source=f"{source} --set")
    except ConfigError as exc:
        raise CalibrateError(str(exc)) from None
    return cfg


def _check_field(path: str, spec: Any, base: TrialConfig, where: str) -> FittedField:
    if path not in set(field_paths()):
        raise CalibrateError(f"{where} {unknown_field_message(path)}")
    section = path.split(".")[0]
    engine = base.physics.engine
    if section in ENGINES and section != engine:
        raise CalibrateError(f"{where} {path}: acts only in {section}, and the model runs in {engine} "
                             f"(physics.engine; --engine): it would fit nothing")
    if path in ("physics.engine", "control.strategy", "seed", "duration_s", "stop_early", "wall_limit_s"):
        raise CalibrateError(f"{where} {path}: not a model parameter (the engine, the strategy, the "
                             "seed and the duration come from the data and --engine)")
    if not isinstance(spec, dict) or len(spec) != 1:
        raise CalibrateError(f"{where} {path} = {spec!r}: give exactly one of {{ uniform = [low, high] }}, "
                             "{ loguniform = [low, high] }, { choice = [a, b, ...] }")
    (kind, values), = spec.items()
    kind = ALIASES.get(kind, kind)
    if kind not in KINDS:
        hint = did_you_mean(str(kind), [*KINDS, *ALIASES])
        raise CalibrateError(f"{where} {path}: unknown distribution {kind!r}; "
                             f"{hint + ' ' if hint else ''}(known: uniform, loguniform, choice)")
    section_cls = type_hints(TrialConfig).get(section)
    expected = type_hints(section_cls).get(path.split(".", 1)[1]) if section_cls is not None and "." in path else None
    if not isinstance(values, list) or not values:
        raise CalibrateError(f"{where} {path}: {kind} = {values!r} must be a non-empty list")
    if kind in ("uniform", "loguniform"):
        if path == "control.rate_hz":
            raise CalibrateError(f"{where} {path}: give {{ choice = [...] }} of rates the physics "
                                 "step divides (e.g. 30.0, 60.0); a continuous range reaches rates it does not")
        if expected is not float:
            raise CalibrateError(f"{where} {path}: a {getattr(expected, '__name__', expected)} field "
                                 f"takes {{ choice = [...] }}, not {kind}")
        ok = (len(values) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                       and math.isfinite(v) for v in values) and values[0] < values[1])
        if not ok or (kind == "loguniform" and values[0] <= 0):
            need = "0 < low < high" if kind == "loguniform" else "low < high"
            raise CalibrateError(f"{where} {path}: {kind} = {values!r}: need [low, high], numbers, {need}")
        values = [float(v) for v in values]
    elif any(isinstance(v, (list, dict)) for v in values) or len(set(map(repr, values))) != len(values):
        raise CalibrateError(f"{where} {path}: choice = {values!r}: give distinct numbers, strings or booleans")
    for v in (values if kind == "choice" else (values[0], values[-1])):
        try:
            base.with_overrides({path: v}, source=where)
        except ConfigError as exc:
            raise CalibrateError(f"{where} {path}: the range reaches a value the model refuses: {exc}") from None
    return FittedField(path, kind, tuple(values))


def space_from_dict(data: dict[str, Any], source: str, *, overrides: dict[str, Any] | None = None,
                    config: TrialConfig | None = None, engine: str | None = None) -> CalibrationSpace:
    """Validate a parsed space file (module docstring). `config`: the model under [base]
    (``--config``); `overrides`: ``--set`` (dotted), laid over [base]; `engine`: ``--engine``."""
    for key in data:
        if key not in TOP_LEVEL_KEYS:
            hint = did_you_mean(str(key), TOP_LEVEL_KEYS)
            raise CalibrateError(f"{source}: unknown key {key!r}; {hint + ' ' if hint else ''}"
                                 f"(a space file has {', '.join(TOP_LEVEL_KEYS)})")
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str) or not name.strip() or "/" in name:
        raise CalibrateError(f"{source}: name = {name!r}: give a short name (it names the study)")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise CalibrateError(f"{source}: description must be a string")
    ov = dict(overrides or {})
    if engine is not None:
        ov["physics.engine"] = engine
    base_table = data.get("base", {})
    base = _base(base_table, source, ov, config)
    raw = data.get("space")
    if raw is None:
        raise CalibrateError(f"{source}: missing [space]: the fields to fit, e.g. "
                             "\"ground.friction\" = { uniform = [0.5, 1.5] }")
    if not isinstance(raw, dict) or not raw:
        raise CalibrateError(f"{source}: [space] is empty: list at least one field to fit")
    flat = _flatten_space(raw)
    fitted = tuple(_check_field(p, spec, base, f"{source}: [space]") for p, spec in flat.items())
    obj_table = data.get("objective", {})
    if not isinstance(obj_table, dict):
        raise CalibrateError(f"{source}: [objective] must be a table ({', '.join(OBJECTIVE_KEYS)})")
    for key in obj_table:
        if key not in OBJECTIVE_KEYS:
            hint = did_you_mean(str(key), OBJECTIVE_KEYS)
            raise CalibrateError(f"{source}: [objective] unknown key {key!r}; {hint + ' ' if hint else ''}"
                                 f"(known: {', '.join(OBJECTIVE_KEYS)})")
    try:
        objective = Objective(**obj_table)
    except ConfigError as exc:
        raise CalibrateError(f"{source}: {exc}") from None
    if objective.heading_arm_m == 0:
        objective = Objective(**{**{k: getattr(objective, k) for k in OBJECTIVE_KEYS},
                                 "heading_arm_m": base.robot.length_m / 2})
    table = flatten_dotted(base_table) if isinstance(base_table, dict) else {}
    return CalibrationSpace(name.strip(), source, base, fitted, objective, description.strip(), {**table, **ov})


def _flatten_space(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Dotted keys or nested tables; a field's table (its distribution) is a leaf."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        path = f"{prefix}{key}"
        if (isinstance(value, dict) and not any(k in value for k in (*KINDS, *ALIASES))
                and path not in set(field_paths())):
            out.update(_flatten_space(value, f"{path}."))
        else:
            out[path] = value
    return out


def load_space(path: str | Path, *, overrides: dict[str, Any] | None = None,
               config: TrialConfig | None = None, engine: str | None = None) -> CalibrationSpace:
    """Read and validate a space file (`space_from_dict`)."""
    p = Path(path)
    if not p.is_file():
        raise CalibrateError(f"--space {p}: no such file (a space file: docs/calibration.md)")
    try:
        data = load_toml(p)
    except ConfigError as exc:
        raise CalibrateError(str(exc)) from None
    return space_from_dict(data, str(p), overrides=overrides, config=config, engine=engine)
