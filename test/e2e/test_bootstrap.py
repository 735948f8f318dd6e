"""Re-running the bootstrap when nothing changed does nothing but rewrite env.sh."""
import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_second_bootstrap_is_a_no_op():
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    done = subprocess.run(["bash", str(ROOT / "scripts" / "bootstrap.sh")], capture_output=True, text=True,
                          env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines() == ["bootstrap: ready (. ./env.sh)"], done.stdout
    assert (ROOT / "env.sh").read_text().count("AMENT_PREFIX_PATH") == 1
