"""Parameters the ROS way, in plain Python: one schema per node, and the YAML files of config/.

A `Parameter` states a node parameter's type (from its default), default, unit, description and
bounds, and whether it may change while the node runs; a `Schema` is one node's parameters plus a
check across them. The nodes declare their parameters from their schema (pbd_grasp.ros.parameters:
rclpy ParameterDescriptors, so `ros2 param describe` shows unit and range, read-only unless dynamic);
the same schema validates the shipped YAML, the command line's overrides and `ros2 param set`.
The schemas live beside this module, one per node (`schema_of(node)`).

`load_node_params` reads the `<name>: ros__parameters:` section of a config/ file from plain Python
(the sweeps, the CLI, the tests); plain configuration files that are no node's (experience, demo,
rfch_training) use the same layout.
"""
from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from pbd_grasp.infra.resources import config_path

BOOL, INTEGER, DOUBLE, STRING = "bool", "integer", "double", "string"
DOUBLE_ARRAY, INTEGER_ARRAY, STRING_ARRAY = "double_array", "integer_array", "string_array"
_SCALAR = {bool: BOOL, int: INTEGER, float: DOUBLE, str: STRING}
_ARRAY = {float: DOUBLE_ARRAY, int: INTEGER_ARRAY, str: STRING_ARRAY}


class ParameterError(ValueError):
    """A node's start value is wrong-typed or out of range (the node exits with code 2)."""


def _kind_of(value) -> str:
    if isinstance(value, (list, tuple)):
        if not value:
            raise ValueError("an array parameter needs a non-empty default (its element type)")
        return _ARRAY[type(value[0])]
    return _SCALAR[type(value)]


@dataclass(frozen=True)
class Parameter:
    """One node parameter.

    default: its value when not set; its Python type gives the ROS type (bool, int, float, str, or a
    non-empty list of one of float, int, str). unit: e.g. 's', 'm', 'Hz' ('' = none). low / high:
    inclusive bounds of a number or of every element of an array (open_low: > low); choices: the
    allowed strings; length: the exact number of elements of an array (None = any);
    dynamic: may be changed with `ros2 param set` while the node runs (else read-only).
    """

    name: str
    default: Any
    description: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    open_low: bool = False
    choices: tuple[str, ...] = ()
    length: int | None = None
    dynamic: bool = False

    @property
    def kind(self) -> str:
        """The ROS parameter type: bool, integer, double, string or a *_array."""
        return _kind_of(self.default)

    def text(self) -> str:
        """Description with unit and bounds, as `ros2 param describe` shows it."""
        unit = f" [{self.unit}]" if self.unit else ""
        return f"{self.description}{unit}" + (f"; {self.constraints()}" if self.constraints() else "")

    def constraints(self) -> str:
        """The bounds in words ('' when there are none)."""
        parts = []
        if self.low is not None or self.high is not None:
            lo = "-inf" if self.low is None else f"{self.low:g}"
            hi = "inf" if self.high is None else f"{self.high:g}"
            parts.append(f"{'(' if self.open_low else '['}{lo}, {hi}]")
        if self.choices:
            parts.append("one of " + ", ".join(self.choices))
        if self.length is not None:
            parts.append(f"{self.length} values")
        return "; ".join(parts)

    def check(self, value) -> Any:
        """`value` in this parameter's Python type if it is valid, else ValueError naming the
        parameter, what it expects and what it got."""
        kind = self.kind
        if kind.endswith("_array"):
            if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) and not hasattr(value, "tolist"):
                raise self._error(f"expects an array of {kind[:-6]}s, got {value!r}")
            items = list(value.tolist() if hasattr(value, "tolist") else value)
            if self.length is not None and len(items) != self.length:
                raise self._error(f"expects {self.length} values, got {len(items)}")
            return [self._scalar(kind[:-6], v) for v in items]
        return self._scalar(kind, value)

    def _scalar(self, kind: str, value):
        if kind == DOUBLE and isinstance(value, int) and not isinstance(value, bool):
            raise self._error(f"is a double: write {value}.0, got the integer {value}")
        expected = {BOOL: bool, INTEGER: int, DOUBLE: float, STRING: str}[kind]
        if type(value) is not expected:
            raise self._error(f"expects a {kind}, got {type(value).__name__} {value!r}")
        if kind in (INTEGER, DOUBLE):
            if not math.isfinite(value):
                raise self._error(f"must be finite, got {value!r}")
            if self.low is not None and (value < self.low or self.open_low and value == self.low):
                raise self._error(f"must be {'>' if self.open_low else '>='} {self.low:g}, got {value:g}")
            if self.high is not None and value > self.high:
                raise self._error(f"must be <= {self.high:g}, got {value:g}")
        if self.choices and value not in self.choices:
            raise self._error(f"must be one of {list(self.choices)}, got {value!r}")
        return value

    def _error(self, what: str) -> ValueError:
        return ValueError(f"parameter '{self.name}' {what}")


