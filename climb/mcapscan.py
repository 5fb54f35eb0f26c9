"""A bounded, damage-tolerant MCAP scanner: every readable record of a file, in file order.

This is the one place that parses MCAP bytes for reading (`climb.trialfile.read_trial`,
`climb doctor`, `climb doctor --recover`). It trusts nothing in the file:

* memory is bounded: no record may claim more bytes than remain in the file, no chunk may
  decompress to more than `MAX_CHUNK_UNCOMPRESSED_BYTES` (decompression stops there, so a
  "zip bomb" chunk costs at most that much), no record body larger than the file is read;
* time is linear in the file size (every loop advances through the bytes);
* a damaged chunk whose record framing is intact (bad compression, bad CRC, garbage inside)
  is skipped and scanning continues with the next record, so every message of every other
  chunk is kept; damaged framing (an impossible length, an unknown record type) stops the
  scan there; a file that is not ok and still ends in its footer is read a second time
  through what survives of its indexes (summary, chunk, message, metadata and attachment
  indexes: `_use_indexes`) and the larger reading is kept (`Scan.read_by_index`), so a
  flipped bit in one record's length loses nothing the indexes can find;
* nothing from the file is ever evaluated (no pickle, no eval): messages stay raw bytes.

The outcome is a `Scan`: schemas, channels, messages, metadata, attachments and a
``status`` of ``ok`` (a valid footer, summary and trailing magic, no damage found),
``incomplete`` (the data ends early: no footer, the writer crashed or is still running)
or ``corrupt`` (something in the file is wrong; ``problems`` says where and why).
A file that is missing, empty or does not start with the MCAP magic raises
`TrialFileError` (the caller reports it as "not mcap").
"""

from __future__ import annotations

import io
import stat
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from climb.errors import TrialFileError

MCAP_MAGIC = b"\x89MCAP0\r\n"

#: No chunk climb writes decompresses to more than a few MiB (TrialWriter uses 512 KiB).
MAX_CHUNK_UNCOMPRESSED_BYTES = 64 * 2**20
#: No record climb writes is larger than this; a longer claimed length is damage.
MAX_RECORD_BYTES = 256 * 2**20

OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE = 0x01, 0x02, 0x03, 0x04, 0x05
OP_CHUNK, OP_MESSAGE_INDEX, OP_CHUNK_INDEX, OP_ATTACHMENT = 0x06, 0x07, 0x08, 0x09
OP_ATTACHMENT_INDEX, OP_STATISTICS, OP_METADATA, OP_METADATA_INDEX = 0x0A, 0x0B, 0x0C, 0x0D
OP_SUMMARY_OFFSET, OP_DATA_END = 0x0E, 0x0F

OPCODE_NAMES = {
    0x01: "Header", 0x02: "Footer", 0x03: "Schema", 0x04: "Channel", 0x05: "Message",
    0x06: "Chunk", 0x07: "MessageIndex", 0x08: "ChunkIndex", 0x09: "Attachment",
    0x0A: "AttachmentIndex", 0x0B: "Statistics", 0x0C: "Metadata", 0x0D: "MetadataIndex",
    0x0E: "SummaryOffset", 0x0F: "DataEnd",
}

_REC_HEAD = struct.Struct("<BQ")
_MSG_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
_U16, _U32, _U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")


class _Bad(Exception):
    """Damage inside one record (its framing is intact)."""


@dataclass
class SchemaInfo:
    id: int
    name: str
    encoding: str
    data: bytes


@dataclass
class ChannelInfo:
    id: int
    topic: str
    message_encoding: str
    schema_id: int
    metadata: dict[str, str]


@dataclass
class AttachmentInfo:
    name: str
    media_type: str
    log_time_ns: int
    create_time_ns: int
    data: bytes


@dataclass
class ChannelMessages:
    """The kept messages of one channel, in file order: log times (ns) and raw bytes."""

    log_time_ns: list[int] = field(default_factory=list)
    data: list[bytes] = field(default_factory=list)


