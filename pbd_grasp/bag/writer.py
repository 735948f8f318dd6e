"""Write a rosbag2 bag folder: ``metadata.yaml`` + ``<name>_<i>.mcap`` files, split by size.

Each MCAP file has the ``ros2`` profile, one ``ros2msg`` schema per type carrying the full
definition (:mod:`.definitions`), one ``cdr`` channel per topic with rosbag2's channel metadata
(``offered_qos_profiles``, ``topic_type_hash``), zstd-compressed chunks, a complete summary and
chunk CRCs. A chunk is written when it is full or when :meth:`BagWriter.flush` is called (the recorder
does every ``flush_s``), so after a SIGKILL everything but the chunk being filled can be recovered
(:func:`pbd_grasp.bag.recover.recover`). When a write fails (a full disk), the bag is finished with
what fit: the file is cut after its last intact record and sealed with a summary in place
(:func:`pbd_grasp.bag.salvage.seal`), ``metadata.yaml`` is written into the room of a reserve file
kept in the folder while recording (:data:`RESERVE_FILE`), and :class:`RecordingStopped` says so.
"""
from __future__ import annotations

import errno
import os
from pathlib import Path

from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType, Writer

from .definitions import DefinitionNotFound, full_definition, type_hash
from .metadata import BagMetadata, FileInfo, TopicInfo, span, write_metadata
from .reader import scan_file
from .salvage import seal

LIBRARY = "pbd_grasp.bag"
COMPRESSION = {"zstd": CompressionType.ZSTD, "none": CompressionType.NONE}
RESERVE_FILE = ".pbd_grasp_reserve"  # space held while recording, freed to finish the bag on a full disk
RESERVE_BYTES = 256 * 1024  # the summary and metadata.yaml of a bag of ~100 topics fit in it [bytes]


class RecordingStopped(OSError):
    """Writing failed (a full disk): the bag was finished with what fit, ``messages`` of them."""

    def __init__(self, message: str, messages: int):
        super().__init__(message)
        self.messages = messages


class _File:
    """One open MCAP file of the bag and its bookkeeping."""

    def __init__(self, path: Path, chunk_size: int, compression: CompressionType):
        self.path = path
        self.stream = open(path, "xb")
        self.mcap = Writer(self.stream, chunk_size=chunk_size, compression=compression)
        self.mcap.start(profile="ros2", library=LIBRARY)
        self.schemas: dict[str, int] = {}
        self.channels: dict[str, int] = {}
        self.info = FileInfo(path.name)
        self.counts: dict[str, int] = {}
        self.end_ns = 0

    def add_topic(self, topic: TopicInfo, definition: str) -> None:
        if topic.type not in self.schemas:
            self.schemas[topic.type] = self.mcap.register_schema(
                topic.type, SchemaEncoding.ROS2, definition.encode())
        self.channels[topic.name] = self.mcap.register_channel(
            topic.name, MessageEncoding.CDR, self.schemas[topic.type],
            {"offered_qos_profiles": topic.qos_yaml(), "topic_type_hash": topic.type_description_hash},
        )

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int, seq: int) -> None:
        self.mcap.add_message(self.channels[topic], log_time_ns, data, publish_time_ns, seq)
        self.stream.flush()
        info = self.info
        if info.message_count == 0:
            info.starting_time_ns = self.end_ns = log_time_ns
        info.starting_time_ns = min(info.starting_time_ns, log_time_ns)
        self.end_ns = max(self.end_ns, log_time_ns)
        info.message_count += 1
        info.duration_ns = self.end_ns - info.starting_time_ns
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def flush(self) -> None:
        self.mcap.flush()

    def close(self) -> None:
        self.mcap.finish()
        self.stream.close()

    def abandon(self) -> None:
        """Close the file without finishing it (after a failed write): the buffered data's flush
        fails again and is dropped, the descriptor is closed once. (Closing the descriptor behind
        the file object's back closed it a second time when the object was collected: by then its
        number could belong to another file of the process.)"""
        try:
            self.stream.close()
        except OSError:
            pass


