"""Opening ROS 2 bags (rosbags 0.11, pinned): the only module that reads them.

A bag is a rosbag2 folder (``metadata.yaml`` + storage files, MCAP or SQLite) or a bare
``.mcap`` file written by ROS 2 (profile ``ros2``, CDR messages). `bag_info(path)` lists
topics, types, counts and rates; `read_topics(path, topics)` decodes the messages of the
named topics. Every rosbags error becomes a one-line `Ros2Error` naming the bag.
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


def _open(path: Path):
    from rosbags.rosbag2 import Reader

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
    pass over the messages without decoding them)."""
    p = Path(path)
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
    from climb.ros2.msgdefs import typestore

    p = Path(path)
    wanted = set(topics)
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


def read_string_topic(path: str | Path, topic: str) -> str | None:
    """The last std_msgs/msg/String on `topic` (e.g. /robot_description), None if absent."""
    info = bag_info(path, times=False)
    ts = info.topics.get(topic)
    if ts is None or ts.msgtype != "std_msgs/msg/String":
        return None
    msgs = read_topics(path, [topic]).get(topic) or []
    return msgs[-1][1].data if msgs else None
