"""The trial file: one MCAP per trial, JSON messages, JSON Schemas from ``schemas/``.

Writing (record/): `TrialWriter` writes ``NAME.mcap.part`` and renames it to ``NAME.mcap``
only when the trial finished and the file is closed, so a folder never holds a
finished-looking file that is not. It closes a chunk at least once per second of wall
time (`flush_interval_s`), so a crash loses at most the last second.

Metadata records: ``trial_config`` (written first: config, seed, trial id, versions, so
even a crashed file says what it was) and ``trial`` (written last: the same plus the
termination reason and the start pose). Attachment: ``robot.urdf``.

Reading (analyze/, replay/, doctor): `read_trial` streams the records in file order once
(through the bounded scanner `climb.mcapscan`), keeps every message's raw JSON bytes per
topic, skips a damaged chunk and stops at damaged framing, returning what it read with
``complete=False``, ``status`` ``incomplete``/``corrupt`` and a one-line reason. It never
raises for a bad file except `TrialFileError` for one that cannot be read at all (not
MCAP, empty, missing, not a regular file). Messages are never decoded here: nothing from a
file is evaluated.
"""

from __future__ import annotations

import json
import os
import struct
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

import orjson

from climb.errors import TrialFileError
from climb.schemas import schema_bytes
from climb.schemas.messages import TOPICS

MCAP_MAGIC = b"\x89MCAP0\r\n"
PART_SUFFIX = ".part"
PROFILE = ""  # no ROS profile: plain JSON messages
#: zstd level of the chunks: 1 compresses a trial's JSON smaller than mcap's default 3 and
#: at less than half its CPU (docs/benchmarks.md, "Chunk compression"); readers do not see it.
ZSTD_LEVEL = 1


