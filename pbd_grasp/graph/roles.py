"""The roles a node of a user's can take in the cell, and the wait for a role's contract on the graph.

A role is one of the cell's node names (ROLES); `pbd-grasp demo|grasp --external ROLE[,ROLE]` starts
every other node as usual and, for a named role, waits until the graph has what the role's contract
(docs/contracts.md, pbd_grasp.infra.contracts) marks `must`: each topic published or subscribed with
its type and a QoS that matches the cell's, each service offered with its type, by nodes this command
did not start (any node name, on this host or another). No rclpy import here: the wait drives the
command's GraphClient.
"""
from __future__ import annotations

from collections.abc import Iterable

from pbd_grasp.graph.processes import CELL_NODES, SIDES, expand_nodes
from pbd_grasp.infra import contracts

# The roles: every node of the cell but the recorder (the commands read its bag).
ROLES = tuple(n for n in CELL_NODES if n != "recorder")
# Nodes that subscribe to everything (recorders, the bridge): they never fill a role's subscriptions.
OBSERVERS = ("recorder", "rosbag2_recorder", "foxglove_bridge")


def parse_roles(values: Iterable[str], allowed: Iterable[str] = ROLES) -> tuple[str, ...]:
    """Roles from command-line values, each 'ROLE[,ROLE...]' (a side, robot or teacher, stands for its
    nodes), once each in the cell's order; ValueError naming an unknown or not allowed one."""
    names = [name.strip() for value in values for name in value.split(",") if name.strip()]
    allowed = tuple(allowed)
    choices = ", ".join(allowed + tuple(s for s, members in SIDES.items() if set(members) <= set(allowed)))
    for name in names:
        if name not in allowed and not (name in SIDES and set(SIDES[name]) <= set(allowed)):
            raise ValueError(f"unknown role {name!r}: one of {choices}")
    return expand_nodes(names)


def missing(node, role: str, own: Iterable[str]) -> tuple[list[str], set[str]]:
    """What of `role`'s required endpoints the graph lacks, seen from rclpy node `node`, with endpoints
    of the nodes in `own` (started by the command) and OBSERVERS not counting; and the names of the
    nodes that provide the rest (the role's providers)."""
    skip = set(own) | set(OBSERVERS) | {node.get_name()}
    services = dict(node.get_service_names_and_types())
    lacking: list[str] = []
    providers: set[str] = set()
    for endpoint in contracts.contract_of(role).required():
        if endpoint.kind == contracts.SERVES:
            if endpoint.type not in services.get(endpoint.name, ()):
                offered = services.get(endpoint.name)
                lacking.append(f"{endpoint}: " + (f"offered as {offered}" if offered else "no server"))
            continue
        infos = (node.get_publishers_info_by_topic if endpoint.kind == contracts.PUBLISHES
                 else node.get_subscriptions_info_by_topic)(endpoint.name)
        theirs = [i for i in infos if i.node_name not in skip]
        typed = [i for i in theirs if i.topic_type == endpoint.type]
        problems = {i.node_name: contracts.qos_problem(endpoint, i.qos_profile.reliability.name.lower(),
                                                       i.qos_profile.durability.name.lower()) for i in typed}
        good = [name for name, problem in problems.items() if not problem]
        if good:
            providers.update(good)
        elif problems:
            lacking.append(f"{endpoint}: " + "; ".join(f"node '{n}' {p}" for n, p in sorted(problems.items())))
        elif theirs:
            lacking.append(f"{endpoint}: only of type(s) {sorted({i.topic_type for i in theirs})}")
        else:
            lacking.append(f"{endpoint}: no {'publisher' if endpoint.kind == contracts.PUBLISHES else 'subscriber'}")
    return lacking, providers


def wait_for_roles(client, roles: Iterable[str], own: Iterable[str], timeout_s: float) -> dict[str, list[str]]:
    """Until every role's contract is on the graph (see `missing`); {role: its providers' node names}.
    GraphTimeout (pbd_grasp.graph.client) after timeout_s [s] naming, per role, what is missing."""
    roles, own = tuple(roles), tuple(own)
    state: dict[str, tuple[list[str], set[str]]] = {}

    def done() -> bool:
        state.update({role: missing(client.node, role, own) for role in roles})
        return not any(lacking for lacking, _ in state.values())

    try:
        client.spin_until(done, timeout_s, "roles")
    except TimeoutError:
        from pbd_grasp.graph.client import GraphTimeout

        lines = [f"role '{role}' (--external): " + "; ".join(lacking) for role, (lacking, _) in state.items()
                 if lacking]
        raise GraphTimeout(f"not up after {timeout_s:g} s, of the contracts in {contracts.contracts_path()}:\n"
                           + "\n".join(lines)) from None
    return {role: sorted(providers) for role, (_, providers) in state.items()}
