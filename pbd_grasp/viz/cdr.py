"""CDR bytes of a visualization_msgs/msg/MarkerArray (ROS 2 Jazzy definition), in plain Python.

rclpy needs ~1.9 ms here to convert and serialize a MarkerArray of 70 markers (its Python-to-C
conversion walks every field of every Marker, textures and meshes included); hand_sim publishes
markers beside its 1 kHz lane, so it publishes these bytes instead (rclpy's Publisher.publish takes
serialized messages). Encoding: plain CDR, little endian (encapsulation 00 01 00 00), each primitive
aligned to its size from the first byte after the encapsulation header. Per marker only the stamp,
pose, scale, colour, points and text change from message to message; the bytes around them are
cached per (ns, id, type, action, alignment) and per text. The tests decode these bytes with rclpy
and with mcap_ros2 (an independent decoder) and compare field by field.
"""
from __future__ import annotations

import struct
from functools import lru_cache

import numpy as np

from pbd_grasp.infra.cdr import ENCAPSULATION, Writer
from pbd_grasp.viz.markers import FRAME, MarkerSpec
from pbd_grasp.vocabulary import NS_PER_S

_STAMP = struct.Struct("<iI")
_BODY = struct.Struct("<10d4f")  # pose (7), scale (3) [float64], colour (4) [float32]
_U32 = struct.Struct("<I")
# lifetime (0 s), frame_locked (false), padding to the points' length field
_LIFETIME = b"\x00" * 9 + b"\x00" * 3


@lru_cache(maxsize=4096)
def _head(frame: str, ns: str, marker_id: int, kind: int, action: int, offset8: int) -> bytes:
    """frame_id .. action of a Marker whose frame_id starts at offset8 (mod 8), padded so that
    the pose that follows starts 8-aligned."""
    w = Writer(offset8)
    w.string(frame)
    w.string(ns)
    w.u32(marker_id, "<i")
    w.u32(kind, "<i")
    w.u32(action, "<i")
    w.align(8)
    return w.bytes()


@lru_cache(maxsize=1024)
def _tail(text: str) -> bytes:
    """texture_resource .. mesh_use_embedded_materials, starting 4-aligned (texture, uv coordinates,
    mesh all empty)."""
    w = Writer(4)
    w.string("")  # texture_resource
    w.u32(0, "<i")  # texture.header.stamp
    w.u32(0)
    w.string("")  # texture.header.frame_id
    w.string("")  # texture.format
    w.u32(0)  # texture.data
    w.u32(0)  # uv_coordinates
    w.string(text)
    w.string("")  # mesh_resource
    w.string("")  # mesh_file.filename
    w.u32(0)  # mesh_file.data
    w.raw(b"\x00")  # mesh_use_embedded_materials
    return w.bytes()


def encode_marker_array(markers: list[MarkerSpec], frame: str = FRAME) -> bytes:
    """The serialized MarkerArray (what rclpy.serialization.serialize_message would give) of
    `markers`, every one in frame `frame`."""
    parts = [ENCAPSULATION, _U32.pack(len(markers))]
    offset = 4  # from the first byte after the encapsulation header
    for m in markers:
        pad = -offset % 4
        if pad:
            parts.append(b"\x00" * pad)
            offset += pad
        parts.append(_STAMP.pack(*divmod(int(m.stamp_ns), NS_PER_S)))
        head = _head(frame, m.ns, int(m.id), int(m.type), int(m.action), (offset + 8) % 8)
        parts.append(head)
        parts.append(_BODY.pack(*m.pose, *m.scale, *m.rgba))
        parts.append(_LIFETIME)
        offset += 8 + len(head) + _BODY.size + len(_LIFETIME)
        points = b"" if m.points is None else np.ascontiguousarray(m.points, dtype="<f8").tobytes()
        parts.append(_U32.pack(len(points) // 24))
        parts.append(points)
        parts.append(_U32.pack(0))  # colors
        tail = _tail(m.text)
        parts.append(tail)
        offset += 8 + len(points) + len(tail)
    return b"".join(parts)
