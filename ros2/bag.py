"""Opening ROS 2 bags (rosbags 0.11, pinned): the only module that reads them.

A bag is a rosbag2 folder (``metadata.yaml`` + storage files, MCAP or SQLite) or a bare
``.mcap`` file written by ROS 2 (profile ``ros2``, CDR messages). `bag_info(path)` lists
topics, types, counts and rates; `read_topics(path, topics)` decodes the messages of the
named topics. Every rosbags error becomes a one-line `Ros2Error` naming the bag.

A damaged bag (an MCAP storage file cut short by a crash, or with a damaged chunk, which
rosbags refuses as a whole: "File end magic is invalid") is read as climb reads its own
recordings: through `climb.mcapscan`, every message of every intact chunk, with the
bag's status (``incomplete`` / ``corrupt``) and reason in `BagInfo.status` / ``reason``
(`damage`), and `recover_bag` writes what it holds as a new, valid bag. A metadata.yaml
that is not what rosbag2 writes is one line naming the key (`check_metadata`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

from climb.errors import Ros2Error

MCAP_MAGIC = b"\x89MCAP0\r\n"


@dataclass(frozen=True)
class TopicSummary:
    topic: str
    msgtype: str | None
    """None when connections of one topic disagree on the type."""
    count: int
    first_ns: int | None = None
    last_ns: int | None = None

    @property
    def rate_hz(self) -> float | None:
        if self.count < 2 or self.first_ns is None or self.last_ns is None or self.last_ns <= self.first_ns:
            return None
        return (self.count - 1) / ((self.last_ns - self.first_ns) / 1e9)


@dataclass
class BagInfo:
    """What a bag holds (log times in ns)."""

    path: Path
    storage: str
    """``rosbag2 folder`` or ``mcap file``."""
    topics: dict[str, TopicSummary] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int | None = None
    custom_data: dict[str, str] = field(default_factory=dict)
    """rosbag2 metadata ``custom_data`` (a climb export keeps its trial's labels there)."""
    status: str = "ok"
    """``ok``, or ``incomplete`` / ``corrupt`` for a damaged storage file (`damage`)."""
    reason: str | None = None
    """Why it is not ok (one line: the storage file and what the scanner found)."""

    def types(self) -> dict[str, str | None]:
        return {t: s.msgtype for t, s in self.topics.items()}


def is_bag(path: str | Path) -> bool:
    """A rosbag2 folder, or an .mcap file that is a ROS 2 bag (not a climb recording)."""
    p = Path(path)
    if p.is_dir():
        return (p / "metadata.yaml").is_file()
    return p.suffix == ".mcap" and p.is_file() and mcap_profile(p) == "ros2"


def mcap_profile(path: Path) -> str | None:
    """The MCAP header's profile (``ros2`` for a ROS 2 bag, ``""`` for ours), None if not MCAP."""
    try:
        with path.open("rb") as fh:
            head = fh.read(8 + 9 + 4 + 256)
    except OSError:
        return None
    if not head.startswith(MCAP_MAGIC) or len(head) < 8 + 9 + 4 or head[8] != 0x01:
        return None
    n = int.from_bytes(head[17:21], "little")
    return head[21:21 + n].decode("utf-8", "replace")


def find_bags(paths: Iterable[str | Path]) -> list[Path]:
    """Each path that is a bag, and the bags inside folders that are not (recursively)."""
    out: list[Path] = []
    for p in map(Path, paths):
        if not p.exists():
            raise Ros2Error(f"{p}: no such file or folder (give a rosbag2 folder or a .mcap bag)")
        if is_bag(p):
            out.append(p)
        elif p.is_dir():
            found = sorted({m.parent for m in p.rglob("metadata.yaml")})
            loose = sorted(q for q in p.rglob("*.mcap")
                           if not any(b in q.parents for b in found) and is_bag(q))
            out.extend(sorted(found + loose))
        else:
            raise Ros2Error(f"{p}: not a ROS 2 bag (a rosbag2 folder with metadata.yaml, or an "
                            ".mcap file with the ros2 profile)")
    return out


_INFO = "rosbag2_bagfile_information"
_FIX = "the bag's metadata is damaged: restore it from the bag's source, or export it again"


def _type_name(v: Any) -> str:
    return "null" if v is None else {dict: "a table", list: "a list", str: "a string",
                                     bool: "a boolean", int: "an integer",
                                     float: "a number"}.get(type(v), type(v).__name__)


def check_metadata(bag: Path) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` table of a bag folder's metadata.yaml, checked
    for everything the reader needs; a one-line `Ros2Error` naming the file, the key and
    what is wrong, where rosbags would only say ``'NoneType' object is not subscriptable``."""
    from ruamel.yaml import YAML
    from ruamel.yaml.error import YAMLError

    meta = bag / "metadata.yaml"
    where = f"{meta}:"
    try:
        raw = meta.read_bytes()
    except OSError as exc:
        raise Ros2Error(f"{where} cannot read ({exc.strerror or exc})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise Ros2Error(f"{where} not UTF-8 text (byte 0x{raw[exc.start]:02x} on line {line}); "
                        f"{_FIX}") from None
    try:
        doc = YAML(typ="safe").load(text)
    except (YAMLError, RecursionError, ValueError) as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" on line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or type(exc).__name__
        raise Ros2Error(f"{where} not valid YAML{at} ({problem}); {_FIX}") from None

    def bad(key: str, value: Any, expected: str) -> Ros2Error:
        shown = "missing" if value is _MISSING else f"{_type_name(value)}"
        return Ros2Error(f"{where} {key}: {shown}, expected {expected}; {_FIX}")

    if not isinstance(doc, dict) or not isinstance(doc.get(_INFO), dict):
        got = doc.get(_INFO, _MISSING) if isinstance(doc, dict) else doc
        if not isinstance(doc, dict):
            raise Ros2Error(f"{where} {_type_name(doc) if doc is not None else 'empty'}, not a "
                            f"rosbag2 metadata file (a table {_INFO}); {_FIX}")
        raise bad(_INFO, got, "the table of the bag's information")
    info = doc[_INFO]

    def get(key: str, kind: type | tuple, expected: str, table: dict = info,
            prefix: str = _INFO + ".") -> Any:
        v = table.get(key, _MISSING)
        if isinstance(v, bool) and kind is int or not isinstance(v, kind):
            raise bad(prefix + key, v, expected)
        return v

    version = get("version", int, "an integer (the rosbag2 format version)")
    if not 1 <= version <= 9:
        raise Ros2Error(f"{where} {_INFO}.version: {version}, this reader reads rosbag2 "
                        "versions 1 to 9")
    storage = get("storage_identifier", str, 'a string ("mcap" or "sqlite3")')
    if storage not in ("mcap", "sqlite3"):
        raise Ros2Error(f"{where} {_INFO}.storage_identifier: {storage!r}, expected "
                        f'"mcap" or "sqlite3"; {_FIX}')
    files = get("relative_file_paths", list, "a list of the bag's storage files")
    if not all(isinstance(f, str) for f in files):
        raise bad(_INFO + ".relative_file_paths", files, "a list of file names (strings)")
    get("message_count", int, "an integer")
    get("nanoseconds", int, "an integer", get("duration", dict, "a table with nanoseconds"),
        _INFO + ".duration.")
    get("nanoseconds_since_epoch", int, "an integer",
        get("starting_time", dict, "a table with nanoseconds_since_epoch"), _INFO + ".starting_time.")
    topics = get("topics_with_message_count", list, "a list of topics")
    for i, t in enumerate(topics):
        key = f"{_INFO}.topics_with_message_count.{i}."
        if not isinstance(t, dict):
            raise bad(key.rstrip("."), t, "a table (message_count, topic_metadata)")
        get("message_count", int, "an integer", t, key)
        tm = get("topic_metadata", dict, "a table (name, type, serialization_format)", t, key)
        for name in ("name", "type", "serialization_format"):
            get(name, str, "a string", tm, key + "topic_metadata.")
    for key, kind, expected in (("custom_data", (dict, type(None)), "a table"),
                                ("files", (list, type(None)), "a list"),
                                ("compression_mode", (str, type(None)), "a string"),
                                ("compression_format", (str, type(None)), "a string")):
        if key in info:
            get(key, kind, expected)
    return info


_MISSING = object()


def _open(path: Path):
    from rosbags.rosbag2 import Reader

    if path.is_dir() and (path / "metadata.yaml").is_file():
        check_metadata(path)
    try:
        reader = Reader(path)
        reader.open()
    except FileNotFoundError as exc:
        raise Ros2Error(f"{path}: no such bag") from exc
    except Exception as exc:  # rosbags raises ReaderError and others for a bad bag
        raise Ros2Error(f"{path}: cannot read the bag ({' '.join(str(exc).split())[:200]})") from exc
    return reader


def bag_info(path: str | Path, *, times: bool = True) -> BagInfo:
    """Topics, types and counts (and, with `times`, first/last log time per topic: one
    pass over the messages without decoding them). A damaged bag: what its intact chunks
    hold, with `BagInfo.status` and ``reason`` (module docstring)."""
    p = Path(path)
    try:
        return _bag_info(p, times)
    except Ros2Error:
        scanned = damage(p)
        if scanned is None:
            raise
        return scanned.info()


def _bag_info(p: Path, times: bool) -> BagInfo:
    reader = _open(p)
    try:
        info = BagInfo(p, "rosbag2 folder" if p.is_dir() else "mcap file",
                       custom_data=dict(getattr(reader.storage.metadata, "custom", None) or {}))
        counts = {t: ti for t, ti in reader.topics.items()}
        first: dict[str, int] = {}
        last: dict[str, int] = {}
        n: dict[str, int] = {}
        if times:
            try:
                for conn, t_ns, _ in reader.messages():
                    first.setdefault(conn.topic, t_ns)
                    last[conn.topic] = t_ns
                    n[conn.topic] = n.get(conn.topic, 0) + 1
            except Exception as exc:
                raise Ros2Error(f"{p}: cannot read the bag's messages "
                                f"({' '.join(str(exc).split())[:200]})") from exc
        for topic, ti in counts.items():
            info.topics[topic] = TopicSummary(topic, ti.msgtype, n.get(topic, ti.msgcount),
                                              first.get(topic), last.get(topic))
        if first:
            info.start_ns, info.end_ns = min(first.values()), max(last.values())
        return info
    finally:
        reader.close()


def read_topics(path: str | Path, topics: Iterable[str]) -> dict[str, list[tuple[int, Any]]]:
    """topic -> [(log time ns, decoded message)] in log-time order, for the named topics.

    Messages are decoded with `climb.ros2.msgdefs.typestore` (ROS 2 Humble + gazebo_msgs);
    a type it lacks is registered from the bag's own definition when the bag carries one.
    """
    p = Path(path)
    wanted = set(topics)
    try:
        return _read_topics(p, wanted)
    except Ros2Error:
        scanned = damage(p)
        if scanned is None:
            raise
        return scanned.read_topics(wanted)


def _read_topics(p: Path, wanted: set[str]) -> dict[str, list[tuple[int, Any]]]:
    from climb.ros2.msgdefs import typestore

    store = typestore()
    reader = _open(p)
    out: dict[str, list[tuple[int, Any]]] = {t: [] for t in wanted}
    try:
        conns = [c for c in reader.connections if c.topic in wanted]
        for c in conns:
            if c.msgtype not in store.types:
                _register_from_bag(store, c, p)
        try:
            for conn, t_ns, raw in reader.messages(connections=conns):
                try:
                    msg = store.deserialize_cdr(raw, conn.msgtype)
                except Exception as exc:
                    raise Ros2Error(f"{p}: topic {conn.topic}: a {conn.msgtype} message at log time "
                                    f"{t_ns / 1e9:.3f} s does not decode ({' '.join(str(exc).split())[:120]})"
                                    ) from exc
                out[conn.topic].append((t_ns, msg))
        except Ros2Error:
            raise
        except Exception as exc:
            raise Ros2Error(f"{p}: cannot read the bag's messages ({' '.join(str(exc).split())[:200]})") from exc
    finally:
        reader.close()
    for msgs in out.values():
        msgs.sort(key=lambda m: m[0])
    return out


def _register_from_bag(store, conn, path: Path) -> None:
    from rosbags.interfaces import MessageDefinitionFormat
    from rosbags.typesys import get_types_from_idl, get_types_from_msg

    md = conn.msgdef
    try:
        if md.format == MessageDefinitionFormat.MSG and md.data:
            store.register(get_types_from_msg(md.data, conn.msgtype))
        elif md.format == MessageDefinitionFormat.IDL and md.data:
            store.register(get_types_from_idl(md.data))
        else:
            raise Ros2Error(f"{path}: topic {conn.topic}: type {conn.msgtype} is unknown to climb "
                            "and the bag carries no definition of it")
    except Ros2Error:
        raise
    except Exception as exc:
        raise Ros2Error(f"{path}: topic {conn.topic}: cannot use the bag's definition of "
                        f"{conn.msgtype} ({' '.join(str(exc).split())[:120]})") from exc


# ------------------------------------------------------------------ damaged bags
@dataclass
class _Conn:
    """What `read_topics` needs of a connection, from a scanned storage file."""

    topic: str
    msgtype: str
    msgdef: Any


@dataclass
class ScannedBag:
    """A damaged bag read through `climb.mcapscan` (every message of every intact chunk)."""

    path: Path
    storage: str
    scans: list[Any]
    """One `climb.mcapscan.Scan` per storage file (all topics kept, in file order)."""
    metadata: dict[str, Any] = field(default_factory=dict)
    """The bag's ``rosbag2_bagfile_information`` (a folder with a readable metadata.yaml)."""

    @property
    def status(self) -> str:
        return "corrupt" if any(s.status == "corrupt" for s in self.scans) else "incomplete"

    @property
    def reason(self) -> str:
        bad = [s for s in self.scans if s.status != "ok"]
        return "; ".join(f"{s.path.name}: {s.reason}" for s in bad) or "damaged"

    def connections(self) -> dict[str, _Conn]:
        from rosbags.interfaces import MessageDefinition, MessageDefinitionFormat

        out: dict[str, _Conn] = {}
        for scan in self.scans:
            for ch in scan.channels.values():
                sch = scan.schemas.get(ch.schema_id)
                if sch is None or ch.topic in out:
                    continue
                fmt = (MessageDefinitionFormat.IDL if sch.encoding == "ros2idl"
                       else MessageDefinitionFormat.MSG)
                out[ch.topic] = _Conn(ch.topic, sch.name, MessageDefinition(
                    fmt, sch.data.decode("utf-8", "replace")))
        for t in self.metadata.get("topics_with_message_count") or []:
            tm = t.get("topic_metadata") if isinstance(t, dict) else None
            if isinstance(tm, dict) and isinstance(tm.get("name"), str) and tm["name"] not in out:
                # listed by metadata.yaml, its channel record lost with the damage: no messages
                out[tm["name"]] = _Conn(tm["name"], str(tm.get("type")),
                                        MessageDefinition(MessageDefinitionFormat.NONE, ""))
        return out

    def messages(self) -> list[tuple[str, int, bytes]]:
        """(topic, log time ns, raw CDR) of every message read, in log-time order."""
        out: list[tuple[str, int, bytes]] = []
        for scan in self.scans:
            for cid, msgs in scan.messages.items():
                topic = scan.channels[cid].topic
                out.extend((topic, t, d) for t, d in zip(msgs.log_time_ns, msgs.data))
        out.sort(key=lambda m: m[1])
        return out

    def counts_expected(self) -> dict[str, int]:
        """topic -> messages the bag's metadata says it holds (empty if unknown)."""
        out: dict[str, int] = {}
        for t in self.metadata.get("topics_with_message_count") or []:
            try:
                out[t["topic_metadata"]["name"]] = int(t["message_count"])
            except (KeyError, TypeError, ValueError):
                return {}
        return out

    def info(self) -> BagInfo:
        custom = self.metadata.get("custom_data") or {}
        info = BagInfo(self.path, self.storage, custom_data={str(k): str(v) for k, v in custom.items()},
                       status=self.status, reason=self.reason)
        conns = self.connections()
        first: dict[str, int] = {}
        last: dict[str, int] = {}
        n: dict[str, int] = {}
        for topic, t_ns, _ in self.messages():
            first.setdefault(topic, t_ns)
            last[topic] = t_ns
            n[topic] = n.get(topic, 0) + 1
        for topic, c in conns.items():
            info.topics[topic] = TopicSummary(topic, c.msgtype, n.get(topic, 0),
                                              first.get(topic), last.get(topic))
        if first:
            info.start_ns, info.end_ns = min(first.values()), max(last.values())
        return info

    def read_topics(self, wanted: set[str]) -> dict[str, list[tuple[int, Any]]]:
        from climb.ros2.msgdefs import typestore

        store = typestore()
        conns = {t: c for t, c in self.connections().items() if t in wanted}
        messages = self.messages()
        present = {m[0] for m in messages}
        for conn in conns.values():
            if conn.msgtype not in store.types and conn.topic in present:
                _register_from_bag(store, conn, self.path)
        out: dict[str, list[tuple[int, Any]]] = {t: [] for t in wanted}
        for topic, t_ns, raw in messages:
            c = conns.get(topic)
            if c is None:
                continue
            try:
                out[topic].append((t_ns, store.deserialize_cdr(raw, c.msgtype)))
            except Exception as exc:
                raise Ros2Error(f"{self.path}: topic {topic}: a {c.msgtype} message at log time "
                                f"{t_ns / 1e9:.3f} s does not decode ({' '.join(str(exc).split())[:120]})"
                                ) from exc
        return out


def damage(path: str | Path) -> ScannedBag | None:
    """The bag read through the damage-tolerant scanner when one of its MCAP storage files
    is not ok (cut short, a damaged chunk), else None (the bag is sound, or not MCAP: its
    problem is another one)."""
    from climb.errors import TrialFileError
    from climb.mcapscan import scan_mcap

    p = Path(path)
    meta: dict[str, Any] = {}
    if p.is_dir():
        if not (p / "metadata.yaml").is_file():
            return None
        meta = check_metadata(p)
        if meta.get("storage_identifier") != "mcap":
            return None
        files = [p / Path(str(f)).name for f in meta.get("relative_file_paths") or []]
        storage = "rosbag2 folder"
    else:
        files, storage = [p], "mcap file"
    scans = []
    for f in files:
        try:
            scans.append(scan_mcap(f, keep_order=True))
        except TrialFileError as exc:  # shorter than the magic, empty: nothing readable
            if not f.is_file():
                return None
            from climb.mcapscan import Scan

            empty = Scan(path=f, size_bytes=f.stat().st_size, ordered=[])
            empty.truncated = str(exc).removeprefix(f"{f}: ")
            scans.append(empty)
    if all(s.status == "ok" for s in scans):
        return None
    return ScannedBag(p, storage, scans, meta)


#: rosbag2 custom_data key of a bag that `recover_bag` wrote (JSON: source, status, reason,
#: messages saved and lost): analysis reads it as an incomplete trial (climb.ros2.convert).
RECOVERED_KEY = "climb.recovered"


@dataclass(frozen=True)
class RecoveredBag:
    source: Path
    output: Path
    source_status: str
    messages_saved: int
    messages_lost: int | None
    """Known from the source's metadata.yaml (its per-topic counts), else None."""


def default_recovered(path: Path) -> Path:
    """``BAG`` (a folder) or ``BAG.mcap`` -> the bag folder ``BAG.recovered`` beside it."""
    name = path.name[:-len(".mcap")] if path.name.endswith(".mcap") else path.name
    return path.with_name(name + ".recovered")


def recover_bag(path: str | Path, out: str | Path | None = None) -> RecoveredBag:
    """Write every readable message of a damaged bag as a new, valid rosbag2 folder (MCAP
    storage, the same topics, types and definitions, the original's custom_data plus
    `RECOVERED_KEY`), at `out` (default `default_recovered`), written under ``OUT.part``
    and renamed when whole; nothing existing is overwritten, the source is only read.
    Raises `Ros2Error` (one line) for a bag that is not damaged or cannot be written."""
    import json
    import shutil

    from rosbags.rosbag2 import StoragePlugin, Writer

    from climb.ros2.msgdefs import typestore

    p = Path(path)
    scanned = damage(p)
    if scanned is None:
        raise Ros2Error(f"{p}: not a damaged MCAP bag: nothing to recover")
    dst = Path(out) if out is not None else default_recovered(p)
    if dst.exists():
        raise Ros2Error(f"{dst}: already exists; delete it or choose another --out")
    staging = dst.with_name(dst.name + ".part")
    if staging.exists():
        shutil.rmtree(staging)
    store = typestore()
    hashes = {t["topic_metadata"]["name"]: t["topic_metadata"].get("type_description_hash")
              for t in scanned.metadata.get("topics_with_message_count") or []
              if isinstance(t, dict) and isinstance(t.get("topic_metadata"), dict)}
    messages = scanned.messages()
    expected = scanned.counts_expected()
    try:
        staging.mkdir(parents=True)
        writer = Writer(staging / dst.name, version=9, storage_plugin=StoragePlugin.MCAP)
        for k, v in (scanned.metadata.get("custom_data") or {}).items():
            if k != RECOVERED_KEY:
                writer.set_custom_data(str(k), str(v))
        lost = max(0, sum(expected.values()) - len(messages)) if expected else None
        writer.set_custom_data(RECOVERED_KEY, json.dumps({
            "source": str(p), "source_status": scanned.status, "reason": scanned.reason,
            "messages_saved": len(messages), "messages_lost": "unknown" if lost is None else lost}))
        writer.open()
        conns = {}
        present = {m[0] for m in messages}
        for topic, c in scanned.connections().items():
            if not c.msgdef.data:  # only its name and type survived (metadata.yaml)
                if topic not in present and c.msgtype in store.types:
                    conns[topic] = writer.add_connection(topic, c.msgtype, typestore=store)
                continue
            rihs01 = hashes.get(topic)
            if not rihs01:
                if c.msgtype not in store.types:
                    _register_from_bag(store, c, p)
                rihs01 = store.hash_rihs01(c.msgtype)
            conns[topic] = writer.add_connection(topic, c.msgtype, msgdef=c.msgdef.data,
                                                 rihs01=rihs01)
        for topic, t_ns, raw in messages:
            if topic in conns:
                writer.write(conns[topic], t_ns, raw)
        writer.close()
        (staging / dst.name).rename(dst)
        staging.rmdir()
    except Ros2Error:
        raise
    except OSError as exc:
        raise Ros2Error(f"{dst}: cannot write the recovered bag ({exc.strerror or exc})") from exc
    except Exception as exc:  # rosbags' WriterError
        raise Ros2Error(f"{dst}: cannot write the recovered bag ({type(exc).__name__}: "
                        f"{' '.join(str(exc).split())[:160]})") from exc
    return RecoveredBag(p, dst, scanned.status, len(messages), lost)
