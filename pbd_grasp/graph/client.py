"""One graph client: everything that drives a running ROS graph from outside its nodes.

`GraphClient` owns its own rclpy context, node and executor (so it never disturbs a process's other
rclpy use), and gives the commands that start node processes (`pbd-grasp demo`, `grasp`, `replay`,
`bench loop`, `make-bags`) the few things they need, each bounded in time:

- `spin_until(done, timeout_s, what)`: spin until done() is true; `GraphTimeout` naming `what`
  after timeout_s; `NodeDied` (pbd_grasp.graph.processes) as soon as a watched node process dies or
  stops;
- `call(service, request, timeout_s)`: a service call with a named timeout per call, re-sent every
  retry_s while unanswered (every request the cell's clients make is safe to repeat);
- `collect(msg_type, topic, qos)`: a subscription that appends every message to a list;
- `wait_for_nodes`, `wait_for_topics`, `wait_for_services`, `wait_for_subscriber`: graph discovery with a
  timeout;
- `wait_for_recorders`: before an episode, until every recorder on the graph records its topics.
"""
from __future__ import annotations

import os
import re
import time
from collections.abc import Callable, Iterable

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from pbd_grasp.graph.processes import ProcessWatch, RemoteNodeLost, private_domain, shared_domain
from pbd_grasp.infra.argtypes import ros_namespace
from pbd_grasp.robot import limits

POLL_S = 0.1  # longest single spin; a dead node is noticed within this [s]
RETRY_S = 3.0  # a service request unanswered this long is sent again [s]
REMOTE_CHECK_S = 0.5  # the graph is looked at for the watched remote nodes this often while waiting [s]
RECORDER_NODES = ("recorder", "rosbag2_recorder")  # node names of recorders (this project's, ros2 bag's)
# How long a command looks for another cell's nodes before it starts its own [s]: on localhost a node
# is seen within ~0.2 s on a quiet machine; this leaves room for a busy one.
DISCOVERY_S = 2.0
# How long a command waits for the node processes it started to be up: on the graph, their services
# offered, their topics subscribed (a node loads its model or scene first) [s].
START_S = 60.0


class GraphTimeout(TimeoutError):
    """A wait on the graph did not finish in time; the message names what was waited for."""


class CellRunning(RuntimeError):
    """Nodes of another cell run on the domain a command was about to start its nodes in."""


