"""One vocabulary: outcome names, controller phases, joint and pad names are defined once
(pbd_grasp.vocabulary) and imported everywhere; no other module spells them as string literals."""
import ast
from pathlib import Path

from pbd_grasp_msgs.msg import GraspResult

from pbd_grasp import vocabulary as v

PACKAGE = Path(__file__).resolve().parents[2] / "pbd_grasp"
NAMES = set(v.EPISODE_OUTCOMES) | set(v.CONTROLLER_PHASES) | {v.PLACED} | set(v.JOINT_NAMES[1:]) | set(v.PAD_NAMES)


def literals(path: Path) -> list[tuple[int, str]]:
    """String constants of a module that are not dict keys or docstrings."""
    tree = ast.parse(path.read_text())
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            skip.update(id(k) for k in node.keys if k is not None)
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                skip.add(id(first.value))
    return [(n.lineno, n.value) for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in skip]


def test_no_module_but_the_vocabulary_spells_its_names():
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name == "vocabulary.py":
            continue
        found += [f"{path.relative_to(PACKAGE)}:{line}: {text!r}" for line, text in literals(path) if text in NAMES]
    assert not found, "\n".join(found)


def test_the_messages_outcome_constants_are_the_vocabularys():
    assert [getattr(GraspResult, name.upper()) for name in v.EPISODE_OUTCOMES] == list(v.EPISODE_OUTCOMES)


def test_time_stamps_convert_both_ways():
    class Stamp:
        sec = nanosec = 0

    stamp = Stamp()
    v.set_stamp(stamp, 12 * v.NS_PER_S + 345)
    assert (stamp.sec, stamp.nanosec) == (12, 345)
    assert v.stamp_ns(stamp) == 12_000_000_345 and abs(v.stamp_s(stamp) - 12.000000345) < 1e-12
    assert v.tick_of_ns(5 * v.TICK_NS) == 5


# A nanosecond <-> second conversion spelled as a number: the integer 1_000_000_000 anywhere, or the float
# 1e9 / 1e-9 as a factor or divisor (`x * 1e9`, `ns * 1e-9`, `ns / 1e9`). Tolerances (`+ 1e-9`, `> 1e-9`)
# and bounds (`number(0.0, 1e9)`) are other facts and pass.
_SCALES = (ast.Mult, ast.Div, ast.FloorDiv)


def raw_ns_literals(path: Path) -> list[int]:
    """Lines of `path` that convert between ns and s with a literal instead of NS_PER_S / S_PER_NS."""
    tree = ast.parse(path.read_text())
    found = [n.lineno for n in ast.walk(tree) if isinstance(n, ast.Constant) and type(n.value) is int
             and n.value == v.NS_PER_S]
    for node in ast.walk(tree):
        if isinstance(node, ast.BinOp) and isinstance(node.op, _SCALES):
            found += [side.lineno for side in (node.left, node.right) if isinstance(side, ast.Constant)
                      and type(side.value) is float and side.value in (1e9, 1e-9)]
    return sorted(found)


def test_no_module_but_the_vocabulary_converts_ns_with_a_literal():
    found = [f"{path.relative_to(PACKAGE)}:{line}" for path in sorted(PACKAGE.rglob("*.py"))
             if path.name != "vocabulary.py" for line in raw_ns_literals(path)]
    assert not found, "use vocabulary.NS_PER_S / S_PER_NS / ns_of_s / stamp_ns / set_stamp:\n" + "\n".join(found)


def test_the_ns_scan_finds_each_spelling(tmp_path):
    sample = tmp_path / "sample.py"
    sample.write_text("a = t * 1e9\nb = ns * 1e-9\nc = ns / 1e9\nd = divmod(ns, 1_000_000_000)\n"
                      "e = x + 1e-9\nf = bounded(x, 0.0, 1e9)\ng = y > 1e-9\n")
    assert raw_ns_literals(sample) == [1, 2, 3, 4]


def test_nanoseconds_of_seconds_round_to_the_nearest():
    assert v.ns_of_s(1.5) == 1_500_000_000 and v.ns_of_s(0.0000000016) == 2 and v.ns_of_s(2 * v.S_PER_NS) == 2
