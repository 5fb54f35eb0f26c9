"""The trial recorder: the simulation hands over plain values, a writer process encodes.

Why a process: building, encoding and writing a step's messages costs a large share of
the physics at 60 Hz (docs/recording-format.md, docs/benchmarks.md). Here the simulation
process only packs each step into a tuple of plain values (the readers' tuples, the contact rows, the observation's fields:
a few µs) and every `BATCH_S` of wall time pickles the batch into a pipe. A child process
(``python -m climb.record.recorder``) rebuilds the step's `RawContact` / `Observation` /
`Command` values, builds the messages with the same `record.messages_out` builders, and
writes them through the same `climb.trialfile.TrialWriter` (same topics, schemas, fields,
sequence numbers, chunking rule) as an in-process writer would.

Crash safety (at most about one second lost):
- the simulation sends what it was handed at least every `BATCH_S` (0.02 s); the child's
  `TrialWriter` closes a chunk within `flush_interval_s` of each write (and fsyncs it);
- the child ignores SIGINT/SIGTERM (the parent turns those into a clean ``interrupted``
  end and then closes the file); if the parent dies (SIGKILL), the child reads what
  the pipe still holds, closes the open chunk, fsyncs and exits, leaving the ``.part``
  file without its summary: a crashed-looking file that ``climb doctor`` recovers;
- the ``.part`` file is created by the parent (so a bad output path fails at once with a
  `TrialFileError`) before the child opens it.

One writer process serves one trial at a time and is kept for the next trial of the same
process (a sweep worker records many), so its start-up (its imports) is paid once per
worker, not per trial; `run_trial` starts it before the world settles.

Live view (``climb record --view``): the child also feeds every message, as encoded, to
`replay.live.LiveView` (rerun, through `replay.rerun_io`); the MCAP bytes do not depend
on it. A view that fails is switched off with one line on stderr; the recording goes on.
"""

from __future__ import annotations

import atexit
import dataclasses
import os
import pickle
import signal
import struct
import subprocess
import sys
import threading
import time
from collections import namedtuple
from operator import attrgetter
from pathlib import Path
from typing import IO, Any, cast

from climb.errors import TrialFileError
from climb.trialfile import PART_SUFFIX

#: Wall time (s) the simulation keeps handed-over messages before sending them (small, so
#: that little is left for the writer to do when the trial ends).
BATCH_S = 0.02
#: Pipe buffer asked for (bytes; Linux caps it at /proc/sys/fs/pipe-max-size): several
#: seconds of simulated 60 Hz steps, so the simulation does not wait for the child.
PIPE_BYTES = 1 << 20
#: Idle writer processes kept per process for later trials.
MAX_IDLE = 2

#: Environment variable choosing where a trial is encoded and written: ``process`` (the
#: default: a writer process beside the simulation) or ``inline`` (in the simulation
#: process, as before the writer process existed). Sweep workers that fill every core
#: use ``inline`` (sweep/backends.py): a writer process only helps when a core is free.
WRITER_ENV = "CLIMB_RECORD_WRITER"
WRITER_MODES = ("process", "inline")

_HEADER = struct.Struct("<I")
_SPEC, _STEP, _MSG, _META, _ATTACH, _CLOSE, _ABORT = range(7)

#: The `RawContact` fields /contacts/window keeps (all `messages_out.contact_window_msg`
#: reads): only these cross the pipe.
_GROUND_FIELDS = ("link_a", "position_on_b", "normal_on_b", "normal_force_n")
_GroundRow = namedtuple("_GroundRow", _GROUND_FIELDS)  # type: ignore[misc]  # mypy wants a literal list


def _fields(cls) -> tuple[str, ...]:
    if not dataclasses.is_dataclass(cls):  # a named tuple (RawContact)
        return tuple(cls._fields)
    return tuple(f.name for f in dataclasses.fields(cls))


def _getter(names: tuple[str, ...]):
    g = attrgetter(*names)
    return g if len(names) > 1 else (lambda o: (g(o),))


