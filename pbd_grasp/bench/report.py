"""Fill the table of goals of docs/BENCHMARKS.md from benchmark results (`pbd-grasp bench <what> --json > F`).

Each result's goals are its keys with `<key>_goal` and `<key>_met` beside them, and the flags of its
`goals_met` block (a goal whose figure is yes or no); its `host` block gives the command, CPU, date and
load. A row is one (benchmark, key): the rows of the results given replace the page's rows of the same
benchmark and key, the other rows stay, so a run of one benchmark updates only its own rows. Without
--write the rows are printed as JSON only. The figures are never typed by hand: the page's table lies
between the two marker comments and is rewritten whole.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from pbd_grasp.infra import safefile

MEASURES = False  # this bench reads results: no host block of its own
BEGIN = "<!-- bench report: the rows below are written by `pbd-grasp bench report`; do not edit them -->"
END = "<!-- bench report: end -->"
HEADER = ("| benchmark | key | goal | figure | met | command | host | date | load (1 min, start-end) |\n"
          "|---|---|---|---|---|---|---|---|---|")


def add_arguments(parser) -> None:
    parser.add_argument("results", nargs="+", type=Path, help="JSON files printed by pbd-grasp bench <what> --json")
    parser.add_argument("--write", type=Path, default=None,
                        help="the Markdown page whose table to update (e.g. docs/BENCHMARKS.md)")


def _figure(value) -> str:
    if value is None:
        return "not measured"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}" if math.isfinite(value) else str(value)
    return str(value)


def _flags(block, prefix: str = ""):
    """(name, met) of a goals_met block: flat {name: bool} or one level per configuration."""
    for name, value in block.items():
        if isinstance(value, dict):
            yield from _flags(value, f"{prefix}{name}.")
        else:
            yield prefix + name, value


def goal_rows(result: dict, source: str) -> list[dict]:
    """The rows of one benchmark result (`source` names it in errors); ValueError if it is not one."""
    host = result.get("host")
    if not isinstance(host, dict) or not {"bench", "command", "cpu", "date"} <= host.keys():
        raise ValueError(f"{source}: no host block (bench, command, cpu, date): not the JSON of "
                         "`pbd-grasp bench <what> --json` of this version")
    load = f"{host.get('load_1min_start', '?')}-{host.get('load_1min_end', '?')}"
    common = {"benchmark": host["bench"], "command": host["command"], "date": host["date"], "load": load,
              "host": f"{host['cpu']}, {host.get('cores')} cores"}
    rows = [dict(common, key=key, goal=_figure(result[f"{key}_goal"]), figure=_figure(result.get(key)),
                 met=_figure(result.get(f"{key}_met")))
            for key in sorted(k[:-len("_goal")] for k in result if k.endswith("_goal") and f"{k[:-5]}_met" in result)]
    rows += [dict(common, key=name, goal="yes", figure=_figure(met), met=_figure(met))
             for name, met in _flags(result.get("goals_met", {}))]
    if not rows:
        raise ValueError(f"{source}: a {host['bench']} result with no goals (<key>_goal / goals_met)")
    return rows


def _cells(row: dict) -> str:
    cells = [row["benchmark"], f"`{row['key']}`", row["goal"], row["figure"], row["met"], f"`{row['command']}`",
             row["host"], row["date"], row["load"]]
    return "| " + " | ".join(c.replace("|", "/") for c in cells) + " |"


def _table_rows(page: str, source: Path) -> tuple[str, dict[tuple[str, str], str], str]:
    """(text before the table, {(benchmark, key): row line}, text after) of a page with the markers."""
    if page.count(BEGIN) != 1 or page.count(END) != 1 or page.index(BEGIN) > page.index(END):
        raise ValueError(f"{source}: needs the two marker lines, once each, in order:\n{BEGIN}\n{END}")
    before, rest = page.split(BEGIN, 1)
    table, after = rest.split(END, 1)
    rows = {}
    for line in table.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and len(cells) > 2 and cells[0] not in ("benchmark", "---"):
            rows[(cells[0], cells[1].strip("`"))] = line
    return before, rows, after


def write_page(path: Path, rows: list[dict]) -> int:
    """Replace `path`'s rows of the same (benchmark, key) as `rows`, keep the others; the row count."""
    before, table, after = _table_rows(path.read_text(encoding="utf-8"), path)
    table.update({(r["benchmark"], r["key"]): _cells(r) for r in rows})
    body = "\n".join([BEGIN, HEADER, *(table[k] for k in sorted(table)), END])
    safefile.write(path, before + body + after)
    return len(table)


def _refuse(message: str):
    """Exit 2 with the message: nothing was written."""
    print(f"pbd-grasp bench report: {message}", file=sys.stderr)
    raise SystemExit(2)


def run(args) -> dict:
    rows = []
    for source in args.results:
        try:
            result = json.loads(source.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            _refuse(f"{source}: not a readable JSON file ({exc})")
        try:
            rows += goal_rows(result if isinstance(result, dict) else {}, str(source))
        except ValueError as exc:
            _refuse(str(exc))
    out = {"rows": rows}
    if args.write is not None:
        try:
            out["page_rows"] = write_page(args.write, rows)
        except (OSError, ValueError) as exc:
            _refuse(str(exc))
        out["written"] = str(args.write)
    return out
