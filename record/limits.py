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

None of this needs the strategy's cooperation: a ``step`` that swallows `TrialStop`
(``try: ... except BaseException: pass`` in a loop), blocks or ignores the signals is
still stopped. `WallLimit` runs a watchdog thread beside the trial (`Watchdog`): it
checks the limit itself (not only through the signals), and when a stop has been pending
for `GRACE_S` of wall time while the main thread is still inside an `interruptible`
stretch (the strategy did not return), or a second signal insists, it ends the trial
without the strategy: the finaliser the runner registered (`WallLimit.on_abandon`:
before t = 0 the empty ``.part`` is removed; after, the recording is finished and named
with termination reason ``timeout`` / ``interrupted`` and an ``abandoned`` note in its
``trial`` metadata) runs in the watchdog's thread, then the process ends (``os._exit``:
exit 1 for a timeout, 128 + the signal for a signal, `request_stop`'s ``exit_code``).
The main thread, should the strategy return meanwhile, stops at the end of its stretch
and never touches the file again. A sweep's pool restarts a worker ended this way
(sweep/backends.py).
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from typing import Any, Callable


class TrialStop(BaseException):
    """Raised out of an `interruptible` stretch: the trial is stopped from outside.
    `reason`: ``interrupted`` (Ctrl-C / SIGTERM) or ``timeout`` (the time limit)."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class _State:
    interruptible = False
    pending: str | None = None
    inside = 0
    """`interruptible` stretches the main thread is in (it stays in one when the strategy
    swallows the `TrialStop` raised out of it)."""
    insist = False
    """A stop was asked for again while one was pending (a second Ctrl-C / SIGTERM)."""
    exit_code: int | None = None
    """The exit code of a process the watchdog ends (`request_stop`'s)."""
    abandoning = False
    """The watchdog is ending the trial without the strategy (`Watchdog`)."""
    lock = threading.Lock()


_state = _State()


class interruptible:
    """``with interruptible():`` the enclosed code may be abandoned by `TrialStop`."""

    __slots__ = ("prev",)

    def __enter__(self) -> None:
        self.prev = _state.interruptible
        if _state.pending is not None:
            raise TrialStop(_state.pending)
        _state.interruptible = True
        _state.inside += 1

    def __exit__(self, *exc) -> None:
        _state.interruptible = self.prev
        with _state.lock:
            _state.inside -= 1
            abandoned = _state.abandoning
        if abandoned:  # the watchdog finishes the trial and ends the process: keep out of it
            while True:
                time.sleep(3600)


def request_stop(reason: str, *, exit_code: int | None = None) -> None:
    """Ask the running trial to stop (from a signal handler): raises `TrialStop` when the
    main thread is in an `interruptible` stretch, else leaves the request for the loop.
    Asked again while a stop is pending, the watchdog ends the trial at once.
    `exit_code`: that of the process, should the watchdog have to end it (default: 1 for
    a timeout, 130 otherwise)."""
    if _state.pending is None:
        _state.pending = reason
        _state.exit_code = exit_code
    else:
        _state.insist = True
    if _state.interruptible:
        _state.interruptible = False
        raise TrialStop(reason)


def pending() -> str | None:
    """The stop requested so far (``interrupted`` / ``timeout``), or None."""
    return _state.pending


#: The wall-clock backstop, as a multiple of the CPU-time limit (module docstring).
BACKSTOP_FACTOR = 5.0
#: Wall time (s) a strategy is given to return after a stop before the watchdog ends the
#: trial without it (module docstring).
GRACE_S = 5.0
#: How often (s) the watchdog looks.
WATCH_S = 0.25


class Watchdog:
    """The thread that stops a trial whose strategy does not (module docstring)."""

    def __init__(self, limit: "WallLimit") -> None:
        self.limit = limit
        self.finish: Callable[[str], Any] = lambda reason: None
        self._done = threading.Event()
        self._since: float | None = None
        self._thread = threading.Thread(target=self._watch, name="climb-watchdog", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        """Stop watching, and wait for the thread to end: a watchdog that outlived its
        limit could otherwise set a stale ``timeout`` into the next trial of the process
        (a sweep worker's), stopping that trial's constructor at once."""
        self._done.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join()

    def _watch(self) -> None:
        while not self._done.wait(WATCH_S):
            if _state.pending is None and not self._done.is_set() and self.limit.expired():
                _state.pending = "timeout"  # even with the signals blocked: the loop sees it too
            if _state.pending is None:
                continue
            now = time.monotonic()
            if self._since is None:
                self._since = now
            if (now - self._since >= GRACE_S or _state.insist) and self._abandon():
                return

    def _abandon(self) -> bool:
        """End the trial without the strategy, if it is still inside it; then the process."""
        with _state.lock:
            if _state.inside <= 0 or self._done.is_set():
                return False  # the strategy returned: the loop ends the trial itself
            _state.abandoning = True
        reason = _state.pending or "interrupted"
        code = _state.exit_code if _state.exit_code is not None else (1 if reason == "timeout" else 130)
        why = "its time limit" if reason == "timeout" else "the stop (a signal)"
        path = None
        try:
            path = self.finish(reason)
            where = f"; the recording is finished as {reason}: {path}" if path else "; nothing recorded"
        except BaseException as exc:  # a full disk...: the .part stays, a resume redoes it
            where = f"; the recording could not be finished ({type(exc).__name__}: {exc}), its .part is kept"
        print(f"climb: the strategy did not return within {GRACE_S:g} s of {why}: the trial "
              f"was ended without it{where}", file=sys.stderr, flush=True)
        if self.limit.print_path and path:
            print(path, file=sys.stdout, flush=True)
        os._exit(code)


def abandoned_trial(writer: Any, meta: dict[str, str], reason: str) -> Any:
    """The watchdog's finaliser for a trial that started (`Watchdog`): the ``trial``
    metadata (the trial's own, with the termination reason and why), then the file is
    finished and named. Returns its path."""
    meta = dict(meta)
    meta.update(termination_reason=reason, recorder_outcome="none",
                abandoned=f"the strategy's step did not return within {GRACE_S:g} s of the "
                          f"stop ({reason}): the trial was ended without it")
    writer.add_metadata("trial", meta)
    return writer.close()


class WallLimit:
    """The trial's time limit, from entering the ``with`` block: `limit_s` of this
    process's CPU time, or `BACKSTOP_FACTOR` x `limit_s` of wall time (module docstring)."""

    #: Set by `climb record`: the watchdog prints the finished file's path on stdout too
    #: (the command's last stdout line is its recording's path).
    print_path: bool | None = None

    def __init__(self, limit_s: float) -> None:
        self.limit_s = float(limit_s)
        self._restart()
        self._old: dict[int, object] = {}
        self.watchdog = Watchdog(self)

    def on_abandon(self, finish: Callable[[str], Any]) -> None:
        """What the watchdog runs (in its thread) to end the trial without the strategy:
        ``finish(reason)`` returns the finished file's path, or None (module docstring)."""
        self.watchdog.finish = finish

    def _restart(self) -> None:
        self.cpu_deadline = time.process_time() + self.limit_s
        self.wall_deadline = time.perf_counter() + BACKSTOP_FACTOR * self.limit_s

    def expired(self) -> bool:
        return time.process_time() >= self.cpu_deadline or time.perf_counter() >= self.wall_deadline

    def __enter__(self) -> "WallLimit":
        _state.pending = None
        _state.interruptible = False
        _state.inside = 0
        _state.insist = _state.abandoning = False
        _state.exit_code = None
        self._restart()
        self.watchdog.start()
        if threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer"):
            for sig, timer, after_s in ((signal.SIGPROF, signal.ITIMER_PROF, self.limit_s),
                                        (signal.SIGALRM, signal.ITIMER_REAL, BACKSTOP_FACTOR * self.limit_s)):
                self._old[sig] = signal.signal(sig, self._on_alarm)
                signal.setitimer(timer, after_s)
        return self

    def _on_alarm(self, signum, frame) -> None:
        request_stop("timeout")

    def __exit__(self, *exc) -> None:
        self.watchdog.stop()
        for sig, timer in ((signal.SIGPROF, signal.ITIMER_PROF), (signal.SIGALRM, signal.ITIMER_REAL)):
            if sig in self._old:
                signal.setitimer(timer, 0)
                old = self._old.pop(sig)
                signal.signal(sig, old if old is not None else signal.SIG_DFL)  # type: ignore[arg-type]
        _state.pending = None
        _state.interruptible = False
