# Grasp recognition (node `grasp_classifier`, pbd_grasp.grasp_recognition): segmentation and the model.
/**/grasp_classifier:  # any namespace (--ros-args -r __ns:=/cell2)
  ros__parameters:
    # The classifier model by name (entry points of group pbd_grasp.grasp_classifiers): logistic, knn, ...
    classifier: logistic
    # Trained model (.npz). Empty = the classifier's file in the package's models/grasp_classifier/
    # (logistic: model.npz, knn: knn.npz), written by `pbd-grasp train-grasps --classifier NAME`.
    model_path: ""
    # Wrist poses older than this (stream time) are not paired with a glove sample [s].
    max_wrist_age_s: 0.5
    # A glove sample stamped this much after the previous one (or any time before it) is dropped and
    # counted, and does not become the reference: one bad stamp cannot poison the stream [s].
    max_stamp_jump_s: 10.0
    segmentation:
      # Activation = RMS over the 16 hand sensors of (reading - resting baseline). Every grasp type
      # moves the hand ~18 deg RMS away from rest; noise alone ~0.7 deg.
      on_threshold_deg: 10.0   # a demonstration starts above this
      off_threshold_deg: 5.0   # ... and ends below this (the hand is back at rest)
      end_samples: 3           # consecutive quiet samples that end it
      # Hold phase: samples with activation >= this fraction of the demonstration's 95th
      # percentile. The preshape reaches only about half of the grasp's activation.
      hold_fraction: 0.8
      baseline_window: 60      # idle samples kept; the baseline is the median of the older half
      min_hold_samples: 5      # shorter hold phases are rejected (not a grasp)
      max_active_samples: 12000  # a demonstration longer than this (2 min at 100 Hz) is discarded
