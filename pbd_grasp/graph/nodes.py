"""`pbd-grasp nodes`: some of the cell's nodes on this host, for a cell that spans hosts.

`serve(nodes)` starts the node executables (each with its config/<node>.yaml) in the shared ROS domain
(`--domain-id` or ROS_DOMAIN_ID, the environment's discovery settings), refuses to start beside nodes of the
same names already on the domain (another cell: two would answer each other's requests), says when they are
on the graph and then keeps them running until it is stopped (Ctrl-C, SIGTERM) or one of them dies
(NodeDied, named with its last log lines). The orchestrating command on the other host (`pbd-grasp demo
--external ...`, `pbd-grasp grasp --external ...`) finds their roles' contracts there and starts the rest.
"""
from __future__ import annotations

from pathlib import Path

from pbd_grasp.graph.client import START_S, shared_client
from pbd_grasp.graph.processes import Launcher, discovery, start_nodes

WATCH_S = 1.0  # spin period while serving [s]


def serve(nodes: tuple[str, ...], log_dir: Path, domain_id: int | None = None, progress=print,
          namespace: str = "/", compose: str = "none") -> None:
    """Start `nodes` in `namespace` (compose 'lane': the lane's two in one process, processes.start_nodes) and
    keep them running until an exception: NodeDied (checked every WATCH_S [s]), CellRunning, GraphTimeout,
    KeyboardInterrupt; the processes are always stopped on the way out."""
    with Launcher(log_dir, namespace=namespace) as launcher:
        client, launcher.env = shared_client("pbd_grasp_nodes", launcher, nodes, domain_id, namespace)
        with client:
            where = discovery(launcher.env)
            if launcher.env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "").upper() in ("LOCALHOST", "OFF"):
                progress(f"nodes: warning: {where}: nodes on other hosts will not find these (unset it or set "
                         f"SUBNET)")
            start_nodes(launcher, dict.fromkeys(nodes), compose)
            client.wait_for_nodes(nodes, START_S)
            client.refuse_twins(nodes)
            progress(f"nodes: {', '.join(nodes)} up in namespace {namespace} of ROS_DOMAIN_ID="
                     f"{client.context.get_domain_id()} ({where}); "
                     f"logs in {log_dir}; Ctrl-C stops them")
            while True:
                client.spin_for(WATCH_S)
