"""docs/contracts.md: read as the role waits read it, and its parameter tables held against the node schemas."""
import pytest

from pbd_grasp.infra import contracts
from pbd_grasp.parameters import schema_of

ROLES = ("hand_sim", "hybrid_controller", "glove", "grasp_classifier", "object_recognizer", "grasp_mapper")


def _text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(_text(v) for v in value) + "]"
    return "''" if value == "" else str(value)


def schema_rows(node: str) -> list[dict]:
    """The parameter rows docs/contracts.md must show for `node`, from its schema."""
    return [dict(zip(contracts.PARAMETER_HEADER, (p.name, p.kind, _text(p.default), p.unit, p.constraints(),
                                                   "yes" if p.dynamic else "no")))
            for p in schema_of(node)]


def markdown(rows: list[dict]) -> str:
    return "\n".join("| " + " | ".join(r.values()) + " |" for r in rows)


def test_every_role_of_the_cell_has_a_contract_with_endpoints_a_replacement_must_provide():
    found = contracts.load()
    assert set(found) == set(ROLES)
    for role in ROLES:
        required = found[role].required()
        assert required, role
        assert all(e.type.count("/") == 2 for e in required)
    lane = {(e.kind, e.name) for e in found["hybrid_controller"].required()}
    assert lane == {("publishes", "/hand/effort_command"), ("subscribes", "/hand/joint_states"),
                    ("subscribes", "/hand/tactile"), ("subscribes", "/hand/episode")}
    command = next(e for e in found["hybrid_controller"].endpoints if e.name == "/hand/effort_command")
    assert (command.reliability, command.durability, command.depth) == ("reliable", "volatile", 1000)


@pytest.mark.parametrize("role", ROLES)
def test_the_parameter_table_is_the_nodes_schema(role):
    documented = list(contracts.contract_of(role).parameters)
    expected = schema_rows(role)
    assert documented == expected, (f"docs/contracts.md, `{role}`: the parameter table differs from "
                                    f"pbd_grasp/parameters/{role}.py; the rows should read:\n{markdown(expected)}")


@pytest.mark.parametrize("row, complaint", [
    ("| sends | /a | std_msgs/msg/String | reliable, volatile, depth 1 | x | must |", "kind 'sends'"),
    ("| publishes | /a | std_msgs/msg/String | reliable, volatile, depth 1 | x | perhaps |", "replacement"),
    ("| publishes | /a | std_msgs/msg/String | reliable, depth 1 | x | must |", "QoS"),
    ("| publishes | /a | std_msgs/msg/String | sure, volatile, depth 1 | x | must |", "QoS"),
    ("| publishes | a b | std_msgs/msg/String | reliable, volatile, depth 1 | x | must |", "no ROS name"),
    ("| serves | /a | std_srvs/srv/Empty | reliable, volatile, depth 1 | x | must |", "a service has no QoS"),
    ("| publishes | /a | std_msgs/msg/String | reliable, volatile, depth 1 | must |", "5 cells"),
])
def test_a_malformed_row_is_refused_naming_its_line(row, complaint):
    text = "## `node`\n\n| " + " | ".join(contracts.ENDPOINT_HEADER) + " |\n|---|---|---|---|---|---|\n" + row + "\n"
    with pytest.raises(ValueError, match=complaint) as error:
        contracts.parse(text, "page.md")
    assert "page.md:5" in str(error.value)


def test_an_unknown_role_is_refused_naming_the_known_ones():
    with pytest.raises(ValueError, match="no contract for role 'gripper'.*hand_sim"):
        contracts.contract_of("gripper")


def _row(kind: str, name: str):
    return next(e for c in contracts.load().values() for e in c.endpoints if e.kind == kind and e.name == name)


@pytest.mark.parametrize("kind, name, reliability, durability, problem", [
    ("publishes", "/hand/effort_command", "reliable", "volatile", ""),
    ("publishes", "/hand/effort_command", "reliable", "transient_local", ""),  # offers more than asked
    ("publishes", "/hand/effort_command", "best_effort", "volatile",
     "offers best_effort where the cell needs reliable"),
    ("publishes", "/grasp/human", "reliable", "volatile", "offers volatile where the cell needs transient_local"),
    ("subscribes", "/hand/episode", "reliable", "transient_local", ""),  # hand_sim offers it latched
    ("subscribes", "/hand/joint_states", "best_effort", "volatile", ""),  # asks less: matches (may lose some)
    ("subscribes", "/hand/joint_states", "reliable", "transient_local",
     "asks for transient_local where the cell offers volatile"),
    ("subscribes", "/glove/joint_states", "reliable", "transient_local", ""),  # glove offers transient_local
])
def test_an_endpoint_stands_for_the_contracts_only_with_a_qos_that_matches_the_cells(kind, name, reliability,
                                                                                     durability, problem):
    assert contracts.qos_problem(_row(kind, name), reliability, durability) == problem