class GraphClient:
    """An rclpy node in a context of its own, driving the graph (use as a context manager).

    Args:
        name: the node's name (made unique with the process id).
        domain_id: ROS_DOMAIN_ID of the context (None: the environment's).
        watch: node processes to watch while waiting (None: none).
        namespace: the cell's namespace: relative names resolve under it, and the cell checks
            (refuse_other_cell, refuse_twins) look at the nodes in it only. ValueError naming an
            invalid one.
    """

    def __init__(self, name: str, domain_id: int | None = None, watch: ProcessWatch | None = None,
                 namespace: str = "/") -> None:
        self.watch = watch
        self.namespace = ros_namespace(namespace)
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(f"{name}_{os.getpid()}", namespace=self.namespace, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._clients: dict[str, object] = {}
        self.remote: frozenset[str] = frozenset()  # nodes on other hosts the command relies on (watch_remote)
        self._remote_checked = 0.0

    def close(self) -> None:
        """Destroy the node and shut the context down (idempotent)."""
        if self.context.ok():
            self.executor.shutdown()
            self.node.destroy_node()
            rclpy.try_shutdown(context=self.context)

    def __enter__(self) -> GraphClient:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ waiting
    def spin_until(self, done: Callable[[], bool], timeout_s: float, what: str) -> None:
        """Spin until done() is true. Raises NodeDied as soon as a watched process dies or stops,
        GraphTimeout naming `what` after timeout_s [s]."""
        limits.bounded("timeout_s", timeout_s, 0.0, limits.MAX_WAIT_S)
        deadline = time.monotonic() + timeout_s
        while not done():
            if self.watch is not None:
                self.watch.check()
            if self.remote and time.monotonic() - self._remote_checked >= REMOTE_CHECK_S:
                self._check_remote()
            left = deadline - time.monotonic()
            if left <= 0.0:
                raise GraphTimeout(f"{what}: nothing within {timeout_s:g} s")
            self.executor.spin_once(timeout_sec=min(POLL_S, left))

    def watch_remote(self, names: Iterable[str]) -> None:
        """From now on every wait raises RemoteNodeLost (a NodeDied) when one of `names`, nodes on other
        hosts that are on the graph now, leaves it: a command never waits out its timeout, or reports a
        result, on a node that died elsewhere."""
        self.remote = frozenset(names)

    def _check_remote(self) -> None:
        self._remote_checked = time.monotonic()
        gone = sorted(self.remote - {n for n, _ in self.node.get_node_names_and_namespaces()})
        if gone:
            raise RemoteNodeLost(gone[0], self.context.get_domain_id())

    def spin_for(self, seconds: float) -> None:
        """Serve callbacks for `seconds` [s] (a watched process dying still raises)."""
        deadline = time.monotonic() + seconds
        self.spin_until(lambda: time.monotonic() >= deadline, seconds + 1.0, "spin")

    def call(self, srv_type, service: str, request, timeout_s: float, retry_s: float = RETRY_S):
        """Call `service` and return its response; GraphTimeout naming the service and the node that
        offers it (its first name part) when unanswered within timeout_s [s].

        Right after a server starts, Fast DDS can drop a response (the reply reader is not matched
        yet), so an unanswered request is sent again every retry_s.
        """
        client = self._clients.get(service)
        if client is None:
            client = self._clients[service] = self.node.create_client(srv_type, service)
        owner = service.strip("/").split("/")[-2] if service.count("/") > 1 else service.strip("/")
        deadline = time.monotonic() + timeout_s
        while True:
            future = client.call_async(request)
            left = deadline - time.monotonic()
            try:
                self.spin_until(future.done, max(min(retry_s, left), 0.0), service)
                return future.result()
            except GraphTimeout:
                client.remove_pending_request(future)
                if time.monotonic() >= deadline:
                    raise GraphTimeout(f"{service}: no answer from node '{owner}' within {timeout_s:g} s") from None

    def collect(self, msg_type, topic: str, qos) -> list:
        """Subscribe to `topic`; returns the list every message is appended to."""
        box: list = []
        self.node.create_subscription(msg_type, topic, box.append, qos)
        return box

    def wait_new(self, box: list, since: int, timeout_s: float, what: str, accept=lambda m: True):
        """The first message of `box` after index `since` that `accept` takes (spinning meanwhile)."""
        self.spin_until(lambda: any(accept(m) for m in box[since:]), timeout_s, what)
        return next(m for m in box[since:] if accept(m))

    # ------------------------------------------------------------------ discovery
    def refuse_other_cell(self, names: Iterable[str], wait_s: float = DISCOVERY_S) -> None:
        """Raise CellRunning when nodes named like any of `names` show up on this client's domain within
        wait_s [s]: another cell runs there, and two would answer each other's requests."""
        wanted = set(names)
        found: set[str] = set()

        def seen() -> bool:
            found.update(n for n in self._node_names() if n in wanted)
            found.update(n for n in wanted if self._servers_named(n))
            return bool(found)

        try:
            self.spin_until(seen, wait_s, "discovery")
        except GraphTimeout:
            return
        raise self._cell_running(found, "already there")

    def refuse_twins(self, names: Iterable[str]) -> None:
        """Raise CellRunning when a node of `names` runs twice on this client's domain: the check after
        this command's own nodes are up, for another cell that refuse_other_cell missed (discovery of a
        busy machine can take longer than its wait) or that started meanwhile."""
        seen = self._node_names()
        twins = {n for n in set(names) if max(seen.count(n), self._servers_named(n)) > 1}
        if twins:
            raise self._cell_running(twins, "running twice")

    def in_namespace(self, name: str) -> bool:
        """Whether a topic or service name lies in this client's namespace (every name does in "/")."""
        return self.namespace == "/" or name.startswith(self.namespace + "/")

    def ours(self, endpoint, node_name: str) -> bool:
        """Whether an endpoint (TopicEndpointInfo) belongs to node `node_name` of this namespace."""
        return endpoint.node_name == node_name and endpoint.node_namespace == self.namespace

    def _node_names(self) -> list[str]:
        """The names of the nodes on the graph in this client's namespace (repeated when twice)."""
        return [n for n, ns in self.node.get_node_names_and_namespaces() if ns == self.namespace]

    def _servers_named(self, name: str) -> int:
        """How many nodes `name` in this namespace serve their parameters (<ns>/<name>/get_parameters):
        a second count of the nodes of that name, through the middleware's endpoint discovery rather
        than the node-name graph (which missed a running hand_sim once while its endpoints were matched)."""
        return self.node.count_services(self.node.resolve_service_name(f"{name}/get_parameters"))

    def _cell_running(self, names: set[str], how: str) -> CellRunning:
        where = "" if self.namespace == "/" else f" in namespace {self.namespace}"
        return CellRunning(f"another cell runs on ROS_DOMAIN_ID={self.context.get_domain_id()}{where}: node(s) "
                           f"{', '.join(sorted(names))} {how}; stop it or use another ROS_DOMAIN_ID or --namespace")

    def wait_for_nodes(self, names: Iterable[str], timeout_s: float) -> None:
        """Until a node of every name is on the graph (on this host or another); GraphTimeout naming the
        missing ones."""
        wanted = set(names)
        self._discover(lambda: wanted - set(self._node_names()), "nodes", timeout_s)

    def wait_for_topics(self, topics: Iterable[str], timeout_s: float) -> None:
        """Until every topic has a publisher; GraphTimeout naming the missing ones."""
        wanted = set(topics)
        self._discover(lambda: wanted - {name for name, _ in self.node.get_topic_names_and_types()}, "topics",
                       timeout_s)

    def wait_for_services(self, services: Iterable[str], timeout_s: float) -> None:
        """Until every service is offered; GraphTimeout naming the missing ones."""
        wanted = set(services)
        self._discover(lambda: wanted - {name for name, _ in self.node.get_service_names_and_types()},
                       "services", timeout_s)

    def wait_for_subscriber(self, subscriber: str, exclude_regex: str, timeout_s: float) -> None:
        """Until node `subscriber` (of this namespace) subscribes to every topic of this namespace now on
        the graph that has a publisher and whose whole name does not match `exclude_regex` (a scenario
        starts only once the recorder records everything: a message sent before its subscription exists
        would be missing from the bag, as with `ros2 bag record`; a topic nobody publishes, e.g.
        /controller/status beside a user's controller that sends none, is not recorded)."""
        skip = re.compile(exclude_regex) if exclude_regex else None
        node = self.node

        def missing():
            return {topic for topic, _ in node.get_topic_names_and_types()
                    if self.in_namespace(topic) and not (skip and skip.fullmatch(topic))
                    and node.count_publishers(topic)
                    and not any(self.ours(i, subscriber) for i in node.get_subscriptions_info_by_topic(topic))}

        self._discover(missing, f"subscriptions of '{subscriber}' to", timeout_s)

    def wait_for_recorders(self, topics: Iterable[str], timeout_s: float) -> dict[str, set[str]]:
        """Until every recorder node on the graph subscribes to each of `topics`, for at most timeout_s
        [s] (a recorder polls the graph for new topics, then subscribes: an episode that starts before
        would be missing its first messages from the bag). Returns {recorder: topics it did not take
        in time} for every recorder (what its topic filter leaves out, or it is too slow).
        """
        wanted = set(topics)
        node = self.node

        def missing() -> dict[str, set[str]]:
            names = {n for n in self._node_names() if n in RECORDER_NODES}
            return {name: {t for t in wanted if not any(self.ours(i, name)
                                                       for i in node.get_subscriptions_info_by_topic(t))}
                    for name in names}

        try:
            self.spin_until(lambda: not any(missing().values()), timeout_s, "recorders")
        except GraphTimeout:
            pass
        return missing()

    def wait_for_subscribers(self, topic_counts: dict[str, int], timeout_s: float) -> None:
        """Until each topic has at least the given number of subscribers."""
        def missing():
            return {t for t, n in topic_counts.items() if self.node.count_subscribers(t) < n}

        self._discover(missing, "subscribers of", timeout_s)

    def _discover(self, missing_now: Callable[[], set], what: str, timeout_s: float) -> None:
        left: set = set()

        def done() -> bool:
            nonlocal left
            left = missing_now()
            return not left

        try:
            self.spin_until(done, timeout_s, what)
        except GraphTimeout:
            raise GraphTimeout(f"{what} {sorted(left)} not up after {timeout_s:g} s") from None


def private_client(name: str, launcher, nodes: Iterable[str], domain_id: int | None = None,
                   tries: int = 5, namespace: str = "/") -> tuple[GraphClient, dict[str, str]]:
    """A GraphClient (watching `launcher`, in `namespace`) and the environment for node processes in a
    ROS domain of their own: `domain_id`, or a random private one (pbd_grasp.graph.processes.private_domain) where no
    node of `nodes` runs yet, tried up to `tries` times. Raises CellRunning when none was free."""
    for _ in range(1 if domain_id is not None else tries):
        domain, env = private_domain(domain_id)
        client = GraphClient(name, domain_id=domain, watch=ProcessWatch(launcher), namespace=namespace)
        try:
            client.refuse_other_cell(nodes)
            return client, env
        except CellRunning:
            client.close()
            if domain_id is not None:
                raise
    raise CellRunning(f"no free private ROS domain after {tries} tries (every one had one of {sorted(nodes)})")


def shared_client(name: str, launcher, nodes: Iterable[str], domain_id: int | None = None,
                  namespace: str = "/") -> tuple[GraphClient, dict[str, str]]:
    """A GraphClient (watching `launcher`, in `namespace`) and the environment for node processes that
    talk to nodes on other hosts (pbd_grasp.graph.processes.shared_domain: `domain_id` or ROS_DOMAIN_ID,
    the environment's discovery). Raises CellRunning when a node of `nodes` already runs there."""
    domain, env = shared_domain(domain_id)
    client = GraphClient(name, domain_id=domain, watch=ProcessWatch(launcher), namespace=namespace)
    try:
        client.refuse_other_cell(nodes)
    except BaseException:
        client.close()
        raise
    return client, env
