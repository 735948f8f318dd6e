"""What can still be read from a damaged MCAP file: every intact chunk, and the damaged byte ranges.

:class:`Salvage` walks the file record by record like :func:`~pbd_grasp.bag.mcapfile.iter_records`,
but at a truncated or corrupted record it does not stop: it notes the damaged range and resumes at
the next chunk that parses with a valid CRC (a byte search for the chunk opcode). Schemas and
channels defined only in a damaged chunk are taken from the file's summary when that is intact.
:func:`seal` finishes, in place, a file whose writing stopped (a full disk): it cuts the file after
its last intact record and appends a summary, so it needs only a few kilobytes of space.
"""
from __future__ import annotations

import os
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    McapRecord,
    Message,
    MessageIndex,
    Schema,
    Statistics,
)

from .mcapfile import MAGIC, BagError, check_regular, read_record, summary_crc_ok

SEARCH_BLOCK = 1 << 20  # bytes read at a time when searching for the next chunk


@dataclass
class Damage:
    """Bytes [start, end) of a file that could not be read, and why."""

    start: int
    end: int
    reason: str

    def __str__(self) -> str:
        return f"bytes {self.start}-{self.end} ({self.end - self.start} bytes): {self.reason}"


@dataclass
class Salvage:
    """Iterate to get ``(offset, record)`` of the intact records (schemas, channels, messages, chunks
    as their records); ``damaged`` and ``orphans`` (messages of channels defined nowhere intact)
    are complete once the iteration has ended."""

    path: Path
    damaged: list[Damage] = field(default_factory=list)
    orphans: int = 0

    def __iter__(self) -> Iterator[tuple[int, McapRecord]]:
        size = check_regular(self.path)
        channels: set[int] = set()
        with open(self.path, "rb") as f:
            summary = _summary_definitions(f, self.path, size)
            offset = len(MAGIC)
            if f.read(len(MAGIC)) != MAGIC:
                offset = self._resume(f, 0, size, "not an MCAP file (bad magic)")
            while offset < size:
                try:
                    opcode, length, record, inner, _ = read_record(f, self.path, offset, size)
                except BagError as err:
                    offset = self._resume(f, offset, size, err.reason)
                    continue
                if opcode in (Opcode.DATA_END, Opcode.FOOTER):
                    return
                if record is None:  # readers skip private records; a writer of bags writes none
                    self.damaged.append(Damage(offset, offset + length + 9, f"skipped a record of private opcode "
                                               f"0x{opcode:02x} (a damaged opcode?)"))
                for _, item in inner or ([(0, record)] if record is not None else []):
                    if isinstance(item, Channel):
                        channels.add(item.id)
                    elif isinstance(item, Message) and item.channel_id not in channels:
                        if item.channel_id not in summary:
                            self.orphans += 1
                            continue
                        schema, channel = summary.pop(item.channel_id)
                        channels.add(channel.id)
                        if schema is not None:
                            yield offset, schema
                        yield offset, channel
                    yield offset, item
                offset += length + 9

    def _resume(self, f, start: int, size: int, reason: str) -> int:
        """Note the damage from `start`; the offset of the next intact chunk (or `size`)."""
        position = start + 1
        while position < size:
            f.seek(position)
            block = f.read(SEARCH_BLOCK + 9)
            hit = block.find(bytes([Opcode.CHUNK]))
            while hit != -1 and hit + 9 <= len(block):
                candidate = position + hit
                length = struct.unpack_from("<Q", block, hit + 1)[0]
                if 40 <= length <= size - candidate - 9:
                    try:
                        read_record(f, self.path, candidate, size)
                    except BagError:
                        pass
                    else:
                        self.damaged.append(Damage(start, candidate, reason))
                        return candidate
                hit = block.find(bytes([Opcode.CHUNK]), hit + 1)
            position += SEARCH_BLOCK
        self.damaged.append(Damage(start, size, reason))
        return size


def _summary_definitions(f, path: Path, size: int) -> dict[int, tuple[Schema | None, Channel]]:
    """Channel id -> (schema, channel) from the summary section, {} when it is not intact."""
    try:
        opcode, _, footer, _, _ = read_record(f, path, size - len(MAGIC) - 29, size)
        if opcode != Opcode.FOOTER or not footer.summary_start or not footer.summary_crc \
                or not summary_crc_ok(f, size - len(MAGIC) - 29, footer):
            return {}
        schemas, channels, offset = {}, {}, footer.summary_start
        while offset < size - len(MAGIC) - 29:
            _, length, record, _, _ = read_record(f, path, offset, size)
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            offset += length + 9
    except BagError:
        return {}
    finally:
        f.seek(0)
    return {cid: (schemas.get(c.schema_id), c) for cid, c in channels.items()}


