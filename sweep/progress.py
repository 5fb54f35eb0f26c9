"""The sweep's progress line on stderr: done, running, failed, outcomes so far, ETA.

`ProgressState` is plain counters; `format_line` is pure (tested without a terminal);
`Progress` writes it: on a TTY one line rewritten in place (``\\r`` + clear to end of
line), otherwise one plain line per finished trial (logs, CI).
"""

from __future__ import annotations

import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import TextIO

from climb.sweep.jobs import TrialResult


@dataclass
class ProgressState:
    total: int
    """Trials this run has to record (already finished ones excluded)."""
    workers: int
    skipped: int = 0
    """Trials found finished in the output folder and not rerun."""
    done: int = 0
    failed: int = 0
    outcomes: Counter = field(default_factory=Counter)
    """termination_reason -> count, over the trials finished in this run."""
    busy_s: float = 0.0
    """Sum of the finished trials' wall times (s)."""
    started_s: float = field(default_factory=time.monotonic)

    @property
    def finished(self) -> int:
        return self.done + self.failed

    @property
    def running(self) -> int:
        return min(self.workers, self.total - self.finished)

    def add(self, result: TrialResult) -> None:
        if result.ok:
            self.done += 1
            self.outcomes[result.termination_reason or "unknown"] += 1
        else:
            self.failed += 1
        self.busy_s += result.wall_s

    def eta_s(self, now_s: float) -> float | None:
        """Remaining wall time (s) at the rate observed so far; None before the first trial."""
        if self.finished == 0:
            return None
        elapsed = now_s - self.started_s
        return elapsed / self.finished * (self.total - self.finished)


def format_duration(seconds: float | None) -> str:
    if seconds is None:
        return "?"
    seconds = max(0, round(seconds))
    if seconds < 60:
        return f"{seconds}s"
    minutes, sec = divmod(seconds, 60)
    if minutes < 60:
        return f"{minutes}m{sec:02d}s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours}h{minutes:02d}m"


def format_line(state: ProgressState, now_s: float, last: TrialResult | None = None) -> str:
    """``[ 12/54] running 2 failed 0 | climbed_over 7, duration 5 | 31s, ETA 1m40s``."""
    width = len(str(state.total))
    outcomes = ", ".join(f"{k} {v}" for k, v in sorted(state.outcomes.items())) or "-"
    line = (f"[{state.finished:>{width}}/{state.total}] running {state.running} "
            f"failed {state.failed} | {outcomes} | {format_duration(now_s - state.started_s)}, "
            f"ETA {format_duration(state.eta_s(now_s))}")
    if state.skipped:
        line += f" | {state.skipped} already done"
    if last is not None:
        what = last.error if last.error else last.termination_reason
        line += f" | {last.file_name or last.trial_id}: {what}"
    return line


class Progress:
    """Writes `format_line` to `stream` (stderr) as trials finish."""

    def __init__(self, state: ProgressState, stream: TextIO | None = None,
                 tty: bool | None = None) -> None:
        self.state = state
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self._open_line = False

    def start(self, message: str) -> None:
        self.message(message)
        if self.tty:
            self._draw(None)

    def update(self, result: TrialResult) -> None:
        self.state.add(result)
        if self.tty:
            if result.error:  # keep failures visible above the progress line
                self.message(f"failed: {result.file_name or result.trial_id}: {result.error}")
            self._draw(None)
        else:
            self.stream.write(format_line(self.state, time.monotonic(), result) + "\n")
            self.stream.flush()

    def message(self, text: str) -> None:
        if self._open_line:
            self.stream.write("\r\x1b[K")
            self._open_line = False
        self.stream.write(text + "\n")
        self.stream.flush()

    def _draw(self, last: TrialResult | None) -> None:
        self.stream.write("\r\x1b[K" + format_line(self.state, time.monotonic(), last))
        self.stream.flush()
        self._open_line = True

    def close(self) -> None:
        if self._open_line:
            self.stream.write("\n")
            self.stream.flush()
            self._open_line = False
