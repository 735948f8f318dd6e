"""The rosbag2 bag-folder description ``metadata.yaml`` (format version 9, as ROS 2 Jazzy writes it).

QoS profiles are plain dicts in the version-9 layout (lower-case policy names, durations as
``{sec, nsec}``), e.g. ``{'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
'durability': 'volatile', ...}``; see :func:`qos_profile`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import yaml

from pbd_grasp.infra import safefile
from pbd_grasp.vocabulary import NS_PER_S

METADATA_FILE = "metadata.yaml"
VERSION = 9


class MetadataError(ValueError):
    """A ``metadata.yaml`` that is missing or cannot be understood."""


def _duration(ns: int) -> dict:
    sec, nsec = divmod(int(ns), NS_PER_S)
    return {"sec": sec, "nsec": nsec}


def qos_profile(
    reliability: str = "reliable",
    durability: str = "volatile",
    history: str = "unknown",
    depth: int = 0,
    deadline_ns: int = 2**63 - 1,
    lifespan_ns: int = 2**63 - 1,
    liveliness: str = "automatic",
    liveliness_lease_duration_ns: int = 2**63 - 1,
) -> dict:
    """One offered QoS profile as metadata.yaml v9 stores it.

    Args:
        reliability: 'reliable' | 'best_effort' | 'system_default' | 'unknown'.
        durability: 'volatile' | 'transient_local' | 'system_default' | 'unknown'.
        history: 'keep_last' | 'keep_all' | 'unknown' (publishers' history is not discoverable).
        depth: history depth [messages], 0 when unknown.
        deadline_ns, lifespan_ns, liveliness_lease_duration_ns: [ns], INT64_MAX = infinite.
        liveliness: 'automatic' | 'manual_by_topic' | 'system_default' | 'unknown'.
    """
    return {
        "history": history,
        "depth": int(depth),
        "reliability": reliability,
        "durability": durability,
        "deadline": _duration(deadline_ns),
        "lifespan": _duration(lifespan_ns),
        "liveliness": liveliness,
        "liveliness_lease_duration": _duration(liveliness_lease_duration_ns),
        "avoid_ros_namespace_conventions": False,
    }


@dataclass
class TopicInfo:
    """One recorded topic: name, type ``pkg/msg/Type``, offered QoS profiles, RIHS01 hash."""

    name: str
    type: str
    offered_qos_profiles: list[dict] = field(default_factory=list)
    type_description_hash: str = ""
    serialization_format: str = "cdr"

    def qos_yaml(self) -> str:
        """The profiles as the YAML string rosbag2 stores in MCAP channel metadata."""
        return yaml.safe_dump(self.offered_qos_profiles, sort_keys=False).strip()


@dataclass
class FileInfo:
    """One storage file of the bag: relative path, first log time [ns], duration [ns], count."""

    path: str
    starting_time_ns: int = 0
    duration_ns: int = 0
    message_count: int = 0


@dataclass
class BagMetadata:
    """Everything ``metadata.yaml`` says: topics, per-topic counts, files, overall span [ns]."""

    topics: list[TopicInfo]
    topic_counts: dict[str, int]
    files: list[FileInfo]
    starting_time_ns: int = 0
    duration_ns: int = 0
    storage_identifier: str = "mcap"
    ros_distro: str = "jazzy"

    @property
    def message_count(self) -> int:
        """Total number of messages [-]."""
        return sum(self.topic_counts.values())


def span(files: list[FileInfo]) -> tuple[int, int]:
    """(starting time [ns], duration [ns]) covering every non-empty file."""
    used = [f for f in files if f.message_count]
    if not used:
        return 0, 0
    start = min(f.starting_time_ns for f in used)
    end = max(f.starting_time_ns + f.duration_ns for f in used)
    return start, end - start


def write_metadata(bag_dir: Path, meta: BagMetadata) -> None:
    """Write ``bag_dir/metadata.yaml`` atomically (temp file + rename)."""
    info = {
        "version": VERSION,
        "storage_identifier": meta.storage_identifier,
        "duration": {"nanoseconds": meta.duration_ns},
        "starting_time": {"nanoseconds_since_epoch": meta.starting_time_ns},
        "message_count": meta.message_count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.type,
                    "serialization_format": t.serialization_format,
                    "offered_qos_profiles": t.offered_qos_profiles,
                    "type_description_hash": t.type_description_hash,
                },
                "message_count": meta.topic_counts.get(t.name, 0),
            }
            for t in meta.topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f.path for f in meta.files],
        "files": [
            {
                "path": f.path,
                "starting_time": {"nanoseconds_since_epoch": f.starting_time_ns},
                "duration": {"nanoseconds": f.duration_ns},
                "message_count": f.message_count,
            }
            for f in meta.files
        ],
        "custom_data": None,
        "ros_distro": meta.ros_distro,
    }
    # a fresh temp file renamed over metadata.yaml: never written through a link planted in the folder
    safefile.write(Path(bag_dir) / METADATA_FILE, yaml.safe_dump({"rosbag2_bagfile_information": info},
                                                                 sort_keys=False), root=bag_dir)


def read_metadata(bag_dir: Path) -> BagMetadata:
    """Parse ``bag_dir/metadata.yaml``.

    Raises:
        MetadataError: missing file, not YAML, or not a rosbag2 description.
    """
    path = Path(bag_dir) / METADATA_FILE
    if not path.exists():
        raise MetadataError(f"{path}: no such file (not a bag folder, or the recording was killed)")
    if not path.is_file():
        raise MetadataError(f"{path}: not a regular file")
    try:
        info = yaml.safe_load(path.read_text())["rosbag2_bagfile_information"]
        topics, counts = [], {}
        for entry in info["topics_with_message_count"] or []:
            tm = entry["topic_metadata"]
            qos = tm.get("offered_qos_profiles") or []
            if isinstance(qos, str):  # versions <= 8 store a YAML string
                qos = yaml.safe_load(qos) or []
            topics.append(
                TopicInfo(tm["name"], tm["type"], qos, tm.get("type_description_hash", ""),
                          tm.get("serialization_format", "cdr"))
            )
            counts[tm["name"]] = int(entry["message_count"])
        files = [
            FileInfo(f["path"], int(f["starting_time"]["nanoseconds_since_epoch"]),
                     int(f["duration"]["nanoseconds"]), int(f["message_count"]))
            for f in info.get("files") or []
        ] or [FileInfo(p) for p in info["relative_file_paths"]]
        return BagMetadata(
            topics, counts, files,
            int(info["starting_time"]["nanoseconds_since_epoch"]),
            int(info["duration"]["nanoseconds"]),
            info.get("storage_identifier", ""),
            info.get("ros_distro", ""),
        )
    except (yaml.YAMLError, KeyError, TypeError, ValueError, AttributeError) as exc:
        raise MetadataError(f"{path}: not a rosbag2 metadata file ({type(exc).__name__}: {exc})") from None
