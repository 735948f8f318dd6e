"""rosbag2-compatible MCAP bags without rosbag2: write, read with validation, recover.

Plain Python (no rclpy): :class:`BagWriter` (bag folder, chunked zstd MCAP, split by size, a full
disk ends it with what fit), :class:`BagReader` and :func:`open_checked` (validating reader, errors
name file and byte offset), :func:`recover` (after a killed recording or damage: keeps every intact
chunk), :class:`TopicFilter` (include/exclude patterns).
"""
from .mcapfile import BagError
from .metadata import BagMetadata, FileInfo, MetadataError, TopicInfo, qos_profile, read_metadata
from .reader import BagMessage, BagReader, open_checked
from .recover import RecoverError, RecoveryReport, recover
from .topics import TopicFilter
from .writer import BagWriter, RecordingStopped

__all__ = [
    "BagError", "BagMessage", "BagMetadata", "BagReader", "BagWriter", "FileInfo", "MetadataError",
    "RecordingStopped", "RecoverError", "RecoveryReport", "TopicFilter", "TopicInfo", "open_checked",
    "qos_profile", "read_metadata", "recover",
]
