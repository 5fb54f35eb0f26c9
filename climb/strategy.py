"""The strategy API: what a climbing strategy sees, what it returns, and how it is found.

A strategy is a class. The recorder constructs it once per trial as ``Cls(config)``
(the fully resolved `climb.config.TrialConfig`) and calls ``step(obs) -> Command`` once
per control step (``control.rate_hz``), starting at t = 0::

    from climb.strategy import Command, Observation

    class Cautious:
        def __init__(self, config):
            self.v = config.control.omega_rad_s          # the configured v (rad/s)

        def step(self, obs: Observation) -> Command:
            if obs.s_rad is not None and obs.s_rad < 0:  # tipping onto the ground
                return Command(3, self.v, self.v, "S < 0: drive over")
            return Command(1, -self.v, 0.0, "pivot")

``Observation`` (documented field by field below; `record.sense.observe` builds it):
``t_s``; ``frame`` (the robot frame: ``origin``, quaternion ``q``, ``to_robot``/``to_world``);
``com``; ``p1``/``p2``/``p3`` (world, m, or None when a contact is missing) and
``p1_robot``/``p2_robot``/``p3_robot`` (robot frame x, y); ``p_robot`` (gravity foot P);
``s_rad`` (Force-Angle S, None when undefined) and ``theta_rad`` (theta_1..3);
``in_d2``, ``in_d1``, ``in_d1_d2``; ``tilt_rad``; ``sphere_robot`` (sphere centre in the
robot frame); ``sphere_contact``; ``left_on_ground`` / ``right_on_ground`` (a
force-carrying ground contact on that side); ``support_case`` and ``ground_points`` (how
P1/P3 were chosen, ``sense.ground_points``, docs/sensing.md); ``missing()``.

``Command(motion, c_left_rad_s, c_right_rad_s, reason)``: an integer motion label (the
paper's 1/2/3, 0 = fallback; any int is allowed and recorded), the left / right sprocket
angular velocities (rad/s, finite, at most ``control.omega_rad_s`` in magnitude) and a
one-line reason written to the recording's /events when the motion changes.

Naming a strategy (``control.strategy``, ``climb record --strategy``, a sweep's grid):

- a registered name: the built-ins `BUILTIN` (``baseline``, ``fa``, ``fa_dwell``, ...; the
  classes of `climb.builtin_strategies`, which register themselves with `register`, as
  Gymnasium's environments do; importing `climb` imports them), or a name a package
  registers in the entry point group ``climb.strategies``
  (``[project.entry-points."climb.strategies"] cautious = "mypkg.strategies:Cautious"``);
- ``path/to/file.py:Class``: a Python file (relative paths: see `resolve_reference`);
- ``package.module:Class``: an importable module.

A registered name is looked up to a ``module:Class`` reference too, so built-ins go
through the same loader. The trial metadata records the reference and the strategy's
fingerprint (``strategy_reference``, ``strategy_sha256``, ``strategy_sources``).

The fingerprint (`LoadedStrategy.source_sha256`) covers the source the strategy depends
on, not only the file that defines the class: that file, and every module it imports
(at the top or inside a function, directly or through another such module) from its own
package (a ``package.module:Class``), its own folder (a ``FILE.py:Class``: sibling modules
and packages) or climb (e.g. `climb.family`, which ``robust`` builds on), found by
reading the ``import`` statements (`strategy_sources`). climb's strategy contract and
model code (`API_MODULES`) are left out: ``model_sha256`` (record/provenance.py) covers
them. A strategy of one file keeps the file's own SHA-256 as its fingerprint (as before
the dependencies were followed); with dependencies it is the SHA-256 of their list. What
the reading cannot follow (a module imported by a name computed at run time, data files
read) is listed in `LoadedStrategy.unseen`, and a resumed sweep says so.
"""

from __future__ import annotations

import ast
import hashlib
import importlib
import importlib.util
import inspect
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, TypeVar, runtime_checkable

from climb.errors import StrategyError
from climb.geometry import RobotFrame, Vec2, Vec3