class BagWriter:
    """Context manager writing one bag folder; ``close()`` (or leaving ``with``) finishes it.

    Example::

        with BagWriter('out/demo') as bag:
            bag.add_topic(TopicInfo('/hand/joint_states', 'sensor_msgs/msg/JointState', [qos_profile()]))
            bag.write('/hand/joint_states', cdr_bytes, log_time_ns)

    Args:
        path: bag folder to create (must not exist yet, as with ``ros2 bag record -o``).
        max_bag_size: split to a new file once the current one reaches this size [bytes];
            0 = never split. Files exceed it by at most one chunk.
        chunk_size: uncompressed size at which a chunk is compressed and written [bytes]; also the
            most data a SIGKILL can lose.
        compression: 'zstd' or 'none' (chunk compression).
    """

    def __init__(self, path: Path | str, *, max_bag_size: int = 0, chunk_size: int = 1 << 20,
                 compression: str = "zstd"):
        self.path = Path(path)
        if self.path.exists():
            raise FileExistsError(f"bag output {self.path} already exists; choose another -o")
        if compression not in COMPRESSION:
            raise ValueError(f"compression must be one of {sorted(COMPRESSION)}, not {compression!r}")
        if max_bag_size < 0 or chunk_size <= 0:
            raise ValueError(f"need max_bag_size >= 0 and chunk_size > 0 [bytes], got "
                             f"{max_bag_size}, {chunk_size}")
        self.path.mkdir(parents=True)
        _reserve(self.path / RESERVE_FILE)
        self.max_bag_size = max_bag_size
        self._chunk_size, self._compression = chunk_size, COMPRESSION[compression]
        self.topics: dict[str, TopicInfo] = {}
        self._definitions: dict[str, str] = {}
        self.counts: dict[str, int] = {}
        self._done: list[FileInfo] = []
        self._file_counts: list[dict[str, int]] = []  # per finished file: topic -> messages
        self._file: _File | None = None
        self._guarded(self._open_file)

    def _open_file(self) -> None:
        index = len(self._done)
        self._file = f = _File(self.path / f"{self.path.name}_{index}.mcap", self._chunk_size, self._compression)
        for topic in self.topics.values():
            f.add_topic(topic, self._definitions[topic.type])

    def _guarded(self, action, *args) -> None:
        """Run ``action``; if it fails to write (OSError), finish the bag with what fit and raise
        :class:`RecordingStopped`."""
        try:
            action(*args)
        except OSError as exc:
            raise self._stop(exc) from None

    def _stop(self, exc: OSError) -> RecordingStopped:
        f, self._file = self._file, None
        reason = f"{exc.strerror or exc}" + (f" writing {f.path}" if f is not None else "")
        (self.path / RESERVE_FILE).unlink(missing_ok=True)
        try:
            if f is not None:
                f.abandon()
                seal(f.path)
                _, counts, info = scan_file(f.path)
                self._done.append(info)
                f.counts = counts
            self.counts = {topic: 0 for topic in self.topics}
            for done in self._file_counts + ([f.counts] if f is not None else []):
                for topic, n in done.items():
                    self.counts[topic] = self.counts.get(topic, 0) + n
            self._write_metadata()
        except (OSError, ValueError) as again:
            return RecordingStopped(f"{self.path}: recording stopped: {reason}; finishing the bag failed too "
                                    f"({again}): free some space, then `pbd-grasp recover {self.path}`", 0)
        total = sum(self.counts.values())
        return RecordingStopped(f"{self.path}: recording stopped: {reason}; the bag holds the {total} messages "
                                "that fit (metadata.yaml written)", total)

    def add_topic(self, topic: TopicInfo) -> list[str]:
        """Declare a topic before writing to it; its definition is looked up once per type.

        A missing ``type_description_hash`` is taken from the installed interface files.
        Returns warnings (e.g. the definition is not installed: the schema is then empty and
        readers need the type installed locally). Re-adding a known topic does nothing.
        """
        if topic.name in self.topics:
            return []
        warnings = []
        if topic.type not in self._definitions:
            try:
                self._definitions[topic.type] = full_definition(topic.type)
            except (DefinitionNotFound, ValueError) as exc:
                self._definitions[topic.type] = ""
                warnings.append(f"{topic.name}: recording without a message definition: {exc}")
        if not topic.type_description_hash:
            topic.type_description_hash = type_hash(topic.type)
        self.topics[topic.name] = topic
        self.counts[topic.name] = 0
        self._guarded(self._current().add_topic, topic, self._definitions[topic.type])
        return warnings

    @property
    def closed(self) -> bool:
        """True once the bag is finished (closed, or stopped by a failed write)."""
        return self._file is None

    def _current(self) -> _File:
        if self._file is None:
            raise ValueError(f"bag {self.path} is closed")
        return self._file

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        """Append one serialized (CDR) message; times are integer nanoseconds since the epoch.

        Raises:
            KeyError: the topic was not declared with :meth:`add_topic`.
            RecordingStopped: the write failed (disk full); the bag is finished with what fit.
        """
        if topic not in self.topics:
            raise KeyError(f"topic {topic!r} was not added to bag {self.path}")
        f = self._current()
        self._guarded(f.write, topic, data, log_time_ns,
                      log_time_ns if publish_time_ns is None else publish_time_ns, self.counts[topic])
        self.counts[topic] += 1
        if self.max_bag_size and f.stream.tell() >= self.max_bag_size:
            self.split()

    def flush(self) -> None:
        """Write the chunk in progress now (a SIGKILL then loses nothing written before this call)."""
        if self._file is not None:
            self._guarded(self._file.flush)

    def split(self) -> None:
        """Finish the current file, update ``metadata.yaml``, continue in a new file."""
        self._guarded(self._split)

    def _split(self) -> None:
        self._finish_file()
        self._open_file()

    def _finish_file(self) -> None:
        """Close the current file, count it among the finished ones and rewrite ``metadata.yaml``."""
        f = self._current()
        f.close()
        self._file = None
        self._done.append(f.info)
        self._file_counts.append(f.counts)
        self._write_metadata()

    def _write_metadata(self) -> None:
        start, duration = span(self._done)
        write_metadata(self.path, BagMetadata(list(self.topics.values()), dict(self.counts),
                                              self._done, start, duration))

    def close(self) -> None:
        """Finish the last file and write the final ``metadata.yaml``. Idempotent.

        Raises:
            RecordingStopped: finishing failed (disk full); the bag is finished with what fit.
        """
        if self._file is None:
            return
        self._guarded(self._close)

    def _close(self) -> None:
        self._finish_file()
        (self.path / RESERVE_FILE).unlink(missing_ok=True)

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _reserve(path: Path) -> None:
    """Hold :data:`RESERVE_BYTES` of disk space in ``path`` (OSError when the disk has not even that)."""
    try:
        with open(path, "xb") as f:
            try:
                os.posix_fallocate(f.fileno(), 0, RESERVE_BYTES)
            except OSError as exc:
                if exc.errno not in (errno.EOPNOTSUPP, errno.EINVAL):  # else: no fallocate on this file system
                    raise
                f.write(bytes(RESERVE_BYTES))
                f.flush()
    except OSError as exc:
        path.unlink(missing_ok=True)
        raise OSError(exc.errno, f"no room to record in {path.parent} ({exc.strerror})") from None
