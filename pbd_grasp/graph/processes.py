"""Start the cell's node executables as OS processes, watch them, stop them: launch without `ros2 launch`.

Plain Python (no rclpy). Each process runs `<executable> --ros-args --params-file config/<node>.yaml
-p k:=v`, its output goes to `<log_dir>/<name>.log`, and it is stopped with SIGINT, then SIGTERM, then
SIGKILL; when one of them ended by a signal (SIGKILL: no chance to clean up), the shared-memory files
it left in /dev/shm are removed with Fast DDS's own `fastdds shm clean`. `ProcessWatch` notices a node
that exited or was stopped (SIGSTOP); `private_domain` gives node processes a ROS domain of their own
on this machine, `shared_domain` one that other hosts can join (the cell split over hosts:
`CELL_NODES`, the `SIDES`, `expand_nodes`).
"""
from __future__ import annotations

import json
import os
import random
import shutil
import signal
import subprocess
import sys
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from pbd_grasp.infra import procfs, safefile
from pbd_grasp.infra.resources import config_path, share_dir
from pbd_grasp.parameters import load_node_params
from pbd_grasp.parameters.cell_container import FAILED_PREFIX, HOSTABLE, LANE


class NodeDied(RuntimeError):
    """A node process exited (or stopped answering) while the cell needed it."""

    def __init__(self, name: str, returncode: int | None, last_lines: str):
        self.name, self.returncode, self.last_lines = name, returncode, last_lines
        state = "hangs" if returncode is None else f"exited with code {returncode}"
        super().__init__(f"node '{name}' {state}; its last log lines:\n{last_lines}")


class RemoteNodeLost(NodeDied):
    """A node on another host that the command relies on left the ROS graph (its process ended, or its
    host is unreachable for its discovery lease)."""

    def __init__(self, name: str, domain_id: int):
        self.name, self.returncode, self.last_lines = name, None, ""
        RuntimeError.__init__(self, f"node '{name}' (on another host) left the ROS graph of ROS_DOMAIN_ID="
                                    f"{domain_id}: it ended or its host is unreachable")


# The prefix that ends a started process with SIGTERM when its launcher dies ([] without setpriv).
PARENT_DEATH_SIGNAL = ["setpriv", "--pdeathsig", "TERM"] if shutil.which("setpriv") else []

def find_executable(node: str) -> str:
    """Path of a node's executable: on PATH (the venv), else the colcon install's lib/pbd_grasp."""
    found = shutil.which(node)
    if found:
        return found
    candidate = share_dir() / "install" / "pbd_grasp" / "lib" / "pbd_grasp" / node
    if candidate.is_file():
        return str(candidate)
    raise FileNotFoundError(f"no executable for node '{node}' on PATH; run `make setup` and `. ./env.sh`")


def _yaml_string(value: str) -> str:
    """`value` as one double-quoted YAML scalar (a JSON string is one; non-ASCII characters as they are)."""
    return json.dumps(value, ensure_ascii=False)


def namespace_args(namespace: str) -> list[str]:
    """The remapping that puts a process's nodes into `namespace` (none for "/")."""
    return ["-r", f"__ns:={namespace}"] if namespace != "/" else []


def ros_arguments(node: str, params: dict | None = None, params_file: str | Path | None = None,
                  namespace: str = "/") -> list[str]:
    """`--ros-args` for a node: its namespace (`-r __ns:=`, unless "/"), its config YAML (when present)
    then `-p name:=value` overrides.

    rcl parses each value as YAML: strings (a user's path) go as double-quoted YAML scalars (JSON's
    escapes), so no character changes their meaning (` #` began a comment, `: ` a mapping, a newline or a
    quote broke the parse, digits became a number)."""
    args = ["--ros-args", *namespace_args(namespace)]
    file = Path(params_file) if params_file else config_path(node)
    if file.is_file():
        args += ["--params-file", str(file)]
    for key, value in (params or {}).items():
        if isinstance(value, bool):
            text = "true" if value else "false"
        elif isinstance(value, (list, tuple)):
            text = "[" + ",".join(_yaml_string(v) if isinstance(v, str) else str(v) for v in value) + "]"
        elif isinstance(value, str):
            text = _yaml_string(value)
        else:
            text = str(value)
        args += ["-p", f"{key}:={text}"]
    return args


