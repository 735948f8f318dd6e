"""Read a bag (a rosbag2 MCAP bag folder, or one ``.mcap`` file) with full validation.

Messages come in file order (the recorder writes them in arrival order). Problems raise
:class:`~pbd_grasp.bag.mcapfile.BagError` (file + byte offset) or
:class:`~pbd_grasp.bag.metadata.MetadataError`.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import yaml
from mcap.records import Channel, Message, Schema

from pbd_grasp.infra import safefile
from pbd_grasp.vocabulary import S_PER_NS

from .mcapfile import BagError, check_regular, iter_records
from .metadata import (
    METADATA_FILE,
    BagMetadata,
    FileInfo,
    MetadataError,
    TopicInfo,
    read_metadata,
    span,
)


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: topic, CDR bytes, receive and publish times [ns since epoch]."""

    topic: str
    data: bytes
    log_time_ns: int
    publish_time_ns: int


def _topic_info(path: Path, offset: int, channel: Channel, schema: Schema | None) -> TopicInfo:
    try:
        qos = yaml.safe_load(channel.metadata.get("offered_qos_profiles", "") or "[]") or []
    except yaml.YAMLError as exc:
        raise BagError(path, offset, f"corrupted channel record of {channel.topic}: its QoS is not YAML ({exc})") \
            from None
    if not isinstance(qos, list) or not all(isinstance(q, dict) for q in qos):
        raise BagError(path, offset, f"corrupted channel record of {channel.topic}: its QoS is not a list of profiles")
    return TopicInfo(channel.topic, schema.name if schema else "", qos,
                     channel.metadata.get("topic_type_hash", ""), channel.message_encoding)


def iter_file_messages(path: Path, topics: dict[str, TopicInfo] | None = None) -> Iterator[BagMessage]:
    """Messages of one MCAP file in file order, validating every record.

    Args:
        path: the ``.mcap`` file.
        topics: if given, filled with the topics (from the channel records) as they appear.
    """
    schemas: dict[int, Schema] = {}
    channels: dict[int, str] = {}
    for offset, record in iter_records(path):
        if isinstance(record, Message):
            topic = channels.get(record.channel_id)
            if topic is None:
                raise BagError(path, offset, f"message on unknown channel id {record.channel_id}")
            yield BagMessage(topic, record.data, record.log_time, record.publish_time)
        elif isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel) and record.id not in channels:
            channels[record.id] = record.topic
            if topics is not None and record.topic not in topics:
                topics[record.topic] = _topic_info(path, offset, record, schemas.get(record.schema_id))


def scan_file(path: Path) -> tuple[dict[str, TopicInfo], dict[str, int], FileInfo]:
    """Read one MCAP file completely: its topics, per-topic counts, and :class:`FileInfo`."""
    topics: dict[str, TopicInfo] = {}
    counts: dict[str, int] = {}
    info = FileInfo(Path(path).name)
    end = 0
    for msg in iter_file_messages(Path(path), topics):
        counts[msg.topic] = counts.get(msg.topic, 0) + 1
        if info.message_count == 0:
            info.starting_time_ns = end = msg.log_time_ns
        info.starting_time_ns = min(info.starting_time_ns, msg.log_time_ns)
        end = max(end, msg.log_time_ns)
        info.message_count += 1
    info.duration_ns = end - info.starting_time_ns
    return topics, counts, info


def mcap_files(bag_dir: Path) -> list[Path]:
    """The ``.mcap`` files of a bag folder, in split order (``name_0``, ``name_1``, ... ``name_10``)."""
    def key(p: Path):
        tail = p.stem.rsplit("_", 1)[-1]
        return (int(tail) if tail.isdigit() else -1, p.name)
    return sorted(Path(bag_dir).glob("*.mcap"), key=key)


def _inside(bag_dir: Path, name: str) -> Path:
    """The file ``name`` of metadata.yaml, refused unless it is inside ``bag_dir`` (no ``..``, absolute
    path or link out of it: a bag read never opens another file of the user)."""
    try:
        return safefile.inside(bag_dir, name)
    except safefile.UnsafePathError as err:
        raise MetadataError(f"{bag_dir}/{METADATA_FILE} lists {name!r}: {err.reason}; a bag is read only "
                            "from inside its folder") from None


