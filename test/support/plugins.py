"""Plug-in packages installed as a user would: `pip install --no-deps --no-build-isolation` of a folder
with a pyproject.toml into a temporary target put on PYTHONPATH (nothing downloaded, the venv stays
as it was). The user's example law (examples/my_control_law) and the deliberately broken laws
(test/support/broken_law)."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MY_LAW = ROOT / "examples" / "my_control_law"
BROKEN_LAWS = Path(__file__).resolve().parent / "broken_law"


def install(target: Path, *packages: Path) -> dict[str, str]:
    """Install `packages` into `target`; the environment that sees them (PYTHONPATH first)."""
    for package in packages:
        done = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation",
                               "--no-index", "--quiet", "--target", str(target), str(package)],
                              capture_output=True, text=True, timeout=300, cwd=target.parent)
        assert done.returncode == 0, f"pip install {package} failed:\n{done.stderr[-3000:]}"
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(target), env.get("PYTHONPATH", "")) if p)
    return env