@dataclass
class Scan:
    """What `scan_mcap` could read from one file."""

    path: Path
    size_bytes: int
    library: str | None = None
    schemas: dict[int, SchemaInfo] = field(default_factory=dict)
    channels: dict[int, ChannelInfo] = field(default_factory=dict)
    messages: dict[int, ChannelMessages] = field(default_factory=dict)
    """Kept messages per channel id (see ``keep_topic``)."""
    message_counts: dict[int, int] = field(default_factory=dict)
    """Every message seen per channel id, kept or not."""
    time_span_ns: dict[int, tuple[int, int]] = field(default_factory=dict)
    """(first, last) log time per channel id, over every message seen."""
    ordered: list[tuple[int, int, int, int, bytes]] | None = None
    """With ``keep_order``: (channel id, sequence, log ns, publish ns, data) in file order."""
    metadata: list[tuple[str, dict[str, str]]] = field(default_factory=list)
    attachments: list[AttachmentInfo] = field(default_factory=list)
    chunks_read: int = 0
    chunks_damaged: int = 0
    messages_lost_in_damaged_chunks: int | None = None
    """Messages the summary says exist that were not read (only when a summary exists)."""
    orphan_messages: int = 0
    """Messages whose channel record was never read (it sat in a damaged chunk)."""
    statistics_message_count: int | None = None
    has_footer: bool = False
    truncated: str | None = None
    """Why the data ends early (the file is incomplete), else None."""
    problems: list[str] = field(default_factory=list)
    """Damage found, one line each, in file order (the file is corrupt if non-empty)."""
    end_offset: int = 0
    """Byte offset where reading stopped."""
    notes: list[str] = field(default_factory=list)
    """What the reader did beyond the file-order scan (e.g. read through the summary's
    chunk index), one line each."""
    read_by_index: bool = False
    """The messages were read through the summary's indexes (`read_by_index`): the
    file-order scan lost more of them (damaged framing)."""

    @property
    def status(self) -> str:
        if self.problems:
            return "corrupt"
        if self.truncated is not None or not self.has_footer:
            return "incomplete"
        return "ok"

    @property
    def reason(self) -> str | None:
        """One line: the first problem, else why it is incomplete, else None."""
        if self.problems:
            extra = f" (+{len(self.problems) - 1} more)" if len(self.problems) > 1 else ""
            return self.problems[0] + extra
        if self.truncated is not None:
            return self.truncated
        if not self.has_footer:
            return "no footer: the writer did not finish (crashed or still running)"
        return None

    @property
    def message_count(self) -> int:
        return sum(self.message_counts.values())


# ------------------------------------------------------------------- small parsers
class _Cursor:
    """Reads little-endian fields from a bytes-like body; raises `_Bad` past the end."""

    __slots__ = ("buf", "pos", "end")

    def __init__(self, buf: bytes | memoryview, pos: int = 0, end: int | None = None) -> None:
        self.buf = buf
        self.pos = pos
        self.end = len(buf) if end is None else end

    def take(self, n: int) -> bytes:
        if n < 0 or self.pos + n > self.end:
            raise _Bad(f"field of {n} bytes overruns the record")
        out = bytes(self.buf[self.pos:self.pos + n])
        self.pos += n
        return out

    def u16(self) -> int:
        return _U16.unpack(self.take(2))[0]

    def u32(self) -> int:
        return _U32.unpack(self.take(4))[0]

    def u64(self) -> int:
        return _U64.unpack(self.take(8))[0]

    def string(self) -> str:
        raw = self.take(self.u32())
        try:
            return raw.decode("utf-8")
        except UnicodeDecodeError:
            raise _Bad("a string is not valid UTF-8") from None

    def string_map(self) -> dict[str, str]:
        n = self.u32()
        stop = self.pos + n
        if stop > self.end:
            raise _Bad(f"a map of {n} bytes overruns the record")
        out: dict[str, str] = {}
        saved_end, self.end = self.end, stop
        while self.pos < stop:
            key = self.string()
            out[key] = self.string()
        self.end = saved_end
        return out


def _parse_schema(c: _Cursor) -> SchemaInfo:
    sid = c.u16()
    name = c.string()
    encoding = c.string()
    data = c.take(c.u32())
    return SchemaInfo(sid, name, encoding, data)


def _parse_channel(c: _Cursor) -> ChannelInfo:
    cid = c.u16()
    sid = c.u16()
    topic = c.string()
    encoding = c.string()
    return ChannelInfo(cid, topic, encoding, sid, c.string_map())


