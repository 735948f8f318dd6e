"""A small bag of grasps to browse: the learned best grasps of the grasp-experience database,
re-simulated and written as /scene/markers (one MarkerArray per grasp, one second apart), without ROS.

`best_grasps(db, ...)` reads the best force-closure rows per object and Barrett grasp (by quality);
`grasp_markers(row)` re-runs one row in the simulator (kinematic: place, retract, close; dynamic: the
whole 1 kHz episode with the hybrid controller) and returns the markers of the final grasp with a
label; `write_grasp_bag(path, frames)` writes them with pbd_grasp.bag (zstd MCAP, ros2msg schema), so
Foxglove (config/foxglove_layout.json) or `pbd-grasp view` show them one after the other.
"""
from __future__ import annotations

import sqlite3
from pathlib import Path

from pbd_grasp.bag import BagWriter, TopicInfo, qos_profile
from pbd_grasp.learning.execution import run_episode
from pbd_grasp.planning import experience
from pbd_grasp.planning.mapping import GraspMapping, PlannedGrasp
from pbd_grasp.sim import HandSimulator
from pbd_grasp.viz.cdr import encode_marker_array
from pbd_grasp.viz.markers import TEXT, MarkerSpec, MarkerStream, SceneMarkers, plan_markers
from pbd_grasp.vocabulary import DYNAMIC, FORCE_CLOSURE, NS_PER_S, PLACED, Approach, ObjectPlacement, TablePose

TOPIC = "/scene/markers"
FRAME_PERIOD_NS = NS_PER_S  # one grasp per second of bag time
START_NS = 1_700_000_000 * NS_PER_S  # bag time of the first grasp [ns since the epoch]


def best_grasps(db_path: str | Path, objects, grasps, top: int = 3, variant: str | None = None,
                mode: str | None = None) -> list[sqlite3.Row]:
    """The `top` best learned force-closure rows (by quality) per object and Barrett grasp."""
    conn = experience.connect(db_path)
    try:
        rows = []
        for obj in objects:
            for grasp in grasps:
                where, params = "purpose = ? AND object = ? AND grasp = ? AND outcome = ?", [
                    experience.LEARN, obj, grasp, FORCE_CLOSURE]
                for column, value in (("variant", variant), ("mode", mode)):
                    if value is not None:
                        where, params = where + f" AND {column} = ?", params + [value]
                rows += conn.execute(f"SELECT * FROM attempts WHERE {where} ORDER BY quality DESC, id LIMIT ?",
                                     params + [top]).fetchall()
        return rows
    finally:
        conn.close()


def grasp_markers(row, mapping: GraspMapping | None = None) -> list[MarkerSpec]:
    """The markers of one learned grasp (a database row) re-simulated to its final state, with its
    approach and a label (object, grasp, mode, quality); [] when it no longer places."""
    mapping = mapping or GraspMapping.load()
    obj, true = row["object"], TablePose(row["object_x_m"], row["object_y_m"], row["object_phi_rad"])
    believed = TablePose(true.x + row["error_x_m"], true.y + row["error_y_m"], true.phi + row["error_phi_rad"])
    approach = Approach(row["theta_rad"], row["phi_rad"], row["psi_rad"], row["standoff_m"])
    plan = PlannedGrasp(mapping.barrett_scheme(row["grasp"]), obj, approach, believed).with_retraction(
        row["retraction_m"])
    sim = HandSimulator([ObjectPlacement(obj, true)], row["variant"], obj)
    if row["mode"] == DYNAMIC:
        outcome, _ = run_episode(sim, plan)
    elif sim.place_hand(approach, plan.scheme.preshape_rad, believed) == PLACED:
        sim.retract(row["retraction_m"])
        outcome = sim.kinematic_close(plan.scheme.preshape_rad)
        sim.retract(-sim.params.contact_tolerance_m)  # touching, as it was evaluated
    else:
        return []
    label = (f"{obj} {row['grasp']} ({row['mode']}, {row['variant']}): {outcome.outcome}, quality "
             f"{row['quality']:.4f} (learned row {row['id']})")
    markers = SceneMarkers(sim.model)
    specs = markers.markers(sim.data) + markers.contacts(sim.data)
    specs += plan_markers(obj, row["variant"], approach, believed, f"{row['grasp']} row {row['id']}")
    specs.append(MarkerSpec("label", 0, TEXT, (true.x, true.y, 1.15, 0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.03),
                            text=label))
    return specs


def write_grasp_bag(path: str | Path, frames: list[list[MarkerSpec]]) -> int:
    """Write one /scene/markers message per frame, FRAME_PERIOD_NS apart (each deletes what the
    previous one showed and this one does not); returns the number written."""
    stream = MarkerStream()
    with BagWriter(path) as bag:
        bag.add_topic(TopicInfo(TOPIC, "visualization_msgs/msg/MarkerArray", [qos_profile()]))
        for i, frame in enumerate(frames):
            stamp = START_NS + i * FRAME_PERIOD_NS
            for m in frame:
                m.stamp_ns = stamp
            bag.write(TOPIC, encode_marker_array(stream.update(frame)), stamp, stamp)
    return len(frames)
