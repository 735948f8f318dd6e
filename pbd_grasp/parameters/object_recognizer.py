"""Parameters of node `object_recognizer` (pbd_grasp.nodes.object_recognizer; config/object_recognizer.yaml).

The RFCH parameters the model was trained with are stored in the model file (config/rfch_training.yaml
trains it).
"""
from pbd_grasp.parameters import Parameter, Schema

SCHEMA = Schema("object_recognizer", [
    Parameter("model_file", "models/vision/rfch_model.npz", "trained RFCH model, below the share folder (or "
              "absolute)"),
    Parameter("min_move_m", 0.02, "which-moved: an object moved if its position changed by this much", "m",
              0.0, 1.0, open_low=True, dynamic=True),
    Parameter("min_turn_deg", 15.0, "... or its rotation by this much", "deg", 0.0, 180.0, open_low=True,
              dynamic=True),
    Parameter("max_phase_ahead_s", 5.0, "a /demo/phase stamped further ahead of this node's clock is "
              "refused (no image would ever be stamped after it)", "s", 0.0, 3600.0, open_low=True, dynamic=True),
])
