"""Validating, position-aware reading of one MCAP file, record by record.

Every problem is raised as :class:`BagError` naming the file and the byte offset of the record
that is truncated or corrupted, so users can tell a killed recording (truncated tail) from damage.
Checks: the file is a regular file; magic at both ends and nothing after them; record lengths
against the file size; record syntax (an opcode the MCAP spec reserves is damage); chunk CRCs,
decompression, chunk time ranges and message indexes against the chunk's messages; the
data-section CRC; the summary against what the data section held (statistics, chunk indexes) and
its CRC. :func:`read_record` parses one top-level record, :func:`iter_records` a whole file.
"""
from __future__ import annotations

import stat
import struct
import zlib
from collections import Counter
from io import BytesIO
from pathlib import Path
from typing import BinaryIO, Iterator

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Message,
    MessageIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.stream_reader import get_chunk_data_stream
from zstandard import ZstdError

MAGIC = b"\x89MCAP0\r\n"
_RECORDS = {
    Opcode.HEADER: Header, Opcode.FOOTER: Footer, Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel,
    Opcode.CHUNK: Chunk, Opcode.MESSAGE_INDEX: MessageIndex, Opcode.CHUNK_INDEX: ChunkIndex,
    Opcode.ATTACHMENT: Attachment, Opcode.ATTACHMENT_INDEX: AttachmentIndex,
    Opcode.STATISTICS: Statistics, Opcode.METADATA: Metadata, Opcode.METADATA_INDEX: MetadataIndex,
    Opcode.SUMMARY_OFFSET: SummaryOffset, Opcode.DATA_END: DataEnd,
}
_CHUNK_RECORDS = {Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel, Opcode.MESSAGE: Message}
_PARSE_ERRORS = (McapError, struct.error, UnicodeDecodeError, ValueError, ZstdError, MemoryError,
                 OverflowError, KeyError, IndexError)
PRIVATE_OPCODES = 0x80  # opcodes from here on are private records a reader skips; below, unknown = damage


class BagError(Exception):
    """A bag file that cannot be read: ``path``, byte ``offset`` of the bad record, ``reason``."""

    def __init__(self, path: Path | str, offset: int, reason: str):
        self.path, self.offset, self.reason = Path(path), int(offset), reason
        super().__init__(f"{self.path}: {reason} (at byte {self.offset})")


def _record_name(opcode: int) -> str:
    try:
        return Opcode(opcode).name.lower()
    except ValueError:
        return f"unknown record (opcode 0x{opcode:02x})"


def check_regular(path: Path) -> int:
    """The size [bytes] of ``path``; BagError unless it is a regular file (a FIFO would block)."""
    try:
        mode = path.stat()
    except OSError as exc:
        raise BagError(path, 0, f"cannot open: {exc.strerror or exc}") from None
    if not stat.S_ISREG(mode.st_mode):
        kind = "a directory" if stat.S_ISDIR(mode.st_mode) else "a FIFO" if stat.S_ISFIFO(mode.st_mode) else \
            "not a regular file"
        raise BagError(path, 0, f"{kind}, not an MCAP file")
    return mode.st_size


def _chunk_records(chunk: Chunk) -> list[tuple[int, McapRecord]]:
    """(offset in the uncompressed chunk data, record) of every record of a chunk, CRC checked."""
    stream, length = get_chunk_data_stream(chunk, validate_crc=True)
    records = []
    while stream.count < length:
        position = stream.count
        opcode, size = stream.read1(), stream.read8()
        if size > length - stream.count:
            raise McapError(f"chunk record at {position} runs past the chunk's end")
        record_type = _CHUNK_RECORDS.get(opcode)
        if record_type is None:
            stream.read(size)
            continue
        body = ReadDataStream(BytesIO(stream.read(size)))
        records.append((position, record_type.read(body, size) if record_type is Message else record_type.read(body)))
    messages = [r.log_time for _, r in records if isinstance(r, Message)]
    if messages and (min(messages), max(messages)) != (chunk.message_start_time, chunk.message_end_time):
        raise McapError("chunk start/end time differ from its messages' log times")
    return records


def read_record(f: BinaryIO, path: Path, offset: int, size: int):
    """Parse the top-level record at byte ``offset`` of the open file ``f`` of ``size`` bytes.

    Returns ``(opcode, length, record or None for a private record, records of a chunk with their
    offsets in it, raw head + body)``. Raises BagError (truncated, corrupted, unknown opcode).
    """
    f.seek(offset)
    head = f.read(9)
    if len(head) < 9:
        raise BagError(path, offset, f"file is truncated: it ends at byte {size} without a "
                       "footer (recording killed? try `pbd-grasp recover`)")
    opcode, length = struct.unpack("<BQ", head)
    name = _record_name(opcode)
    if length > size - offset - 9:
        raise BagError(path, offset, f"file is truncated: the {name} record needs {length} "
                       f"bytes but the file ends at byte {size} (try `pbd-grasp recover`)")
    record_type = _RECORDS.get(opcode)
    if record_type is None and opcode < PRIVATE_OPCODES:
        raise BagError(path, offset, f"corrupted: {name}")
    body = f.read(length) if record_type is not None or length < 1 << 26 else b""
    if record_type is None:
        return opcode, length, None, [], head + body
    try:
        record = record_type.read(ReadDataStream(BytesIO(body)))
        inner = _chunk_records(record) if record_type is Chunk else []
    except _PARSE_ERRORS as exc:
        raise BagError(path, offset, f"corrupted {name} record ({type(exc).__name__}: {exc})") from None
    return opcode, length, record, inner, head + body