def _decompress(compression: str, data: bytes, size: int) -> bytes:
    if size > MAX_CHUNK_UNCOMPRESSED_BYTES:
        raise _Bad(f"chunk claims {size} uncompressed bytes "
                   f"(limit {MAX_CHUNK_UNCOMPRESSED_BYTES})")
    if compression == "":
        out = data
    elif compression == "zstd":
        import zstandard
        try:
            out = zstandard.ZstdDecompressor().stream_reader(data).read(size + 1)
        except zstandard.ZstdError as exc:
            raise _Bad(f"zstd data is invalid ({exc})") from None
    elif compression == "lz4":
        import lz4.frame
        try:
            out = lz4.frame.LZ4FrameDecompressor().decompress(data, max_length=size + 1)
        except RuntimeError as exc:
            raise _Bad(f"lz4 data is invalid ({exc})") from None
    else:
        raise _Bad(f"unknown chunk compression {compression[:40]!r}")
    if len(out) != size:
        raise _Bad(f"chunk decompresses to {len(out)}{'+' if len(out) > size else ''} "
                   f"bytes, header says {size}")
    return out


# ------------------------------------------------------------------------ scanner
class _Scanner:
    def __init__(self, scan: Scan, keep_topic: Callable[[str], bool] | None,
                 keep_order: bool) -> None:
        self.s = scan
        self.keep_topic = keep_topic
        self.keep: dict[int, ChannelMessages | None] = {}
        self.pending: dict[int, list[tuple[int, int, int, int, bytes]]] = {}
        """Messages whose channel is not defined yet (its record sat in a damaged chunk):
        adopted when the definition turns up later, e.g. in the summary section."""
        if keep_order:
            scan.ordered = []

    def channel(self, ch: ChannelInfo) -> None:
        s = self.s
        if ch.id in s.channels:
            return
        s.channels[ch.id] = ch
        if self.keep_topic is None or self.keep_topic(ch.topic):
            self.keep[ch.id] = s.messages.setdefault(ch.id, ChannelMessages())
        else:
            self.keep[ch.id] = None
        waiting = self.pending.pop(ch.id, None)
        if waiting:  # already in `ordered` at their place in the file
            s.orphan_messages -= len(waiting)
            self._count(waiting, ordered=None)

    def messages_in(self, buf: bytes, where: int) -> None:
        """Parse the records of one decompressed chunk (all or nothing)."""
        s = self.s
        pos, n = 0, len(buf)
        found: list[tuple[int, int, int, int, bytes]] = []
        schemas: list[SchemaInfo] = []
        channels: list[ChannelInfo] = []
        rec_head, msg_head = _REC_HEAD, _MSG_HEAD
        while pos < n:
            if pos + 9 > n:
                raise _Bad(f"a record header overruns the chunk at chunk byte {pos}")
            op, length = rec_head.unpack_from(buf, pos)
            body = pos + 9
            stop = body + length
            if stop > n:
                raise _Bad(f"a {OPCODE_NAMES.get(op, hex(op))} record overruns the chunk "
                           f"at chunk byte {pos}")
            if op == OP_MESSAGE:
                if length < 22:
                    raise _Bad(f"a Message record of {length} bytes at chunk byte {pos}")
                cid, seq, log_ns, pub_ns = msg_head.unpack_from(buf, body)
                found.append((cid, seq, log_ns, pub_ns, buf[body + 22:stop]))
            elif op == OP_SCHEMA:
                schemas.append(_parse_schema(_Cursor(buf, body, stop)))
            elif op == OP_CHANNEL:
                channels.append(_parse_channel(_Cursor(buf, body, stop)))
            elif op in OPCODE_NAMES or op < 0x80:
                raise _Bad(f"a {OPCODE_NAMES.get(op, f'unknown (0x{op:02x})')} record "
                           f"inside a chunk at chunk byte {pos}")
            pos = stop
        for sc in schemas:
            s.schemas.setdefault(sc.id, sc)
        for ch in channels:
            self.channel(ch)
        self.add_messages(found)

    def add_messages(self, found: list[tuple[int, int, int, int, bytes]]) -> None:
        self._count(found, self.s.ordered)

    def _count(self, found: list[tuple[int, int, int, int, bytes]], ordered) -> None:
        s = self.s
        channels = s.channels
        by: dict[int, list[tuple[int, int, int, int, bytes]]] = {}
        for rec in found:  # one chunk's messages by channel, each channel's in file order
            by.setdefault(rec[0], []).append(rec)
        if all(cid in channels for cid in by):  # the usual case: no orphan in this chunk
            keep, counts, spans = self.keep, s.message_counts, s.time_span_ns
            for cid, recs in by.items():
                counts[cid] = counts.get(cid, 0) + len(recs)
                logs = [r[2] for r in recs]
                lo, hi = min(logs), max(logs)
                span = spans.get(cid)
                spans[cid] = (lo, hi) if span is None else (min(span[0], lo), max(span[1], hi))
                td = keep.get(cid)
                if td is not None:
                    td.log_time_ns.extend(logs)
                    td.data.extend([r[4] for r in recs])
            if ordered is not None:
                ordered.extend(found)
            return
        keep, counts, spans = self.keep, s.message_counts, s.time_span_ns
        for rec in found:
            cid, _seq, log_ns, _pub, data = rec
            if cid not in channels:
                s.orphan_messages += 1
                self.pending.setdefault(cid, []).append(rec)
                if ordered is not None:
                    ordered.append(rec)  # kept in place, written once its channel is known
                continue
            counts[cid] = counts.get(cid, 0) + 1
            span = spans.get(cid)
            if span is None:
                spans[cid] = (log_ns, log_ns)
            elif log_ns < span[0] or log_ns > span[1]:
                spans[cid] = (min(span[0], log_ns), max(span[1], log_ns))
            td = keep.get(cid)
            if td is not None:
                td.log_time_ns.append(log_ns)
                td.data.append(data)
            if ordered is not None:
                ordered.append(rec)

    def record(self, op: int, body: bytes, where: int, fh: io.BufferedReader) -> bool:
        """Handle one top-level record; return True when it was the footer."""
        s = self.s
        c = _Cursor(body)
        if op == OP_CHUNK:
            s.chunks_read += 1
            try:
                c.u64(), c.u64()  # message start/end time
                size = c.u64()
                crc = c.u32()
                compression = c.string()
                data = c.take(c.u64())
                raw = _decompress(compression, data, size)
                if crc and zlib.crc32(raw) != crc:
                    raise _Bad("chunk CRC mismatch (the data was altered)")
                self.messages_in(raw, where)
            except _Bad:
                s.chunks_damaged += 1
                raise
        elif op == OP_MESSAGE:
            if len(body) < 22:
                raise _Bad(f"a Message record of {len(body)} bytes")
            cid, seq, log_ns, pub_ns = _MSG_HEAD.unpack_from(body, 0)
            self.add_messages([(cid, seq, log_ns, pub_ns, body[22:])])
        elif op == OP_SCHEMA:
            sc = _parse_schema(c)
            s.schemas.setdefault(sc.id, sc)
        elif op == OP_CHANNEL:
            self.channel(_parse_channel(c))
        elif op == OP_METADATA:
            name = c.string()
            s.metadata.append((name, c.string_map()))
        elif op == OP_ATTACHMENT:
            log_ns, create_ns = c.u64(), c.u64()
            name, media_type = c.string(), c.string()
            data = c.take(c.u64())
            crc_pos = c.pos
            crc = c.u32()
            if crc and zlib.crc32(body[:crc_pos]) != crc:
                raise _Bad(f"attachment {name[:60]!r} CRC mismatch")
            s.attachments.append(AttachmentInfo(name, media_type, log_ns, create_ns, data))
        elif op == OP_STATISTICS:
            s.statistics_message_count = c.u64()
        elif op == OP_HEADER:
            raise _Bad("a second Header record")
        elif op == OP_FOOTER:
            try:
                summary_start, _offset_start, summary_crc = c.u64(), c.u64(), c.u32()
                if summary_crc and summary_start:
                    self.check_summary_crc(fh, summary_start, where, summary_crc)
            except _Bad as exc:
                s.problems.append(f"Footer at byte {where}: {exc}")
            return True
        # indexes, DataEnd, SummaryOffset, private records (0x80+): nothing to keep
        return False

    def check_summary_crc(self, fh: io.BufferedReader, start: int, footer_at: int,
                          expected: int) -> None:
        if start > footer_at:
            raise _Bad(f"footer points to a summary at byte {start}, past the footer")
        here = fh.tell()
        fh.seek(start)
        crc, left = 0, footer_at - start + 9 + 16
        while left > 0:
            block = fh.read(min(left, 1 << 20))
            if not block:
                break
            crc = zlib.crc32(block, crc)
            left -= len(block)
        fh.seek(here)
        if crc != expected:
            raise _Bad("summary CRC mismatch (the index section was altered)")


