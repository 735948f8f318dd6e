"""Argument types of the `pbd-grasp` verbs, benchmarks and experiments: each checks its value when the
command line is parsed, so a wrong one ends in argparse's one-line error (exit code 2) before anything
starts.

`count(0, 100)`, `number(0.0, 10.0, open_low=True)` give argparse `type=` callables; `out_dir`,
`out_file`, `in_file`, `in_dir` check paths; `sqlite_db` checks a grasp-experience database path;
`scheduler` a Dask scheduler address; `ros_namespace` a ROS namespace.
Light: only the standard library and pbd_grasp.robot.limits (the help of every verb stays fast).
"""
from __future__ import annotations

import argparse
import math
import os
import re
import tempfile
from pathlib import Path

from pbd_grasp.robot import limits

UINT32_MAX = 2**32 - 1
# ROS_DOMAIN_ID: 0..232 is what Fast DDS maps to UDP ports on Linux.
DOMAIN_ID_MAX = 232


def count(low: int = 0, high: int = UINT32_MAX):
    """A whole number within [low, high]."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be within [{low}, {high}], got {value}")
        return value
    parse.__name__ = "count"
    return parse


def number(low: float = -math.inf, high: float = math.inf, open_low: bool = False):
    """A finite number within [low, high] (or (low, high] with open_low)."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
        if value < low or value > high or open_low and value == low:
            bounds = f"{'(' if open_low else '['}{low:g}, {high:g}]"
            raise argparse.ArgumentTypeError(f"must be within {bounds}, got {value:g}")
        return value
    parse.__name__ = "number"
    return parse


seed = count(0, UINT32_MAX)
domain_id = count(0, DOMAIN_ID_MAX)
workers = count(0, 256)
angle = number(-limits.MAX_ANGLE_RAD, limits.MAX_ANGLE_RAD)
timeout_s = number(0.0, limits.MAX_WAIT_S, open_low=True)
rate = number(0.0, 1000.0, open_low=True)


def _writable(folder: Path) -> str:
    """'' if files can be created in `folder` (creating it), else why not."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        return f"cannot write in {folder}: {exc.strerror or exc}"
    return ""


def _refuse(problem: str) -> None:
    if problem:
        raise argparse.ArgumentTypeError(problem)


def _parent(path: Path) -> Path:
    return path.parent if str(path.parent) else Path(".")


def out_dir(text: str) -> Path:
    """A folder to write into (created if missing)."""
    path = Path(text)
    _refuse(f"{path} exists and is not a folder" if path.exists() and not path.is_dir() else _writable(path))
    return path


def new_dir(text: str) -> Path:
    """A folder that does not exist yet, to be made in a writable place (a bag folder)."""
    path = Path(text)
    _refuse(f"{path} exists: choose a new folder" if path.exists() else _writable(_parent(path)))
    return path


def out_file(text: str) -> Path:
    """A file to write (its folder is created if missing; it may exist and is then replaced)."""
    path = Path(text)
    if path.is_dir():
        _refuse(f"{path} is a folder, not a file")
    if path.exists() and not os.access(path, os.W_OK):
        _refuse(f"{path} is not writable")
    _refuse(_writable(_parent(path)))
    return path


def in_file(text: str) -> Path:
    """An existing regular file that can be read."""
    path = Path(text)
    if not path.is_file() or not os.access(path, os.R_OK):
        raise argparse.ArgumentTypeError(f"{path} is not a readable file")
    return path


def in_dir(text: str) -> Path:
    """An existing folder."""
    path = Path(text)
    if not path.is_dir():
        raise argparse.ArgumentTypeError(f"{path} is not a folder")
    return path


SQLITE_MAGIC = b"SQLite format 3\x00"


def sqlite_db(text: str) -> Path:
    """A grasp-experience database: an SQLite file that is writable, or a new file in a writable folder."""
    path = Path(text)
    if os.path.islink(path):  # dangling or not: sqlite would create or change the file it points to
        raise argparse.ArgumentTypeError(f"{path} is a symbolic link (to {os.readlink(path)}): name the file itself")
    if path.exists():
        if not path.is_file():
            raise argparse.ArgumentTypeError(f"{path} is not a file")
        try:
            with open(path, "rb") as f:
                head = f.read(len(SQLITE_MAGIC))
        except OSError as exc:
            raise argparse.ArgumentTypeError(f"cannot read {path}: {exc.strerror or exc}") from None
        if head and head != SQLITE_MAGIC:
            raise argparse.ArgumentTypeError(f"{path} is not an SQLite database")
        if not os.access(path, os.W_OK) or not os.access(path.parent, os.W_OK):
            raise argparse.ArgumentTypeError(f"{path} is not writable (the database and its folder must be)")
        return path
    return out_file(text)


LOCAL_SCHEDULER = "local:"
MAX_LOCAL_WORKERS = 256


def scheduler(text: str) -> str:
    """A Dask scheduler to run sweeps on: 'tcp://HOST:PORT' or 'tls://HOST:PORT' (a running `dask
    scheduler`; TLS: docs/exposure.md) or 'local:N'
    (a LocalCluster of N worker processes on this machine, 1 <= N <= 256); returned as given."""
    from urllib.parse import urlsplit

    if text.startswith(LOCAL_SCHEDULER):
        try:
            count(1, MAX_LOCAL_WORKERS)(text[len(LOCAL_SCHEDULER):])
        except argparse.ArgumentTypeError as exc:
            raise argparse.ArgumentTypeError(f"local:N, N worker processes: {exc}") from None
        return text
    try:
        parts = urlsplit(text)
        port = parts.port
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"not a scheduler address {text!r}: {exc}") from None
    if parts.scheme not in ("tcp", "tls") or not parts.hostname or port is None or parts.path not in ("", "/"):
        raise argparse.ArgumentTypeError(f"not tcp://HOST:PORT, tls://HOST:PORT or local:N: {text!r}")
    return text


_NAME_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class InvalidNamespace(argparse.ArgumentTypeError, ValueError):
    """A namespace that is not a valid ROS name (argparse's exit 2 on the command line, a ValueError
    in Python)."""


def ros_namespace(text: str) -> str:
    """A ROS 2 namespace ("/", "/cell2", "/lab/cell2"; a leading "/" is added when missing).
    InvalidNamespace naming it when it is not a valid ROS name: tokens of
    letters, digits and underscores, none starting with a digit, no empty token, no "~" or "{}"."""
    name = text if text.startswith("/") else "/" + text
    tokens = name[1:].split("/") if name != "/" else []
    if not all(_NAME_TOKEN.fullmatch(t) for t in tokens):
        raise InvalidNamespace(f"namespace {text!r} is not a valid ROS name (tokens of letters, digits and "
                                         "'_' separated by '/', none starting with a digit)")
    return name


def add_executor_arguments(parser, workers_default: int = 2) -> None:
    """--workers N (local worker processes) or --scheduler (a Dask cluster): where a sweep's jobs run."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=workers, default=workers_default,
                       help=f"local worker processes (0 = in this process; default {workers_default})")
    where.add_argument("--scheduler", type=scheduler, metavar="tls://HOST:PORT|tcp://HOST:PORT|local:N",
                       help="run the jobs on a Dask cluster: a running `dask scheduler` and its `dask worker`s "
                            "(README: more than one machine), or local:N, a LocalCluster of N worker processes "
                            "here; the client alone writes the database")