__all__ = ["BUILTIN", "CRAWLER_MEAN", "ENTRY_POINT_GROUP", "GROUND_POINTS", "SUPPORT_HULL",
           "Command", "LoadedStrategy", "Observation", "RobotFrame", "Strategy", "check_command",
           "is_reference", "load_strategy", "register", "registered_names", "resolve_reference",
           "strategy_label"]

ENTRY_POINT_GROUP = "climb.strategies"

#: How sensing chose P1 and P3 (``sense.ground_points``, `Observation.ground_points`;
#: `record.sense` implements both rules, docs/sensing.md).
SUPPORT_HULL = "support_hull"
CRAWLER_MEAN = "crawler_mean"
GROUND_POINTS = (SUPPORT_HULL, CRAWLER_MEAN)


# ----------------------------------------------------------------- the contract
@dataclass(frozen=True, slots=True)
class Command:
    """What a strategy returns: the motion label (the paper's 1/2/3, 0 = fallback; any int
    is recorded), the left / right sprocket angular velocities (rad/s) and a one-line
    reason (written to /events when the motion changes)."""

    motion: int
    c_left_rad_s: float
    c_right_rad_s: float
    reason: str


@dataclass(frozen=True, slots=True)
class Observation:
    """What the controller may read at one control step (world frame unless ``_robot``)."""

    t_s: float
    frame: RobotFrame
    com: Vec3
    p1: Vec3 | None
    p2: Vec3 | None
    p3: Vec3 | None
    p1_robot: Vec2 | None
    p2_robot: Vec2 | None
    p3_robot: Vec2 | None
    p_robot: Vec2 | None
    s_rad: float | None
    theta_rad: tuple[float, ...]
    in_d2: bool
    in_d1: bool
    tilt_rad: float
    sphere_robot: Vec3
    """Sphere centre in the robot frame."""
    sphere_contact: bool
    ground_points: str = CRAWLER_MEAN
    """The rule that chose P1 and P3 (``sense.ground_points``, one of `GROUND_POINTS`)."""
    support_case: str | None = None
    """support_hull only: ``hull_vertex`` | ``inside_ground_hull`` | ``line_support`` |
    ``no_ground_contact`` | ``no_sphere_contact`` (`climb.geometry.support_hull_neighbours`)."""
    p2_body: str | None = None
    """The obstacle P2 comes from (the most-loaded one), None without obstacle contact."""
    obstacle_loads_n: tuple[tuple[str, float], ...] = ()
    """(obstacle, total robot–obstacle normal force) for each obstacle touching the robot."""
    left_on_ground: bool = False
    """A force-carrying ground contact at robot-frame y >= 0 (left crawler side)."""
    right_on_ground: bool = False
    """A force-carrying ground contact at robot-frame y < 0 (right crawler side)."""

    @property
    def in_d1_d2(self) -> bool:
        return self.in_d1 and self.in_d2

    def missing(self) -> list[str]:
        return [n for n, v in (("P1", self.p1), ("P2", self.p2), ("P3", self.p3)) if v is None]


@runtime_checkable
class Strategy(Protocol):
    """What the recorder needs of a strategy class's instances."""

    def step(self, obs: Observation) -> Command: ...


# ----------------------------------------------------------------- the registry
#: Every registered name -> ``module:Class`` (`register`; entry points are added by
#: `registered_names`).
_REGISTRY: dict[str, str] = {}
#: The built-in strategies: name -> ``module:Class``, filled by `climb.builtin_strategies`.
BUILTIN: dict[str, str] = {}

_C = TypeVar("_C", bound=type)


def register(name: str, *, builtin: bool = False) -> Callable[[_C], _C]:
    """Class decorator: register a strategy class (taking ``Cls(config)``) under `name`,
    as ``module:Class``. A name is registered once; `builtin` is for climb's own."""
    def deco(cls: _C) -> _C:
        reference = f"{cls.__module__}:{cls.__qualname__}"
        if _REGISTRY.get(name, reference) != reference:
            raise StrategyError(f"strategy name {name!r} is registered already "
                                f"({_REGISTRY[name]}); pick another name for {reference}")
        _REGISTRY[name] = reference
        if builtin:
            BUILTIN[name] = reference
        return cls
    return deco


