"""Byte-level tools for building damaged MCAP files in tests (no physics, milliseconds).

`small_trial(path)` writes a short, valid trial with the shared synthetic generator;
`top_records(data)` lists the top-level records of a file; `raw_record`, `chunk_record`,
`message_record` build records by hand; `rewrite(src, dst, ...)` copies a trial with
changed metadata or messages (for "valid file, hostile content" cases).
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path
from typing import Callable

MAGIC = b"\x89MCAP0\r\n"
OP_HEADER, OP_FOOTER, OP_MESSAGE, OP_CHUNK, OP_METADATA, OP_DATA_END = 1, 2, 5, 6, 0x0C, 0x0F


def small_trial(path: str | Path, *, kind: str = "climbed", duration_s: float = 8.0,
                **kwargs) -> Path:
    """A valid synthetic trial (60 Hz, `kind` of climb.testing.SCENARIOS) via TrialWriter."""
    from climb.testing import scenario, write_trial

    return write_trial(Path(path), scenario(kind, duration_s=duration_s), **kwargs)


def top_records(data: bytes) -> list[tuple[int, int, int]]:
    """(offset, opcode, body length) of each top-level record, up to the footer."""
    out, pos = [], len(MAGIC)
    while pos + 9 <= len(data):
        op, length = struct.unpack_from("<BQ", data, pos)
        out.append((pos, op, length))
        pos += 9 + length
        if op == OP_FOOTER:
            break
    return out


def raw_record(op: int, body: bytes) -> bytes:
    return struct.pack("<BQ", op, len(body)) + body


def _string(s: str | bytes) -> bytes:
    b = s.encode() if isinstance(s, str) else s
    return struct.pack("<I", len(b)) + b


def header_record(library: str = "climb") -> bytes:
    return raw_record(OP_HEADER, _string("") + _string(library))


def message_record(channel_id: int, log_ns: int, data: bytes, seq: int = 0) -> bytes:
    return raw_record(OP_MESSAGE, struct.pack("<HIQQ", channel_id, seq, log_ns, log_ns) + data)


def chunk_record(inner: bytes, *, compression: str = "", payload: bytes | None = None,
                 uncompressed_size: int | None = None, crc: int | None = None) -> bytes:
    """A Chunk holding `inner` records; override fields to make it lie."""
    payload = inner if payload is None else payload
    size = len(inner) if uncompressed_size is None else uncompressed_size
    crc = zlib.crc32(inner) if crc is None else crc
    body = (struct.pack("<QQQI", 0, 0, size, crc) + _string(compression)
            + struct.pack("<Q", len(payload)) + payload)
    return raw_record(OP_CHUNK, body)


def chunk_offsets(data: bytes) -> list[tuple[int, int]]:
    """(offset, total length) of each top-level Chunk record."""
    return [(pos, 9 + length) for pos, op, length in top_records(data) if op == OP_CHUNK]


def flip_byte(data: bytes, offset: int) -> bytes:
    return data[:offset] + bytes([data[offset] ^ 0xFF]) + data[offset + 1:]


def rewrite(src: str | Path, dst: str | Path, *,
            metadata: Callable[[str, dict[str, str]], dict[str, str]] | None = None,
            message: Callable[[str, bytes], bytes] | None = None) -> Path:
    """Copy a trial file, passing each metadata record / message through the callbacks."""
    from mcap.writer import CompressionType, Writer

    from climb.mcapscan import scan_mcap

    scan = scan_mcap(src, keep_order=True)
    with open(dst, "wb") as fh:
        w = Writer(fh, compression=CompressionType.ZSTD)
        w.start(profile="", library="climb")
        for name, values in scan.metadata:
            w.add_metadata(name, metadata(name, dict(values)) if metadata else values)
        sids = {sid: w.register_schema(s.name, s.encoding, s.data)
                for sid, s in sorted(scan.schemas.items())}
        cids = {cid: w.register_channel(c.topic, c.message_encoding, sids[c.schema_id])
                for cid, c in sorted(scan.channels.items())}
        for cid, seq, log_ns, pub_ns, data in scan.ordered:
            topic = scan.channels[cid].topic
            w.add_message(cids[cid], log_ns, message(topic, data) if message else data,
                          pub_ns, seq)
        w.finish()
    return Path(dst)
