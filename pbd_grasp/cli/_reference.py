"""The reference of every `pbd-grasp` verb, benchmark and experiment, generated from their argparse
parsers (so it cannot drift from the code): `python -m pbd_grasp.cli._reference > docs/CLI.md`.
test/unit/test_cli_reference.py checks that docs/CLI.md is what this prints."""
from __future__ import annotations

import argparse
import os

WIDTH = 100  # the help's line width, fixed so the file does not depend on the terminal


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    return {name: sub for action in parser._actions if isinstance(action, argparse._SubParsersAction)
            for name, sub in action.choices.items()}


def _sections(parser: argparse.ArgumentParser, name: str, depth: int) -> list[str]:
    parts = [f"{'#' * depth} `{name}`", "", "```text", parser.format_help().rstrip(), "```", ""]
    for sub_name, sub in _subcommands(parser).items():
        parts += _sections(sub, f"{name} {sub_name}", depth + 1)
    return parts


def reference() -> str:
    """docs/CLI.md: the help of the command and of each verb (and each verb's sub-verbs), in order."""
    os.environ["COLUMNS"] = str(WIDTH)
    from pbd_grasp.cli import build_parser

    parser = build_parser()
    lines = ["# The `pbd-grasp` command line", "",
             "Generated from the parsers by `python -m pbd_grasp.cli._reference > docs/CLI.md`; do not edit by "
             "hand (test/unit/test_cli_reference.py fails when it differs from the code).", ""]
    lines += _sections(parser, "pbd-grasp", 2)
    return "\n".join(lines).rstrip() + "\n"


if __name__ == "__main__":
    print(reference(), end="")