@dataclass(frozen=True)
class LoadedStrategy:
    """A strategy class found from its name or reference."""

    name: str
    """As given in the config (a registered name or a reference)."""
    reference: str
    """``module:Class`` or ``/abs/path/file.py:Class`` actually loaded."""
    cls: type
    source_path: str
    source_sha256: str
    """The strategy's fingerprint (hex; '' if it has no source): the SHA-256 of the file that
    defines the class, or, when it imports modules of its own package, folder or climb,
    of the list of `sources` (module docstring)."""
    sources: tuple[tuple[str, str], ...] = ()
    """(label, SHA-256) of every source file the fingerprint covers, the defining file
    first (labels: paths from the package's or folder's parent, ``mypkg/helper.py``)."""
    unseen: tuple[str, ...] = ()
    """What the fingerprint cannot follow, one line each (``mypkg/x.py:12 imports a module
    by a name computed at run time``)."""

    def build(self, config: Any) -> Strategy:
        """``cls(config)``; any exception becomes a one-line `StrategyError`."""
        try:
            obj = self.cls(config)
        except Exception as exc:
            raise StrategyError(f"strategy {self.name!r}: {self.cls.__name__}(config) raised "
                                f"{exception_line(exc)}") from exc
        if not callable(getattr(obj, "step", None)):
            raise StrategyError(f"strategy {self.name!r}: {self.cls.__name__} has no step(obs) method")
        return obj


def exception_line(exc: BaseException) -> str:
    tb = inspect.trace()[-1] if inspect.trace() else None
    where = f" at {Path(tb.filename).name}:{tb.lineno}" if tb else ""
    text = str(exc).splitlines()[0] if str(exc) else ""
    return f"{type(exc).__name__}: {text}{where}" if text else f"{type(exc).__name__}{where}"


def is_reference(name: str) -> bool:
    """True for ``something:Class`` (a file or module reference), False for a plain name."""
    target, sep, attr = name.rpartition(":")
    return bool(sep and target and attr)


def _is_file_target(target: str) -> bool:
    return target.endswith(".py") or "/" in target or "\\" in target


def registered_names() -> dict[str, str]:
    """Every registered name -> reference: the built-ins and `register`ed classes, then
    entry points (which cannot replace either)."""
    out = dict(_REGISTRY)
    try:
        from importlib.metadata import entry_points

        for ep in entry_points(group=ENTRY_POINT_GROUP):
            out.setdefault(ep.name, ep.value)
    except Exception:  # broken metadata of some other package: the built-ins still work
        pass
    return out


def check_name(name: str) -> None:
    """Syntax check for config validation (nothing imported): a registered name or a
    ``target:Class`` reference. Raises `StrategyError`."""
    if not isinstance(name, str) or not name.strip():
        raise StrategyError(f"control.strategy = {name!r}: give a strategy name or FILE.py:Class")
    if is_reference(name) or name in _REGISTRY:
        return
    names = registered_names()
    if name not in names:
        from climb.config.catalog import did_you_mean

        hint = did_you_mean(name, list(names))
        raise StrategyError(f"control.strategy = {name!r}: not a registered strategy; "
                            f"{hint + ' ' if hint else ''}(known: {', '.join(names)}; or your "
                            f"own class, FILE.py:Class / package.module:Class)")


def resolve_reference(name: str, base_dir: str | Path | None = None) -> str:
    """The canonical form stored in the config: names and module references unchanged; a
    file reference with a relative path made absolute against `base_dir` (default: the
    current directory). `climb record` and ``--set`` resolve against the current directory,
    an experiment file's [base]/[grid] against the experiment file's folder, a ``--config``
    TOML against its folder."""
    if not is_reference(name):
        return name
    target, _, attr = name.rpartition(":")
    if not _is_file_target(target):
        return name
    p = Path(target).expanduser()
    if not p.is_absolute():
        p = Path(base_dir or Path.cwd()) / p
    return f"{p.resolve()}:{attr}"