class TrialWriter:
    """Write one trial. Use as a context manager or call `close` / `abort` yourself.

    ``writer.write(topic, log_time_ns, obj)`` takes a JSON-ready dict (see
    `schemas.messages.encode`). Log time = simulation time in ns.

    Crash safety: every message is in a closed chunk, handed to the OS, within
    `flush_interval_s` of wall time after `write` returned (checked on every write and by
    a small background thread, so it holds even when writes stop), and the file is
    fsynced about once per interval, so SIGKILL or a power loss loses at most the last
    interval. The methods are thread-safe (one lock).
    """

    def __init__(self, path: str | Path, *, flush_interval_s: float = 1.0,
                 chunk_size: int = 512 * 1024, lock: bool = True) -> None:
        from mcap.writer import CompressionType

        from climb.locks import PartLock

        if not flush_interval_s > 0:
            raise TrialFileError(f"{path}: flush_interval_s must be > 0, got {flush_interval_s}")
        self.path = Path(path)
        self.part_path = self.path.with_name(self.path.name + PART_SUFFIX)
        self.flush_interval_s = flush_interval_s
        self._part_lock = None  # `lock=False`: the caller holds it (record/recorder.py)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if lock:
                self._part_lock = PartLock(self.part_path)
            self._fh: BinaryIO = open(self.part_path, "wb")
        except OSError as exc:
            if self._part_lock is not None:
                self._part_lock.release()
            raise TrialFileError(f"{self.part_path}: cannot create ({exc.strerror})") from exc
        self._writer = _writer_class()(self._fh, chunk_size=chunk_size, compression=CompressionType.ZSTD,
                                       enable_data_crcs=True)  # any altered byte is detected
        self._writer.zstd_level = ZSTD_LEVEL
        self._writer.start(profile=PROFILE, library="climb")
        self._add = self._writer.add_message_fast
        self._channels: dict[str, int] = {}
        schema_ids: dict[str, int] = {}
        for topic, schema_name in TOPICS.items():
            if schema_name not in schema_ids:
                schema_ids[schema_name] = self._writer.register_schema(
                    name=schema_name, encoding="jsonschema", data=schema_bytes(schema_name))
            self._channels[topic] = self._writer.register_channel(
                topic=topic, message_encoding="json", schema_id=schema_ids[schema_name])
        self._fh.flush()  # the header is on disk at once: even an instant crash is MCAP
        self._seq = 0
        self._lock = threading.Lock()
        self._pending_since: float | None = None  # wall time of the oldest unflushed write
        self._flush_after_s = 0.8 * flush_interval_s
        self._needs_sync = False
        self._last_flush = time.monotonic()
        self.flush_times: list[float] = []
        """Monotonic wall times (s) at which a chunk was closed by the time rule."""
        self.closed = False
        self.message_count = 0
        self._stop = threading.Event()
        self._flusher = threading.Thread(target=self._flush_loop, name="trialwriter-flush",
                                         daemon=True)
        self._flusher.start()

    def write(self, topic: str, log_time_ns: int, obj: dict[str, Any]) -> bytes:
        """Write one message; returns its JSON bytes."""
        channel_id = self._channels.get(topic)
        if channel_id is None:
            raise TrialFileError(f"{self.part_path}: unknown topic {topic!r} "
                                 f"(known: {', '.join(TOPICS)})")
        data = orjson.dumps(obj)  # NaN/inf -> null: never invalid JSON
        with self._lock:
            self._add(channel_id, log_time_ns, data, self._seq)
            self._seq += 1
            self.message_count += 1
            now = time.monotonic()
            if self._pending_since is None:
                self._pending_since = now
            elif now - self._pending_since >= self._flush_after_s:
                self._timed_flush(now)
        return data

    def write_many(self, log_time_ns: int, messages: list[tuple[str, dict[str, Any]]]) -> list[bytes]:
        """Write several messages of one log time, in order (one control step's): as
        `write` each, under one lock and one clock reading; returns their JSON bytes."""
        channels = self._channels
        try:
            encoded = [(channels[topic], orjson.dumps(obj)) for topic, obj in messages]
        except KeyError as exc:
            raise TrialFileError(f"{self.part_path}: unknown topic {exc.args[0]!r} "
                                 f"(known: {', '.join(TOPICS)})") from None
        add = self._add
        with self._lock:
            seq = self._seq
            for channel_id, data in encoded:
                add(channel_id, log_time_ns, data, seq)
                seq += 1
            self.message_count += seq - self._seq
            self._seq = seq
            now = time.monotonic()
            if self._pending_since is None:
                self._pending_since = now
            elif now - self._pending_since >= self._flush_after_s:
                self._timed_flush(now)
        return [data for _, data in encoded]

    def write_encoded(self, log_time_ns: int, messages: list[tuple[str, bytes]]) -> None:
        """`write_many` of messages already encoded: (topic, JSON bytes) each, one log time."""
        channels = self._channels
        try:
            encoded = [(channels[topic], data) for topic, data in messages]
        except KeyError as exc:
            raise TrialFileError(f"{self.part_path}: unknown topic {exc.args[0]!r} "
                                 f"(known: {', '.join(TOPICS)})") from None
        with self._lock:
            self._writer.add_messages_fast(log_time_ns, encoded, self._seq)
            self._seq += len(encoded)
            self.message_count += len(encoded)
            now = time.monotonic()
            if self._pending_since is None:
                self._pending_since = now
            elif now - self._pending_since >= self._flush_after_s:
                self._timed_flush(now)

    def _timed_flush(self, now: float) -> None:
        """Close the open chunk (caller holds the lock); the flusher thread fsyncs it."""
        self._writer.flush()
        self._pending_since = None
        self._last_flush = now
        self._needs_sync = True
        self.flush_times.append(now)

    def _flush_loop(self) -> None:
        tick_s = self.flush_interval_s / 10
        while not self._stop.wait(tick_s):
            sync = False
            with self._lock:
                if self.closed:
                    return
                since = self._pending_since
                if since is not None and time.monotonic() - since >= self._flush_after_s:
                    try:
                        self._timed_flush(time.monotonic())
                    except Exception:  # the writing thread will meet the same error
                        return
                sync, self._needs_sync = self._needs_sync, False
                fd = self._fh.fileno()
            if sync:
                try:
                    os.fsync(fd)  # outside the lock: the simulation keeps writing
                except OSError:
                    pass

    def flush(self) -> None:
        """Close the open chunk and hand it to the OS now."""
        with self._lock:
            self._writer.flush()
            self._pending_since = None
            self._last_flush = time.monotonic()

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        with self._lock:
            self._writer.add_metadata(name, {k: str(v) for k, v in data.items()})
            self._fh.flush()  # rare and small: hand it to the OS now

    def add_attachment(self, name: str, media_type: str, data: bytes, log_time_ns: int = 0) -> None:
        with self._lock:
            self._writer.add_attachment(create_time=0, log_time=log_time_ns, name=name,
                                        media_type=media_type, data=data)
            self._fh.flush()

    def _stop_flusher(self) -> None:
        self._stop.set()
        if self._flusher.is_alive() and threading.current_thread() is not self._flusher:
            self._flusher.join(timeout=5)

    def close(self) -> Path:
        """Finish the MCAP (summary, indexes), close it and rename .part -> final."""
        if self.closed:
            return self.path
        self._stop_flusher()
        with self._lock:
            try:
                self._writer.finish()
                self._fh.flush()
                os.fsync(self._fh.fileno())
            except OSError as exc:
                try:
                    self._fh.close()
                except OSError:
                    pass
                self.closed = True
                self._release_lock()
                raise TrialFileError(f"{self.part_path}: cannot finish the recording "
                                     f"({exc.strerror or exc}); the .part file is kept") from exc
            self._fh.close()
            self.closed = True
        from climb.locks import rename_no_replace

        try:
            rename_no_replace(self.part_path, self.path)
        except TrialFileError as exc:
            raise TrialFileError(f"{exc}; this recording is kept as {self.part_path.name}") from None
        finally:
            self._release_lock()
        return self.path

    def _release_lock(self) -> None:
        if self._part_lock is not None:
            self._part_lock.release()
            self._part_lock = None

    def abort(self) -> Path:
        """Finish the file but keep the ``.part`` name: the trial did not complete."""
        self._stop_flusher()
        with self._lock:
            if not self.closed:
                try:
                    self._writer.finish()
                except Exception:  # best effort: a crashed-looking .part is still readable
                    pass
                finally:
                    try:
                        self._fh.close()
                    except OSError:  # a full disk: what reached the file stays readable
                        pass
                    self.closed = True
        self._release_lock()
        return self.part_path

    def __enter__(self) -> "TrialWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


