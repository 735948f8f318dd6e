"""The layers of the package, as the tree shows them: every import runs from a folder to one of the same or
a lower tier, no import circle, plain modules never load rclpy, the CLI's help is light."""
import ast
import json
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "pbd_grasp"
# The packages that may use rclpy: the nodes, the rclpy layer they share, and the graph client.
ROS_PACKAGES = ("pbd_grasp.nodes", "pbd_grasp.ros", "pbd_grasp.graph")
HEAVY = ("rclpy", "mujoco", "cv2", "matplotlib", "dask", "distributed")
# The tiers, lowest first (docs/DEVELOPING.md, "The layers"): a module may import from its own tier or a
# lower one. "parameters" is the schema language (pbd_grasp.parameters itself), "parameters.*" the
# nodes' schemas, which name the configurations of the algorithms they configure.
TIERS = (
    ("vocabulary",),
    ("robot", "lane"),
    ("infra",),
    ("parameters",),
    ("control", "sim", "glove", "vision", "grasp_recognition", "bag"),
    ("parameters.*",),
    ("planning",),
    ("learning",),
    ("viz",),
    ("ros",),
    ("nodes",),
    ("graph",),
    ("bench",),
    ("experiments",),
    ("cli",),
)
TIER_OF = {unit: rank for rank, units in enumerate(TIERS) for unit in units}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def unit_of(module: str) -> str:
    """The layer unit of a module: its folder under pbd_grasp (or the root module's name)."""
    parts = module.split(".")[1:] or ["(package)"]
    if parts[0] == "parameters" and len(parts) > 1:
        return "parameters.*"
    return parts[0]


def imports() -> dict[str, set[str]]:
    """Every module of the package -> the package's modules it imports (at the top or inside a function)."""
    modules = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph = {}
    for name, path in modules.items():
        here = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        found = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                base = ".".join(here[:len(here) - node.level + 1] + [node.module or ""]).rstrip(".") \
                    if node.level else node.module or ""
                names = [base] + [f"{base}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            found |= {n for n in names if n in modules and n != name and not name.startswith(n + ".")}
        graph[name] = found
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan)."""
    index, low, stack, on, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while not component or component[-1] != v:
                component.append(stack.pop())
                on.discard(component[-1])
            if len(component) > 1:
                found.append(sorted(component))

    for v in list(graph):
        if v not in index:
            visit(v)
    return found


def test_every_folder_has_a_tier_and_says_what_it_holds():
    units = {unit_of(m) for m in imports()} - {"(package)", "__main__"}
    assert units - set(TIER_OF) == set(), "folders without a tier"
    for folder in (p for p in PACKAGE.iterdir() if p.is_dir() and p.name != "__pycache__"):
        doc = ast.get_docstring(ast.parse((folder / "__init__.py").read_text()))
        assert doc and len(doc) > 60, f"{folder.name}/__init__.py does not say what it holds"
    assert sorted(p.stem for p in PACKAGE.glob("*.py")) == ["__init__", "vocabulary"], \
        "the package root keeps only what every layer shares"


def upward(graph: dict[str, set[str]]) -> list[str]:
    """The imports of `graph` that run from a tier to a higher one ('a -> b')."""
    return sorted(f"{a} -> {b}" for a, targets in graph.items() for b in targets
                  if TIER_OF.get(unit_of(b), -1) > TIER_OF.get(unit_of(a), len(TIERS)))


def folder_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    folders = {}
    for a, targets in graph.items():
        folders.setdefault(unit_of(a), set()).update(unit_of(b) for b in targets if unit_of(b) != unit_of(a))
    return folders


def test_imports_run_down_the_tiers_and_never_in_a_circle():
    graph = imports()
    assert len(graph) > 140 and "pbd_grasp.learning.sweep" in graph["pbd_grasp.bench.sweep"]  # it sees imports
    assert upward(graph) == [], "imports running from a lower layer up"
    assert circles(graph) == [], "import circles between modules"
    assert circles(folder_graph(graph)) == [], "import circles between folders"


def test_the_checks_find_an_upward_import_and_a_circle():
    bad = {"pbd_grasp.robot.limits": {"pbd_grasp.learning.sweep"}, "pbd_grasp.learning.sweep": {"pbd_grasp.vocabulary"},
           "pbd_grasp.vocabulary": set()}
    assert upward(bad) == ["pbd_grasp.robot.limits -> pbd_grasp.learning.sweep"]
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert circles(folder_graph({"pbd_grasp.sim.x": {"pbd_grasp.vision.y"},
                                 "pbd_grasp.vision.y": {"pbd_grasp.sim.z"}})) == [["sim", "vision"]]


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
    assert len(modules) > 60 and "pbd_grasp.sim.simulator" in modules and "pbd_grasp.lane.lockstep" in modules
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


# The laws of the tree live in their own modules; everything else reaches a law by name
# (pbd_grasp.control.registry) and steps it through pbd_grasp.control.runner.LawRunner.
LAW_MODULES = {"pbd_grasp.control.hybrid": ("HybridController",), "pbd_grasp.control.params": ("ControllerParams",),
               "pbd_grasp.control.position": ("PositionLaw",)}


def named_laws(sources: dict[str, str]) -> list[str]:
    """'module: name' for every module of `sources` (name -> text) outside LAW_MODULES that imports a
    law's module or names a law's class."""
    classes = {c for names in LAW_MODULES.values() for c in names}
    found = []
    for module, text in sources.items():
        if module in LAW_MODULES:
            continue
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.ImportFrom) and node.module in LAW_MODULES:
                found.append(f"{module}: imports {node.module}")
            elif isinstance(node, ast.Name) and node.id in classes or \
                    isinstance(node, ast.Attribute) and node.attr in classes or \
                    isinstance(node, ast.alias) and (node.name in classes or node.name in LAW_MODULES):
                found.append(f"{module}: {getattr(node, 'id', None) or getattr(node, 'attr', None) or node.name}")
    return sorted(set(found))


def test_nothing_outside_a_laws_module_names_the_law():
    sources = {module_name(p): p.read_text() for p in PACKAGE.rglob("*.py")}
    assert set(LAW_MODULES) <= set(sources)
    assert named_laws(sources) == [], "modules that name a control law instead of asking the registry for it"
    # the check finds what it must find
    assert named_laws({"pbd_grasp.nodes.x": "from pbd_grasp.control.hybrid import HybridController",
                       "pbd_grasp.learning.y": "import pbd_grasp.control.params as p\np.ControllerParams()"}) == [
        "pbd_grasp.learning.y: ControllerParams", "pbd_grasp.learning.y: pbd_grasp.control.params",
        "pbd_grasp.nodes.x: HybridController", "pbd_grasp.nodes.x: imports pbd_grasp.control.hybrid"]