@dataclass
class NodeProcess:
    """One running node executable (hosts: the nodes of a `cell_container` process, else ())."""

    name: str
    popen: subprocess.Popen
    log_path: Path
    hosts: tuple[str, ...] = ()

    @property
    def alive(self) -> bool:
        return self.popen.poll() is None

    def dead_name(self) -> str:
        """Who died: the name, or for a container the hosted node its last lines name as failed
        ('<node> (in <name>)'), else '<name> (<hosted nodes>)'."""
        if not self.hosts:
            return self.name
        for line in reversed(self.tail(40).splitlines()):
            if line.startswith(FAILED_PREFIX):
                node = line[len(FAILED_PREFIX):].split("'")[1]
                return f"{node} (in {self.name})"
        return f"{self.name} ({', '.join(self.hosts)})"

    def tail(self, lines: int = 15) -> str:
        """The last `lines` lines the process printed."""
        try:
            text = self.log_path.read_text(errors="replace")
        except OSError:
            return ""
        return "\n".join(text.splitlines()[-lines:])


@dataclass
class Launcher:
    """Starts node processes and always stops them (use as a context manager)."""

    log_dir: Path
    env: dict[str, str] | None = None
    processes: list[NodeProcess] = field(default_factory=list)
    root: Path | None = None  # the folder the user named that holds log_dir (default: log_dir itself)
    namespace: str = "/"  # the ROS namespace of the nodes it starts (the cell's)

    def __post_init__(self):
        self.log_dir = Path(self.log_dir)
        self.root = Path(self.root) if self.root is not None else self.log_dir
        safefile.folder(self.log_dir, self.root)  # never through a planted link (logs -> elsewhere)

    def start(
        self,
        node: str,
        params: dict | None = None,
        name: str | None = None,
        params_file: str | Path | None = None,
        extra_args: Iterable[str] = (),
    ) -> NodeProcess:
        """Start executable `node`; `name` (default: node) labels its log and errors."""
        return self.run(name or node, [find_executable(node), *extra_args,
                                       *ros_arguments(node, params, params_file, self.namespace)])

    def start_composed(self, label: str, nodes: dict[str, dict | None]) -> NodeProcess:
        """Start one `cell_container` process labelled `label` hosting `nodes` (node -> its overrides,
        as `start`'s params): its parameters are one file, <log_dir>/<label>.params.yaml, with every
        hosted node's section of config/<node>.yaml updated by its overrides, and the container's
        `nodes`. ValueError naming a node no container hosts."""
        unknown = [n for n in nodes if n not in HOSTABLE]
        if unknown:
            raise ValueError(f"a cell_container cannot host {unknown}: one of {', '.join(HOSTABLE)}")
        sections = {"/**/cell_container": {"ros__parameters": {"nodes": list(nodes)}}}
        for node, params in nodes.items():
            values = load_node_params(node) if config_path(node).is_file() else {}
            sections[f"/**/{node}"] = {"ros__parameters": {**values, **(params or {})}}  # in any namespace
        params_file = self.log_dir / f"{label}.params.yaml"
        params_file.write_text(yaml.safe_dump(sections, sort_keys=False))
        process = self.run(label, [find_executable("cell_container"), "--ros-args", *namespace_args(self.namespace),
                                   "--params-file", str(params_file)])
        process.hosts = tuple(nodes)
        return process

    def run(self, label: str, command: list[str]) -> NodeProcess:
        """Start any command as a watched node process labelled `label` (its log: <log_dir>/<label>.log).

        The process gets SIGTERM when this one dies, even by SIGKILL (setpriv --pdeathsig, util-linux;
        without setpriv it is left running then): a node stops as on Ctrl-C, a recorder finishes its
        bag. The signal comes when the launching thread ends, so launch from a thread that outlives
        the nodes (the main thread)."""
        log_path = self.log_dir / f"{label}.log"
        env = dict(os.environ if self.env is None else self.env)
        env.setdefault("PYTHONUNBUFFERED", "1")
        env.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(config_path("fastdds.xml")))  # 50 ms heartbeats
        env.setdefault("RCUTILS_LOGGING_BUFFERED_STREAM", "0")
        with safefile.create(log_path, root=self.root, replace=True) as log:
            popen = subprocess.Popen(
                [*PARENT_DEATH_SIGNAL, *command], stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                env=env, start_new_session=True,
            )
        process = NodeProcess(label, popen, log_path)
        self.processes.append(process)
        return process

    def check_alive(self) -> None:
        """Raise NodeDied for the first process that has exited."""
        for process in self.processes:
            if not process.alive:
                raise NodeDied(process.dead_name(), process.popen.returncode, process.tail())

    def stop(self, process: NodeProcess, timeout_s: float = 5.0, interrupted: bool = False) -> int | None:
        """Stop the process group: SIGCONT (a stopped process could not finish), SIGINT (unless
        `interrupted`: already sent), then SIGTERM, then SIGKILL; returns the exit code."""
        steps = ((None if interrupted else signal.SIGINT, timeout_s), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0))
        for sig, wait_s in steps:
            if not process.alive:
                break
            if sig is not None and not _signal(process, sig):
                break
            try:
                process.popen.wait(wait_s)
            except subprocess.TimeoutExpired:
                continue
        return process.popen.poll()

    def stop_all(self, timeout_s: float = 5.0) -> dict[str, int | None]:
        """Stop every process (all get SIGINT at once, then each is waited for); if any ended by a
        signal, remove the shared-memory files it could not (`clean_shared_memory`)."""
        for process in self.processes:
            if process.alive:
                _signal(process, signal.SIGINT)
        codes = {process.name: self.stop(process, timeout_s, interrupted=True) for process in self.processes}
        if any(code is not None and code < 0 for code in codes.values()):
            clean_shared_memory()
        return codes

    def __enter__(self) -> Launcher:
        return self

    def __exit__(self, *exc) -> None:
        self.stop_all()