_WRITER_CLASS: Any = None
#: A Message record's opcode, record length, channel id, sequence, log and publish times.
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")
_OP_MESSAGE = 0x05


def _writer_class():
    """mcap's `Writer` with `add_message_fast`: what ``add_message`` does (statistics,
    the chunk's message index, the Message record, closing a full chunk), without building
    a `Message` object and writing its fields one by one. The bytes written are the same
    (tests/climb/test_trialfile.py compares whole files); it reads the writer's private
    state, so mcap's version is pinned (pyproject.toml)."""
    global _WRITER_CLASS
    if _WRITER_CLASS is not None:
        return _WRITER_CLASS
    import zlib

    import zstandard
    from mcap.records import Chunk, ChunkIndex, MessageIndex
    from mcap.writer import IndexType, Writer

    pack = _MESSAGE_HEAD.pack

    class FastWriter(Writer):
        #: zstd level of the chunks (mcap's writer: 3, zstandard's default).
        zstd_level = 3

        def add_message_fast(self, channel_id: int, log_time: int, data: bytes, sequence: int) -> None:
            me: Any = self  # mcap's private state (name-mangled attributes)
            stats = me._Writer__statistics
            if stats.message_count == 0:
                stats.message_start_time = log_time
            elif log_time < stats.message_start_time:
                stats.message_start_time = log_time
            if log_time > stats.message_end_time:
                stats.message_end_time = log_time
            stats.channel_message_counts[channel_id] += 1
            stats.message_count += 1
            chunk = me._Writer__chunk_builder
            if chunk.num_messages == 0:
                chunk.message_start_time = log_time
            elif log_time < chunk.message_start_time:
                chunk.message_start_time = log_time
            if log_time > chunk.message_end_time:
                chunk.message_end_time = log_time
            buf = chunk.record_writer._buffer
            offset = buf.tell()
            index = chunk.message_indices.get(channel_id)
            if index is None:
                index = chunk.message_indices[channel_id] = MessageIndex(channel_id=channel_id, records=[])
            index.records.append((log_time, offset))
            chunk.num_messages += 1
            buf.write(pack(_OP_MESSAGE, 22 + len(data), channel_id, sequence, log_time, log_time))
            buf.write(data)
            if offset + 31 + len(data) > me._Writer__chunk_size:
                me._Writer__finalize_chunk()

        def add_messages_fast(self, log_time: int, messages: list[tuple[int, bytes]], sequence: int) -> None:
            """`add_message_fast` of several messages of one log time, sequence numbers
            from `sequence` on: the same records, indexes and chunk closing as one call
            each, with the bookkeeping done once per call."""
            me: Any = self
            if not messages:
                return
            stats = me._Writer__statistics
            if stats.message_count == 0 or log_time < stats.message_start_time:
                stats.message_start_time = log_time
            if log_time > stats.message_end_time:
                stats.message_end_time = log_time
            counts = stats.channel_message_counts
            limit = me._Writer__chunk_size
            k, n = 0, len(messages)
            while k < n:
                chunk = me._Writer__chunk_builder
                if chunk.num_messages == 0 or log_time < chunk.message_start_time:
                    chunk.message_start_time = log_time
                if log_time > chunk.message_end_time:
                    chunk.message_end_time = log_time
                buf = chunk.record_writer._buffer
                offset = buf.tell()
                indices = chunk.message_indices
                parts = []
                full = False
                while k < n:
                    channel_id, data = messages[k]
                    index = indices.get(channel_id)
                    if index is None:
                        index = indices[channel_id] = MessageIndex(channel_id=channel_id, records=[])
                    index.records.append((log_time, offset))
                    parts.append(pack(_OP_MESSAGE, 22 + len(data), channel_id, sequence + k, log_time, log_time))
                    parts.append(data)
                    counts[channel_id] += 1
                    offset += 31 + len(data)
                    k += 1
                    chunk.num_messages += 1
                    if offset > limit:
                        full = True
                        break
                buf.write(b"".join(parts))
                stats.message_count += len(parts) // 2
                if full:
                    me._Writer__finalize_chunk()

        def _Writer__finalize_chunk(self) -> None:
            """mcap's own chunk closing (mcap 1.6.0, every chunk zstd), at `zstd_level`."""
            me: Any = self
            builder = me._Writer__chunk_builder
            if not builder or builder.num_messages == 0:
                return
            me._Writer__statistics.chunk_count += 1
            chunk_data = builder.end()
            compressed = zstandard.ZstdCompressor(level=self.zstd_level).compress(chunk_data)
            chunk = Chunk(compression="zstd", data=compressed, message_start_time=builder.message_start_time,
                          message_end_time=builder.message_end_time,
                          uncompressed_crc=zlib.crc32(chunk_data) if me._Writer__enable_crcs else 0,
                          uncompressed_size=len(chunk_data))
            stream, records = me._Writer__stream, me._Writer__record_builder
            me._Writer__flush()
            chunk_start_offset = stream.tell()
            chunk.write(records)
            chunk_index = ChunkIndex(
                message_start_time=chunk.message_start_time, message_end_time=chunk.message_end_time,
                chunk_start_offset=chunk_start_offset, chunk_length=records.count,
                message_index_offsets={}, message_index_length=0, compression=chunk.compression,
                compressed_size=len(compressed), uncompressed_size=chunk.uncompressed_size)
            me._Writer__flush()
            message_index_start_offset = stream.tell()
            if me._Writer__index_types & IndexType.MESSAGE:
                for channel_id, index in builder.message_indices.items():
                    chunk_index.message_index_offsets[channel_id] = message_index_start_offset + records.count
                    index.write(records)
            chunk_index.message_index_length = records.count
            me._Writer__flush()
            me._Writer__chunk_indices.append(chunk_index)
            builder.reset()

    _WRITER_CLASS = FastWriter
    return FastWriter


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
    """True when the writer finished the trial and the file is undamaged: a valid footer
    and summary, no damaged record, and not a copy recovered by ``climb doctor``."""
    error: str | None
    """One-line reason the file is not complete (names the damage), else None."""
    status: str = "ok"
    """``ok``, ``incomplete`` (the writer did not finish, or a recovered copy) or
    ``corrupt`` (damage found; ``error`` says where). ``complete`` == (status == "ok")."""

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


