# Object recognition and (x, y, phi) pose from the table camera with receptive-field co-occurrence
# histograms (node `object_recognizer`, pbd_grasp.vision; paper section 2). The RFCH parameters the
# model was trained with are stored in the model file; config/rfch_training.yaml trains it.
/**/object_recognizer:  # any namespace (--ros-args -r __ns:=/cell2)
  ros__parameters:
    model_file: models/vision/rfch_model.npz  # trained by `pbd-grasp train-vision` (below the share folder)
    # Which-moved: an object moved if its position changed by this much [m] or rotation [deg].
    min_move_m: 0.02
    min_turn_deg: 15.0
    # A /demo/phase stamped further ahead of this node's clock is refused [s]: no image would ever be
    # stamped at or after it (hand_sim stamps images with the wall clock when it renders them).
    max_phase_ahead_s: 5.0