# ------------------------------------------------------------------------ writer processes
class _Child:
    """One ``python -m climb.record.recorder --child`` process and its two pipes."""

    def __init__(self) -> None:
        env = dict(os.environ)  # the child imports this very tree, installed or not
        root = str(Path(__file__).resolve().parents[1])
        env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
        self.proc = subprocess.Popen([sys.executable, "-m", "climb.record.recorder", "--child"],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, close_fds=True,
                                     env=env)
        self.fd = cast(IO[bytes], self.proc.stdin).fileno()  # both pipes exist (PIPE)
        try:
            import fcntl

            fcntl.fcntl(self.fd, fcntl.F_SETPIPE_SZ, PIPE_BYTES)
        except (ImportError, AttributeError, OSError):
            pass  # a smaller pipe only means the simulation may wait for the child

    def send(self, payload: bytes) -> None:
        view = memoryview(_HEADER.pack(len(payload)) + payload)
        while view:
            view = view[os.write(self.fd, view):]

    def status(self) -> str:
        """The child's answer to CLOSE / ABORT (one line), or why there is none."""
        line = cast(IO[bytes], self.proc.stdout).readline().decode(errors="replace").strip()
        return line or self.stop()

    def stop(self) -> str:
        for f in cast(tuple[IO[bytes], IO[bytes]], (self.proc.stdin, self.proc.stdout)):
            try:
                f.close()
            except OSError:
                pass
        code = self.proc.wait()
        return f"error the writer process exited (code {code})"


_idle: list[_Child] = []
_idle_lock = threading.Lock()


def _take_child() -> _Child:
    with _idle_lock:
        while _idle:
            child = _idle.pop()
            if child.proc.poll() is None:
                return child
    return _Child()


def _give_back(child: _Child) -> None:
    with _idle_lock:
        if len(_idle) < MAX_IDLE and child.proc.poll() is None:
            _idle.append(child)
            return
    child.stop()


def prestart() -> None:
    """Start an idle writer process now (its imports run while the caller works); nothing
    when trials are written inline (`WRITER_ENV`)."""
    if os.environ.get(WRITER_ENV) == "inline":
        return
    with _idle_lock:
        if _idle:
            return
    child = _Child()
    _give_back(child)


def _forget_after_fork() -> None:  # a forked worker must not share its parent's children
    for child in _idle:
        for f in cast(tuple[IO[bytes], IO[bytes]], (child.proc.stdin, child.proc.stdout)):
            try:
                os.close(f.fileno())
            except OSError:
                pass
        child.proc.returncode = 0  # not ours to wait for
    _idle.clear()


def _close_idle() -> None:
    with _idle_lock:
        for child in _idle:
            try:
                cast(IO[bytes], child.proc.stdin).close()  # EOF while idle: the child exits
            except OSError:
                pass
        _idle.clear()


os.register_at_fork(after_in_child=_forget_after_fork)
atexit.register(_close_idle)


