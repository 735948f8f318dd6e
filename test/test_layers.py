"""The layers of the package, as the tree shows them: plain modules never load rclpy, the CLI's help is
light, and the benchmarks never import the CLI."""
import ast
import json
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "pbd_grasp"
# The packages that may use rclpy: the nodes, the rclpy layer they share, and the graph client.
ROS_PACKAGES = ("pbd_grasp.nodes", "pbd_grasp.ros", "pbd_grasp.graph")
HEAVY = ("rclpy", "mujoco", "cv2", "matplotlib", "dask", "distributed")


def run_python(code: str) -> dict:
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def plain_modules() -> list[str]:
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        if not name.startswith(ROS_PACKAGES) and not name.endswith("__main__"):
            names.append(name)
    return names


def test_no_plain_module_loads_rclpy():
    modules = plain_modules()
    assert len(modules) > 60 and "pbd_grasp.sim.simulator" in modules and "pbd_grasp.lockstep" in modules
    found = run_python(f"""
import importlib, json, sys
culprits = []
for name in {modules!r}:
    importlib.import_module(name)
    if "rclpy" in sys.modules:
        culprits.append(name)
        break
print(json.dumps(culprits))
""")
    assert found == [], f"{found[0]} loads rclpy"


def test_help_of_every_verb_loads_neither_rclpy_nor_mujoco_opencv_matplotlib_or_dask():
    loaded = run_python(f"""
import contextlib, io, json, sys
from pbd_grasp.cli import build_parser
parser = build_parser()
verbs = list(parser._subparsers._group_actions[0].choices)
inner = {{v: list(a.choices) for v in ("bench", "evaluate")
         for a in parser._subparsers._group_actions[0].choices[v]._subparsers._group_actions}}
seen = {{}}
for argv in [["--help"]] + [[v, "--help"] for v in verbs] + [[v, w, "--help"] for v in inner for w in inner[v]]:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):
        parser.parse_args(argv)
    seen[" ".join(argv)] = sorted(m for m in {HEAVY!r} if m in sys.modules)
print(json.dumps(seen))
""")
    assert len(loaded) > 20  # every verb, benchmark and experiment was asked for its help
    heavy = {argv: mods for argv, mods in loaded.items() if mods}
    assert not heavy, f"--help loads {heavy}"


def test_the_benchmarks_never_import_the_command_line():
    for path in (PACKAGE / "bench").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [node.module or ""] if isinstance(node, ast.ImportFrom) else \
                [a.name for a in node.names] if isinstance(node, ast.Import) else []
            assert not any(n.startswith("pbd_grasp.cli") for n in names), f"{path.name} imports the CLI"
