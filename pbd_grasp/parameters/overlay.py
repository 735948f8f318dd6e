"""A user's parameter overlay (`--params-file my.yaml` of demo, grasp, learn, bench sweep), checked whole
before anything starts.

The file has the ROS parameter-file layout, one section per node (`<node>: ros__parameters: {...}`, nested
names allowed as in config/<node>.yaml); only the parameters it names change: each node still starts
with config/<node>.yaml, and the overlay's values go over it. `load_overlay` refuses (ValueError naming
the file, the node and the parameter) a section of a node the command does not start, a parameter the
node does not have, a value of the wrong type or out of range (the node's schema,
pbd_grasp/parameters/<node>.py, with its check across parameters on the merged values), and a parameter
the command sets itself (e.g. demo's hand_sim.realtime: its --realtime / --lockstep).
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path

import yaml

from pbd_grasp.parameters import flatten, load_node_params, schema_of

SECTION = "ros__parameters"


def load_overlay(path: str | Path, nodes: Iterable[str], reserved: Mapping[str, Iterable[str]] | None = None
                 ) -> dict[str, dict]:
    """{node: {parameter: value}} of the overlay file `path`, each value checked by its node's schema.

    nodes: the nodes the command starts (a section of any other is refused); reserved: {node: parameters
    the command sets itself} (refused, naming the option that sets them). ValueError naming what is wrong.
    """
    path = Path(path)
    nodes = tuple(nodes)
    reserved = {node: set(names) for node, names in (reserved or {}).items()}
    try:
        document = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"--params-file {path}: cannot read it: {exc}") from None
    if not isinstance(document, dict) or not document:
        raise ValueError(f"--params-file {path}: expected sections '<node>: {SECTION}: ...', got {document!r}")
    overlay: dict[str, dict] = {}
    for key, section in document.items():
        node = str(key).lstrip("/")
        where = f"--params-file {path}: {node}"
        if node not in nodes:
            raise ValueError(f"--params-file {path}: unknown node section {key!r}: this command starts "
                             f"{', '.join(nodes)}")
        if not isinstance(section, dict) or set(section) != {SECTION} or not isinstance(section[SECTION], dict):
            raise ValueError(f"{where}: expected '{node}: {SECTION}: {{name: value, ...}}'")
        values = flatten(section[SECTION])
        taken = sorted(set(values) & reserved.get(node, set()))
        if taken:
            raise ValueError(f"{where}: parameter(s) {taken} are set by the command itself (its options)")
        try:
            merged = schema_of(node).validate(flatten(load_node_params(node)) | values)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
        overlay[node] = {name: merged[name] for name in values}
    return overlay


def sweep_overlay(path: str | Path | None) -> tuple:
    """The simulator overrides (pbd_grasp.learning.sweep.GraspJob.sim: sorted (name, value) pairs) of a
    sweep's --params-file (() without one): its `hand_sim` section, of the settings a sweep simulates
    with (SimParams fields of config/hand_sim.yaml); they enter the jobs' keys, so rows made with other
    settings are never reused. Refused (ValueError): any other section (hybrid_controller: the job key
    does not hold the controller's parameters), a hand_sim parameter a sweep does not use, a bad value."""
    from dataclasses import fields

    from pbd_grasp.robot import sim_settings

    if not path:
        return ()
    document = yaml.safe_load(Path(path).read_text(encoding="utf-8")) if Path(path).is_file() else None
    if isinstance(document, dict) and {str(k).lstrip("/") for k in document} & {"hybrid_controller"}:
        raise ValueError(f"--params-file {path}: a sweep takes no hybrid_controller section (its job key does "
                         f"not hold the controller's parameters: rows of other gains would be reused)")
    values = load_overlay(path, ("hand_sim",)).get("hand_sim", {})
    used = {f.name for f in fields(sim_settings.SimParams)}
    unused = sorted(set(values) - used)
    if unused:
        raise ValueError(f"--params-file {path}: hand_sim: parameter(s) {unused} play no part in a sweep; it "
                         f"takes {sorted(used & set(schema_of('hand_sim').parameters))}")
    return sim_settings.checked(values)
