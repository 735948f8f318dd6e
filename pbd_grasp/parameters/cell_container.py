"""Parameters of `cell_container` (pbd_grasp.nodes.cell_container; config/cell_container.yaml)."""
from pbd_grasp.parameters import Parameter, Schema

# The nodes a container can host: the lane's two and the teacher side's (their own loops keep the
# recorder, the player and foxglove_bridge in processes of their own).
HOSTABLE = ("hand_sim", "hybrid_controller", "glove", "grasp_classifier", "object_recognizer", "grasp_mapper")
LANE = ("hand_sim", "hybrid_controller")
# The container's last line when a hosted node raised: FAILED_PREFIX + "'<node>' failed: <error>"
FAILED_PREFIX = "cell_container: node "

SCHEMA = Schema("cell_container", [
    Parameter("nodes", list(LANE), "the nodes this process hosts, each once", choices=HOSTABLE),
])
