"""Parameters of node `hybrid_controller` (pbd_grasp.nodes.hybrid_controller; config/hybrid_controller.yaml).

`law` names the control law the node runs (pbd_grasp.control.registry; read-only: chosen at start).
The default law's parameters (`hybrid`, pbd_grasp.control.params.HYBRID_PARAMETERS) keep their names
of before laws had names and are always declared; another law's are declared under its name
(`position.kp_finger`), so `ros2 param describe` shows the chosen law's gains with unit and range.
The check across them is the laws' own (`registry.checked`: the hybrid law refuses a singular T like
a negative gain) and the watchdog's.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pbd_grasp.control import registry
from pbd_grasp.control.law import PAPER_FORCE_N
from pbd_grasp.control.runner import WATCHDOG_ACTIONS, Watchdog
from pbd_grasp.lane.lockstep import SPIN_S
from pbd_grasp.parameters import Parameter, Schema, section
from pbd_grasp.parameters.lane import REALTIME
from pbd_grasp.robot import limits

_W = Watchdog()
NEXT_EPISODE = " (takes effect at the next episode)"
NODE_PARAMETERS = (
    Parameter("law", registry.DEFAULT_LAW, "the control law (an installed entry point of group "
              f"{registry.GROUP}; `pbd-grasp laws` lists them)"),
    Parameter("watchdog_s", _W.watchdog_s, "no fresh state this long (wall clock) -> safe command" + NEXT_EPISODE,
              "s", 0.0, 10.0, open_low=True, dynamic=True),
    Parameter("watchdog_action", _W.watchdog_action, "safe command: hold the last one or open the fingers"
              + NEXT_EPISODE, choices=WATCHDOG_ACTIONS, dynamic=True),
    Parameter("open_torque_nm", _W.open_torque_nm, "finger torque of the 'open' safe command" + NEXT_EPISODE,
              "N m", 0.0, 10.0, dynamic=True),
    Parameter("default_force_setpoint_n", PAPER_FORCE_N, "grasp force of a plan whose force_setpoint is 0 (paper: 5 N)"
              + NEXT_EPISODE, "N", 0.0, limits.MAX_FORCE_SETPOINT_N, open_low=True, dynamic=True),
    Parameter("status_rate_hz", 10.0, "rate of /controller/status and /diagnostics", "Hz", 0.0, 100.0,
              open_low=True, dynamic=True),
    *REALTIME,
    Parameter("spin_s", SPIN_S, "busy-poll this long for the next state before blocking (0: block at once)",
              "s", 0.0, 0.01, dynamic=True),
    Parameter("episode_log_dir", "", "folder for a per-tick log of every episode, <plan_id>.npz ('' = none)",
              dynamic=True),
    Parameter("episode_log_max_s", 60.0, "longest episode log kept", "s", 0.0, limits.MAX_EPISODE_S,
              open_low=True, dynamic=True),
)


def _prefixed(law: str) -> tuple[Parameter, ...]:
    """The parameters of a law other than the default, named `<law>.<name>` in the node."""
    return tuple(Parameter(f"{law}.{p.name}", p.default, p.description, p.unit, p.low, p.high, p.open_low,
                           p.choices, p.length, p.dynamic) for p in registry.parameters(law))


def schema_for(law: str = registry.DEFAULT_LAW) -> Schema:
    """The node's parameters when it runs `law` (LawNotFound, a ValueError, if it is not installed)."""
    extra = _prefixed(law) if law != registry.DEFAULT_LAW else ()

    def check(values: dict) -> None:
        for name in dict.fromkeys((registry.DEFAULT_LAW, law)):
            registry.checked(name, law_values(values, name))
        Watchdog.from_dict(values)

    law_param = Parameter("law", law, NODE_PARAMETERS[0].description)
    return Schema("hybrid_controller", [law_param, *registry.parameters(registry.DEFAULT_LAW),
                                        *NODE_PARAMETERS[1:], *extra], check)


def law_values(values: Mapping[str, Any], law: str) -> dict[str, Any]:
    """The parameters of `law` (by the law's own names) among the node's validated `values`."""
    if law == registry.DEFAULT_LAW:
        return {p.name: values[p.name] for p in registry.parameters(law)}
    return section(values, law)


def configured_law(law: str = registry.DEFAULT_LAW, path=None) -> dict[str, Any]:
    """The values of `law`'s parameters in config/hybrid_controller.yaml (or `path`), checked."""
    from pbd_grasp.parameters import flatten, load_node_params

    schema = schema_for(law)  # the file's sections of other laws are theirs
    file_values = {k: v for k, v in flatten(load_node_params("hybrid_controller", path)).items()
                   if k in schema.parameters or k.split(".")[0] not in registry.installed()}
    return law_values(schema.validate(file_values), law)


SCHEMA = schema_for()
