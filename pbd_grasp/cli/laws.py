"""`pbd-grasp laws`: the installed control laws (entry points of group `pbd_grasp.control_laws`) with
their one-line descriptions; with --params each law's parameters (unit and range) as the node
`hybrid_controller` declares them (`-p law:=NAME`). A law whose entry point does not load is listed as
broken with the reason (exit 1).
"""
from __future__ import annotations

import json


def register(subparsers) -> None:
    p = subparsers.add_parser("laws", help="list the installed control laws", description=__doc__)
    p.add_argument("--params", action="store_true", help="also each law's parameters")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    from pbd_grasp.control import registry
    from pbd_grasp.parameters.hybrid_controller import schema_for

    laws = {}
    for name, (loads, description) in registry.descriptions().items():
        entry = {"description": description if loads else f"(broken) {description}", "loads": loads,
                 "entry_point": registry.installed()[name].value, "default": name == registry.DEFAULT_LAW}
        if args.params and loads:
            prefix = "" if name == registry.DEFAULT_LAW else f"{name}."
            schema = schema_for(name)
            entry["parameters"] = {prefix + p.name: schema[prefix + p.name].text() for p in registry.parameters(name)}
        laws[name] = entry
    if args.json:
        print(json.dumps(laws, sort_keys=True))
    else:
        width = max(map(len, laws))
        for name, entry in laws.items():
            mark = " (default)" if entry["default"] else ""
            print(f"{name:<{width}}  {entry['description']}{mark}")
            for pname, text in entry.get("parameters", {}).items():
                print(f"{'':<{width}}    {pname}: {text}")
    return 0 if all(e["loads"] for e in laws.values()) else 1