class _Check:
    """What the data section held, to check the message indexes and the summary against it."""

    def __init__(self, path: Path):
        self.path = path
        self.chunks: list[tuple[int, int, int, int]] = []  # (offset, length, start, end time [ns])
        self.messages: Counter = Counter()  # channel id -> messages
        self.last_chunk: list[tuple[int, McapRecord]] = []
        self.summary_start = 0

    def chunk(self, offset: int, length: int, chunk: Chunk, inner) -> None:
        self.chunks.append((offset, length, chunk.message_start_time, chunk.message_end_time))
        self.last_chunk = inner
        self.messages.update(r.channel_id for _, r in inner if isinstance(r, Message))

    def message_index(self, offset: int, index: MessageIndex) -> None:
        expected = sorted((r.log_time, position) for position, r in self.last_chunk
                          if isinstance(r, Message) and r.channel_id == index.channel_id)
        if sorted(index.records) != expected:
            raise BagError(self.path, offset, f"corrupted message index of channel {index.channel_id}: "
                           "it does not match the chunk before it")

    def statistics(self, offset: int, stats: Statistics) -> None:
        counted = {k: v for k, v in stats.channel_message_counts.items() if v}
        if (stats.message_count, stats.chunk_count, counted) != (
                sum(self.messages.values()), len(self.chunks), dict(self.messages)):
            raise BagError(self.path, offset, f"corrupted summary: its statistics count {stats.message_count} "
                           f"messages in {stats.chunk_count} chunks, the file holds {sum(self.messages.values())} "
                           f"in {len(self.chunks)} (a record was damaged)")

    def chunk_indexes(self, offset: int, indexes: list[ChunkIndex]) -> None:
        listed = sorted((i.chunk_start_offset, i.chunk_length, i.message_start_time, i.message_end_time)
                        for i in indexes)
        if listed != self.chunks:
            raise BagError(self.path, offset, "corrupted summary: its chunk indexes do not match the chunks")

    def footer(self, f: BinaryIO, offset: int, footer: Footer) -> None:
        if footer.summary_start not in (0, self.summary_start):
            raise BagError(self.path, offset, "corrupted footer: wrong summary start")
        if not summary_crc_ok(f, offset, footer):
            raise BagError(self.path, footer.summary_start, "summary section CRC mismatch (file damaged)")


def summary_crc_ok(f: BinaryIO, footer_offset: int, footer: Footer) -> bool:
    """True if the summary section's CRC (from its start through the footer's fields) matches, or is 0."""
    if not footer.summary_crc:
        return True
    f.seek(footer.summary_start)
    crc = zlib.crc32(f.read(max(0, footer_offset - footer.summary_start)))
    crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, footer.summary_start, footer.summary_offset_start), crc)
    return crc == footer.summary_crc


def iter_records(path: Path | str) -> Iterator[tuple[int, McapRecord]]:
    """Yield ``(byte offset, record)`` for every record of the file, chunks opened.

    Records inside a chunk (schemas, channels, messages) carry the chunk's offset; a chunk is
    checked completely before any of its records is yielded, so a consumer that stops at the first
    :class:`BagError` has seen only intact chunks. The summary section is read and checked too.

    Raises:
        BagError: the file is not MCAP, is truncated, or a record is corrupted.
    """
    path = Path(path)
    size = check_regular(path)
    check = _Check(path)
    chunk_indexes: list[ChunkIndex] = []
    with open(path, "rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            raise BagError(path, 0, "not an MCAP file (bad magic)")
        crc = zlib.crc32(MAGIC)
        offset, in_data = len(MAGIC), True
        while True:
            opcode, length, record, inner, raw = read_record(f, path, offset, size)
            if offset == len(MAGIC) and opcode != Opcode.HEADER:
                raise BagError(path, offset, "corrupted: the file does not begin with a header record")
            if in_data and opcode != Opcode.DATA_END:
                crc = zlib.crc32(raw, crc)
            if isinstance(record, Chunk):
                check.chunk(offset, length + 9, record, inner)
            elif isinstance(record, MessageIndex):
                check.message_index(offset, record)
            elif isinstance(record, DataEnd):
                in_data, check.summary_start = False, offset + length + 9
                if record.data_section_crc not in (0, crc):
                    raise BagError(path, offset, "data section CRC mismatch (file damaged)")
            elif isinstance(record, Statistics):
                check.statistics(offset, record)
            elif isinstance(record, ChunkIndex):
                chunk_indexes.append(record)
            elif isinstance(record, Footer):
                if chunk_indexes or check.chunks and record.summary_start:
                    check.chunk_indexes(offset, chunk_indexes)
                check.footer(f, offset, record)
                f.seek(offset + length + 9)
                if f.read(len(MAGIC)) != MAGIC:
                    raise BagError(path, offset + length + 9, "bad or missing magic after the footer")
                if f.tell() != size:
                    raise BagError(path, f.tell(), f"{size - f.tell()} bytes after the end magic (file damaged)")
                return
            if isinstance(record, Chunk):
                yield from ((offset, r) for _, r in inner)
            elif record is not None:
                yield offset, record
            offset += length + 9
