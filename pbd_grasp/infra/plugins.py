"""Plug-ins by name: the entry points of a group (importlib.metadata), the way pluginlib finds
ros2_control's controllers. A package declares its plug-ins in its pyproject.toml (or setup.py), e.g.

    [project.entry-points."pbd_grasp.control_laws"]
    my_law = "my_control_law:MyLaw"

Standard library only.
"""
from __future__ import annotations

from importlib.metadata import EntryPoint, entry_points


class PluginNotFound(ValueError):
    """The plug-in is not installed, or its entry point fails to import (a start-time error: exit 2)."""


def installed(group: str) -> dict[str, EntryPoint]:
    """Name -> entry point of every installed plug-in of `group`, sorted by name (the first of a
    repeated name)."""
    found: dict[str, EntryPoint] = {}
    for point in entry_points(group=group):
        found.setdefault(point.name, point)
    return dict(sorted(found.items()))


def load(group: str, name: str, kind: str, required: tuple[str, ...] = ()) -> type:
    """The object of plug-in `name` of `group` (a `kind`, e.g. 'control law'), checked to have the
    attributes `required`; PluginNotFound naming the installed ones if it is not installed, its entry
    point fails to import or it lacks one of them."""
    points = installed(group)
    listing = ", ".join(points) or "none"
    if name not in points:
        raise PluginNotFound(f"no {kind} {name!r} is installed; installed: {listing}")
    try:
        obj = points[name].load()
    except Exception as exc:  # noqa: BLE001 - any import error of a user's package is reported by name
        raise PluginNotFound(f"{kind} {name!r} ({points[name].value}) fails to import: "
                             f"{type(exc).__name__}: {exc}; installed: {listing}") from exc
    missing = [a for a in required if not hasattr(obj, a)]
    if missing:
        raise PluginNotFound(f"{kind} {name!r} ({points[name].value}) lacks {missing}; installed: {listing}")
    return obj


def describe(group: str, kind: str, required: tuple[str, ...] = ()) -> dict[str, tuple[bool, str]]:
    """Name -> (loads, its DESCRIPTION or why it does not load) of every installed plug-in of `group`."""
    out = {}
    for name in installed(group):
        try:
            out[name] = (True, str(load(group, name, kind, required).DESCRIPTION))
        except PluginNotFound as exc:
            out[name] = (False, str(exc))
    return out


def argument(group: str, kind: str, required: tuple[str, ...] = ()):
    """An argparse `type=` that accepts the name of a plug-in of `group` that loads (else argparse's
    exit 2 with the reason and the installed ones)."""
    import argparse

    def parse(text: str) -> str:
        try:
            load(group, text, kind, required)
        except PluginNotFound as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        return text
    parse.__name__ = kind.replace(" ", "_")
    return parse