def seal(path: Path | str) -> int:
    """Cut ``path`` after its last intact chunk and append that chunk's message indexes, DataEnd, a
    summary (schemas, channels, statistics, chunk indexes) and the footer, in place; returns the
    messages it holds [-].

    For a file whose writer stopped midway (disk full): it needs only the space of the summary.
    """
    path = Path(path)
    size = check_regular(path)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    indexes: list[ChunkIndex] = []
    stats = Statistics(attachment_count=0, channel_count=0, channel_message_counts={}, chunk_count=0,
                       message_count=0, message_end_time=0, message_start_time=0, metadata_count=0, schema_count=0)
    offset, end, last = len(MAGIC), len(MAGIC), []
    with open(path, "rb") as f:
        try:
            while True:
                opcode, length, record, inner, _ = read_record(f, path, offset, size)
                if opcode in (Opcode.DATA_END, Opcode.FOOTER):
                    break
                if isinstance(record, Chunk):
                    indexes.append(ChunkIndex(
                        chunk_length=length + 9, chunk_start_offset=offset, compression=record.compression,
                        compressed_size=len(record.data), message_end_time=record.message_end_time,
                        message_index_length=0, message_index_offsets={},
                        message_start_time=record.message_start_time, uncompressed_size=record.uncompressed_size))
                    last, end = inner, offset + length + 9
                elif isinstance(record, MessageIndex) and indexes:
                    indexes[-1].message_index_offsets[record.channel_id] = offset
                for _, item in inner or [(0, record)]:
                    if isinstance(item, Schema):
                        schemas.setdefault(item.id, item)
                    elif isinstance(item, Channel):
                        channels.setdefault(item.id, item)
                    elif isinstance(item, Message):
                        _count(stats, item)
                offset += length + 9
                if not isinstance(record, Chunk | MessageIndex):
                    end = offset
        except BagError:
            pass
    stats.schema_count, stats.channel_count, stats.chunk_count = len(schemas), len(channels), len(indexes)
    out = RecordBuilder()
    if indexes:  # the last chunk's message indexes, written anew (they may be cut)
        indexes[-1].message_index_offsets = {}
        for channel_id, entries in sorted(_message_index(last).items()):
            indexes[-1].message_index_offsets[channel_id] = end + out.count
            MessageIndex(channel_id, entries).write(out)
    for index in indexes:
        offsets = sorted(index.message_index_offsets.values())
        if offsets:  # from the first index record to the DataEnd or the next chunk
            following = [i.chunk_start_offset for i in indexes if i.chunk_start_offset > index.chunk_start_offset]
            index.message_index_length = (following[0] if following else end + out.count) - offsets[0]
    DataEnd(0).write(out)
    summary_start = end + out.count
    summary = RecordBuilder()
    for record in (*schemas.values(), *channels.values(), stats, *indexes):
        record.write(summary)
    data = summary.end()
    crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, 0), zlib.crc32(data))
    head = out.end()
    tail = RecordBuilder()
    Footer(summary_start, 0, crc).write(tail)
    with open(path, "r+b") as f:
        f.truncate(end)
        f.seek(end)
        f.write(head + data + tail.end() + MAGIC)
        f.flush()
        os.fsync(f.fileno())
    return stats.message_count


def _message_index(records) -> dict[int, list[tuple[int, int]]]:
    """Channel id -> [(log time [ns], offset in the chunk)] of a chunk's (offset, record) list."""
    entries: dict[int, list[tuple[int, int]]] = {}
    for position, record in records:
        if isinstance(record, Message):
            entries.setdefault(record.channel_id, []).append((record.log_time, position))
    return entries


def _count(stats: Statistics, message: Message) -> None:
    if stats.message_count == 0 or message.log_time < stats.message_start_time:
        stats.message_start_time = message.log_time
    stats.message_end_time = max(stats.message_end_time, message.log_time)
    stats.message_count += 1
    stats.channel_message_counts[message.channel_id] = stats.channel_message_counts.get(message.channel_id, 0) + 1
