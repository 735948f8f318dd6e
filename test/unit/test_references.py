"""No stale references: every module path, file path and `pbd_grasp.x.name` that the docs, the config
files and the code's own comments name exists in the tree."""
import ast
import re
from functools import lru_cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# Where references are written: docs, config comments, model READMEs, and the code's docstrings/comments.
PLACES = ("README.md", "docs", "config", "models", "pbd_grasp", "test", "scripts", "examples", "setup.py",
          "Makefile")
TEXT = {".md", ".yaml", ".yml", ".py", ".sh", ".xml", ".cfg", ".toml", ".json", ""}
DOTTED = re.compile(r"(?<![\w./-])pbd_grasp(?:\.[A-Za-z_]\w*)+")
FILE_NAME = re.compile(r"\.(yaml|yml|py|xml|md|json|txt|log|sqlite|mcap)$")  # pbd_grasp.yaml is a file name
SELF = {"test/unit/test_layers.py", "test/unit/test_references.py"}  # their made-up names are examples
# Entry-point groups (the keys of setup.py's entry_points, e.g. pbd_grasp.control_laws) are names, not modules.
GROUPS = frozenset(re.findall(r'"(pbd_grasp\.\w+)": \[', (ROOT / "setup.py").read_text()))
# A repository path: top-level folder, then a path ending in a file with an extension or a folder's slash.
PATHS = re.compile(r"(?<![\w./-])((?:pbd_grasp|config|docs|models|test|scripts|msg_defs|bags|examples)/"
                   r"[\w./<>*{},-]*\w(?:\.\w+|/))")


def texts():
    for place in PLACES:
        path = ROOT / place
        files = [path] if path.is_file() else sorted(path.rglob("*")) if path.is_dir() else []
        for file in files:
            if file.is_file() and file.suffix in TEXT and "__pycache__" not in file.parts and \
                    not file.name.endswith((".png", ".mcap")):
                yield file, file.read_text(errors="replace")


@lru_cache(maxsize=None)
def top_names(module_file: Path) -> frozenset[str]:
    """The names a module defines or imports at its top level."""
    names = set()
    for node in ast.parse(module_file.read_text()).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names |= {n.id for t in targets for n in ast.walk(t) if isinstance(n, ast.Name)}
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names |= {(a.asname or a.name).split(".")[0] for a in node.names}
    return frozenset(names)


def dotted_exists(name: str) -> bool:
    """`pbd_grasp.a.b.c`: the longest prefix that is a module or package, then one name defined there."""
    parts = name.split(".")
    for cut in range(len(parts), 0, -1):
        base = ROOT.joinpath(*parts[:cut])
        module = base / "__init__.py" if base.is_dir() else base.with_suffix(".py")
        if module.is_file():
            rest = parts[cut:]
            return not rest or rest[0] in top_names(module) or (base / rest[0]).is_dir()
    return False


def path_exists(ref: str) -> bool:
    if any(c in ref for c in "<>*{}"):  # a pattern such as config/<node>.yaml: its folder must exist
        return (ROOT / re.split(r"[<>*{}]", ref)[0]).parent.exists()
    return (ROOT / ref.rstrip("/")).exists() or (ROOT / ref.rstrip(".")).exists()


def stale() -> list[str]:
    found = []
    for file, text in texts():
        where = file.relative_to(ROOT)
        if str(where) in SELF:
            continue
        found += [f"{where}: {m}" for m in DOTTED.findall(text)
                  if not FILE_NAME.search(m) and m not in GROUPS and not dotted_exists(m)]
        found += [f"{where}: {m}" for m in PATHS.findall(text) if not path_exists(m)]
    return sorted(set(found))


def test_every_module_and_file_the_docs_and_comments_name_exists():
    assert stale() == []


def test_the_check_finds_a_stale_reference():
    assert dotted_exists("pbd_grasp.learning.sweep.run_jobs") and dotted_exists("pbd_grasp.sim.HandSimulator")
    assert not dotted_exists("pbd_grasp.sweep") and not dotted_exists("pbd_grasp.learning.sweep.no_such_name")
    assert path_exists("config/hand_sim.yaml") and path_exists("config/<node>.yaml")
    assert not path_exists("pbd_grasp/nodes/lockstep.py")
