"""Control laws by name: the entry points of group `pbd_grasp.control_laws` (pbd_grasp.infra.plugins),
the way pluginlib finds ros2_control's controllers. pbd_grasp declares `hybrid` (the default) and
`position` in setup.py; a user's package declares its own in its pyproject.toml:

    [project.entry-points."pbd_grasp.control_laws"]
    my_law = "my_control_law:MyLaw"

A law's identity (`identity`) is its name and a hash of its parameter values; it is '' for the
default law with its default values, so the job keys of databases learned before laws had names stay.
"""
from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from typing import Any

from pbd_grasp.control.law import ControlLaw
from pbd_grasp.infra import plugins
from pbd_grasp.infra.plugins import PluginNotFound as LawNotFound
from pbd_grasp.parameters import Parameter

GROUP = "pbd_grasp.control_laws"
DEFAULT_LAW = "hybrid"
KIND = "control law"
REQUIRED = ("PARAMETERS", "DESCRIPTION", "configure", "reset", "update")

__all__ = ["DEFAULT_LAW", "GROUP", "LawNotFound", "checked", "defaults", "identity", "installed", "law_class",
           "make", "parameters"]


def installed() -> dict[str, Any]:
    """Name -> entry point of every installed control law."""
    return plugins.installed(GROUP)


def law_class(name: str) -> type:
    """The class of control law `name`; LawNotFound (a ValueError) naming the installed ones if it is
    not installed, fails to import or lacks part of the interface (pbd_grasp.control.law)."""
    return plugins.load(GROUP, name, KIND, REQUIRED)


def descriptions() -> dict[str, tuple[bool, str]]:
    """Name -> (loads, one-line description or why it does not load) of every installed law."""
    return plugins.describe(GROUP, KIND, REQUIRED)


def parameters(name: str) -> tuple[Parameter, ...]:
    """The parameters of law `name`."""
    return tuple(law_class(name).PARAMETERS)


def defaults(name: str) -> dict[str, Any]:
    """Every parameter of law `name` at its default."""
    return {p.name: p.default for p in parameters(name)}


def make(name: str, values: Mapping[str, Any] | None = None) -> ControlLaw:
    """Law `name` built and configured with `values` over its defaults (`checked`)."""
    law = law_class(name)()
    law.configure(checked(name, values or {}))
    return law


def checked(name: str, values: Mapping[str, Any]) -> dict[str, Any]:
    """`values` over law `name`'s defaults, each checked against its Parameter and then together by
    the law's optional `check` (ValueError naming a bad or unknown one)."""
    params = {p.name: p for p in parameters(name)}
    unknown = sorted(set(values) - set(params))
    if unknown:
        raise ValueError(f"control law {name!r} has no parameter(s) {unknown}; known: {sorted(params)}")
    out = {p: params[p].default for p in params}
    out.update({k: params[k].check(v) for k, v in values.items()})
    across = getattr(law_class(name), "check", None)
    if across is not None:
        across(out)
    return out


def identity(name: str, values: Mapping[str, Any]) -> str:
    """'' for the default law at its defaults, else 'name:hash' of its checked values (12 hex digits)."""
    full = checked(name, values)
    if name == DEFAULT_LAW and full == defaults(name):
        return ""
    text = json.dumps(full, sort_keys=True).encode()
    return f"{name}:{hashlib.sha256(text).hexdigest()[:12]}"


def add_law_argument(parser, what: str) -> None:
    """`--law NAME` (default the default law) on a verb's parser; `what` says where the law runs. A law
    not installed or failing to import ends the command with exit 2 naming the installed ones."""
    parser.add_argument("--law", type=plugins.argument(GROUP, KIND, REQUIRED), default=DEFAULT_LAW, metavar="NAME",
                        help=f"control law of {what} (default {DEFAULT_LAW}; `pbd-grasp laws` lists the installed "
                             f"ones, entry points of group {GROUP})")


def law_overlay(law: str, external, params: dict) -> dict:
    """`params` ({node: {name: value}}, the command's parameter overlay) with hybrid_controller's law set
    to `--law` when it is not the default; ValueError when hybrid_controller is `external` (not started
    by the command: its law is set where it runs)."""
    if law == DEFAULT_LAW:
        return params
    if "hybrid_controller" in external:
        raise ValueError(f"--law {law} needs hybrid_controller here: start the external one with law:={law} instead")
    return params | {"hybrid_controller": params.get("hybrid_controller", {}) | {"law": law}}