def clean_shared_memory(timeout_s: float = 10.0) -> str:
    """Remove the /dev/shm segments and ports of Fast DDS participants whose process is gone (Fast DDS
    finds them by their locks: `fastdds shm clean`; the files of live processes stay). Returns the
    tool's report, '' when the tool is not installed here (another RMW) or did not answer in time."""
    script = Path(sys.prefix) / "tools" / "fastdds" / "fastdds.py"  # the fastdds wheel's tool in this venv
    command = [sys.executable, str(script)] if script.is_file() else [shutil.which("fastdds") or ""]
    if not command[0]:
        return ""
    try:
        done = subprocess.run([*command, "shm", "clean"], capture_output=True, text=True, timeout=timeout_s)
    except (OSError, subprocess.TimeoutExpired):
        return ""
    return done.stdout.strip()


def _signal(process: NodeProcess, sig: int) -> bool:
    """Send `sig` to the process group (after SIGCONT, so that a stopped process can act on it);
    False when the group is gone."""
    try:
        os.killpg(process.popen.pid, signal.SIGCONT)
        os.killpg(process.popen.pid, sig)
    except ProcessLookupError:
        return False
    return True


class ProcessWatch:
    """Raise NodeDied when a node process of `launcher` exits or is stopped (SIGSTOP: state T).

    may_finish: names of processes that may end on their own with exit code 0 (a player that has
    played its bag); any other exit is a death.
    """

    def __init__(self, launcher: Launcher, may_finish: Iterable[str] = ()):
        self.launcher = launcher
        self.may_finish = frozenset(may_finish)

    def check(self) -> None:
        for process in self.launcher.processes:
            code = process.popen.poll()
            if code is not None and not (code == 0 and process.name in self.may_finish):
                raise NodeDied(process.dead_name(), code, process.tail())
            if code is None and _stopped(process):
                raise NodeDied(process.dead_name(), None, process.tail())


