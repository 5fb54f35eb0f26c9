"""Stream a trial to rerun while it is recorded (``climb record --view``), pure glue.

The recorder's writer process (record/recorder.py) hands every message it writes, as the
JSON bytes that went into the MCAP, to `LiveView.add`; every `BATCH_S` of wall time the
batch becomes a `replay.columns.ReplayData` (the same decoding `climb replay` uses) and
goes to `replay.rerun_io.LiveStream` (the one module importing rerun): the same entities
and blueprint as the replay of the finished file, live. Only the log entries that depend
on the previous batch (motion switches) are carried across batches here.

A view that fails (viewer closed, server gone) sets `failed` and says so once on stderr;
the recording is not affected.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from climb.trialfile import TopicData, TrialRecording
from climb.replay.columns import LogEntry, replay_data
from climb.schemas.messages import TOPICS

#: Wall time (s) between two batches sent to the viewer.
BATCH_S = 0.2


if TYPE_CHECKING:
    from climb.replay.rerun_io import LiveStream

class LiveView:
    def __init__(self, target: dict[str, Any]) -> None:
        self.target = target
        self.failed = False
        self._stream: LiveStream | None = None
        self._meta: dict[str, dict[str, str]] = {}
        self._attach: dict[str, bytes] = {}
        self._batch: dict[str, TopicData] = {}
        self._sent_at = time.monotonic()
        self._last_motion: int | None = None
        self._batches = 0

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self._meta[name] = dict(data)

    def add_attachment(self, name: str, data: bytes) -> None:
        self._attach[name] = bytes(data)

    def add(self, topic: str, t_ns: int, data: bytes) -> None:
        td = self._batch.get(topic)
        if td is None:
            td = self._batch[topic] = TopicData(TOPICS.get(topic, ""))
        td.log_time_ns.append(t_ns)
        td.data.append(data)
        if time.monotonic() - self._sent_at >= BATCH_S and "/stability" in self._batch:
            self._flush()

    def _flush(self) -> None:
        self._sent_at = time.monotonic()
        if self.failed or not self._batch:
            return
        batch, self._batch = self._batch, {}
        rec = TrialRecording(path=Path("live"), topics=batch, metadata=dict(self._meta),
                             attachments=dict(self._attach), complete=True, error=None)
        try:
            data = replay_data(rec)
            data.log = self._log(data)
            if self._stream is None:
                from climb.replay.rerun_io import LiveStream

                self._stream = LiveStream(self.target, data)
            self._stream.send(data)
            self._batches += 1
        except Exception as exc:  # the recording matters more than the view
            self.failed = True
            print(f"climb record: --view stopped ({type(exc).__name__}: "
                  f"{' '.join(str(exc).split())[:200]}); the recording goes on", file=sys.stderr)

    def _log(self, data) -> list[LogEntry]:
        """The batch's log, with motion switches relative to the previous batch and the
        trial's header line only once."""
        out = []
        for e in data.log:
            if e.text.startswith("command: start -> motion ") and self._last_motion is not None:
                motion = int(e.text.split("-> motion ", 1)[1].split()[0])
                if motion == self._last_motion:
                    continue
                e = LogEntry(e.t_ns, e.level, e.text.replace("command: start ->",
                                                             f"command: motion {self._last_motion} ->", 1))
            if self._batches and e.text.startswith("trial "):
                continue
            out.append(e)
        if len(data.command.motion):
            self._last_motion = int(data.command.motion[-1])
        return out

    def close(self) -> None:
        self._flush()
        if self._stream is not None and not self.failed:
            try:
                self._stream.close()
            except Exception as exc:
                print(f"climb record: --view: closing the viewer stream failed "
                      f"({type(exc).__name__}: {exc})", file=sys.stderr)