class Schema:
    """The parameters of one node and the check across them.

    Args:
        node: the node's name (its config/<node>.yaml section).
        parameters: its Parameters.
        check: called with all validated values; raises ValueError naming what does not fit together.
    """

    def __init__(self, node: str, parameters: Sequence[Parameter],
                 check: Callable[[dict], None] | None = None) -> None:
        self.node = node
        self.parameters = {p.name: p for p in parameters}
        if len(self.parameters) != len(parameters):
            raise ValueError(f"{node}: a parameter name repeats")
        self._check = check

    def __iter__(self) -> Iterator[Parameter]:
        return iter(self.parameters.values())

    def __getitem__(self, name: str) -> Parameter:
        return self.parameters[name]

    def defaults(self) -> dict[str, Any]:
        """Every parameter's default."""
        return {p.name: p.default for p in self}

    def validate(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """All parameters: `values` over the defaults, each checked, then the check across them.

        Raises ValueError naming an unknown parameter or the first bad value.
        """
        unknown = sorted(set(values) - set(self.parameters))
        if unknown:
            raise ValueError(f"{self.node} has no parameter(s) {unknown}; known: {sorted(self.parameters)}")
        out = self.defaults()
        for name, value in values.items():
            out[name] = self.parameters[name].check(value)
        if self._check is not None:
            self._check(out)
        return out

    def load(self, path: str | Path | None = None) -> dict[str, Any]:
        """The validated values of config/<node>.yaml (or `path`)."""
        return self.validate(flatten(load_node_params(self.node, path)))


def schema_of(node: str) -> Schema:
    """The Schema of node `node` (pbd_grasp.parameters.<node>.SCHEMA)."""
    try:
        module = importlib.import_module(f"pbd_grasp.parameters.{node}")
    except ModuleNotFoundError:
        raise ValueError(f"no parameter schema for node {node!r}") from None
    return module.SCHEMA


def flatten(section: Mapping, prefix: str = "") -> dict[str, Any]:
    """Nested YAML mappings to dotted names, as rclpy reads a parameter file (a: {b: 1} -> a.b)."""
    out = {}
    for key, value in section.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, name + "."))
        else:
            out[name] = value
    return out


def load_node_params(node: str, path: str | Path | None = None) -> dict[str, Any]:
    """The `ros__parameters` of `node` in config/<node>.yaml (or in `path`), as written (nested).

    Raises:
        FileNotFoundError: the file does not exist.
        KeyError: the file has no `<node>: ros__parameters:` section.
    """
    file = Path(path) if path else config_path(node)
    with open(file, encoding="utf-8") as stream:
        document = yaml.safe_load(stream) or {}
    for key in (node, f"/{node}", f"/**/{node}", "/**"):
        section = document.get(key)
        if isinstance(section, dict) and "ros__parameters" in section:
            return dict(section["ros__parameters"])
    raise KeyError(f"{file}: no '{node}: ros__parameters:' section")


# Parameters every rclpy node has besides its schema's (rclpy's own; qos_overrides.<topic>... of rclcpp's QoS
# overrides are refused: no node here reads them).
ROS_PARAMETERS = ("use_sim_time", "start_type_description_service")


def check_params_file(path: str | Path, node: str, schema: Schema | None) -> None:
    """Refuse a node's --params-file that rclpy would read only in part or not at all: not YAML (rcl's
    parser raised a traceback), a top-level section for another node (rclpy ignores it silently), a
    section without `ros__parameters`, or names the schema does not have (ignored silently too; not
    checked without a schema).

    Sections that apply to `node`: `node`, `/node`, `/<namespace>/node` and the wildcards `/**`, `**`.

    Raises:
        ParameterError: naming the file and what is wrong in it.
    """
    try:
        with open(path, encoding="utf-8") as stream:
            document = yaml.safe_load(stream)
    except OSError as exc:
        raise ParameterError(f"--params-file {path}: cannot read it ({exc.strerror or exc})") from None
    except yaml.YAMLError as exc:
        where = getattr(exc, "problem_mark", None)
        at = f" at line {where.line + 1}, column {where.column + 1}" if where is not None else ""
        raise ParameterError(f"--params-file {path}: not YAML{at} ({getattr(exc, 'problem', None) or exc})") from None
    if document is None:
        return
    if not isinstance(document, dict):
        raise ParameterError(f"--params-file {path}: not a mapping of node names to their ros__parameters")
    other = [key for key in document if not (key in (node, "/**", "**") or str(key).endswith(f"/{node}"))]
    if other:
        raise ParameterError(f"--params-file {path}: sections {other} are for other nodes than {node!r} "
                             f"(rclpy would ignore them)")
    known = {p.name for p in schema or ()} | set(ROS_PARAMETERS)
    for key, body in document.items():
        if not isinstance(body, dict) or set(body) != {"ros__parameters"} or not isinstance(
                body["ros__parameters"], dict):
            raise ParameterError(f"--params-file {path}: section {key!r} must hold exactly 'ros__parameters:' "
                                 "with the parameters under it")
        unknown = sorted(set(flatten(body["ros__parameters"])) - known)
        if schema is not None and unknown:
            raise ParameterError(f"--params-file {path}: {node} has no parameter {', '.join(map(repr, unknown))} "
                                 f"(section {key!r}; rclpy would ignore it)")


def section(values: Mapping[str, Any], prefix: str) -> dict[str, Any]:
    """The values under `prefix.` with the prefix removed ({'a.b': 1}, 'a' -> {'b': 1})."""
    cut = len(prefix) + 1
    return {k[cut:]: v for k, v in values.items() if k.startswith(prefix + ".")}
