"""Deterministic, non-default values for any ROS message or service type (round-trip tests)."""
from __future__ import annotations

import importlib

from rosidl_parser.definition import (
    AbstractNestedType,
    AbstractSequence,
    Array,
    BasicType,
    BoundedString,
    NamespacedType,
    UnboundedString,
)


def interface_types(package: str = "pbd_grasp_msgs") -> tuple[list[type], list[type]]:
    """All message classes and service classes of an interface package."""
    msgs = importlib.import_module(f"{package}.msg")
    srvs = importlib.import_module(f"{package}.srv")
    messages = [getattr(msgs, n) for n in dir(msgs) if n[0].isupper() and hasattr(getattr(msgs, n), "SLOT_TYPES")]
    services = [getattr(srvs, n) for n in dir(srvs) if n[0].isupper() and hasattr(getattr(srvs, n), "Request")]
    return messages, services


def _class_of(namespaced: NamespacedType) -> type:
    module = importlib.import_module(".".join(namespaced.namespaces))
    return getattr(module, namespaced.name)


def _value(slot, seed: int):
    if isinstance(slot, (UnboundedString, BoundedString)):
        return f"v{seed}"
    if isinstance(slot, BasicType):
        kind = slot.typename
        if kind == "boolean":
            return seed % 2 == 1
        if kind in ("float", "double"):
            return seed + 0.25
        if kind in ("octet", "char", "uint8"):
            return seed % 200 + 1
        if kind.startswith("int"):
            return -(seed % 100) - 1
        return seed % 60000 + 1
    if isinstance(slot, NamespacedType):
        return filled(_class_of(slot), seed)
    if isinstance(slot, Array):
        return [_value(slot.value_type, seed + i) for i in range(slot.size)]
    if isinstance(slot, AbstractSequence):
        return [_value(slot.value_type, seed + i) for i in range(2)]
    raise TypeError(f"unsupported slot type {slot!r}")


def filled(cls: type, seed: int = 1):
    """An instance of message class `cls` with every field set to a value derived from `seed`."""
    message = cls()
    for index, (name, slot) in enumerate(zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES)):
        value = _value(slot, seed + 7 * index)
        if isinstance(slot, AbstractNestedType) and isinstance(slot.value_type, BasicType):
            current = getattr(message, name)
            if hasattr(current, "dtype"):  # numpy-backed arrays keep their dtype
                import numpy as np

                value = np.array(value, dtype=current.dtype)
        setattr(message, name, value)
    return message


def equal(a, b) -> bool:
    """Field-wise equality that treats numpy arrays and lists alike."""
    if hasattr(a, "get_fields_and_field_types"):
        return type(a) is type(b) and all(
            equal(getattr(a, f), getattr(b, f)) for f in a.get_fields_and_field_types()
        )
    if hasattr(a, "tolist"):
        a = a.tolist()
    if hasattr(b, "tolist"):
        b = b.tolist()
    if isinstance(a, (list, tuple)) or isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(equal(x, y) for x, y in zip(a, b))
    return a == b
