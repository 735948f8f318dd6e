"""Plain CDR bytes (little endian, as rmw_fastrtps writes them) and templates of the 1 kHz lane's
messages, in plain Python.

rclpy converts every message between Python and C field by field. Measured here (one process, one
reader, median of 2,000 with the message already queued): taking a sensor_msgs/JointState costs 64 us,
its serialized bytes 8.5 us; publishing it 36 us, its bytes 20 us (TactileArray 79/11 and 48/25 us,
HandCommand 89/12 and 58/30 us). The lane sends five such messages per 1 ms tick, so hand_sim,
hybrid_controller and the loop benchmark publish and take the bytes of these templates instead.

A `Template` is the serialized form of one message whose strings and sequence lengths are fixed (the
joint names, the pad names, one plan_id); only its slots (stamps, ticks, fixed-length float64 arrays)
change. `pack` fills them, `unpack` reads them from bytes of the same layout and returns None for any
other (another frame_id, other names, other lengths, foreign bytes): the caller then decodes the
message with rclpy, so a message of any layout is handled, only more slowly. The tests compare these
bytes with rclpy's serialize_message, and what `unpack` reads with what rclpy decodes.

Encoding: encapsulation 00 01 00 00 (CDR_LE), then each primitive aligned to its size counted from
the first byte after the encapsulation.
"""
from __future__ import annotations

import struct
from collections import namedtuple
from typing import Sequence

ENCAPSULATION = b"\x00\x01\x00\x00"  # CDR_LE
_HEAD = len(ENCAPSULATION)
MAX_TRAILING = 8  # bytes after the last field that a serializer may leave (alignment of its buffer)


class Writer:
    """Bytes with CDR alignment counted from `offset` (the position of the first byte)."""

    def __init__(self, offset: int = 0) -> None:
        self.offset = offset
        self.parts: list[bytes] = []
        self.padding: list[tuple[int, int]] = []  # [start, end) of each alignment gap

    def align(self, size: int) -> None:
        pad = -self.offset % size
        if pad:
            self.padding.append((self.offset, self.offset + pad))
            self.raw(b"\x00" * pad)

    def raw(self, data: bytes) -> None:
        self.parts.append(data)
        self.offset += len(data)

    def u32(self, value: int, fmt: str = "<I") -> None:
        self.align(4)
        self.raw(struct.pack(fmt, value))

    def string(self, text: str) -> None:
        data = text.encode() + b"\x00"
        self.u32(len(data))
        self.raw(data)

    def strings(self, texts: Sequence[str]) -> None:
        self.u32(len(texts))
        for text in texts:
            self.string(text)

    def bytes(self) -> bytes:
        return b"".join(self.parts)


class Template:
    """One fixed message layout with variable slots (see the module docstring).

    Build it with `slot` calls between the fixed parts written through `writer`, then `freeze`.
    """

    def __init__(self) -> None:
        self.writer = Writer(0)
        self._slots: list[tuple[int, struct.Struct]] = []
        self.data = b""
        self._fixed: tuple[tuple[int, int], ...] = ()

    def slot(self, fmt: str, alignment: int) -> None:
        """A variable part of struct format `fmt` (little endian), aligned to `alignment` bytes."""
        self.writer.align(alignment)
        fields = struct.Struct("<" + fmt)
        self._slots.append((_HEAD + self.writer.offset, fields))
        self.writer.raw(b"\x00" * fields.size)

    def freeze(self) -> Template:
        """Done: the bytes and the fixed ranges (neither slot nor alignment gap) are computed."""
        self.data = ENCAPSULATION + self.writer.bytes()
        gaps = sorted([(offset, offset + fields.size) for offset, fields in self._slots]
                      + [(_HEAD + a, _HEAD + b) for a, b in self.writer.padding])
        fixed, start = [], 0
        for a, b in gaps:
            if a > start:
                fixed.append((start, a))
            start = b
        if start < len(self.data):
            fixed.append((start, len(self.data)))
        self._fixed = tuple(fixed)
        return self

    def pack(self, *values: Sequence) -> bytes:
        """The message's bytes with slot i holding values[i] (a sequence for its struct format)."""
        buf = bytearray(self.data)
        for (offset, fields), value in zip(self._slots, values):
            fields.pack_into(buf, offset, *value)
        return bytes(buf)

    def unpack(self, data: bytes) -> list[tuple] | None:
        """The slots' values of `data`, or None when `data` is not of this layout. The bytes of
        alignment gaps and up to MAX_TRAILING bytes after the message are ignored (rclpy's
        serializer leaves them uninitialized)."""
        if not 0 <= len(data) - len(self.data) <= MAX_TRAILING:
            return None
        for start, end in self._fixed:
            if data[start:end] != self.data[start:end]:
                return None
        return [fields.unpack_from(data, offset) for offset, fields in self._slots]


