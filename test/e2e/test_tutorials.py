"""Every page of docs/tutorials works as written: its blocks marked `bash runnable` or `python runnable`
run in order, in a fresh folder that sees the checkout's files (config/, examples/, models/, bags/, ...),
on the session's private ROS domain. A line followed by `# ci: <line>` runs as that line instead (a small
size where the page gives the real one). A block fails the page when it exits non-zero. What a block
leaves running in the background (a cell a later block drives) is stopped when the page ends."""
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = sorted((ROOT / "docs" / "tutorials").glob("*.md"))
BLOCK = re.compile(r"^```(bash|python) runnable\n(.*?)^```", re.S | re.M)
CI_LINE = re.compile(r"^\s*# ci: (.*)$")
BLOCK_TIMEOUT_S = 600


def blocks(page: Path) -> list[tuple[str, str]]:
    """The runnable blocks of a page as (language, code), `# ci:` lines applied."""
    found = []
    for language, code in BLOCK.findall(page.read_text()):
        lines = []
        for line in code.splitlines():
            ci = CI_LINE.match(line)
            if ci and lines:
                lines[-1] = ci.group(1)
            elif not ci:
                lines.append(line)
        found.append((language, "\n".join(lines) + "\n"))
    return found


def test_every_tutorial_has_runnable_blocks_and_the_ci_lines_apply(tmp_path):
    assert PAGES, "docs/tutorials has no page"
    for page in PAGES:
        assert blocks(page), f"{page.name} has no runnable block"
    sample = tmp_path / "sample.md"
    sample.write_text("```bash runnable\npbd-grasp learn --approaches 1377\n# ci: pbd-grasp learn --approaches 9\n```\n"
                      "```bash\nnot run\n```\n")
    assert blocks(sample) == [("bash", "pbd-grasp learn --approaches 9\n")]


@pytest.mark.parametrize("page", PAGES, ids=[p.stem for p in PAGES])
def test_the_tutorial_runs_as_written(page, tmp_path, ros_env):
    work = tmp_path / "work"
    work.mkdir()
    for entry in ROOT.iterdir():  # the checkout's files, read-only by convention; outputs land in work/
        if entry.name not in {".git", "out", "build", "install", "log"}:
            (work / entry.name).symlink_to(entry)
    env = dict(os.environ, HOME=str(tmp_path / "home"), PIP_NO_INDEX="1")
    groups = []
    try:
        for number, (language, code) in enumerate(blocks(page), 1):
            command = ["bash", "-euo", "pipefail", "-c", code] if language == "bash" else [sys.executable, "-c", code]
            # output into files, not pipes: a process the block left in the background keeps a pipe open,
            # and a block that failed early would then be waited for until the timeout
            out, err = tmp_path / f"block{number}.out", tmp_path / f"block{number}.err"
            with out.open("w") as stdout, err.open("w") as stderr:
                block = subprocess.Popen(command, cwd=work, env=env, stdout=stdout, stderr=stderr,
                                         start_new_session=True)
                groups.append(block.pid)
                block.wait(timeout=BLOCK_TIMEOUT_S)
            assert block.returncode == 0, (f"{page.name}, block {number} exited {block.returncode}:\n{code}\n"
                                           f"--- stdout ---\n{out.read_text()[-3000:]}\n"
                                           f"--- stderr ---\n{err.read_text()[-3000:]}")
    finally:
        for group in groups:  # the block's session: its background processes too
            stop_group(group)


def stop_group(group: int, timeout_s: float = 20.0) -> None:
    """SIGTERM a process group (the cell's nodes stop on it), SIGKILL what is left after timeout_s."""
    deadline = time.monotonic() + timeout_s
    sig = signal.SIGTERM
    while True:
        try:
            os.killpg(group, sig)
        except ProcessLookupError:
            return
        sig = signal.SIGKILL if time.monotonic() > deadline else 0  # 0: is anything of it still alive?
        time.sleep(0.1)