def scan_mcap(path: str | Path, *, keep_topic: Callable[[str], bool] | None = None,
              keep_order: bool = False) -> Scan:
    """Read every readable record of the MCAP file at `path`, in file order, once.

    `keep_topic(topic)`: keep the messages of that topic (all if None); every message is
    still counted. `keep_order`: also keep every message in file order (`Scan.ordered`,
    used by recovery). Raises `TrialFileError` for a missing, empty or non-MCAP file;
    never raises for damage after the magic bytes.
    """
    p = Path(path)
    try:
        st = p.stat()
    except OSError as exc:
        raise TrialFileError(_unreadable(p, exc)) from None
    try:
        if stat.S_ISDIR(st.st_mode):
            raise TrialFileError(f"{p}: is a directory, not a recording")
        if not stat.S_ISREG(st.st_mode):
            raise TrialFileError(f"{p}: not a regular file, not a recording")
        size = st.st_size
        fh = open(p, "rb")
    except FileNotFoundError:
        raise TrialFileError(f"{p}: no such file") from None
    except OSError as exc:
        raise TrialFileError(f"{p}: cannot read ({exc.strerror or exc})") from exc
    with fh:
        if size == 0:
            raise TrialFileError(f"{p}: empty file (0 bytes), not a recording")
        head = fh.read(len(MCAP_MAGIC))
        if head != MCAP_MAGIC:
            if MCAP_MAGIC.startswith(head):
                raise TrialFileError(f"{p}: not an MCAP file (only {size} bytes, "
                                     "shorter than the magic)")
            raise TrialFileError(f"{p}: not an MCAP file (bad magic bytes)")
        scan = Scan(path=p, size_bytes=size)
        sc = _Scanner(scan, keep_topic, keep_order)
        try:
            _scan_records(fh, size, scan, sc)
        except (OSError, MemoryError, ValueError, struct.error, _Bad) as exc:
            # not expected (every parser above is bounded), but a reader must not crash
            text = " ".join(str(exc).split())[:160] or type(exc).__name__
            scan.problems.append(f"unreadable after byte {scan.end_offset}: "
                                 f"{type(exc).__name__}: {text}")
        if scan.problems or scan.truncated is not None or not scan.has_footer \
                or scan.orphan_messages:
            try:
                _use_indexes(fh, size, scan, keep_topic, keep_order)
            except (OSError, MemoryError, ValueError, struct.error, _Bad):
                pass  # the indexes are a second chance only: the file-order scan stands
        if scan.has_footer and scan.statistics_message_count is not None and not scan.problems:
            seen = scan.message_count + scan.orphan_messages
            if seen != scan.statistics_message_count:
                scan.problems.append(f"summary says {scan.statistics_message_count} messages, "
                                     f"the data holds {seen}")
        if scan.problems and scan.statistics_message_count is not None:
            scan.messages_lost_in_damaged_chunks = max(
                0, scan.statistics_message_count - scan.message_count)
        if scan.orphan_messages:
            scan.problems.append(f"{scan.orphan_messages} messages on channels whose "
                                 "definition was lost")
    return scan