# ------------------------------------------------------------------------ building + writing
class _Writing:
    """Builds one trial's messages with `record.messages_out` and writes them with
    `climb.trialfile.TrialWriter` (and to the live view, if any): in the writer process,
    or inline in the simulation process. The one place the per-step topics are listed."""

    def __init__(self, path: str, flush_interval_s: float, chunk_size: int,
                 view: dict[str, Any] | None) -> None:
        from climb.trialfile import TrialWriter
        from climb.record import messages_out

        self.mo = messages_out
        # the simulation side (TrialRecorder) holds the trial's lock (climb/locks.py)
        self.writer = TrialWriter(path, flush_interval_s=flush_interval_s, chunk_size=chunk_size,
                                  lock=False)
        self.view = _open_view(view) if view else None

    def emit(self, topic: str, t_ns: int, obj: dict) -> None:
        data = self.writer.write(topic, t_ns, obj)
        if self.view is not None:
            self.view.add(topic, t_ns, data)
            if self.view.failed:
                self.view = None

    def step(self, rec) -> None:
        """One control step's messages (`record.episode.StepRecord`): /contacts/window when
        the record holds the period's earlier steps, then the eight per-step topics,
        encoded at once (`record.messages_out.encode_step`)."""
        t_ns = rec.t_ns
        encoded = self.mo.encode_step(rec)
        self.writer.write_encoded(t_ns, encoded)  # one lock and one clock reading per step
        if self.view is not None:
            for topic, data in encoded:
                self.view.add(topic, t_ns, data)
                if self.view.failed:
                    self.view = None
                    break

    def metadata(self, name: str, data: dict[str, str]) -> None:
        self.writer.add_metadata(name, data)
        if self.view is not None:
            self.view.add_metadata(name, data)

    def attachment(self, name: str, media_type: str, data: bytes, log_time_ns: int) -> None:
        self.writer.add_attachment(name, media_type, data, log_time_ns)
        if self.view is not None:
            self.view.add_attachment(name, data)

    def end(self, close: bool) -> Path:
        path = self.writer.close() if close else self.writer.abort()
        if self.view is not None:
            self.view.close()
            self.view = None
        return path

    def keep_what_was_written(self) -> None:
        """The simulation died: close the open chunk and fsync, leave the .part as it is."""
        self.writer.flush()
        os.fsync(self.writer._fh.fileno())


