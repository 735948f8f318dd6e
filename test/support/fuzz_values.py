"""Adversarial field values for any ROS message or service request (the message fuzzer's generator).

Plain: no rclpy node, only the message classes (`SLOT_TYPES`, rosidl_parser definitions). From a VALID
base message, `Mutator(base, seed).mutants(n)` returns n seeded mutants, each the base with one field
(sometimes two) set to an adversarial value of that field's type:

  float32/64  nan, +inf, -inf, 1e300, -1e300, 1e6, a negative value, 0
  integers    the width's min and max, -1 for signed types, 0
  bool        the other value
  string      '', 4 kB, an unknown name, unicode
  sequences   empty, oversized (10 000 elements more than the base), one too many, one too few;
              then the first element's fields, recursively
  fixed arrays  each element (a wrong length is not representable: counted as not sendable)
  builtin_interfaces/Time  2^31 - 1 s (far future), 0 (far past), negative seconds,
              nanosec >= 1e9 (malformed) on the base's seconds (a test re-stamping a mutant keeps those
              kinds relative: see `relative_stamp`)
  nested messages  recursively, field by field

A value rclpy cannot represent (a uint32 of -1, a float64[4] of 3 elements) raises in the field's
setter, which the generator turns on for its own assignments (`_check_fields`): such a mutant is
returned with `sendable = False` (a client-side error, never a node input).
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
from rosidl_parser.definition import (
    AbstractNestedType,
    AbstractSequence,
    Array,
    BasicType,
    BoundedString,
    NamespacedType,
    UnboundedString,
)

OVERSIZED = 10_000  # elements of an oversized array
LONG_STRING = "x" * 4096  # 4 kB
UNKNOWN_NAME = "fuzz_unknown_name"
UNICODE = "h\u00e4nd \u270b \U0001f916 \u63e1"
FAR_FUTURE_S = 2 ** 31 - 1  # the largest builtin_interfaces/Time.sec [s]

_INT_RANGES = {
    "int8": (-2 ** 7, 2 ** 7 - 1), "uint8": (0, 2 ** 8 - 1), "octet": (0, 2 ** 8 - 1), "char": (0, 2 ** 8 - 1),
    "int16": (-2 ** 15, 2 ** 15 - 1), "uint16": (0, 2 ** 16 - 1),
    "int32": (-2 ** 31, 2 ** 31 - 1), "uint32": (0, 2 ** 32 - 1),
    "int64": (-2 ** 63, 2 ** 63 - 1), "uint64": (0, 2 ** 64 - 1),
}
_FLOATS = ("float", "double", "long double")


@dataclass
class Mutant:
    """One generated input: `msg` (a message or service request), and per mutated field its path
    ('plan.approach.theta', 'poses[0].x', 'effort', 'header.stamp'), the kind of value ('nan',
    'oversized', 'future', ...) and the value set (for sequences: its length). sendable False: rclpy
    refused the value in the setter (not an input a node can ever receive)."""

    msg: object
    changes: list  # [(path, kind, value)]
    sendable: bool = True
    error: str = ""

    @property
    def paths(self) -> list[str]:
        return [p for p, _, _ in self.changes]

    @property
    def kinds(self) -> list[str]:
        return [k for _, k, _ in self.changes]

    def describe(self) -> str:
        return ", ".join(f"{p}={k}" for p, k, _ in self.changes)


RELATIVE_STAMP_KINDS = ("nanosec_overflow", "nanosec_1e9")


def relative_stamp(mutant, path: str, stamp) -> None:
    """Re-stamp the mutant's Time at `path` with `stamp` (sec, nanosec), keeping a malformed-nanosec
    mutation of that field (its seconds become stamp's)."""
    obj = mutant.msg
    for part in path.split("."):
        obj = getattr(obj, part)
    kinds = [k for p, k, _ in mutant.changes if p == path]
    if not kinds:
        obj.sec, obj.nanosec = stamp
    elif kinds[0] in RELATIVE_STAMP_KINDS:
        obj.sec = stamp[0]


def _class_of(namespaced: NamespacedType) -> type:
    import importlib

    return getattr(importlib.import_module(".".join(namespaced.namespaces)), namespaced.name)


def _is_time(slot) -> bool:
    return isinstance(slot, NamespacedType) and tuple(slot.namespaces) == ("builtin_interfaces", "msg") \
        and slot.name == "Time"


def _scalar_values(slot, base, rng: np.random.Generator) -> list[tuple[str, object]]:
    """(kind, value) candidates for one basic or string slot."""
    if isinstance(slot, (UnboundedString, BoundedString)):
        return [("empty_string", ""), ("4kB", LONG_STRING), ("unknown_name", UNKNOWN_NAME), ("unicode", UNICODE)]
    kind = slot.typename
    if kind == "boolean":
        return [("flipped", not base)]
    if kind in _FLOATS:
        negative = -abs(float(base)) if base else -float(rng.uniform(0.1, 10.0))
        return [("nan", float("nan")), ("inf", float("inf")), ("-inf", float("-inf")), ("huge", 1e300),
                ("-huge", -1e300), ("large", 1e6), ("negative", negative), ("zero", 0.0)]
    low, high = _INT_RANGES[kind]
    values = [("int_min", low), ("int_max", high), ("zero", 0)]
    values.append(("negative", -1))  # not representable in unsigned types: not sendable
    return values


def _time_values(base) -> list[tuple[str, tuple[int, int]]]:
    """Far future and past, negative seconds, and nanosec >= 1e9 (malformed) on the base's seconds."""
    return [("future", (FAR_FUTURE_S, 0)), ("past", (0, 0)), ("negative_sec", (-2 ** 31, 0)),
            ("nanosec_overflow", (base.sec, 2 ** 32 - 1)), ("nanosec_1e9", (base.sec, 1_000_000_000))]


class Mutator:
    """Seeded mutants of a valid base message (or service request).

    Args:
        base: the valid message; never modified.
        seed: numpy Generator seed (same seed, same base: the same mutants).
        skip: fields not to mutate: 'header' (and all inside it), 'data[' (its elements only).
    """

    def __init__(self, base, seed: int, skip: tuple[str, ...] = ()) -> None:
        self.base = base
        self.rng = np.random.default_rng(seed)
        self.skip = skip
        self.candidates = [c for c in self._candidates(base, "") if not any(
            c[0] == s or c[0].startswith(s if s.endswith("[") else s + ".") or c[0].startswith(s + "[")
            for s in skip)]

    # ---------------------------------------------------------------- what can be mutated
    def _candidates(self, msg, prefix: str) -> list[tuple[str, str, object]]:
        """(path, kind, value) for every field of msg, recursively."""
        out = []
        for name, slot in zip(msg.get_fields_and_field_types(), type(msg).SLOT_TYPES):
            path = f"{prefix}{name}"
            value = getattr(msg, name)
            out += self._slot_candidates(slot, value, path)
        return out

    def _slot_candidates(self, slot, value, path: str) -> list[tuple[str, str, object]]:
        if _is_time(slot):
            return [(path, kind, v) for kind, v in _time_values(value)]
        if isinstance(slot, NamespacedType):
            return self._candidates(value, path + ".")
        if isinstance(slot, AbstractNestedType):
            out = []
            element = slot.value_type
            n = len(value)
            if isinstance(slot, AbstractSequence):
                out.append((path, "empty_array", (0, element)))
                out.append((path, "oversized", (n + OVERSIZED, element)))
                out.append((path, "one_more", (n + 1, element)))
                if n > 0:
                    out.append((path, "one_less", (n - 1, element)))
            elif isinstance(slot, Array):
                out.append((path, "wrong_length", (n + 1, element)))  # not representable: not sendable
            if n > 0:
                indices = sorted({0, int(self.rng.integers(n))})
                for i in indices:
                    out += self._slot_candidates(element, value[i], f"{path}[{i}]")
            return out
        return [(path, kind, v) for kind, v in _scalar_values(slot, value, self.rng)]

    # ---------------------------------------------------------------- making mutants
    def mutants(self, n: int) -> list[Mutant]:
        """n mutants: every candidate once (seeded order), then random pairs of candidates."""
        order = list(self.rng.permutation(len(self.candidates)))
        out = []
        while len(out) < n:
            if order:
                picks = [self.candidates[order.pop()]]
            else:
                i, j = self.rng.choice(len(self.candidates), size=2, replace=False)
                picks = [self.candidates[i], self.candidates[j]]
                if _related(picks[0][0], picks[1][0]):  # one inside the other: keep one
                    picks = picks[:1]
            out.append(self.apply(picks))
        return out

    def apply(self, picks) -> Mutant:
        msg = copy.deepcopy(self.base)
        mutant = Mutant(msg, [])
        for path, kind, value in picks:
            try:
                _assign(msg, path, kind, value)
            except (AssertionError, TypeError, ValueError, OverflowError) as exc:
                mutant.sendable, mutant.error = False, f"{path}={kind}: {exc}"
            mutant.changes.append((path, kind, value))
        return mutant


def _related(a: str, b: str) -> bool:
    """True when field path a lies inside b or b inside a (or they are the same field)."""
    root_a, root_b = a.split("[")[0], b.split("[")[0]
    return root_a == root_b or root_a.startswith(root_b + ".") or root_b.startswith(root_a + ".")


def _split(path: str) -> list:
    """'poses[0].x' -> ['poses', 0, 'x']."""
    parts = []
    for piece in path.split("."):
        while "[" in piece:
            head, rest = piece.split("[", 1)
            if head:
                parts.append(head)
            index, piece = rest.split("]", 1)
            parts.append(int(index))
        if piece:
            parts.append(piece)
    return parts


def _set_checked(obj, name: str, value) -> None:
    """setattr with rclpy's field checks on (off by default: ROS_PYTHON_CHECK_FIELDS)."""
    saved = obj._check_fields
    obj._check_fields = True
    try:
        setattr(obj, name, value)
    finally:
        obj._check_fields = saved


def _resized(current, length: int, element_slot):
    """A sequence of `length` elements made from `current` (repeating its elements, else defaults)."""
    if hasattr(current, "typecode"):  # array.array of a basic type
        import array

        fill = current if len(current) else array.array(current.typecode, [0])
        return (fill * (length // len(fill) + 1))[:length]
    if isinstance(current, np.ndarray):
        return np.resize(current if len(current) else np.zeros(1, current.dtype), length)
    items = list(current)
    if not items:
        if isinstance(element_slot, NamespacedType):
            items = [_class_of(element_slot)()]
        elif isinstance(element_slot, BasicType) and element_slot.typename == "boolean":
            items = [False]
        elif isinstance(element_slot, BasicType):
            items = [0.0 if element_slot.typename in _FLOATS else 0]
        else:
            items = [""]
    return [items[i % len(items)] for i in range(length)]  # shared elements: serialized by value


def _assign(msg, path: str, kind: str, value) -> None:
    parts = _split(path)
    obj = msg
    for part in parts[:-1]:
        obj = obj[part] if isinstance(part, int) else getattr(obj, part)
    last = parts[-1]
    if isinstance(last, int):  # an element of an array: rebuild the array with it
        parent, name = _parent(msg, parts[:-1])
        seq = getattr(parent, name)
        if isinstance(seq, np.ndarray):
            seq = seq.copy()
            if seq.dtype.kind in "ui" and not np.iinfo(seq.dtype).min <= value <= np.iinfo(seq.dtype).max:
                raise ValueError(f"{value} does not fit {seq.dtype}")
            seq[last] = value
        elif hasattr(seq, "typecode"):
            import array

            seq = array.array(seq.typecode, seq)
            seq[last] = value
        else:
            seq = list(seq)
            if _is_time_obj(seq[last]) or hasattr(seq[last], "get_fields_and_field_types"):
                raise TypeError("element paths of message sequences go through their fields")
            seq[last] = value
        _set_checked(parent, name, seq)
        return
    current = getattr(obj, last)
    if _is_time_obj(current):
        sec, nanosec = value
        _set_checked(current, "sec", sec)
        _set_checked(current, "nanosec", nanosec)
        return
    if kind in ("empty_array", "oversized", "one_more", "one_less", "wrong_length"):
        _set_checked(obj, last, _resized(current, *value))
        return
    _set_checked(obj, last, value)


def _parent(msg, parts):
    obj = msg
    for part in parts[:-1]:
        obj = obj[part] if isinstance(part, int) else getattr(obj, part)
    return obj, parts[-1]


def _is_time_obj(obj) -> bool:
    return type(obj).__name__ == "Time" and type(obj).__module__.startswith("builtin_interfaces")
