"""Argument types of the `pbd-grasp` verbs, benchmarks and experiments: each checks its value when the
command line is parsed, so a wrong one ends in argparse's one-line error (exit code 2) before anything
starts.

`count(0, 100)`, `number(0.0, 10.0, open_low=True)` give argparse `type=` callables; `out_dir`,
`out_file`, `in_file`, `in_dir` check paths; `sqlite_db` checks a grasp-experience database path.
Light: only the standard library and pbd_grasp.limits (the help of every verb stays fast).
"""
from __future__ import annotations

import argparse
import math
import os
import tempfile
from pathlib import Path

from pbd_grasp import limits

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


def out_dir(text: str) -> Path:
    """A folder to write into (created if missing)."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{path} exists and is not a folder")
    why = _writable(path)
    if why:
        raise argparse.ArgumentTypeError(why)
    return path


def out_file(text: str) -> Path:
    """A file to write (its folder is created if missing; it may exist and is then replaced)."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{path} is a folder, not a file")
    if path.exists() and not os.access(path, os.W_OK):
        raise argparse.ArgumentTypeError(f"{path} is not writable")
    why = _writable(path.parent if str(path.parent) else Path("."))
    if why:
        raise argparse.ArgumentTypeError(why)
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
