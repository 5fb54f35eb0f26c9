"""``replay:FILE.mcap``: a recording's track commands, replayed open loop.

``climb record --strategy replay:FILE.mcap`` (or ``control.strategy = "replay:FILE.mcap"``)
drives the tracks with the commands of FILE's ``/command`` track at its control steps: at
control time t the command of the last recorded step at or before t (a zero-order hold;
after the track's last step its last command holds). It never looks at the observation,
so the controller's reaction cannot hide a difference between two models: "what would
this run have done in another engine or model?" (`climb calibrate` re-simulates every
recording this way, docs/calibration.md). The recorded motion label and reason are kept
(prefixed ``replay:``), so the motion tables show what the recorded controller did.

FILE is a climb recording (any schema version; a ROS 2 bag goes through `climb
calibrate`, which writes its commands to such a file). A missing, unreadable or
commandless file is a one-line `StrategyError` when the strategy is loaded, before
anything is simulated; so is a command beyond ``control.omega_rad_s``, when it is built.
The strategy's fingerprint (``strategy_sha256``) covers this module and the file's bytes
(`fingerprint`), so a sweep redoes the trials of a file that changed.
"""

from __future__ import annotations

import bisect
import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from climb.errors import StrategyError
from climb.strategies.contract import Command, Observation

if TYPE_CHECKING:
    from climb.config import TrialConfig

PREFIX = "replay:"
COMMAND_TOPIC = "/command"


def is_replay(name: Any) -> bool:
    """``replay:FILE`` (any FILE, checked when loaded)."""
    return isinstance(name, str) and name.startswith(PREFIX)


def replay_path(name: str) -> Path:
    """The file of ``replay:FILE``."""
    return Path(name[len(PREFIX):]).expanduser()


@dataclass(frozen=True)
class CommandTrack:
    """The /command track of one recording: per control step its time (s, from t = 0),
    sprocket commands (rad/s), motion label and reason."""

    path: Path
    t_s: tuple[float, ...]
    c_left_rad_s: tuple[float, ...]
    c_right_rad_s: tuple[float, ...]
    motion: tuple[int, ...]
    reason: tuple[str, ...]
    sha256: str
    """Of the file's bytes."""

    def __len__(self) -> int:
        return len(self.t_s)

    @property
    def max_abs_rad_s(self) -> float:
        return max(max(abs(v) for v in self.c_left_rad_s), max(abs(v) for v in self.c_right_rad_s))

    def index_at(self, t_s: float) -> int:
        """The step whose command holds at `t_s` (the last at or before it, 1 us slack)."""
        return max(0, bisect.bisect_right(self.t_s, t_s + 1e-6) - 1)


_TRACKS: dict[tuple[str, int, int], CommandTrack] = {}


def read_track(path: str | Path, name: str | None = None) -> CommandTrack:
    """The /command track of a recording (cached per file, size and modification time);
    a one-line `StrategyError` naming the strategy and the file for a missing or unreadable
    file, one without /command messages, or one whose commands are not numbers."""
    p = Path(path).expanduser()
    who = f"strategy {name or PREFIX + str(p)!r}"
    try:
        st = p.stat()
    except OSError:
        raise StrategyError(f"{who}: no such file {p} (give a climb recording, FILE.mcap)") from None
    if not p.is_file():
        raise StrategyError(f"{who}: {p} is not a file (give a climb recording, FILE.mcap)")
    key = (str(p.resolve()), st.st_size, st.st_mtime_ns)
    cached = _TRACKS.get(key)
    if cached is not None:
        return cached
    from climb.errors import TrialFileError
    from climb.trialfile import read_trial

    try:
        data = p.read_bytes()
        rec = read_trial(p, topics={COMMAND_TOPIC})
    except (OSError, TrialFileError) as exc:
        raise StrategyError(f"{who}: cannot read {p} as a recording ({exc})") from None
    td = rec.topic(COMMAND_TOPIC)
    if not len(td):
        raise StrategyError(f"{who}: {p} has no {COMMAND_TOPIC} messages to replay"
                            + (f" ({rec.error})" if rec.error else ""))
    t0 = td.log_time_ns[0]
    ts: list[float] = []
    cl: list[float] = []
    cr: list[float] = []
    motion: list[int] = []
    reason: list[str] = []
    for i, (t_ns, raw) in enumerate(zip(td.log_time_ns, td.data)):
        try:
            msg = json.loads(raw)
            left, right = float(msg["c_left_rad_s"]), float(msg["c_right_rad_s"])
        except (ValueError, TypeError, KeyError):
            raise StrategyError(f"{who}: {p}: {COMMAND_TOPIC} message {i} (t = {(t_ns - t0) / 1e9:.3f} s) "
                                "holds no c_left_rad_s / c_right_rad_s numbers to replay") from None
        if not (math.isfinite(left) and math.isfinite(right)):
            raise StrategyError(f"{who}: {p}: {COMMAND_TOPIC} message {i} holds a non-finite command")
        if ts and t_ns - t0 <= round(ts[-1] * 1e9):
            continue  # a repeated log time: the first message holds
        ts.append((t_ns - t0) / 1e9)
        cl.append(left)
        cr.append(right)
        m = msg.get("motion", 0)
        motion.append(m if isinstance(m, int) and not isinstance(m, bool) else 0)
        reason.append(str(msg.get("reason", "")))
    track = CommandTrack(p, tuple(ts), tuple(cl), tuple(cr), tuple(motion), tuple(reason),
                         hashlib.sha256(data).hexdigest())
    _TRACKS[key] = track
    return track


class Replay:
    """The commands of ``control.strategy = "replay:FILE"``'s /command track, open loop
    (module docstring)."""

    def __init__(self, config: "TrialConfig") -> None:
        name = config.control.strategy
        if not is_replay(name):
            raise StrategyError(f"strategy {name!r}: Replay needs control.strategy = \"replay:FILE.mcap\"")
        self.track = read_track(replay_path(name), name)
        limit = config.control.omega_rad_s
        if self.track.max_abs_rad_s > limit * (1 + 1e-9):
            raise StrategyError(f"strategy {name!r}: the recording commands up to "
                                f"{self.track.max_abs_rad_s:g} rad/s, more than control.omega_rad_s = "
                                f"{limit:g}: set control.omega_rad_s to at least that")
        self.guard_fired = 0

    def step(self, obs: Observation) -> Command:
        tr = self.track
        k = tr.index_at(obs.t_s)
        return Command(tr.motion[k], tr.c_left_rad_s[k], tr.c_right_rad_s[k],
                       f"replay: {tr.reason[k]}" if tr.reason[k] else f"replay: step {k}")


def fingerprint(name: str) -> tuple[str, tuple[tuple[str, str], ...]]:
    """The fingerprint of ``replay:FILE`` (`climb.strategies.loader.LoadedStrategy`): the
    SHA-256 of this module's and the file's labels and hashes, and those (label, SHA-256)."""
    track = read_track(replay_path(name), name)
    here = Path(__file__).resolve()
    sources = (("climb/strategies/replay.py", hashlib.sha256(here.read_bytes()).hexdigest()),
               (f"replay data {track.path.name}", track.sha256))
    h = hashlib.sha256("".join(f"{label}\0{sha}\n" for label, sha in sources).encode())
    return h.hexdigest(), sources
