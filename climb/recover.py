"""Recover a damaged trial file: a new, valid, indexed MCAP with everything readable.

`recover_file(src, dst)` copies every message of every intact chunk of `src` (in file
order, with its channel, sequence, log and publish times), every readable schema, channel,
metadata record and attachment into a new file `dst` (what `climb.mcapscan` reads: the
larger of its file-order scan and its reading through every index that survives, the
summary, chunk and message indexes; docs/doctor.md, "The recovery rule"), and adds one
metadata record
``recovered`` (source file, its status and reason, messages saved and lost) so nobody
mistakes the copy for a finished trial (`read_trial` reports it as incomplete). The source
is only read, never modified; `dst` is written as ``dst.part`` (locked, climb/locks.py:
a second recovery of the same file refuses, a ``.part`` a failed one left is reused),
checked by reading it back, and renamed only then; an existing file is never overwritten;
a failed recovery (a full disk) removes its ``.part``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from climb.errors import TrialFileError
from climb.locks import PartLock, rename_no_replace
from climb.mcapscan import Scan, scan_mcap
from climb.trialfile import PART_SUFFIX, RECOVERED_METADATA


@dataclass(frozen=True)
class RecoverResult:
    """What `recover_file` wrote."""

    source: Path
    output: Path
    source_status: str
    messages_saved: int
    messages_lost: int | None
    """Messages known to exist but not saved (from the summary or lost channels), if known."""
    metadata_saved: int
    attachments_saved: int


def default_output(src: Path) -> Path:
    """``NAME.mcap`` or ``NAME.mcap.part`` -> ``NAME.recovered.mcap`` beside it."""
    name = src.name
    for suffix in (".mcap" + PART_SUFFIX, ".mcap"):
        if name.endswith(suffix):
            name = name[: -len(suffix)]
            break
    return src.with_name(name + ".recovered.mcap")


def recover_file(src: str | Path, dst: str | Path | None = None,
                 scan: Scan | None = None) -> RecoverResult:
    """Write a recovered copy of `src` to `dst` (default `default_output`).

    Raises `TrialFileError` if `src` is not MCAP, if `dst` exists or is `src`, or if the
    copy cannot be written.
    """
    src = Path(src)
    out = Path(dst) if dst is not None else default_output(src)
    if scan is None or scan.ordered is None:
        scan = scan_mcap(src, keep_topic=lambda _t: False, keep_order=True)
    try:
        same = out.exists() and os.path.samefile(out, src)
    except OSError:
        same = False
    if same or out.resolve() == src.resolve():
        raise TrialFileError(f"{out}: is the damaged file itself; choose another --out")
    if out.exists():
        raise TrialFileError(f"{out}: already exists; delete it or choose another --out")
    part = out.with_name(out.name + PART_SUFFIX)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise TrialFileError(f"{out.parent}: cannot create ({exc.strerror or exc})") from exc
    # a .part another live recovery holds is refused; one a failed recovery left is reused
    lock = PartLock(part, what="recovering")
    try:
        return _write_copy(src, out, part, scan)
    except BaseException:
        lock.discard_any()  # nothing half-written is left to block the next try
        raise
    finally:
        lock.release()


def _write_copy(src: Path, out: Path, part: Path, scan: Scan) -> RecoverResult:
    from mcap.writer import CompressionType, Writer

    try:
        fh = open(part, "wb")
    except OSError as exc:
        raise TrialFileError(f"{part}: cannot create ({exc.strerror or exc})") from exc
    saved = 0
    try:
        with fh:
            w = Writer(fh, compression=CompressionType.ZSTD)
            w.start(profile="", library="climb doctor --recover")
            for name, values in scan.metadata:
                if name != RECOVERED_METADATA:
                    w.add_metadata(name, values)
            for a in scan.attachments:
                w.add_attachment(create_time=a.create_time_ns, log_time=a.log_time_ns,
                                 name=a.name, media_type=a.media_type, data=a.data)
            schema_ids: dict[int, int] = {}
            for sid, sc in sorted(scan.schemas.items()):
                schema_ids[sid] = w.register_schema(name=sc.name, encoding=sc.encoding,
                                                    data=sc.data)
            channel_ids: dict[int, int] = {}
            for cid, ch in sorted(scan.channels.items()):
                channel_ids[cid] = w.register_channel(
                    topic=ch.topic, message_encoding=ch.message_encoding,
                    schema_id=schema_ids.get(ch.schema_id, 0), metadata=ch.metadata)
            for cid, seq, log_ns, pub_ns, data in scan.ordered or ():
                new_id = channel_ids.get(cid)
                if new_id is None:
                    continue
                w.add_message(channel_id=new_id, log_time=log_ns, data=data,
                              publish_time=pub_ns, sequence=seq)
                saved += 1
            # the summary's count covers every message never read, orphans included
            lost = scan.orphan_messages
            if scan.messages_lost_in_damaged_chunks is not None:
                lost = scan.messages_lost_in_damaged_chunks
            known_lost = lost if (lost or scan.statistics_message_count is not None) else None
            w.add_metadata(RECOVERED_METADATA, {
                "source": str(src),
                "source_status": scan.status,
                "reason": scan.reason or "",
                "messages_saved": str(saved),
                "messages_lost": "unknown" if known_lost is None else str(known_lost),
                "chunks_damaged": str(scan.chunks_damaged),
            })
            w.finish()
            fh.flush()
            os.fsync(fh.fileno())
        check = scan_mcap(part, keep_topic=lambda _t: False)
        if check.status != "ok" or check.message_count != saved:
            raise TrialFileError(f"{part}: the recovered copy does not read back "
                                 f"({check.status}: {check.reason})")
        rename_no_replace(part, out)
    except OSError as exc:
        raise TrialFileError(f"{part}: cannot write the recovered copy "
                             f"({exc.strerror or exc})") from exc
    return RecoverResult(source=src, output=out, source_status=scan.status,
                         messages_saved=saved, messages_lost=known_lost,
                         metadata_saved=len([m for m in scan.metadata
                                             if m[0] != RECOVERED_METADATA]),
                         attachments_saved=len(scan.attachments))
