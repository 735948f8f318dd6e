"""Recover a bag whose recording was killed (SIGKILL, power loss, a full disk) or whose files are damaged.

Every ``.mcap`` file of the folder is checked; a file that is not intact is rewritten from all of
its intact chunks (a damaged chunk is skipped, its byte range reported; :class:`.salvage.Salvage`)
with a complete summary, and the original is kept as ``<file>.damaged``. A file with nothing
intact in it is moved aside the same way. Then ``metadata.yaml`` is rebuilt from the files. This is
what ``mcap recover`` + ``ros2 bag reindex`` do for rosbag2. Nothing is written unless the disk has
room for it (the space a rewrite needs is checked first; a write that fails is undone).
"""
from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Channel, Message, Schema
from mcap.writer import CompressionType, Writer

from pbd_grasp.infra import safefile

from .mcapfile import BagError, check_regular
from .metadata import METADATA_FILE, BagMetadata, TopicInfo, span, write_metadata
from .reader import mcap_files, scan_file
from .salvage import Salvage
from .writer import LIBRARY, RESERVE_FILE

SPACE_MARGIN = 1 << 20  # free space a rewrite needs beyond the size of the damaged file [bytes]


class RecoverError(Exception):
    """Recovery refused or failed; nothing in the bag folder was changed for the better or worse."""


@dataclass
class RecoveryReport:
    """What :func:`recover` did: per rewritten file what was wrong and what was skipped, and the totals."""

    damaged: dict[str, str] = field(default_factory=dict)
    skipped: dict[str, list[str]] = field(default_factory=dict)
    topic_counts: dict[str, int] = field(default_factory=dict)

    @property
    def message_count(self) -> int:
        """Messages in the recovered bag [-]."""
        return sum(self.topic_counts.values())


def _rewrite(src: Path, dst: Path) -> Salvage:
    """Copy every intact record of ``src`` into a new, finished ``dst``; returns what was skipped."""
    salvage = Salvage(src)
    with open(dst, "xb") as out:
        writer = Writer(out, compression=CompressionType.ZSTD)
        writer.start(profile="ros2", library=LIBRARY)
        schema_ids: dict[int, int] = {0: 0}
        channel_ids: dict[int, int] = {}
        for _, record in salvage:
            if isinstance(record, Schema) and record.id not in schema_ids:
                schema_ids[record.id] = writer.register_schema(record.name, record.encoding, record.data)
            elif isinstance(record, Channel) and record.id not in channel_ids:
                channel_ids[record.id] = writer.register_channel(
                    record.topic, record.message_encoding, schema_ids.get(record.schema_id, 0), record.metadata)
            elif isinstance(record, Message) and record.channel_id in channel_ids:
                writer.add_message(channel_ids[record.channel_id], record.log_time, record.data,
                                   record.publish_time, record.sequence)
        writer.finish()
    return salvage


def _repair(path: Path, error: BagError, report: RecoveryReport) -> bool:
    """Rewrite the damaged ``path`` (original kept as .damaged); False if nothing in it was intact."""
    free = shutil.disk_usage(path.parent).free
    needed = path.stat().st_size + SPACE_MARGIN
    if free < needed:
        raise RecoverError(f"{path}: damaged ({error.reason}, at byte {error.offset}), and rewriting it needs "
                           f"{needed} bytes free on its disk, which has {free}: free some space or copy the bag "
                           "elsewhere, then recover again (nothing was changed)")
    fixed = path.with_name(path.name + ".recovering")
    fixed.unlink(missing_ok=True)
    try:
        salvage = _rewrite(path, fixed)
    except OSError as exc:
        fixed.unlink(missing_ok=True)
        raise RecoverError(f"{path}: could not write the repaired copy ({exc.strerror or exc}); nothing was "
                           "changed") from None
    report.damaged[path.name] = str(error)
    report.skipped[path.name] = [str(d) for d in salvage.damaged]
    if salvage.orphans:
        report.skipped[path.name].append(f"{salvage.orphans} messages of channels defined only in damaged bytes")
    path.rename(path.with_name(path.name + ".damaged"))
    kept = bool(scan_file(fixed)[2].message_count)
    if kept:
        fixed.rename(path)
    else:
        fixed.unlink()
        report.skipped[path.name].append("nothing intact: the file was moved aside")
    return kept


def recover(bag_dir: Path | str) -> RecoveryReport:
    """Make ``bag_dir`` a valid bag again and rebuild its ``metadata.yaml``.

    Raises:
        RecoverError: not a bag folder, no .mcap files, one is not a regular file, nothing in the
            files is intact, or the disk has no room for the repair (the message says which).
    """
    bag_dir = Path(bag_dir)
    if not bag_dir.is_dir():
        raise RecoverError(f"{bag_dir}: no such bag folder")
    files = mcap_files(bag_dir)
    if not files:
        raise RecoverError(f"{bag_dir}: no .mcap files to recover")
    meta = bag_dir / METADATA_FILE
    if meta.exists() and not meta.is_file():
        raise RecoverError(f"{meta}: not a regular file; remove it, then recover again")
    for path in files:
        try:
            safefile.inside(bag_dir, path.name)  # a link to a file outside the bag is not the bag's
            check_regular(path)
        except safefile.UnsafePathError as err:
            raise RecoverError(f"{err}: remove it, then recover again (nothing was changed)") from None
        except BagError as err:
            raise RecoverError(f"{err}: remove or rename it, then recover again (nothing was changed)") from None
    (bag_dir / RESERVE_FILE).unlink(missing_ok=True)  # a killed recorder's reserve: room for the repair
    report = RecoveryReport()
    topics: dict[str, TopicInfo] = {}
    infos = []
    for path in files:
        try:
            scan = scan_file(path)
        except BagError as err:
            if not _repair(path, err, report):
                continue
            scan = scan_file(path)
        file_topics, counts, info = scan
        for name, topic in file_topics.items():
            topics.setdefault(name, topic)
        for name, n in counts.items():
            report.topic_counts[name] = report.topic_counts.get(name, 0) + n
        infos.append(info)
    if not infos:
        raise RecoverError(f"{bag_dir}: nothing intact in {[p.name for p in files]} (moved aside as .damaged)")
    try:
        write_metadata(bag_dir, BagMetadata(list(topics.values()), dict(report.topic_counts), infos, *span(infos)))
    except OSError as exc:
        raise RecoverError(f"{meta}: could not write it ({exc.strerror or exc})") from None
    return report