def strategy_label(name: str) -> str:
    """Short display name: ``/a/b/my.py:Cautious`` -> ``my.py:Cautious``; names unchanged.
    Safe in file names (no path separators or colons)."""
    if not is_reference(name):
        return name
    target, _, attr = name.rpartition(":")
    if _is_file_target(target):
        return f"{Path(target).stem}.{attr}"
    return f"{target}.{attr}"


def _sha256_file(path: str | Path | None) -> tuple[str, str]:
    if not path:
        return "", ""
    try:
        return str(path), hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return str(path), ""


def _load_file(name: str, target: str, attr: str) -> tuple[type, str]:
    path = Path(target).expanduser()
    if not path.is_absolute():
        path = Path.cwd() / path
    if not path.is_file():
        raise StrategyError(f"strategy {name!r}: no such file {path}")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    mod_name = f"climb_user_strategy_{path.stem}_{digest[:12]}"
    module = sys.modules.get(mod_name)
    if module is None:
        spec = importlib.util.spec_from_file_location(mod_name, path)
        if spec is None or spec.loader is None:
            raise StrategyError(f"strategy {name!r}: {path} is not a Python file")
        module = importlib.util.module_from_spec(spec)
        sys.modules[mod_name] = module
        try:
            spec.loader.exec_module(module)
        except Exception as exc:
            sys.modules.pop(mod_name, None)
            raise StrategyError(f"strategy {name!r}: importing {path.name} raised "
                                f"{exception_line(exc)}") from exc
    return _get_class(name, module, attr, path.name), str(path)


def _load_module(name: str, target: str, attr: str) -> tuple[type, str]:
    try:
        module = importlib.import_module(target)
    except ImportError as exc:
        raise StrategyError(f"strategy {name!r}: cannot import module {target} ({exc})") from exc
    except Exception as exc:
        raise StrategyError(f"strategy {name!r}: importing {target} raised {exception_line(exc)}") from exc
    cls = _get_class(name, module, attr, target)
    try:
        src = inspect.getsourcefile(cls) or ""
    except TypeError:
        src = ""
    return cls, src


def _get_class(name: str, module: Any, attr: str, where: str) -> type:
    obj = module
    for part in attr.split("."):
        owner, obj = obj, getattr(obj, part, None)
        if obj is None:
            from climb.config.catalog import did_you_mean

            classes = [n for n, v in vars(owner).items()
                       if inspect.isclass(v) and not n.startswith("_")]
            hint = did_you_mean(part, classes)
            raise StrategyError(f"strategy {name!r}: {where} defines no {attr}"
                                + (f"; {hint}" if hint else ""))
    if not inspect.isclass(obj):
        raise StrategyError(f"strategy {name!r}: {attr} in {where} is not a class")
    if not callable(getattr(obj, "step", None)):
        raise StrategyError(f"strategy {name!r}: class {attr} has no step(obs) method")
    return obj


# ----------------------------------------------------------------- the fingerprint
#: climb's modules that a strategy uses as its contract (this API, the geometry and
#: stability it computes with, the config it is given, the errors, the message schemas):
#: `strategy_sources` does not follow them; ``model_sha256`` covers their code.
API_MODULES = ("climb.strategy", "climb.geometry", "climb.stability", "climb.config",
               "climb.errors", "climb.schemas")


def _is_api(module: str) -> bool:
    return any(module == m or module.startswith(m + ".") for m in API_MODULES)


