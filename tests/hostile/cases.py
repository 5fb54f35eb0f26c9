"""The named hostile files: one builder per case, and what `climb doctor` must say.

`build_cases(folder, good)` writes every case next to each other (from the valid trial
file `good`) and returns {name: Case}. Every file ends in ``.mcap`` so folder scans pick
them all up.
"""

from __future__ import annotations

import random
import re
import struct
from dataclasses import dataclass
from pathlib import Path

from tests.hostile.mcapbytes import (MAGIC, chunk_offsets, chunk_record, header_record,
                                     message_record, rewrite)

HTML = "<script>alert('pwned')</script><img src=x onerror=alert(1)>"
CONTROL = "\x1b[2J\x1b[31mred\x00\x07bell\r\n"


#: Valid MCAP bytes with hostile content: only a content check (doctor, analyze) sees it.
CONTENT_CASES = frozenset({
    "message_not_json", "message_violates_schema", "message_nan", "message_infinity",
    "message_number_overflow", "message_deeply_nested", "unknown_schema_version",
    "metadata_html_and_control"})


@dataclass(frozen=True)
class Case:
    path: Path
    status: str
    """What `climb doctor` must report."""
    reason: str
    """A substring of doctor's reason."""


def _chunk_fields(data: bytes, off: int) -> tuple[int, int, int]:
    """(offset of the compression string, its length, offset of the payload) of a chunk."""
    body = off + 9
    comp_len_at = body + 8 + 8 + 8 + 4
    (comp_len,) = struct.unpack_from("<I", data, comp_len_at)
    comp_at = comp_len_at + 4
    payload_at = comp_at + comp_len + 8
    return comp_at, comp_len, payload_at


def _nth(topic: str, n: int, new: bytes | None = None, sub: tuple[bytes, bytes] | None = None):
    counter = {"i": 0}

    def edit(t: str, data: bytes) -> bytes:
        if t != topic:
            return data
        counter["i"] += 1
        if counter["i"] != n:
            return data
        if new is not None:
            return new
        assert sub is not None
        out, k = re.subn(sub[0], sub[1], data, count=1)
        assert k == 1, f"pattern {sub[0]!r} not in {data[:80]!r}"
        return out
    return edit


def build_cases(folder: Path, good: Path) -> dict[str, Case]:
    folder.mkdir(parents=True, exist_ok=True)
    data = good.read_bytes()
    rng = random.Random(7)
    cases: dict[str, Case] = {}

    def put(name: str, content: bytes, status: str, reason: str) -> None:
        p = folder / f"{name}.mcap"
        p.write_bytes(content)
        cases[name] = Case(p, status, reason)

    put("random_bytes", bytes(rng.randrange(256) for _ in range(5000)), "not mcap", "bad magic")
    put("zero_length", b"", "not mcap", "empty file")
    put("magic_only", MAGIC[:5], "not mcap", "shorter than the magic")
    put("header_then_garbage",
        MAGIC + header_record() + bytes([0x42]) + bytes(rng.randrange(256) for _ in range(3000)),
        "corrupt", "unknown record type 0x42")
    put("truncated_60pct", data[: int(len(data) * 0.6)], "incomplete", "no footer")
    put("truncated_in_header", data[:12], "incomplete", "no footer")
    # a power loss leaves a preallocated file's tail zero-filled, from a record boundary or
    # from inside a record (here: the middle of the second chunk, wherever the writer cut it)
    at = next(off for off, _ in chunk_offsets(data) if off >= len(data) // 2)
    put("zero_filled_tail", data[:at] + bytes(len(data) // 4), "incomplete", "zero-filled tail")
    off1, len1 = chunk_offsets(data)[1]
    put("zero_filled_tail_in_chunk", data[: off1 + len1 // 2] + bytes(len(data) // 4),
        "incomplete", "zero-filled tail")
    put("length_claims_gigabytes",
        MAGIC + header_record() + struct.pack("<BQ", 0x06, 5 * 2**30) + b"\x01" * 100,
        "corrupt", "claims 5368709120 bytes")
    off2, _ = chunk_offsets(data)[2]
    put("chunk_length_claims_terabyte",
        data[: off2 + 1] + struct.pack("<Q", 2**40) + data[off2 + 9:],
        "corrupt", f"Chunk record at byte {off2} claims 1099511627776 bytes")
    off1, len1 = chunk_offsets(data)[1]
    comp_at, comp_len, payload_at = _chunk_fields(data, off1)
    garbage = bytes(rng.randrange(256) for _ in range(off1 + len1 - payload_at))
    put("chunk_invalid_zstd", data[:payload_at] + garbage + data[off1 + len1:],
        "corrupt", f"Chunk at byte {off1}: zstd data is invalid")
    put("chunk_unknown_compression",
        data[:comp_at] + b"brot"[:comp_len].ljust(comp_len, b"x") + data[comp_at + comp_len:],
        "corrupt", "unknown chunk compression 'brot'")
    inner = message_record(1, 0, b"{}")
    put("chunk_claims_huge_uncompressed",
        MAGIC + header_record() + chunk_record(inner, uncompressed_size=10 * 2**30),
        "corrupt", "claims 10737418240 uncompressed bytes")

    def meta(**changes: str):
        def fn(name: str, values: dict[str, str]) -> dict[str, str]:
            return {**values, **changes} if name in ("trial_config", "trial") else values
        return fn

    def edited(name: str, status: str, reason: str, **kw) -> None:
        p = rewrite(good, folder / f"{name}.mcap", **kw)
        cases[name] = Case(p, status, reason)

    edited("message_not_json", "corrupt", "/command: 1 of",
           message=_nth("/command", 5, new=b"\x00not json {"))
    edited("message_violates_schema", "corrupt", "missing field 'theta_rad'",
           message=_nth("/stability", 7, new=b'{"timestamp":{"sec":0,"nsec":0},"s_rad":0.1}'))
    edited("message_nan", "corrupt", "NaN is not JSON",
           message=_nth("/stability", 9, sub=(rb'"s_rad":-?[0-9.e+-]+', b'"s_rad":NaN')))
    edited("message_infinity", "corrupt", "Infinity is not JSON",
           message=_nth("/robot/state", 11, sub=(rb'"roll_rad":-?[0-9.e+-]+',
                                                b'"roll_rad":-Infinity')))
    edited("message_number_overflow", "corrupt", "not a finite number",
           message=_nth("/robot/state", 13, sub=(rb'"pitch_rad":-?[0-9.e+-]+',
                                                b'"pitch_rad":1e999')))
    edited("message_deeply_nested", "corrupt", "nested too deeply",
           message=_nth("/contacts", 3, new=b"[" * 200_000 + b"]" * 200_000))
    edited("unknown_schema_version", "corrupt", "unknown schema version '99'",
           metadata=meta(schema_version="99"))
    edited("metadata_html_and_control", "ok", "",
           metadata=meta(trial_id=HTML + CONTROL, strategy=HTML, recorder_outcome=CONTROL,
                         termination_reason=HTML + CONTROL))
    return cases
