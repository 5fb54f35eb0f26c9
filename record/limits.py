"""Stopping a trial from outside: the time limit and signals, even inside a strategy.

A strategy's ``step`` (or constructor) that never returns, or settling that takes far
longer than meant, would hang a recording for ever: a stop flag polled by the loop is
never read. So the runner marks the stretches of code that may be abandoned at any
bytecode (`interruptible`: the strategy's constructor and ``step``, settling, where no
file is half-written) and the signal handlers call `request_stop`: inside such a stretch
it raises `TrialStop` at once, elsewhere it only leaves the request for the loop, which
ends the trial at the next control step and finishes its file.

`WallLimit(limit_s)` is the trial's time limit (``wall_limit_s``), counted in the CPU time
of the trial's own process, not in wall time: a loaded machine (a sweep on every core, other
jobs) slows a trial's wall time several-fold but not the computing it needs, and cutting
such a trial short would turn the machine's load into a result (an ODE trial needing 9 s
alone took over 60 s at a load average of 8). A hung strategy burns CPU and is stopped at
the limit all the same; one that waits instead (a ``time.sleep``, a blocking read) is
stopped by a wall-clock backstop of `BACKSTOP_FACTOR` x the limit. `expired` is polled
every control step; in the main thread ``SIGPROF`` (``ITIMER_PROF``, the process's CPU
time) and ``SIGALRM`` (the backstop) call `request_stop("timeout")`, so a strategy stuck in
Python code is stopped too. (Code stuck inside a C call, e.g. the physics engine, cannot be
interrupted from Python; the limit then acts once the call returns.)
"""

from __future__ import annotations

import signal
import threading
import time


class TrialStop(BaseException):
    """Raised out of an `interruptible` stretch: the trial is stopped from outside.
    `reason`: ``interrupted`` (Ctrl-C / SIGTERM) or ``timeout`` (the time limit)."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class _State:
    interruptible = False
    pending: str | None = None


_state = _State()


class interruptible:
    """``with interruptible():`` the enclosed code may be abandoned by `TrialStop`."""

    __slots__ = ("prev",)

    def __enter__(self) -> None:
        self.prev = _state.interruptible
        if _state.pending is not None:
            raise TrialStop(_state.pending)
        _state.interruptible = True

    def __exit__(self, *exc) -> None:
        _state.interruptible = self.prev


def request_stop(reason: str) -> None:
    """Ask the running trial to stop (from a signal handler): raises `TrialStop` when the
    main thread is in an `interruptible` stretch, else leaves the request for the loop."""
    if _state.pending is None:
        _state.pending = reason
    if _state.interruptible:
        _state.interruptible = False
        raise TrialStop(reason)


def pending() -> str | None:
    """The stop requested so far (``interrupted`` / ``timeout``), or None."""
    return _state.pending


#: The wall-clock backstop, as a multiple of the CPU-time limit (module docstring).
BACKSTOP_FACTOR = 5.0


class WallLimit:
    """The trial's time limit, from entering the ``with`` block: `limit_s` of this
    process's CPU time, or `BACKSTOP_FACTOR` x `limit_s` of wall time (module docstring)."""

    def __init__(self, limit_s: float) -> None:
        self.limit_s = float(limit_s)
        self._restart()
        self._old: dict[int, object] = {}

    def _restart(self) -> None:
        self.cpu_deadline = time.process_time() + self.limit_s
        self.wall_deadline = time.perf_counter() + BACKSTOP_FACTOR * self.limit_s

    def expired(self) -> bool:
        return time.process_time() >= self.cpu_deadline or time.perf_counter() >= self.wall_deadline

    def __enter__(self) -> "WallLimit":
        _state.pending = None
        _state.interruptible = False
        self._restart()
        if threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer"):
            for sig, timer, after_s in ((signal.SIGPROF, signal.ITIMER_PROF, self.limit_s),
                                        (signal.SIGALRM, signal.ITIMER_REAL, BACKSTOP_FACTOR * self.limit_s)):
                self._old[sig] = signal.signal(sig, self._on_alarm)
                signal.setitimer(timer, after_s)
        return self

    def _on_alarm(self, signum, frame) -> None:
        request_stop("timeout")

    def __exit__(self, *exc) -> None:
        for sig, timer in ((signal.SIGPROF, signal.ITIMER_PROF), (signal.SIGALRM, signal.ITIMER_REAL)):
            if sig in self._old:
                signal.setitimer(timer, 0)
                old = self._old.pop(sig)
                signal.signal(sig, old if old is not None else signal.SIG_DFL)  # type: ignore[arg-type]
        _state.pending = None
        _state.interruptible = False