def _header(t: Template) -> None:
    """std_msgs/Header with an empty frame_id: the stamp (sec int32, nanosec uint32) is a slot."""
    t.slot("iI", 4)
    t.writer.string("")


def joint_state(names: Sequence[str]) -> Template:
    """sensor_msgs/JointState: slots stamp (sec, nanosec), position (len(names) floats [rad]);
    velocity and effort empty."""
    t = Template()
    _header(t)
    t.writer.strings(names)
    t.writer.u32(len(names))
    t.slot(f"{len(names)}d", 8)
    t.writer.u32(0)
    t.writer.u32(0)
    return t.freeze()


def tactile(pads: Sequence[str]) -> Template:
    """pbd_grasp_msgs/TactileArray: slots stamp (sec, nanosec), (tick,), normal_force (len(pads) [N])."""
    t = Template()
    _header(t)
    t.slot("Q", 8)
    t.writer.strings(pads)
    t.writer.u32(len(pads))
    t.slot(f"{len(pads)}d", 8)
    return t.freeze()


def clock() -> Template:
    """rosgraph_msgs/Clock: slot clock (sec, nanosec)."""
    t = Template()
    t.slot("iI", 4)
    return t.freeze()


def hand_command(plan_id: str, joint_names: Sequence[str]) -> Template:
    """pbd_grasp_msgs/HandCommand of one plan: slots stamp (sec, nanosec), (tick,), effort
    (len(joint_names) [N m])."""
    t = Template()
    _header(t)
    t.slot("Q", 8)
    t.writer.string(plan_id)
    t.writer.strings(joint_names)
    t.writer.u32(len(joint_names))
    t.slot(f"{len(joint_names)}d", 8)
    return t.freeze()


# What CommandCodec.unpack gives: the HandCommand fields the lane reads (joint_names a tuple).
LaneCommand = namedtuple("LaneCommand", "plan_id tick joint_names effort")
_PLAN_ID_AT = _HEAD + 24  # the plan_id's length field: after stamp, empty frame_id, tick
_U32 = struct.Struct("<I")


class CommandCodec:
    """HandCommand templates for `joint_names`, one per plan_id (the last `keep` kept)."""

    def __init__(self, joint_names: Sequence[str], keep: int = 8) -> None:
        self.joint_names = tuple(joint_names)
        self._keep = keep
        self._templates: dict[str, Template] = {}

    def template(self, plan_id: str) -> Template:
        t = self._templates.get(plan_id)
        if t is None:
            if len(self._templates) >= self._keep:
                self._templates.pop(next(iter(self._templates)))
            t = self._templates[plan_id] = hand_command(plan_id, self.joint_names)
        return t

    def unpack(self, data: bytes) -> LaneCommand | None:
        """The command in `data`, or None when it is not of the templates' layout."""
        if len(data) < _PLAN_ID_AT + 4:
            return None
        (length,) = _U32.unpack_from(data, _PLAN_ID_AT)
        raw_id = data[_PLAN_ID_AT + 4:_PLAN_ID_AT + 3 + length]
        try:
            plan_id = raw_id.decode()
        except UnicodeDecodeError:
            return None
        if not 0 < length <= len(data) or "\x00" in plan_id:
            return None
        fields = self.template(plan_id).unpack(data)
        if fields is None:
            return None
        _stamp, (tick,), effort = fields
        return LaneCommand(plan_id, tick, self.joint_names, effort)