def _unreadable(p: Path, exc: OSError) -> str:
    """One line on a path that cannot be opened: a dangling symbolic link, a link loop,
    missing, no permission."""
    import errno
    import os

    if exc.errno == errno.ELOOP:
        return f"{p}: a symbolic link loop (it points back to itself), not a recording"
    if p.is_symlink():
        try:
            target = os.readlink(p)
        except OSError:
            target = "?"
        return f"{p}: a dangling symbolic link (its target {target} does not exist)"
    if isinstance(exc, FileNotFoundError):
        return f"{p}: no such file"
    return f"{p}: cannot read ({exc.strerror or exc})"


def _scan_records(fh: io.BufferedReader, size: int, scan: Scan, sc: _Scanner) -> None:
    pos = len(MCAP_MAGIC)
    first = True
    zero_from = _zero_tail_start(fh, size)  # a finished file ends in its magic, never in zeros
    crc = zlib.crc32(MCAP_MAGIC)  # of the data section so far (the writer's DataEnd CRC)
    data_end_seen = False
    while True:
        scan.end_offset = pos
        left = size - pos
        if left == 0:
            scan.truncated = scan.truncated or (
                "no footer: the writer did not finish (crashed or still running); "
                f"data ends cleanly at byte {pos}")
            return
        if left < 9:
            if _all_zero(fh, pos, size):
                scan.truncated = f"no footer: zero-filled tail from byte {pos}"
            else:
                scan.truncated = f"no footer: file ends inside a record header at byte {pos}"
            return
        head = fh.read(9)
        op, length = _REC_HEAD.unpack(head)
        name = OPCODE_NAMES.get(op)
        if name is None and op < 0x80:
            if _all_zero(fh, pos, size):
                scan.truncated = (f"no footer: zero-filled tail from byte {pos} "
                                  "(typical after a power loss)")
            else:
                scan.problems.append(f"unknown record type 0x{op:02x} at byte {pos}: "
                                     "the data is garbage from here")
            return
        if first and op != OP_HEADER:
            scan.problems.append(f"first record at byte {pos} is a "
                                 f"{name or hex(op)}, not a Header")
            return
        if length > left - 9:
            if length > MAX_RECORD_BYTES or name is None:
                scan.problems.append(f"{name or 'private'} record at byte {pos} claims "
                                     f"{length} bytes, the file has {left - 9} left")
            else:
                scan.truncated = (f"no footer: file ends inside a {name} record at byte "
                                  f"{pos} ({length} bytes claimed, {left - 9} present)")
            return
        if zero_from < pos + 9 + length:  # the write stopped inside this record
            scan.truncated = (f"no footer: zero-filled tail from byte {zero_from}, inside the "
                              f"{name or 'private'} record at byte {pos} (typical after a power loss)")
            return
        body = fh.read(length)
        if op == OP_DATA_END and not data_end_seen:
            data_end_seen = True
            expected = _U32.unpack_from(body)[0] if length >= 4 else 0
            if expected and expected != crc:
                scan.problems.append(f"data section CRC mismatch at the DataEnd record at "
                                     f"byte {pos}: some byte before it was altered")
        elif not data_end_seen:
            crc = zlib.crc32(body, zlib.crc32(head, crc))
        if name is None:
            scan.problems.append(f"record type 0x{op:02x} at byte {pos} is not one climb "
                                 "writes (skipped)")
            first = False
            pos += 9 + length
            continue
        if op == OP_FOOTER and not data_end_seen:
            scan.problems.append(f"Footer at byte {pos} without a DataEnd record before it")
        try:
            if first:
                c = _Cursor(body)
                c.string()  # profile
                scan.library = c.string()
                is_footer = False
            else:
                is_footer = sc.record(op, body, pos, fh)
        except _Bad as exc:
            scan.problems.append(f"{name or 'record'} at byte {pos}: {exc}")
            is_footer = False
        first = False
        pos += 9 + length
        if is_footer:
            scan.end_offset = pos
            tail = fh.read(len(MCAP_MAGIC) + 1)
            if tail[:len(MCAP_MAGIC)] != MCAP_MAGIC:
                if MCAP_MAGIC.startswith(tail):
                    scan.truncated = f"file ends inside the closing magic at byte {pos}"
                else:
                    scan.problems.append(f"bad closing magic after the footer at byte {pos}")
            elif len(tail) > len(MCAP_MAGIC):
                scan.problems.append(f"{size - pos - len(MCAP_MAGIC)} unexpected bytes "
                                     f"after the closing magic at byte {pos + 8}")
            else:
                scan.has_footer = True
            return


