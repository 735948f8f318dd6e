"""Parameters of node `grasp_classifier` (pbd_grasp.nodes.grasp_classifier; config/grasp_classifier.yaml)."""
from pbd_grasp.grasp_recognition.models import DEFAULT_CLASSIFIER, GROUP
from pbd_grasp.grasp_recognition.segmentation import SegmenterConfig
from pbd_grasp.parameters import Parameter, Schema, section


def _check(values: dict) -> None:
    SegmenterConfig.from_params(section(values, "segmentation"))


SCHEMA = Schema("grasp_classifier", [
    Parameter("classifier", DEFAULT_CLASSIFIER, f"the classifier model (an installed entry point of group {GROUP}: "
              "logistic, knn, ...)"),
    Parameter("model_path", "", "trained model (.npz); '' = the classifier's file in the package's "
              "models/grasp_classifier/ (logistic: model.npz)"),
    Parameter("max_wrist_age_s", 0.5, "wrist poses older than this (stream time) are not paired with a glove "
              "sample", "s", 0.0, 10.0, open_low=True, dynamic=True),
    Parameter("max_stamp_jump_s", 10.0, "a sample stamped this much after (or any time before) the previous "
              "one is dropped and counted, and does not become the reference", "s", 0.0, 3600.0, open_low=True,
              dynamic=True),
    Parameter("segmentation.on_threshold_deg", 10.0, "activation that starts a demonstration", "deg", 0.0, 90.0,
              open_low=True),
    Parameter("segmentation.off_threshold_deg", 5.0, "activation below which a demonstration ends", "deg",
              0.0, 90.0, open_low=True),
    Parameter("segmentation.end_samples", 3, "consecutive quiet samples that end a demonstration", "", 1, 1000),
    Parameter("segmentation.hold_fraction", 0.8, "hold phase: activation >= this fraction of the 95th "
              "percentile", "", 0.0, 1.0, open_low=True),
    Parameter("segmentation.baseline_window", 60, "idle samples kept for the resting baseline", "", 10, 100_000),
    Parameter("segmentation.min_hold_samples", 5, "shorter hold phases are rejected", "", 1, 100_000),
    Parameter("segmentation.max_active_samples", 12000, "a demonstration longer than this is discarded", "",
              2, 1_000_000),
], _check)