def _type_checking_only(node: Any) -> bool:
    test = getattr(node, "test", None)
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: Any) -> tuple[list[tuple[str, int, tuple[str, ...], int]], list[int]]:
    """The imports of a module's syntax tree, ``if TYPE_CHECKING:`` blocks left out:
    (module or '', relative level, names imported from it, line) each; and the lines of
    calls that import a module by a computed name (importlib.import_module, __import__)."""
    found: list[tuple[str, int, tuple[str, ...], int]] = []
    dynamic: list[int] = []
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and _type_checking_only(node):
            stack.extend(node.orelse)
            continue
        if isinstance(node, ast.Import):
            found.extend((a.name, 0, (), node.lineno) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            found.append((node.module or "", node.level, tuple(a.name for a in node.names),
                          node.lineno))
        elif isinstance(node, ast.Call):
            f = node.func
            fname = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
            if fname in ("import_module", "__import__"):
                arg = node.args[0] if node.args else None
                if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                    found.append((arg.value, 0, (), node.lineno))
                else:
                    dynamic.append(node.lineno)
        stack.extend(ast.iter_child_nodes(node))
    return found, dynamic


class _Scope:
    """Where a strategy's own modules live: a package (by name) or a folder of modules."""

    def __init__(self, package: str | None, folder: Path) -> None:
        self.package = package
        self.folder = folder
        """The package's folder (its __init__.py's), or the folder of the modules."""

    def label(self, path: Path) -> str:
        base = self.folder.parent if self.package else self.folder
        try:
            return path.relative_to(base).as_posix()
        except ValueError:
            return path.name

    def find(self, module: str) -> Path | None:
        """The source file of `module` if it is one of this scope's, else None."""
        parts = module.split(".")
        if self.package is not None:
            if parts[0] != self.package:
                return None
            loaded = sys.modules.get(module)
            src = getattr(loaded, "__file__", None) if loaded is not None else None
            if src:
                return Path(src)
            try:
                spec = importlib.util.find_spec(module)
            except Exception:  # a parent that does not import, a name that is no module
                return None
            return Path(spec.origin) if spec is not None and spec.origin else None
        here = self.folder
        for part in parts[:-1]:
            here = here / part
        for candidate in (here / parts[-1] / "__init__.py", here / f"{parts[-1]}.py"):
            if candidate.is_file():
                return candidate
        return None


def _package_of(module: str, path: Path) -> str:
    """The package a module's relative imports start from."""
    return module if path.name == "__init__.py" else module.rpartition(".")[0]


def strategy_sources(source: Path, module: str | None) -> tuple[list[tuple[str, Path]], list[str]]:
    """The source files a strategy depends on (module docstring): (label, path) of the file
    that defines it (`source`; its module name `module`, None for a file reference), then
    of every module it imports from its own package or folder and from climb (not
    `API_MODULES`), sorted by label; and what cannot be followed."""
    source = source.resolve()
    top = (module or "").split(".")[0]
    pkg = sys.modules.get(top) if module else None
    scopes = []
    if pkg is not None and getattr(pkg, "__path__", None) and module:
        scopes.append(_Scope(top, Path(list(pkg.__path__)[0]).resolve()))
    else:
        scopes.append(_Scope(None, source.parent))
    import climb

    if not (scopes[0].package == "climb"):
        scopes.append(_Scope("climb", Path(climb.__file__).resolve().parent))
    found: dict[Path, str] = {}
    unseen: list[str] = []
    queue: list[tuple[Path, str | None, _Scope]] = [(source, module, scopes[0])]
    while queue:
        path, mod, scope = queue.pop()
        if path in found:
            continue
        found[path] = scope.label(path)
        try:
            tree = ast.parse(path.read_bytes())
        except (OSError, SyntaxError, ValueError):
            continue
        imports, dynamic = _imports(tree)
        unseen += [f"{found[path]}:{line} imports a module by a name computed at run time"
                   for line in dynamic]
        for name, level, names, _line in imports:
            if level:
                if mod is None:
                    continue  # a file reference has no package to be relative to
                base = _package_of(mod, path).split(".")
                base = base[:len(base) - (level - 1)] if level > 1 else base
                name = ".".join([*base, name] if name else base)
            # `import a.b` follows a.b; `from a import n` follows a.n where n is a module,
            # and a itself for the names that are not (they are defined in a); the
            # packages a module sits in are not followed (their __init__ is not its source)
            subs = [f"{name}.{n}" for n in names if n != "*"]
            hits = [(c, h) for c in subs for sc in scopes for h in [sc.find(c)] if h is not None]
            candidates = [c for c, _ in hits]
            if not names or len(hits) < len(names):
                candidates.append(name)
            for cand in dict.fromkeys(candidates):
                if cand.split(".")[0] == "climb" and _is_api(cand):
                    continue
                for sc in scopes:
                    hit = sc.find(cand)
                    if hit is not None:
                        hit = hit.resolve()
                        if hit not in found and hit.suffix == ".py":
                            queue.append((hit, cand if sc.package else None, sc))
                        break
    first = [(found[source], source)]
    rest = sorted((label, p) for p, label in found.items() if p != source)
    return first + rest, unseen


def _fingerprint(files: list[tuple[str, Path]]) -> tuple[str, tuple[tuple[str, str], ...]]:
    sources = []
    for label, path in files:
        try:
            sources.append((label, hashlib.sha256(path.read_bytes()).hexdigest()))
        except OSError:
            sources.append((label, ""))
    if len(sources) == 1:  # one file: its own SHA-256, as before dependencies were followed
        return sources[0][1], tuple(sources)
    h = hashlib.sha256("".join(f"{label}\0{sha}\n" for label, sha in sources).encode())
    return h.hexdigest(), tuple(sources)


def load_strategy(name: str) -> LoadedStrategy:
    """Find the class for a registered name or reference; raises a one-line `StrategyError`
    naming the strategy (missing file / module / class, no ``step``)."""
    check_name(name)
    # a built-in or registered name needs no look at the installed entry points (a scan of
    # every distribution's metadata: ~10 ms per trial)
    reference = name if is_reference(name) else (_REGISTRY.get(name) or registered_names()[name])
    if not is_reference(reference):
        raise StrategyError(f"strategy {name!r}: registered as {reference!r}, expected module:Class")
    target, _, attr = reference.rpartition(":")
    if _is_file_target(target):
        cls, src = _load_file(name, target, attr)
        module = None
    else:
        cls, src = _load_module(name, target, attr)
        module = getattr(cls, "__module__", None) or target
    path, digest = _sha256_file(src)
    if not digest:
        return LoadedStrategy(name=name, reference=reference, cls=cls, source_path=path,
                              source_sha256=digest)
    files, unseen = strategy_sources(Path(path), module)
    fingerprint, sources = _fingerprint(files)
    return LoadedStrategy(name=name, reference=reference, cls=cls, source_path=path,
                          source_sha256=fingerprint, sources=sources, unseen=tuple(unseen))


def check_command(cmd: Any, name: str, t_s: float, limit_rad_s: float) -> Command:
    """The command a step returned, checked: a `Command` (or an object with its four
    fields) with an int motion, finite speeds within +-`limit_rad_s` (with 1e-9 relative
    slack) and a str reason. Raises a one-line `StrategyError` naming the strategy."""
    if (type(cmd) is Command and type(cmd.motion) is int and type(cmd.reason) is str
            and type(cmd.c_left_rad_s) is float and type(cmd.c_right_rad_s) is float
            and abs(cmd.c_left_rad_s) <= limit_rad_s and abs(cmd.c_right_rad_s) <= limit_rad_s):
        return cmd  # the common case, every control step: nothing to convert or report
    where = f"strategy {name!r} at t = {t_s:.3f} s"
    try:
        motion, c_l, c_r, reason = cmd.motion, cmd.c_left_rad_s, cmd.c_right_rad_s, cmd.reason
    except AttributeError:
        raise StrategyError(f"{where}: step returned {type(cmd).__name__}, expected "
                            f"climb.strategy.Command(motion, c_left_rad_s, c_right_rad_s, reason)") from None
    if isinstance(motion, bool) or not isinstance(motion, int):
        raise StrategyError(f"{where}: Command.motion = {motion!r}: must be an int")
    tol = limit_rad_s * (1 + 1e-9)
    for field_name, v in (("c_left_rad_s", c_l), ("c_right_rad_s", c_r)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise StrategyError(f"{where}: Command.{field_name} = {v!r}: must be a finite number")
        if abs(v) > tol:
            raise StrategyError(f"{where}: Command.{field_name} = {v!r} exceeds the configured "
                                f"limit |c| <= control.omega_rad_s = {limit_rad_s}")
    if not isinstance(reason, str):
        raise StrategyError(f"{where}: Command.reason = {reason!r}: must be a str")
    if type(cmd) is Command and isinstance(c_l, float) and isinstance(c_r, float):
        return cmd
    return Command(int(motion), float(c_l), float(c_r), reason)
