"""hybrid_controller with another control law, as a real process: the law chosen by the parameter law
(a deliberately broken one installed as a user would, test/support/broken_law), stopped safely at the
tick it breaks, named in the status, and the next episode runs; a law that is not installed is refused
at start (exit 2) naming the installed ones."""
import os

import pytest
from plugins import BROKEN_LAWS, install

from pbd_grasp.graph.loop_peer import LockstepPeer
from pbd_grasp.graph.processes import NodeDied

Q = (0.1, 0.4, 0.6, 0.5)
NO_TOUCH = (0.0, 0.0, 0.0)
CLOSING = [0.0, 0.3, 0.3, 0.3]  # the broken laws' command until they break [N m]


def positions(q):
    return [q[0], q[1], q[1] / 3, q[2], q[2] / 3, q[3], q[3] / 3]


@pytest.fixture(scope="module")
def plugin_env(tmp_path_factory):
    return install(tmp_path_factory.mktemp("plugins") / "site", BROKEN_LAWS)


def test_a_broken_law_is_stopped_at_its_tick_and_the_next_episode_runs(launch_node, launcher, graph, plugin_env):
    launcher.env = dict(os.environ, PYTHONPATH=plugin_env["PYTHONPATH"])
    controller = launch_node("hybrid_controller", {"law": "broken_nan", "broken_nan.at_tick": 5},
                             topics=["/hand/effort_command"])
    peer = LockstepPeer(graph)
    peer.keep_commands = True
    peer.wait_for_controller()
    for episode in ("p1", "p2"):
        peer.start_episode(episode, [0.3, 0.0, 0.0, 0.0], force_n=5.0)
        efforts = []
        for tick in range(10):
            peer.send_state(tick, positions(Q), NO_TOUCH)
            efforts.append(list(peer.command_for(tick).effort))
        assert efforts[:5] == [CLOSING] * 5 and efforts[5:] == [[0.0] * 4] * 5  # answered, zero from tick 5
        graph.spin_until(lambda: any(s.plan_id == episode and s.phase == "failed" and s.failed for s in peer.status),
                         10.0, f"the failed status of {episode}")
    assert controller.alive
    text = controller.tail(200)
    assert "law 'broken_nan' returned NaN at tick 5" in text


@pytest.mark.parametrize("law, message", [
    ("pd_plus", "parameter 'law': no control law 'pd_plus' is installed; installed: broken_import, "),
    ("broken_import", "parameter 'law': control law 'broken_import' (broken_law.missing:Nothing) fails to import: "
                      "ModuleNotFoundError"),
])
def test_a_law_not_installed_or_not_importable_is_refused_at_start_naming_the_installed_ones(launch_node, launcher,
                                                                                           plugin_env, law, message):
    launcher.env = dict(os.environ, PYTHONPATH=plugin_env["PYTHONPATH"])
    with pytest.raises(NodeDied) as died:
        launch_node("hybrid_controller", {"law": law}, topics=["/hand/effort_command"], timeout_s=20)
    assert died.value.returncode == 2
    assert message in died.value.last_lines and "hybrid, position" in died.value.last_lines
