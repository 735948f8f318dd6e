"""docs/CLI.md is the help of every verb as the code prints it today."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_the_cli_reference_is_what_the_parsers_print():
    printed = subprocess.run([sys.executable, "-m", "pbd_grasp.cli._reference"], capture_output=True, text=True,
                             timeout=120, check=True).stdout
    assert "## `pbd-grasp demo`" in printed and "### `pbd-grasp bench sweep`" in printed
    assert (ROOT / "docs" / "CLI.md").read_text() == printed, \
        "docs/CLI.md is stale: python -m pbd_grasp.cli._reference > docs/CLI.md"


def test_the_list_of_verbs_read_from_the_sources_is_what_the_verbs_register():
    """`pbd-grasp --help` lists the verbs without importing them: each help line read from a verb's
    source equals the one its parser registers, and a run imports only the verb it runs."""
    import argparse

    from pbd_grasp.cli import EVERY_VERB, build_parser

    def verbs(parser):
        action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        return [(choice.dest, choice.help) for choice in action._choices_actions]

    assert verbs(build_parser(None)) == verbs(build_parser(EVERY_VERB))
    script = ("import sys; from pbd_grasp.cli import build_parser; build_parser('laws'); "
              "print(sorted(m for m in sys.modules if m.startswith('pbd_grasp.cli.')))")
    imported = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60,
                              check=True).stdout
    assert imported.strip() == "['pbd_grasp.cli.laws']"