class BagReader:
    """A bag opened for reading.

    Args:
        path: a bag folder with ``metadata.yaml`` (rosbag2 layout) or a single ``.mcap`` file
            (then the file is scanned once to learn its topics).

    Attributes:
        metadata: :class:`BagMetadata` (topics with QoS and counts, files, start and duration [ns]).
        files: absolute paths of the storage files, in order.
    """

    def __init__(self, path: Path | str):
        self.path = Path(path)
        if self.path.exists() and not self.path.is_dir():
            topics, counts, info = scan_file(self.path)
            self.files = [self.path]
            self.metadata = BagMetadata(list(topics.values()), counts, [info],
                                        *span([info]))
            return
        if not self.path.is_dir():
            raise MetadataError(f"{self.path}: no such bag folder or .mcap file")
        if not (self.path / METADATA_FILE).is_file() and mcap_files(self.path):
            raise MetadataError(f"{self.path}: .mcap files but no {METADATA_FILE} (recording killed?); "
                                f"rebuild it with `pbd-grasp recover {self.path}`")
        self.metadata = read_metadata(self.path)
        self.files = [_inside(self.path, f.path) for f in self.metadata.files]
        missing = [str(f) for f in self.files if not f.exists()]
        if missing:
            raise MetadataError(f"{self.path}: metadata.yaml lists files that do not exist: {missing}")
        for f in self.files:
            check_regular(f)
        unlisted = sorted(set(mcap_files(self.path)) - set(self.files))
        if unlisted:
            raise MetadataError(
                f"{self.path}: {[p.name for p in unlisted]} not listed in metadata.yaml (recording "
                f"killed?); rebuild it with `pbd-grasp recover {self.path}`")

    @property
    def topics(self) -> dict[str, TopicInfo]:
        """Topic name -> :class:`TopicInfo`."""
        return {t.name: t for t in self.metadata.topics}

    def messages(self, topics: set[str] | None = None, start_ns: int | None = None) -> Iterator[BagMessage]:
        """Yield messages in file order, optionally only ``topics`` and log time >= ``start_ns``."""
        for path in self.files:
            for msg in iter_file_messages(path):
                if (topics is None or msg.topic in topics) and (start_ns is None or msg.log_time_ns >= start_ns):
                    yield msg

    def validate(self) -> dict[str, int]:
        """Read everything once (CRCs, decompression, structure); return per-topic counts.

        Raises:
            BagError: a file is truncated or damaged (names file and byte offset).
            MetadataError: the files hold other counts or another time span than ``metadata.yaml`` says.
        """
        counts: dict[str, int] = {}
        infos = []
        for path in self.files:
            _, file_counts, info = scan_file(path)
            infos.append(info)
            for topic, n in file_counts.items():
                counts[topic] = counts.get(topic, 0) + n
        expected = {t: n for t, n in self.metadata.topic_counts.items() if n}
        if counts != expected:
            raise MetadataError(f"{self.path}: messages per topic in the files {counts} differ from "
                                f"metadata.yaml {expected}; rebuild it with `pbd-grasp recover`")
        said = (self.metadata.starting_time_ns, self.metadata.duration_ns)
        if said != span(infos):
            raise MetadataError(
                f"{self.path}: metadata.yaml says the bag starts at {said[0]} ns and lasts {said[1] * S_PER_NS:.9g} s, "
                f"its files start at {span(infos)[0]} ns and last {span(infos)[1] * S_PER_NS:.9g} s; rebuild it with "
                "`pbd-grasp recover`")
        return counts


def open_checked(path: Path | str) -> BagReader:
    """The bag at ``path`` opened and read through once: what the player (and ``pbd-grasp replay``)
    does before it publishes anything.

    Raises:
        BagError: a file is not a regular file, or is truncated or damaged (names file and byte offset).
        MetadataError: no bag there, or ``metadata.yaml`` is missing, broken or disagrees with the files.
    """
    reader = BagReader(path)
    reader.validate()
    return reader
