"""`pbd-grasp bench report`: docs/BENCHMARKS.md's table of goals filled from real benchmark JSON."""
import json
import shutil
import subprocess
from pathlib import Path

from pbd_grasp.bench.report import BEGIN, END

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "BENCHMARKS.md"


def _bench_sim(out: Path, steps: int) -> dict:
    with out.open("w") as f:
        subprocess.run(["pbd-grasp", "bench", "sim", "--steps", str(steps), "--repeats", "1", "--closes", "2",
                        "--json"], stdout=f, check=True, timeout=300)
    return json.loads(out.read_text())


def _report(*argv) -> subprocess.CompletedProcess:
    return subprocess.run(["pbd-grasp", "bench", "report", *map(str, argv)], capture_output=True, text=True,
                          timeout=120)


def _rows(page: Path) -> list[list[str]]:
    table = page.read_text().split(BEGIN, 1)[1].split(END, 1)[0]
    return [[c.strip() for c in line.strip().strip("|").split("|")] for line in table.strip().splitlines()[2:]]


def test_a_run_replaces_its_own_rows_and_keeps_the_others(tmp_path):
    page = tmp_path / "BENCHMARKS.md"
    shutil.copy(PAGE, page)
    others = [r for r in _rows(page) if r[0] != "sim"]
    first = _bench_sim(tmp_path / "a.json", 200)
    assert _report(tmp_path / "a.json", "--write", page).returncode == 0
    second = _bench_sim(tmp_path / "b.json", 300)
    done = _report(tmp_path / "b.json", "--write", page)
    assert done.returncode == 0, done.stderr
    rows = _rows(page)
    sim = [r for r in rows if r[0] == "sim"]
    assert len(sim) == 1, "a second run of a benchmark replaces its row, it does not add one"
    _, key, goal, figure, met, command, host, date, _ = sim[0]
    assert (key, goal, figure) == ("`steps_per_s`", str(second["steps_per_s_goal"]), str(second["steps_per_s"]))
    assert met == ("yes" if second["steps_per_s_met"] else "no")
    assert command == "`pbd-grasp bench sim --steps 300 --repeats 1 --closes 2`" != f"`{first['host']['command']}`"
    assert date == second["host"]["date"] and host.startswith(second["host"]["cpu"])
    assert [r for r in rows if r[0] != "sim"] == others, "the rows of other benchmarks stay as they were"


def test_what_is_not_a_result_or_a_page_with_the_table_is_refused_and_nothing_written(tmp_path):
    page = tmp_path / "BENCHMARKS.md"
    shutil.copy(PAGE, page)
    before = page.read_bytes()
    (tmp_path / "torn.json").write_text('{"host": {"bench": "sim"')
    (tmp_path / "foreign.json").write_text('{"steps_per_s": 1}')
    for bad, says in (("torn.json", "not a readable JSON file"), ("foreign.json", "no host block")):
        refused = _report(tmp_path / bad, "--write", page)
        assert refused.returncode == 2 and says in refused.stderr and bad in refused.stderr
    assert page.read_bytes() == before
    bare = tmp_path / "bare.md"
    bare.write_text("# no table here\n")
    _bench_sim(tmp_path / "ok.json", 100)
    refused = _report(tmp_path / "ok.json", "--write", bare)
    assert refused.returncode == 2 and "marker" in refused.stderr and bare.read_text() == "# no table here\n"


def test_the_shipped_page_holds_only_generated_rows():
    rows = _rows(PAGE)
    assert rows and all(len(r) == 9 and r[1].startswith("`") and r[5].startswith("`pbd-grasp bench ") for r in rows)