# ------------------------------------------------------------------------ the simulation side
class TrialRecorder:
    """The simulation side. API of `climb.trialfile.TrialWriter` (``write``,
    ``add_metadata``, ``add_attachment``, ``flush``, ``close``, ``abort``,
    ``message_count``) plus `step`, which takes one control step's values and stands for
    its messages (eight for the paper's single sphere).

    `view`: ``None``, or a dict for `replay.live.LiveView` (``{"save": PATH}`` or
    ``{"url": URL}``): what is also streamed to rerun. `writer`: ``process`` or
    ``inline`` (default: the `WRITER_ENV` environment variable, else ``process``).
    Messages, file and crash safety are the same in both modes. `lock`: the trial's
    `climb.locks.PartLock`, if the caller took it already (else it is taken here); the
    recorder releases it once the file is renamed or left as a ``.part``.
    """

    _inline: _Writing | None  # the writer itself in inline mode, else None

    def __init__(self, path: str | Path, *, flush_interval_s: float = 1.0,
                 chunk_size: int = 512 * 1024, view: dict[str, Any] | None = None,
                 writer: str | None = None, lock: Any = None) -> None:
        from climb.record.sense import RawContact
        from climb.strategies.contract import Command, Observation

        self.mode = writer or os.environ.get(WRITER_ENV) or "process"
        if self.mode not in WRITER_MODES:
            raise TrialFileError(f"{WRITER_ENV}={self.mode!r}: expected one of {', '.join(WRITER_MODES)}")
        self.path = Path(path)
        self.part_path = self.path.with_name(self.path.name + PART_SUFFIX)
        if not flush_interval_s > 0:
            raise TrialFileError(f"{path}: flush_interval_s must be > 0, got {flush_interval_s}")
        from climb.locks import PartLock

        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise TrialFileError(f"{self.part_path}: cannot create ({exc.strerror})") from exc
        # this process holds the trial's lock until the file is renamed (climb/locks.py)
        if lock is not None and lock.path != self.part_path:
            raise TrialFileError(f"{self.part_path}: the lock given is for {lock.path}")
        self._lock = lock if lock is not None else PartLock(self.part_path)
        self._count = 0
        self.closed = False
        if self.mode == "inline":
            try:
                self._inline = _Writing(str(self.path), flush_interval_s, chunk_size, view)
            except BaseException:
                self._lock.release()
                raise
            self.step = self._inline.step  # type: ignore[method-assign]  # no packing at all
            return
        self._inline = None
        self._contact = _getter(_fields(RawContact))
        self._ground = attrgetter(*_GROUND_FIELDS)
        obs_names = tuple(n for n in _fields(Observation) if n != "frame")
        self._obs = _getter(obs_names)
        self._cmd = _getter(_fields(Command))
        try:
            self._child = _take_child()
        except OSError as exc:
            self._lock.release()
            raise TrialFileError(f"{self.part_path}: cannot start the writer process "
                                 f"({exc.strerror or exc})") from exc
        spec = {"path": str(self.path), "flush_interval_s": flush_interval_s,
                "chunk_size": chunk_size, "view": view, "obs_fields": obs_names}
        self._ops: list[tuple] = [(_SPEC, spec)]
        self._sent_at = time.monotonic()
        self._send()

    @property
    def message_count(self) -> int:
        """Messages handed to the recorder so far."""
        return self._inline.writer.message_count if self._inline is not None else self._count

    # ------------------------------------------------------------ hot path
    def step(self, rec) -> None:
        """One control step (`record.episode.StepRecord`): /contacts/window (when the record
        holds the control period's earlier physics steps), /tf (robot, sphere, every other
        obstacle), /robot/state, /sphere/state, /obstacles/state, /contacts, /stability,
        /command, built in the writer process exactly as `record.messages_out` builds them."""
        c, g = self._contact, self._ground
        window = [(t, [g(k) for k in cs]) for t, cs in rec.window] if rec.window else None
        self._ops.append((_STEP, rec.t_ns, rec.origin, rec.q, rec.lin, rec.ang, rec.states,
                          [c(k) for k in rec.contacts], window, self._obs(rec.obs), self._cmd(rec.cmd),
                          rec.strategy, rec.slope_deg))
        self._count += 7 + len(rec.states) + (window is not None)
        if time.monotonic() - self._sent_at >= BATCH_S:
            self._send()

    def write(self, topic: str, log_time_ns: int, obj: dict[str, Any]) -> None:
        """One message (a JSON-ready dict), as `TrialWriter.write`."""
        if self._inline is not None:
            self._inline.emit(topic, log_time_ns, obj)
            return
        self._ops.append((_MSG, topic, log_time_ns, obj))
        self._count += 1
        if time.monotonic() - self._sent_at >= BATCH_S:
            self._send()

    # ------------------------------------------------------------ rare records
    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        data = {k: str(v) for k, v in data.items()}
        if self._inline is not None:
            return self._inline.metadata(name, data)
        self._ops.append((_META, name, data))
        self._send()

    def add_attachment(self, name: str, media_type: str, data: bytes, log_time_ns: int = 0) -> None:
        if self._inline is not None:
            return self._inline.attachment(name, media_type, bytes(data), log_time_ns)
        self._ops.append((_ATTACH, name, media_type, bytes(data), log_time_ns))
        self._send()

    def flush(self) -> None:
        """Hand everything written so far to the writer process (or the OS) now."""
        if self._inline is not None:
            return self._inline.writer.flush()
        self._send()

    # ------------------------------------------------------------ plumbing
    def _send(self) -> None:
        ops, self._ops = self._ops, []
        self._sent_at = time.monotonic()
        if not ops or self.closed:
            return
        try:
            self._child.send(pickle.dumps(ops, protocol=pickle.HIGHEST_PROTOCOL))
        except BrokenPipeError as exc:
            self.closed = True
            raise TrialFileError(f"{self.part_path}: the writer process stopped "
                                 f"({self._child.status().removeprefix('error ')})") from exc

    def _end(self, op: int) -> Path:
        try:
            return self._end_locked(op)
        finally:
            self._lock.release()  # after the rename: the finished file is never rewritten

    def _end_locked(self, op: int) -> Path:
        if self.closed:
            return self.path if op == _CLOSE else self.part_path
        if self._inline is not None:
            self.closed = True
            return self._inline.end(close=op == _CLOSE)
        self._ops.append((op,))
        try:
            self._send()
        except TrialFileError:
            if op == _CLOSE:
                raise
            return self.part_path
        self.closed = True
        status = self._child.status()
        if not status.startswith("ok "):
            self._child.stop()
            raise TrialFileError(f"{self.part_path}: the writer process failed: "
                                 f"{status.removeprefix('error ')}; the .part file is kept")
        _give_back(self._child)
        return Path(status[3:])

    def close(self) -> Path:
        """Finish the MCAP (summary, indexes) and rename .part -> final; wait for it."""
        return self._end(_CLOSE)

    def abort(self) -> Path:
        """Finish the file but keep the ``.part`` name: the trial did not complete."""
        try:
            return self._end(_ABORT)
        except (TrialFileError, OSError):
            return self.part_path

    def __enter__(self) -> "TrialRecorder":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