#: Metadata record `climb doctor --recover` adds to a recovered copy.
RECOVERED_METADATA = "recovered"


def read_trial(path: str | Path, topics: set[str] | None = None) -> TrialRecording:
    """Read a trial file once, in file order; tolerate any damage after the magic bytes.

    `topics`: keep only these topics' messages (others are skipped cheaply). Messages
    of damaged chunks are left out, every other chunk is kept (see `climb.mcapscan`).
    Raises `TrialFileError` (and nothing else) if the file is missing, empty, not a
    regular file or not MCAP at all; memory and time are bounded by the file size.
    """
    from climb.mcapscan import scan_mcap

    keep = None if topics is None else (lambda t: t in topics)
    scan = scan_mcap(path, keep_topic=keep)
    out: dict[str, TopicData] = {}
    merged: set[str] = set()
    for cid, msgs in scan.messages.items():
        ch = scan.channels[cid]
        sc = scan.schemas.get(ch.schema_id)
        td = out.get(ch.topic)
        if td is None:
            out[ch.topic] = TopicData(sc.name if sc else "", msgs.log_time_ns, msgs.data)
        else:  # two channels, one topic: keep one list, ordered by log time
            td.log_time_ns = td.log_time_ns + msgs.log_time_ns
            td.data = td.data + msgs.data
            merged.add(ch.topic)
    for topic in merged:
        td = out[topic]
        order = sorted(range(len(td.data)), key=td.log_time_ns.__getitem__)
        td.log_time_ns = [td.log_time_ns[i] for i in order]
        td.data = [td.data[i] for i in order]
    metadata = {name: values for name, values in scan.metadata}
    attachments = {a.name: a.data for a in scan.attachments}
    status, error = scan.status, scan.reason
    recovered = metadata.get(RECOVERED_METADATA)
    if status == "ok" and recovered is not None:
        status = "incomplete"
        error = ("recovered by climb doctor from a damaged file: "
                 + " ".join(recovered.get("reason", "unknown reason").split())[:200])
    return TrialRecording(path=scan.path, topics=out, metadata=metadata,
                          attachments=attachments, complete=status == "ok", error=error,
                          status=status)
