"""Stopping a trial from outside: the wall-clock limit and signals, even inside a strategy.

A strategy's ``step`` (or constructor) that never returns, or settling that takes far
longer than meant, would hang a recording for ever: a stop flag polled by the loop is
never read. So the runner marks the stretches of code that may be abandoned at any
bytecode (`interruptible`: the strategy's constructor and ``step``, settling, where no
file is half-written) and the signal handlers call `request_stop`: inside such a stretch
it raises `TrialStop` at once, elsewhere it only leaves the request for the loop, which
ends the trial at the next control step and finishes its file.

`WallLimit(limit_s)` is the trial's wall-clock limit (``wall_limit_s``): `expired` is
polled every control step, and in the main thread a ``SIGALRM`` timer calls
`request_stop("timeout")` at the deadline, so a strategy stuck in Python code is stopped
too. (Code stuck inside a C call, e.g. the physics engine, cannot be interrupted from
Python; the limit then acts once the call returns.)
"""

from __future__ import annotations

import signal
import threading
import time


class TrialStop(BaseException):
    """Raised out of an `interruptible` stretch: the trial is stopped from outside.
    `reason`: ``interrupted`` (Ctrl-C / SIGTERM) or ``timeout`` (the wall-clock limit)."""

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


class WallLimit:
    """The trial's wall-clock limit, from entering the ``with`` block (module docstring)."""

    def __init__(self, limit_s: float) -> None:
        self.limit_s = float(limit_s)
        self.deadline = time.perf_counter() + self.limit_s
        self._old = None
        self._armed = False

    def expired(self) -> bool:
        return time.perf_counter() >= self.deadline

    def __enter__(self) -> "WallLimit":
        _state.pending = None
        _state.interruptible = False
        self.deadline = time.perf_counter() + self.limit_s
        if threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer"):
            self._old = signal.signal(signal.SIGALRM, self._on_alarm)
            signal.setitimer(signal.ITIMER_REAL, self.limit_s)
            self._armed = True
        return self

    def _on_alarm(self, signum, frame) -> None:
        request_stop("timeout")

    def __exit__(self, *exc) -> None:
        if self._armed:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, self._old if self._old is not None else signal.SIG_DFL)
            self._armed = False
        _state.pending = None
        _state.interruptible = False
