"""docs/contracts.md held against the running graph: every node's publishers, subscriptions and services,
with their types and QoS, as the graph reports them (not as the code spells them)."""
from pbd_grasp.infra import contracts

ROLES = ("hand_sim", "hybrid_controller", "glove", "grasp_classifier", "object_recognizer", "grasp_mapper")
RCLPY_TOPICS = ("/rosout", "/parameter_events")
RCLPY_SERVICES = ("describe_parameters", "get_parameter_types", "get_parameters", "list_parameters",
                  "set_parameters", "set_parameters_atomically", "get_type_description")


def graph_endpoints(node, role: str) -> dict[tuple[str, str, str], tuple[str, str]]:
    """{(kind, name, type): (reliability, durability)} of node `role` on the graph, rclpy's own left out."""
    found = {}
    for kind, by_node, info in (
            (contracts.PUBLISHES, node.get_publisher_names_and_types_by_node, node.get_publishers_info_by_topic),
            (contracts.SUBSCRIBES, node.get_subscriber_names_and_types_by_node,
             node.get_subscriptions_info_by_topic)):
        for name, types in by_node(role, "/"):
            if name in RCLPY_TOPICS:
                continue
            qos = next(i.qos_profile for i in info(name) if i.node_name == role)
            for msg_type in types:
                found[(kind, name, msg_type)] = (qos.reliability.name.lower(), qos.durability.name.lower())
    for name, types in node.get_service_names_and_types_by_node(role, "/"):
        if name.rsplit("/", 1)[-1] in RCLPY_SERVICES and name.startswith(f"/{role}/"):
            continue
        for srv_type in types:
            found[(contracts.SERVES, name, srv_type)] = ("", "")
    return found


def documented(role: str) -> dict[tuple[str, str, str], tuple[str, str]]:
    return {(e.kind, e.name, e.type): (e.reliability, e.durability) for e in contracts.contract_of(role).endpoints}


def test_the_contracts_are_what_the_running_nodes_offer(launch_node, graph):
    for role in ROLES:
        launch_node(role)
    graph.wait_for_nodes(ROLES, 60.0)
    node = graph.node

    def complete() -> bool:  # discovery reports a node's endpoints one by one
        return all(set(documented(r)) <= set(graph_endpoints(node, r)) for r in ROLES)

    try:
        graph.spin_until(complete, 30.0, "every documented endpoint")
    except TimeoutError:
        pass  # the comparison below names what is missing
    graph.spin_for(1.0)  # and anything undocumented has had time to show up
    differences = []
    for role in ROLES:
        running, written = graph_endpoints(node, role), documented(role)
        differences += [f"{role}: running but not in docs/contracts.md: {k} {running[k]}"
                        for k in sorted(set(running) - set(written))]
        differences += [f"{role}: in docs/contracts.md but not running: {k}"
                        for k in sorted(set(written) - set(running))]
        differences += [f"{role}: {k} runs with QoS {running[k]}, docs/contracts.md says {written[k]}"
                        for k in sorted(set(running) & set(written)) if running[k] != written[k]]
    assert not differences, "\n".join(differences)