# ------------------------------------------------------------ reading by the indexes
#: The Footer record: opcode, length, summary start, summary offset start, summary CRC.
_FOOTER = struct.Struct("<BQQQI")


@dataclass
class _ChunkIndex:
    start: int
    length: int
    """Of the whole Chunk record (opcode and length included), as the index says."""
    message_indexes: dict[int, int]
    """channel id -> offset of its MessageIndex record (after the chunk)."""


def _u16_u64_map(c: _Cursor) -> dict[int, int]:
    n = c.u32()
    if n % 10 or c.pos + n > c.end:
        raise _Bad(f"a map of {n} bytes is not whole u16/u64 pairs")
    out = {}
    for _ in range(n // 10):
        key = c.u16()
        out[key] = c.u64()
    return out


def _footer_at_end(fh: io.BufferedReader, size: int) -> tuple[int, int, int] | None:
    """(footer offset, summary start, summary CRC) when the file ends in a Footer record
    and the closing magic, else None."""
    n = _FOOTER.size + len(MCAP_MAGIC)
    if size < len(MCAP_MAGIC) + n:
        return None
    fh.seek(size - n)
    tail = fh.read(n)
    if tail[-len(MCAP_MAGIC):] != MCAP_MAGIC:
        return None
    op, length, summary_start, _offsets, crc = _FOOTER.unpack_from(tail)
    if op != OP_FOOTER or length != 20:
        return None
    return size - n, summary_start, crc


def _read_record(fh: io.BufferedReader, offset: int, length: int, op: int, limit: int) -> bytes:
    """The body of the record of `length` bytes (opcode and length prefix included, as an
    index gives it) at `offset`; its own length field is not trusted (it may be the damage)."""
    if offset < len(MCAP_MAGIC) or length < 9 or offset + length > limit \
            or length > MAX_RECORD_BYTES:
        raise _Bad(f"an index points to {length} bytes at byte {offset}, outside the data")
    fh.seek(offset)
    head = fh.read(9)
    if len(head) < 9 or head[0] != op:
        raise _Bad(f"an index points to byte {offset}, which holds no "
                   f"{OPCODE_NAMES.get(op, hex(op))} record")
    return fh.read(length - 9)


def _use_indexes(fh: io.BufferedReader, size: int, scan: Scan,
                 keep_topic: Callable[[str], bool] | None, keep_order: bool) -> None:
    """A second reading of a damaged file through what survives of its indexes: the
    summary section (schemas, channels, statistics), its chunk indexes (each chunk read
    where the index says, with the index's length), the message indexes after each chunk
    (the messages of a chunk whose own framing is damaged, when its data is as written)
    and the metadata and attachment indexes. The larger of the two readings is kept
    (`Scan.read_by_index`); the metadata and attachments of both are kept."""
    found = _footer_at_end(fh, size)
    if found is None:
        return
    footer_at, summary_start, summary_crc = found
    if scan.truncated is not None:
        # the data seemed to end early, but the file ends in its footer: not a cut file, a
        # record whose framing (its length) is damaged
        why = scan.truncated.removeprefix("no footer: ")
        scan.problems.append(f"{why}; yet the file ends in its footer at byte {footer_at}: "
                             "the record's framing is damaged, the file is not cut short")
        scan.truncated = None
    if not len(MCAP_MAGIC) < summary_start < footer_at:
        return
    fh.seek(summary_start)
    summary = fh.read(footer_at - summary_start)
    fh.seek(summary_start)
    trusted = True
    if summary_crc:
        crc = zlib.crc32(fh.read(footer_at - summary_start + 9 + 16))
        trusted = crc == summary_crc
    idx = Scan(path=scan.path, size_bytes=size, library=scan.library)
    sc = _Scanner(idx, keep_topic, keep_order)
    chunks: list[_ChunkIndex] = []
    meta_at: list[tuple[int, int]] = []
    attach_at: list[tuple[int, int]] = []
    pos = 0
    while pos + 9 <= len(summary):
        op, length = _REC_HEAD.unpack_from(summary, pos)
        if pos + 9 + length > len(summary):
            break  # damaged framing in the summary: keep what was read
        c = _Cursor(summary, pos + 9, pos + 9 + length)
        try:
            if op == OP_SCHEMA:
                sch = _parse_schema(c)
                idx.schemas.setdefault(sch.id, sch)
            elif op == OP_CHANNEL:
                sc.channel(_parse_channel(c))
            elif op == OP_CHUNK_INDEX:
                c.u64(), c.u64()  # message start/end time
                start, length_ = c.u64(), c.u64()
                chunks.append(_ChunkIndex(start, length_, _u16_u64_map(c)))
            elif op == OP_METADATA_INDEX:
                meta_at.append((c.u64(), c.u64()))
            elif op == OP_ATTACHMENT_INDEX:
                attach_at.append((c.u64(), c.u64()))
            elif op == OP_STATISTICS and trusted:
                idx.statistics_message_count = c.u64()
        except _Bad:
            pass  # one unreadable index record: the others still count
        pos += 9 + length
    for ci in sorted(chunks, key=lambda ci: ci.start):
        idx.chunks_read += 1
        try:
            _chunk_by_index(fh, ci, summary_start, sc)
        except _Bad:
            idx.chunks_damaged += 1
    for op, offsets in ((OP_METADATA, meta_at), (OP_ATTACHMENT, attach_at)):
        for offset, length in offsets:
            try:
                sc.record(op, _read_record(fh, offset, length, op, summary_start), offset, fh)
            except _Bad:
                pass
    # the larger reading wins; what either read of metadata and attachments is kept
    if idx.message_count > scan.message_count:
        before = scan.message_count
        for sid, sch in scan.schemas.items():
            idx.schemas.setdefault(sid, sch)
        scan.schemas = idx.schemas
        for cid, ch in scan.channels.items():
            idx.channels.setdefault(cid, ch)
        scan.channels = idx.channels
        scan.messages, scan.message_counts = idx.messages, idx.message_counts
        scan.time_span_ns, scan.ordered = idx.time_span_ns, idx.ordered
        scan.orphan_messages = idx.orphan_messages
        scan.chunks_read, scan.chunks_damaged = idx.chunks_read, idx.chunks_damaged
        scan.read_by_index = True
        scan.notes.append(f"read through the summary's chunk index: {idx.message_count} "
                          f"messages in {idx.chunks_read - idx.chunks_damaged} of "
                          f"{idx.chunks_read} chunks (reading the file in order gave {before})")
    for item in idx.metadata:
        if item not in scan.metadata:
            scan.metadata.append(item)
    names = {a.name for a in scan.attachments}
    scan.attachments.extend(a for a in idx.attachments if a.name not in names)
    if scan.statistics_message_count is None:
        scan.statistics_message_count = idx.statistics_message_count


def _chunk_by_index(fh: io.BufferedReader, ci: _ChunkIndex, data_end: int, sc: _Scanner) -> None:
    """Read one chunk where its index says; when its records' framing is damaged but its
    data is as written (its CRC matches, or it has none), read its messages one by one
    where its message indexes say."""
    body = _read_record(fh, ci.start, ci.length, OP_CHUNK, data_end)
    c = _Cursor(body)
    c.u64(), c.u64()
    size, crc = c.u64(), c.u32()
    compression = c.string()
    raw = _decompress(compression, c.take(c.u64()), size)
    if crc and zlib.crc32(raw) != crc:
        raise _Bad("chunk CRC mismatch (the data was altered)")
    try:
        sc.messages_in(raw, ci.start)
        return
    except _Bad:
        if not ci.message_indexes:
            raise
    found: list[tuple[int, tuple[int, int, int, int, bytes]]] = []
    for offset in ci.message_indexes.values():
        mi = _Cursor(_read_record(fh, offset, _message_index_length(fh, offset, data_end),
                                  OP_MESSAGE_INDEX, data_end))
        mi.u16()
        n = mi.u32()
        for _ in range(min(n, mi.end - mi.pos) // 16):
            mi.u64()  # log time (the message says it too)
            at = mi.u64()
            if at + 9 + 22 > len(raw) or raw[at] != OP_MESSAGE:
                continue
            length = _U64.unpack_from(raw, at + 1)[0]
            if length < 22 or at + 9 + length > len(raw):
                continue
            cid, seq, log_ns, pub_ns = _MSG_HEAD.unpack_from(raw, at + 9)
            found.append((at, (cid, seq, log_ns, pub_ns, raw[at + 9 + 22:at + 9 + length])))
    if not found:
        raise _Bad("no message of the chunk could be read through its message indexes")
    found.sort(key=lambda f: f[0])
    sc.add_messages([rec for _, rec in found])


def _message_index_length(fh: io.BufferedReader, offset: int, data_end: int) -> int:
    """The whole length of the MessageIndex record at `offset` (from its own length field,
    bounded by the data section)."""
    if offset + 9 > data_end:
        raise _Bad(f"a message index at byte {offset}, past the data")
    fh.seek(offset)
    op, length = _REC_HEAD.unpack(fh.read(9))
    if op != OP_MESSAGE_INDEX or offset + 9 + length > data_end:
        raise _Bad(f"no MessageIndex record at byte {offset}")
    return 9 + length


#: A run of zero bytes at the end of a file at least this long is a zero-filled tail (a
#: record's own bytes may end in a few zeros, but a file is cut there only by a crash).
MIN_ZERO_TAIL = 64


def _zero_tail_start(fh: io.BufferedReader, size: int) -> int:
    """Where the file's trailing run of zero bytes begins (`size` if there is none, or it is
    shorter than `MIN_ZERO_TAIL`)."""
    here = fh.tell()
    start = size
    try:
        while start > 0:
            n = min(start, 1 << 16)
            fh.seek(start - n)
            block = fh.read(n)
            stripped = block.rstrip(b"\0")
            start -= n - len(stripped)
            if stripped:
                break
    finally:
        fh.seek(here)
    return start if size - start >= MIN_ZERO_TAIL else size


def _all_zero(fh: io.BufferedReader, start: int, size: int) -> bool:
    here = fh.tell()
    fh.seek(start)
    try:
        left = size - start
        while left > 0:
            block = fh.read(min(left, 1 << 20))
            if not block or block.count(0) != len(block):
                return False
            left -= len(block)
        return True
    finally:
        fh.seek(here)
