"""The trial file: one MCAP per trial, JSON messages, JSON Schemas from ``schemas/``.

Writing (record/): `TrialWriter` writes ``NAME.mcap.part`` and renames it to ``NAME.mcap``
only when the trial finished and the file is closed, so a folder never holds a
finished-looking file that is not. It closes a chunk at least once per second of wall
time (`flush_interval_s`), so a crash loses at most the last second.

Metadata records: ``trial_config`` (written first: config, seed, trial id, versions, so
even a crashed file says what it was) and ``trial`` (written last: the same plus the
termination reason and the start pose). Attachment: ``robot.urdf``.

Reading (analyze/, replay/, doctor): `read_trial` streams the records in file order once,
keeps every message's raw JSON bytes per topic, and stops at the first damaged record,
returning what it read with ``complete=False`` and a one-line reason. It never raises for
a bad file except `TrialFileError` for one that cannot be read at all (not MCAP, empty,
missing).
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

from climb.errors import TrialFileError
from schemas import schema_bytes
from schemas.messages import TOPICS

MCAP_MAGIC = b"\x89MCAP0\r\n"
PART_SUFFIX = ".part"
PROFILE = ""  # no ROS profile: plain JSON messages


class TrialWriter:
    """Write one trial. Use as a context manager or call `close` / `abort` yourself.

    ``writer.write(topic, log_time_ns, obj)`` takes a JSON-ready dict (see
    `schemas.messages.encode`). Log time = simulation time in ns.
    """

    def __init__(self, path: str | Path, *, flush_interval_s: float = 1.0,
                 chunk_size: int = 512 * 1024) -> None:
        from mcap.writer import CompressionType, Writer

        self.path = Path(path)
        self.part_path = self.path.with_name(self.path.name + PART_SUFFIX)
        self.flush_interval_s = flush_interval_s
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._fh: BinaryIO = open(self.part_path, "wb")
        except OSError as exc:
            raise TrialFileError(f"{self.part_path}: cannot create ({exc.strerror})") from exc
        self._writer = Writer(self._fh, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile=PROFILE, library="climb")
        self._channels: dict[str, int] = {}
        schema_ids: dict[str, int] = {}
        for topic, schema_name in TOPICS.items():
            if schema_name not in schema_ids:
                schema_ids[schema_name] = self._writer.register_schema(
                    name=schema_name, encoding="jsonschema", data=schema_bytes(schema_name))
            self._channels[topic] = self._writer.register_channel(
                topic=topic, message_encoding="json", schema_id=schema_ids[schema_name])
        self._seq = 0
        self._last_flush = time.monotonic()
        self._dumps = json.JSONEncoder(separators=(",", ":"), allow_nan=False).encode
        self.closed = False
        self.message_count = 0

    def write(self, topic: str, log_time_ns: int, obj: dict[str, Any]) -> None:
        data = self._dumps(obj).encode()
        self._writer.add_message(channel_id=self._channels[topic], log_time=log_time_ns,
                                 data=data, publish_time=log_time_ns, sequence=self._seq)
        self._seq += 1
        self.message_count += 1
        if (self._seq & 63) == 0:
            now = time.monotonic()
            if now - self._last_flush >= self.flush_interval_s:
                self._writer.flush()
                self._last_flush = now

    def flush(self) -> None:
        """Close the open chunk and hand it to the OS now."""
        self._writer.flush()
        self._last_flush = time.monotonic()

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self._writer.add_metadata(name, {k: str(v) for k, v in data.items()})

    def add_attachment(self, name: str, media_type: str, data: bytes, log_time_ns: int = 0) -> None:
        self._writer.add_attachment(create_time=0, log_time=log_time_ns, name=name,
                                    media_type=media_type, data=data)

    def close(self) -> Path:
        """Finish the MCAP (summary, indexes), close it and rename .part -> final."""
        if self.closed:
            return self.path
        self._writer.finish()
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._fh.close()
        self.closed = True
        os.replace(self.part_path, self.path)
        return self.path

    def abort(self) -> Path:
        """Finish the file but keep the ``.part`` name: the trial did not complete."""
        if not self.closed:
            try:
                self._writer.finish()
            finally:
                self._fh.close()
                self.closed = True
        return self.part_path

    def __enter__(self) -> "TrialWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


# ------------------------------------------------------------------------ reading
@dataclass
class TopicData:
    """Raw messages of one topic, in file order: log times (ns) and JSON bytes."""

    schema_name: str
    log_time_ns: list[int] = field(default_factory=list)
    data: list[bytes] = field(default_factory=list)

    def decoded(self) -> list[Any]:
        return [json.loads(d) for d in self.data]

    def __len__(self) -> int:
        return len(self.data)


@dataclass
class TrialRecording:
    """Everything readable from one trial file."""

    path: Path
    topics: dict[str, TopicData]
    metadata: dict[str, dict[str, str]]
    attachments: dict[str, bytes]
    complete: bool
    """True when the file ends with a valid footer (the writer finished)."""
    error: str | None
    """One-line reason the file could not be read to its end, else None."""

    def topic(self, name: str) -> TopicData:
        return self.topics.get(name) or TopicData(TOPICS.get(name, ""))

    @property
    def trial_meta(self) -> dict[str, str]:
        """The final ``trial`` metadata if written, else the initial ``trial_config``."""
        return self.metadata.get("trial") or self.metadata.get("trial_config") or {}

    @property
    def config(self) -> dict[str, Any] | None:
        raw = self.trial_meta.get("config")
        if raw is None:
            return None
        try:
            value = json.loads(raw)
        except ValueError:
            return None
        return value if isinstance(value, dict) else None


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text[:200]


def read_trial(path: str | Path, topics: set[str] | None = None) -> TrialRecording:
    """Read a trial file once, in file order; tolerate damage after the header.

    `topics`: keep only these topics' messages (others are skipped cheaply).
    Raises `TrialFileError` if the file is missing, empty or not MCAP at all.
    """
    from mcap.records import Attachment, Channel, Footer, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    p = Path(path)
    try:
        size = p.stat().st_size
        fh = open(p, "rb")
    except FileNotFoundError:
        raise TrialFileError(f"{p}: no such file") from None
    except OSError as exc:
        raise TrialFileError(f"{p}: cannot read ({exc.strerror})") from exc
    with fh:
        head = fh.read(len(MCAP_MAGIC))
        if size == 0:
            raise TrialFileError(f"{p}: empty file (0 bytes), not a recording")
        if head != MCAP_MAGIC:
            raise TrialFileError(f"{p}: not an MCAP file (bad magic bytes)")
        fh.seek(0)
        schemas: dict[int, str] = {}
        channels: dict[int, TopicData | None] = {}
        out: dict[str, TopicData] = {}
        metadata: dict[str, dict[str, str]] = {}
        attachments: dict[str, bytes] = {}
        complete = False
        error: str | None = None
        # No record can be longer than the file: bound memory for hostile length fields.
        reader = StreamReader(fh, record_size_limit=max(size, 1024))
        try:
            for rec in reader.records:
                if isinstance(rec, Message):
                    td = channels.get(rec.channel_id)
                    if td is not None:
                        td.log_time_ns.append(rec.log_time)
                        td.data.append(rec.data)
                elif isinstance(rec, Channel):
                    if topics is not None and rec.topic not in topics:
                        channels[rec.id] = None
                    elif rec.topic in out:
                        channels[rec.id] = out[rec.topic]
                    else:
                        td = TopicData(schemas.get(rec.schema_id, ""))
                        out[rec.topic] = td
                        channels[rec.id] = td
                elif isinstance(rec, Schema):
                    schemas[rec.id] = rec.name
                elif isinstance(rec, Metadata):
                    metadata[rec.name] = dict(rec.metadata)
                elif isinstance(rec, Attachment):
                    attachments[rec.name] = bytes(rec.data)
                elif isinstance(rec, Footer):
                    complete = True
        except Exception as exc:  # any damage: keep what was read, say why in one line
            where = fh.tell() if not fh.closed else -1
            error = f"damaged after byte {where}: {type(exc).__name__}: {_one_line(exc)}"
        if error is None and not complete:
            error = "no footer: the writer did not finish (crashed or still running)"
    return TrialRecording(path=p, topics=out, metadata=metadata, attachments=attachments,
                          complete=complete, error=error)
