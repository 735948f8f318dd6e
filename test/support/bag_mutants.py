"""Seeded mutants of the sample bags (bags/<grasp>/) for the bag fuzzer (test/fuzz/test_bag_fuzz.py).

A mutant is a damaged copy of one sample bag folder: its .mcap file truncated, bit-flipped or with
a chunk zeroed, its metadata.yaml broken, missing or lying (negative or 31-year durations, wrong
counts), an empty .mcap file, a second .mcap file, or a folder that is no bag at all (empty, a
FIFO or a directory named bag_0.mcap). `make(kind, source, dest, rng)` builds one; `MCAP_DAMAGE`
names the kinds after which a refusal must name the .mcap file and a byte offset.
"""
from __future__ import annotations

import os
import random
import shutil
from pathlib import Path

import yaml
from mcap.reader import make_reader

MCAP_DAMAGE = ("truncate", "truncate_tail", "bit_flip", "byte_flips", "zero_chunk", "zero_range",
               "first_chunk", "chunk_header", "summary_flip", "empty_mcap")
METADATA_DAMAGE = ("meta_garbage", "meta_cut", "meta_missing", "meta_negative_duration",
                   "meta_31_years", "meta_count", "meta_start")
OTHER = ("second_mcap", "listed_second_mcap", "empty_folder", "readme_folder", "fifo_mcap",
         "directory_mcap", "metadata_directory")
KINDS = MCAP_DAMAGE + METADATA_DAMAGE + OTHER


def chunk_ranges(path: Path) -> list[tuple[int, int]]:
    """(offset, length) of each chunk record of an intact file (mcap's summary)."""
    with open(path, "rb") as f:
        return sorted((c.chunk_start_offset, c.chunk_length) for c in make_reader(f).get_summary().chunk_indexes)


def _edit(path: Path, edit) -> None:
    data = bytearray(path.read_bytes())
    edit(data)
    path.write_bytes(bytes(data))


def _flip(data: bytearray, offset: int, rng: random.Random) -> None:
    data[offset] ^= 1 << rng.randrange(8)


def _meta(bag: Path, change) -> None:
    path = bag / "metadata.yaml"
    doc = yaml.safe_load(path.read_text())
    change(doc["rosbag2_bagfile_information"])
    path.write_text(yaml.safe_dump(doc, sort_keys=False))


def make(kind: str, source: Path, dest: Path, rng: random.Random) -> Path:
    """Copy bag folder `source` to `dest` and damage it as `kind` says; returns the bag path to open."""
    shutil.copytree(source, dest)
    mcap = dest / "bag_0.mcap"
    size = mcap.stat().st_size
    chunks = chunk_ranges(mcap)
    data_end = chunks[-1][0] + chunks[-1][1]
    if kind == "truncate":
        os.truncate(mcap, rng.randrange(1, size))
    elif kind == "truncate_tail":  # inside the summary / footer
        os.truncate(mcap, rng.randrange(data_end, size))
    elif kind == "bit_flip":
        _edit(mcap, lambda d: _flip(d, rng.randrange(size), rng))
    elif kind == "byte_flips":
        places = rng.sample(range(size), rng.randint(2, 16))
        _edit(mcap, lambda d: [d.__setitem__(i, rng.randrange(256)) for i in places])
    elif kind == "zero_chunk":
        offset, length = rng.choice(chunks)
        _edit(mcap, lambda d: d.__setitem__(slice(offset, offset + length), bytes(length)))
    elif kind == "zero_range":
        start, length = rng.randrange(size), rng.randint(16, 4096)
        _edit(mcap, lambda d: d.__setitem__(slice(start, start + length), bytes(len(d[start:start + length]))))
    elif kind == "first_chunk":
        offset, length = chunks[0]
        _edit(mcap, lambda d: _flip(d, rng.randrange(offset + 9, offset + length), rng))
    elif kind == "chunk_header":  # opcode, length or time range of a chunk
        offset, _ = rng.choice(chunks)
        _edit(mcap, lambda d: _flip(d, offset + rng.randrange(0, 25), rng))
    elif kind == "summary_flip":
        _edit(mcap, lambda d: _flip(d, rng.randrange(data_end, size - 8), rng))
    elif kind == "empty_mcap":
        mcap.write_bytes(b"")
    elif kind == "meta_garbage":
        (dest / "metadata.yaml").write_bytes(bytes(rng.randrange(256) for _ in range(rng.randint(1, 400))))
    elif kind == "meta_cut":
        text = (dest / "metadata.yaml").read_text()
        (dest / "metadata.yaml").write_text(text[: rng.randrange(len(text))])
    elif kind == "meta_missing":
        (dest / "metadata.yaml").unlink()
    elif kind == "meta_negative_duration":
        _meta(dest, lambda m: m["duration"].__setitem__("nanoseconds", -rng.randint(1, 10**10)))
    elif kind == "meta_31_years":
        _meta(dest, lambda m: m["duration"].__setitem__("nanoseconds", 31 * 365 * 86400 * 10**9))
    elif kind == "meta_count":
        _meta(dest, lambda m: m["topics_with_message_count"][rng.randrange(3)].__setitem__(
            "message_count", rng.randint(0, 5000)))
    elif kind == "meta_start":
        _meta(dest, lambda m: m["starting_time"].__setitem__("nanoseconds_since_epoch", rng.randint(0, 2**62)))
    elif kind == "second_mcap":
        shutil.copy(mcap, dest / "bag_1.mcap")
    elif kind == "listed_second_mcap":
        shutil.copy(mcap, dest / "bag_1.mcap")
        _meta(dest, lambda m: m["files"].append(dict(m["files"][0], path="bag_1.mcap")))
    elif kind == "empty_folder":
        shutil.rmtree(dest)
        dest.mkdir()
    elif kind == "readme_folder":
        shutil.rmtree(dest)
        dest.mkdir()
        (dest / "README.md").write_text("not a bag\n")
    elif kind == "fifo_mcap":
        mcap.unlink()
        os.mkfifo(mcap)
    elif kind == "directory_mcap":
        mcap.unlink()
        mcap.mkdir()
    elif kind == "metadata_directory":
        (dest / "metadata.yaml").unlink()
        (dest / "metadata.yaml").mkdir()
    else:
        raise ValueError(f"unknown mutant kind {kind!r}")
    return dest
