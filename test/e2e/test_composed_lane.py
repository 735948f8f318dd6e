"""The composed lane (`--compose lane`: hand_sim and hybrid_controller as two nodes of one cell_container
process): a grasp reaches force closure, its bag holds the same topics with the same types, QoS and
lockstep counts as the two-process lane's; a hosted node that raises is named (exit 3) with nothing
left running; a node name the container does not know ends it with exit 2 listing the known ones."""
from __future__ import annotations

import json
import os
import subprocess
import sys

from command import Command, assert_all_stopped, nodes_of

from pbd_grasp.bag import read_metadata
from pbd_grasp.parameters.cell_container import HOSTABLE
from pbd_grasp.ros.cell_node import INFRASTRUCTURE_TOPICS
from pbd_grasp.viz.demo_outputs import topic_counts
from pbd_grasp.vocabulary import FORCE_CLOSURE

GRASP = ("grasp", "--object", "rice_box", "--grasp", "wrap", "--approach", "1.5708", "0", "0", "--duration", "2",
         "--json")
ONCE_TOPICS = ("/hand/episode", "/grasp/result")


def _grasp(tmp_path, name: str, *extra: str) -> tuple[dict, dict, dict]:
    """One recorded grasp: (its JSON summary, the bag's counts per topic, the bag's {topic: (type, QoS)})."""
    bag = tmp_path / name
    grasp = Command(*GRASP, "--bag", str(bag), *extra)
    assert grasp.finish(240.0) == 0, grasp.text()
    summary = json.loads(grasp.text("out"))
    # type and the distinct QoS offered (a topic of two publishers lists one profile per publisher it saw)
    topics = {t.name: (t.type, sorted({json.dumps(q, sort_keys=True) for q in t.offered_qos_profiles}))
              for t in read_metadata(bag).topics}
    return summary, topic_counts(bag), topics


def test_a_composed_grasp_reaches_force_closure_and_records_what_the_two_process_lane_records(tmp_path, ros_env):
    composed, composed_counts, composed_topics = _grasp(tmp_path, "composed", "--compose", "lane")
    apart, apart_counts, apart_topics = _grasp(tmp_path, "apart")
    assert composed["outcome"] == apart["outcome"] == FORCE_CLOSURE
    assert composed["sim_time_s"] == apart["sim_time_s"]
    # the same graph: names, types, QoS (rclpy's own /rosout, /parameter_events: one more publisher, the container's)
    cell = [t for t in apart_topics if t not in INFRASTRUCTURE_TOPICS]
    assert {t: composed_topics[t] for t in cell} == {t: apart_topics[t] for t in cell}
    assert set(composed_counts) - set(INFRASTRUCTURE_TOPICS) == set(apart_counts) - set(INFRASTRUCTURE_TOPICS)
    # each tick's state pair once (plus re-sends after 20 ms without a command, each answered again)
    for counts, summary in ((composed_counts, composed), (apart_counts, apart)):
        assert counts["/hand/joint_states"] == counts["/hand/tactile"] >= round(summary["sim_time_s"] * 1000)
        assert counts["/hand/effort_command"] >= counts["/hand/joint_states"]
    assert composed_counts["/clock"] == apart_counts["/clock"] == round(composed["sim_time_s"] * 1000)
    assert {t: composed_counts[t] for t in ONCE_TOPICS} == {t: apart_counts[t] for t in ONCE_TOPICS} == \
        dict.fromkeys(ONCE_TOPICS, 1)
    assert composed["tick_timeouts"] == 0


def test_an_exception_in_a_hosted_node_is_named_and_nothing_is_left_running(tmp_path, ros_env):
    # A fault in the controller's law, injected into the container process only (its sitecustomize).
    (tmp_path / "sitecustomize.py").write_text(
        "import os, sys\n"
        "if os.path.basename(sys.argv[0]) == 'cell_container':\n"
        "    from pbd_grasp.learning import controller_episodes as c\n"
        "    def step(self):\n"
        "        raise RuntimeError('injected fault in the law')\n"
        "    c.ControllerEpisodes.step = step\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    grasp = Command(*GRASP, "--compose", "lane", env=env)
    grasp.wait_for_line("grasp: started lane")
    nodes = nodes_of(grasp, 1)
    assert grasp.finish(120.0) == 3
    err = grasp.text("err")
    assert "node 'hybrid_controller (in lane)' exited with code 1" in err, err
    assert "RuntimeError: injected fault in the law" in err
    assert_all_stopped(nodes)


def test_a_node_the_container_does_not_know_exits_2_listing_the_known_ones(ros_env):
    done = subprocess.run([os.path.join(os.path.dirname(sys.executable), "cell_container"), "--ros-args", "-p",
                           "nodes:=[hand_sim,robot]"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert f"parameter 'nodes' must be one of {list(HOSTABLE)}, got 'robot'" in done.stdout + done.stderr