def _stopped(process: NodeProcess) -> bool:
    try:
        return procfs.state(process.popen.pid) in ("T", "t")
    except OSError:
        return False


# Domains `private_domain` picks from: clear of the default 0 and of the test suite's 30-200.
PRIVATE_DOMAINS = (201, 232)


def private_domain(domain_id: int | None = None) -> tuple[int, dict[str, str]]:
    """(domain id, environment) for node processes private to one command: `domain_id`, or a random
    one of PRIVATE_DOMAINS, with localhost-only discovery."""
    domain = random.randint(*PRIVATE_DOMAINS) if domain_id is None else int(domain_id)
    return domain, dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")


def shared_domain(domain_id: int | None = None) -> tuple[int, dict[str, str]]:
    """(domain id, environment) for node processes that talk to nodes on other hosts: `domain_id`, else the
    environment's ROS_DOMAIN_ID (ROS's default 0), with the environment's discovery settings
    (ROS_AUTOMATIC_DISCOVERY_RANGE, ROS_STATIC_PEERS) as they are."""
    domain = int(os.environ.get("ROS_DOMAIN_ID") or 0) if domain_id is None else int(domain_id)
    return domain, dict(os.environ, ROS_DOMAIN_ID=str(domain))


def discovery(env: dict[str, str]) -> str:
    """How the nodes of `env` find others, for messages: its discovery range and static peers."""
    text = f"ROS_AUTOMATIC_DISCOVERY_RANGE={env.get('ROS_AUTOMATIC_DISCOVERY_RANGE') or 'SUBNET (default)'}"
    if env.get("ROS_STATIC_PEERS"):
        text += f", ROS_STATIC_PEERS={env['ROS_STATIC_PEERS']}"
    return text


# The cell's nodes (the demonstration starts them in this order: the recorder first, so that it sees every
# topic from its first message) and its two sides, which may run on different hosts.
CELL_NODES = ("recorder", "hand_sim", "hybrid_controller", "glove", "grasp_classifier", "object_recognizer",
              "grasp_mapper")
SIDES = {"robot": ("hand_sim", "hybrid_controller"),
         "teacher": ("glove", "grasp_classifier", "object_recognizer", "grasp_mapper")}


# --compose: which nodes share a process ('none': one process per node, the paper's cell and the default).
COMPOSE = {"none": (), "lane": LANE}
COMPOSED_LABEL = "lane"  # the log and process name of the composed lane
COMPOSE_HELP = ("lane: hand_sim and hybrid_controller as two nodes of one process (cell_container: the same "
                "topics, one executor); none: each node its own process")


def start_nodes(launcher: Launcher, nodes: dict[str, dict | None], compose: str = "none") -> None:
    """Start `nodes` (node -> its overrides) in their order; with compose 'lane' the lane's nodes
    (COMPOSE) that are among them run as one `cell_container` process labelled COMPOSED_LABEL, started
    in the place of the first of them. ValueError naming an unknown compose."""
    if compose not in COMPOSE:
        raise ValueError(f"unknown --compose {compose!r}: one of {', '.join(COMPOSE)}")
    composed = {n: p for n, p in nodes.items() if n in COMPOSE[compose]}
    if len(composed) < 2:
        composed = {}
    for node, params in nodes.items():
        if node not in composed:
            launcher.start(node, params)
        elif node == next(iter(composed)):
            launcher.start_composed(COMPOSED_LABEL, composed)


def expand_nodes(names: Iterable[str]) -> tuple[str, ...]:
    """Node names with the SIDES ('robot', 'teacher') replaced by their nodes, each once, in the order of
    CELL_NODES; ValueError naming an unknown name."""
    wanted: set[str] = set()
    for name in names:
        if name in SIDES:
            wanted.update(SIDES[name])
        elif name in CELL_NODES:
            wanted.add(name)
        else:
            raise ValueError(f"unknown node {name!r}: one of {', '.join(CELL_NODES + tuple(SIDES))}")
    return tuple(n for n in CELL_NODES if n in wanted)