# ------------------------------------------------------------------------ the child
def _read_exact(fd: int, n: int) -> bytes:
    buf = bytearray()
    while len(buf) < n:
        chunk = os.read(fd, n - len(buf))
        if not chunk:
            raise EOFError
        buf += chunk
    return bytes(buf)


def _child() -> int:
    """Serve trials from stdin, one at a time, until EOF (the parent closed or died)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent ends the trial and closes us
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    from climb.geometry import RobotFrame
    from climb.record.episode import StepRecord
    from climb.record.sense import RawContact
    from climb.strategies.contract import Command, Observation

    status = sys.stdout.buffer
    trial: _Writing | None = None  # set by SPEC, which comes before any other op of a trial
    obs_fields: tuple[str, ...] = ()
    try:
        while True:
            try:
                payload = _read_exact(0, _HEADER.unpack(_read_exact(0, _HEADER.size))[0])
            except EOFError:  # the parent is gone: keep every chunk, leave a crashed .part
                if trial is None:
                    return 0
                trial.keep_what_was_written()
                return 3
            for op in pickle.loads(payload):
                kind = op[0]
                if kind == _STEP:
                    (_, t_ns, origin, q, lin, ang, states, rows, window, obs_row, cmd_row,
                     strategy, slope_deg) = op
                    obs = Observation(frame=RobotFrame(origin, q), **dict(zip(obs_fields, obs_row)))
                    if window is not None:
                        window = [(t, [_GroundRow(*r) for r in cs]) for t, cs in window]
                    cast(_Writing, trial).step(StepRecord(
                        t_ns, origin, q, lin, ang, states, [RawContact(*r) for r in rows],
                        window or [], obs, Command(*cmd_row), strategy, slope_deg))
                elif kind == _MSG:
                    cast(_Writing, trial).emit(op[1], op[2], op[3])
                elif kind == _SPEC:
                    spec = op[1]
                    obs_fields = tuple(spec["obs_fields"])
                    trial = _Writing(spec["path"], spec["flush_interval_s"], spec["chunk_size"],
                                     spec.get("view"))
                elif kind == _META:
                    cast(_Writing, trial).metadata(op[1], op[2])
                elif kind == _ATTACH:
                    cast(_Writing, trial).attachment(op[1], op[2], op[3], op[4])
                elif kind in (_CLOSE, _ABORT):
                    path = cast(_Writing, trial).end(close=kind == _CLOSE)
                    trial = None
                    status.write(f"ok {path}\n".encode())
                    status.flush()
    except Exception as exc:  # one line for the parent, which raises TrialFileError
        text = " ".join(str(exc).split())[:300]
        status.write(f"error {type(exc).__name__}: {text}\n".encode())
        status.flush()
        if trial is not None:
            try:
                trial.writer.abort()
            except Exception:
                pass
        return 1


def _open_view(spec: dict[str, Any]):
    try:
        from climb.replay.live import LiveView

        return LiveView(spec)
    except Exception as exc:  # the recording matters more than the view
        print(f"climb record: --view: cannot open the viewer ({type(exc).__name__}: "
              f"{' '.join(str(exc).split())[:200]}); recording without it", file=sys.stderr)
        return None


if __name__ == "__main__":
    if sys.argv[1:] == ["--child"]:
        sys.exit(_child())
    print("climb.record.recorder is started by climb record (TrialRecorder), not by hand",
          file=sys.stderr)
    sys.exit(2)
