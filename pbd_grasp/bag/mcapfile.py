"""Validating, position-aware reading of one MCAP file, record by record.

Every problem is raised as :class:`BagError` naming the file and the byte offset of the record
that is truncated or corrupted, so users can tell a killed recording (truncated tail) from damage.
Checks: magic at both ends, record lengths against the file size, record syntax, chunk CRCs and
decompression, the data-section CRC.
"""
from __future__ import annotations

import struct
import zlib
from io import BytesIO
from pathlib import Path
from typing import Iterator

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
from mcap.stream_reader import breakup_chunk
from zstandard import ZstdError

MAGIC = b"\x89MCAP0\r\n"
_RECORDS = {
    Opcode.HEADER: Header, Opcode.FOOTER: Footer, Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel,
    Opcode.CHUNK: Chunk, Opcode.MESSAGE_INDEX: MessageIndex, Opcode.CHUNK_INDEX: ChunkIndex,
    Opcode.ATTACHMENT: Attachment, Opcode.ATTACHMENT_INDEX: AttachmentIndex,
    Opcode.STATISTICS: Statistics, Opcode.METADATA: Metadata, Opcode.METADATA_INDEX: MetadataIndex,
    Opcode.SUMMARY_OFFSET: SummaryOffset, Opcode.DATA_END: DataEnd,
}
_PARSE_ERRORS = (McapError, struct.error, UnicodeDecodeError, ValueError, ZstdError, MemoryError)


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


def iter_records(path: Path | str) -> Iterator[tuple[int, McapRecord]]:
    """Yield ``(byte offset, record)`` for every record of the file, chunks opened.

    Records inside a chunk (schemas, channels, messages) carry the chunk's offset; a chunk is
    checked completely before any of its records is yielded, so a consumer that stops at the first
    :class:`BagError` has seen only intact chunks. The summary section is read and checked too.

    Raises:
        BagError: the file is not MCAP, is truncated, or a record is corrupted.
    """
    path = Path(path)
    size = path.stat().st_size
    with open(path, "rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            raise BagError(path, 0, "not an MCAP file (bad magic)")
        crc = zlib.crc32(MAGIC)
        in_data = True
        while True:
            offset = f.tell()
            head = f.read(9)
            if len(head) < 9:
                raise BagError(path, offset, f"file is truncated: it ends at byte {size} without a "
                               "footer (recording killed? try `pbd-grasp recover`)")
            opcode, length = struct.unpack("<BQ", head)
            name = _record_name(opcode)
            if length > size - offset - 9:
                raise BagError(path, offset, f"file is truncated: the {name} record needs {length} "
                               f"bytes but the file ends at byte {size} (try `pbd-grasp recover`)")
            body = f.read(length)
            if in_data and opcode != Opcode.DATA_END:
                crc = zlib.crc32(body, zlib.crc32(head, crc))
            record_type = _RECORDS.get(opcode)
            if record_type is None:
                continue
            try:
                stream = ReadDataStream(BytesIO(body))
                record = (record_type.read(stream, length) if record_type is Message
                          else record_type.read(stream))
                inner = breakup_chunk(record, validate_crc=True) if record_type is Chunk else [record]
            except _PARSE_ERRORS as exc:
                raise BagError(path, offset, f"corrupted {name} record ({type(exc).__name__}: {exc})") from None
            if isinstance(record, DataEnd):
                in_data = False
                if record.data_section_crc not in (0, crc):
                    raise BagError(path, offset, "data section CRC mismatch (file damaged)")
            for item in inner:
                yield offset, item
            if isinstance(record, Footer):
                if f.read(len(MAGIC)) != MAGIC:
                    raise BagError(path, f.tell(), "bad or missing magic after the footer")
                return
