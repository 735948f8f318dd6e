"""The nodes' written contracts (docs/contracts.md) as data: what a node of each role provides and consumes.

docs/contracts.md has, under a heading `## \\`<role>\\``, one endpoint table (columns kind, name, type,
QoS, rate, replacement) and one parameter table (parameter, type, default, unit, range, dynamic). This
module reads them; the role waits of `pbd-grasp demo|grasp --external` (pbd_grasp.graph.roles) and the
tests that hold the page against the running graph and the node schemas use the same reading, so the
page is the one source. Plain Python (no rclpy).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from pbd_grasp.infra.resources import share_path

PUBLISHES, SUBSCRIBES, SERVES = "publishes", "subscribes", "serves"
KINDS = (PUBLISHES, SUBSCRIBES, SERVES)
MUST, MAY = "must", "may"
ENDPOINT_HEADER = ("kind", "name", "type", "QoS", "rate", "replacement")
PARAMETER_HEADER = ("parameter", "type", "default", "unit", "range", "dynamic")
RELIABILITIES = ("reliable", "best_effort")
DURABILITIES = ("volatile", "transient_local")
_ROLE_HEADING = re.compile(r"^## `([a-z_]+)`\s*$")


@dataclass(frozen=True)
class Endpoint:
    """One row of a role's endpoint table.

    kind: PUBLISHES, SUBSCRIBES or SERVES; name: topic or service; type: as the graph spells it
    (pkg/msg/Type, pkg/srv/Type; an action's hidden endpoints pkg/action/Type_SendGoal, ...);
    reliability, durability: of a topic ('' for a service); depth: keep-last history [messages] (0 for a
    service); required: a replacement node must provide it.
    """

    kind: str
    name: str
    type: str
    reliability: str
    durability: str
    depth: int
    rate: str
    required: bool

    def __str__(self) -> str:
        qos = f" ({self.reliability}, {self.durability})" if self.reliability else ""
        return f"{self.kind} {self.name} [{self.type}]{qos}"


@dataclass(frozen=True)
class Contract:
    """One role: its endpoints and its parameter rows (each a dict of PARAMETER_HEADER's columns)."""

    role: str
    endpoints: tuple[Endpoint, ...]
    parameters: tuple[dict, ...]

    def required(self) -> tuple[Endpoint, ...]:
        """The endpoints a node taking this role must provide (what `--external` waits for)."""
        return tuple(e for e in self.endpoints if e.required)


def contracts_path() -> Path:
    """docs/contracts.md of the package's share folder."""
    return share_path("docs", "contracts.md")


def _cells(line: str) -> list[str]:
    return [cell.strip() for cell in line.strip().strip("|").split("|")]


def _qos(text: str, where: str) -> tuple[str, str, int]:
    """'reliable, volatile, depth 1000' -> (reliability, durability, depth); ('', '', 0) for ''."""
    if not text:
        return "", "", 0
    parts = [p.strip() for p in text.split(",")]
    match = re.fullmatch(r"depth (\d+)", parts[-1]) if len(parts) == 3 else None
    if not match or parts[0] not in RELIABILITIES or parts[1] not in DURABILITIES:
        raise ValueError(f"{where}: QoS {text!r} is not 'RELIABILITY, DURABILITY, depth N' "
                         f"(reliability {'|'.join(RELIABILITIES)}, durability {'|'.join(DURABILITIES)})")
    return parts[0], parts[1], int(match.group(1))


def _endpoint(cells: list[str], where: str) -> Endpoint:
    kind, name, msg_type, qos, rate, replacement = cells
    if kind not in KINDS:
        raise ValueError(f"{where}: kind {kind!r} is not one of {KINDS}")
    if replacement not in (MUST, MAY):
        raise ValueError(f"{where}: replacement {replacement!r} is not {MUST!r} or {MAY!r}")
    if not re.fullmatch(r"/[A-Za-z0-9_/]+", name) or not re.fullmatch(r"\w+/(msg|srv|action)/\w+", msg_type):
        raise ValueError(f"{where}: {name!r} [{msg_type!r}] is no ROS name and type")
    reliability, durability, depth = _qos(qos, where)
    if (kind == SERVES) != (not reliability):
        raise ValueError(f"{where}: a service has no QoS column, a topic needs one")
    return Endpoint(kind, name, msg_type, reliability, durability, depth, rate, replacement == MUST)


def parse(text: str, source: str = "contracts") -> dict[str, Contract]:
    """Every role's Contract in the markdown `text`; ValueError naming the line of a malformed row."""
    found: dict[str, tuple[list, list]] = {}
    role = ""
    header: tuple = ()
    for number, line in enumerate(text.splitlines(), 1):
        heading = _ROLE_HEADING.match(line)
        if heading:
            role, header = heading.group(1), ()
            if role in found:
                raise ValueError(f"{source}:{number}: role {role!r} twice")
            found[role] = ([], [])
            continue
        if line.startswith("#"):
            role, header = "", ()
        if not role or not line.startswith("|"):
            header = () if not line.startswith("|") else header
            continue
        cells = _cells(line)
        if tuple(cells) in (ENDPOINT_HEADER, PARAMETER_HEADER):
            header = tuple(cells)
            continue
        if not header or set(line) <= set("|-: "):
            continue
        where = f"{source}:{number}"
        if len(cells) != len(header):
            raise ValueError(f"{where}: {len(cells)} cells, the table has {len(header)} columns")
        if header == ENDPOINT_HEADER:
            found[role][0].append(_endpoint(cells, where))
        else:
            found[role][1].append(dict(zip(PARAMETER_HEADER, cells)))
    return {r: Contract(r, tuple(e), tuple(p)) for r, (e, p) in found.items()}


@lru_cache(maxsize=1)
def load() -> dict[str, Contract]:
    """The contracts of docs/contracts.md, by role."""
    path = contracts_path()
    return parse(path.read_text(encoding="utf-8"), str(path))


def contract_of(role: str) -> Contract:
    """The contract of `role`; ValueError naming the roles that have one."""
    contracts = load()
    if role not in contracts:
        raise ValueError(f"no contract for role {role!r} in {contracts_path()}: roles {sorted(contracts)}")
    return contracts[role]


_RANK = {"best_effort": 0, "reliable": 1, "volatile": 0, "transient_local": 1}


def offered_by_contract(topic: str) -> Endpoint | None:
    """The publisher row of `topic` in any role's contract (what the cell offers on it), None if none."""
    return next((e for c in load().values() for e in c.endpoints if e.kind == PUBLISHES and e.name == topic), None)


def qos_problem(endpoint: Endpoint, reliability: str, durability: str) -> str:
    """'' when an endpoint of another node with this reliability and durability can stand for the
    contract's `endpoint`, else why not (DDS matching: a publisher must offer at least what the cell's
    subscriptions ask, i.e. the row's QoS; a subscription must ask at most what the cell's publisher
    of the topic offers, its publisher row, else the row itself)."""
    if endpoint.kind == PUBLISHES:
        limit, worse = endpoint, lambda mine, theirs: _RANK[mine] < _RANK[theirs]
        role = "offers"
    else:
        limit, worse = offered_by_contract(endpoint.name) or endpoint, lambda mine, theirs: _RANK[mine] > _RANK[theirs]
        role = "asks for"
    for mine, theirs in ((reliability, limit.reliability), (durability, limit.durability)):
        if worse(mine, theirs):
            return f"{role} {mine} where the cell {'needs' if endpoint.kind == PUBLISHES else 'offers'} {theirs}"
    return ""
