"""Declare a node's parameters from its schema (pbd_grasp.parameters) as rclpy ParameterDescriptors.

`declare(node, schema, apply)` declares every parameter with its description, unit, bounds and
read-only flag (so `ros2 param describe` tells the truth), refuses a wrong-typed or out-of-range value
at start with a ValueError naming the parameter (the node then exits with code 2), and registers the
callbacks that keep `ros2 param set` honest: read-only parameters are refused by rclpy, a dynamic one
is validated with the same schema (and the check across all values) and refused with the reason, and
an accepted change is handed to `apply(name, value)`, which makes it take effect.
"""
from __future__ import annotations

from collections.abc import Callable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

from pbd_grasp.parameters import DOUBLE, INTEGER, Parameter, ParameterError, Schema
from pbd_grasp.ros import rcl

# Parameters every rclpy node declares itself (`ros2 param set <node> use_sim_time true` must work).
RCLPY_PARAMETERS = ("use_sim_time",)


def descriptor(p: Parameter) -> ParameterDescriptor:
    """The ParameterDescriptor of one schema parameter (type from its default)."""
    d = ParameterDescriptor(name=p.name, description=p.text(), read_only=not p.dynamic,
                            additional_constraints=p.constraints())
    element = p.kind.replace("_array", "")
    if p.low is not None and p.high is not None:
        if element == DOUBLE:
            d.floating_point_range = [FloatingPointRange(from_value=float(p.low), to_value=float(p.high), step=0.0)]
        elif element == INTEGER:
            d.integer_range = [IntegerRange(from_value=int(p.low), to_value=int(p.high), step=0)]
    return d


def declare(node, schema: Schema, apply: Callable[[str, object], None] | None = None) -> dict:
    """Declare `schema` on `node`; returns the validated values (a dict the callbacks keep current).

    Raises ParameterError naming the parameter whose start value is wrong-typed or out of range.
    """
    for p in schema:
        given = rcl.parameter_override(node, p.name)
        try:
            if given is not None:
                p.check(given)  # the schema's message (rclpy's checks below say less)
            node.declare_parameter(p.name, p.default, descriptor(p))
        except InvalidParameterTypeException as exc:
            raise ParameterError(f"parameter '{p.name}' expects a {p.kind}: {exc}") from None
        except InvalidParameterValueException as exc:
            raise ParameterError(f"parameter '{p.name}': {exc} ({p.constraints()})") from None
        except ValueError as exc:
            raise ParameterError(str(exc)) from None
    try:
        values = schema.validate({p.name: node.get_parameter(p.name).value for p in schema})
    except ValueError as exc:
        raise ParameterError(str(exc)) from None

    def on_set(changes) -> SetParametersResult:
        proposed = dict(values)
        try:
            for change in changes:
                if change.name in RCLPY_PARAMETERS:
                    continue  # rclpy's own (it checks and applies it)
                if change.name not in schema.parameters:
                    return SetParametersResult(successful=False, reason=f"no parameter '{change.name}'")
                proposed[change.name] = schema[change.name].check(change.value)
            schema.validate(proposed)
        except ValueError as exc:
            node.get_logger().warning(f"parameter change refused: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def post_set(changes) -> None:
        for change in changes:
            if change.name in RCLPY_PARAMETERS:
                continue
            values[change.name] = schema[change.name].check(change.value)
            if apply is not None:
                apply(change.name, values[change.name])
            node.get_logger().info(f"parameter {change.name} = {values[change.name]!r}")

    node.add_on_set_parameters_callback(on_set)
    node.add_post_set_parameters_callback(post_set)
    return values
