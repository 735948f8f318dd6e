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
