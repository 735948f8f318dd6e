"""--params-file: a user's overlay merged over config/<node>.yaml, every wrong key or value refused by name."""
import pytest

from pbd_grasp.parameters.overlay import load_overlay, sweep_overlay

NODES = ("hand_sim", "hybrid_controller", "grasp_mapper")


def write(tmp_path, text: str):
    path = tmp_path / "my.yaml"
    path.write_text(text)
    return path


def test_only_what_the_file_names_changes_checked_and_typed_by_the_schema(tmp_path):
    path = write(tmp_path, "hand_sim:\n  ros__parameters:\n    tick_timeout_s: 0.2\n    camera_width: 320\n"
                           "/hybrid_controller:\n  ros__parameters:\n    gains: [1.0, 0.2, 0.5, 0.5]\n")
    assert load_overlay(path, NODES) == {"hand_sim": {"tick_timeout_s": 0.2, "camera_width": 320},
                                         "hybrid_controller": {"gains": [1.0, 0.2, 0.5, 0.5]}}


def test_nested_names_are_flattened_as_ros_reads_them(tmp_path):
    path = write(tmp_path, "grasp_classifier:\n  ros__parameters:\n    segmentation:\n      on_threshold_deg: 12.0\n")
    assert load_overlay(path, ("grasp_classifier",)) == {"grasp_classifier": {"segmentation.on_threshold_deg": 12.0}}


@pytest.mark.parametrize("text, message", [
    ("hand_sim:\n  ros__parameters:\n    tick_timeout: 0.2\n",
     r"hand_sim: hand_sim has no parameter\(s\) \['tick_timeout'\]"),
    ("hand_sim:\n  ros__parameters:\n    tick_timeout_s: -1.0\n", "parameter 'tick_timeout_s' must be > 0, got -1"),
    ("hand_sim:\n  ros__parameters:\n    camera_width: wide\n", "parameter 'camera_width' expects a integer"),
    ("hand_sim:\n  ros__parameters:\n    tick_timeout_s: 1\n", "is a double: write 1.0"),
    ("hand_sim:\n  ros__parameters:\n    resend_s: 0.08\n", "resend_s .* must be shorter than tick_timeout_s"),
    ("glove:\n  ros__parameters:\n    rate_hz: 50.0\n", "unknown node section 'glove': this command starts"),
    ("hand_sim:\n  tick_timeout_s: 0.2\n", "expected 'hand_sim: ros__parameters: "),
    ("- hand_sim\n", "expected sections"),
    ("hand_sim: [\n", "cannot read it"),
    ("hand_sim:\n  ros__parameters:\n    realtime: true\n", r"\['realtime'\] are set by the command itself"),
])
def test_a_bad_overlay_is_refused_naming_file_node_and_parameter(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(ValueError, match=message) as error:
        load_overlay(path, NODES, {"hand_sim": ("realtime",)})
    assert str(path) in str(error.value)


def test_a_sweep_takes_the_simulator_settings_of_hand_sim_into_its_jobs_keys(tmp_path):
    assert sweep_overlay(None) == ()
    path = write(tmp_path, "hand_sim:\n  ros__parameters:\n    breakaway: true\n    arm_base_m: [0.0, -0.5, 0.35]\n")
    assert sweep_overlay(path) == (("arm_base_m", (0.0, -0.5, 0.35)), ("breakaway", True))


@pytest.mark.parametrize("text, message", [
    ("hybrid_controller:\n  ros__parameters:\n    gains: [1.0, 0.2, 0.5, 0.5]\n", "no hybrid_controller section"),
    ("hand_sim:\n  ros__parameters:\n    camera_rate_hz: 2.0\n", r"\['camera_rate_hz'\] play no part in a sweep"),
    ("hand_sim:\n  ros__parameters:\n    reach_m: 0.0\n", "parameter 'reach_m' must be > 0"),
])
def test_what_a_sweep_would_ignore_or_reuse_wrongly_is_refused(tmp_path, text, message):
    with pytest.raises(ValueError, match=message):
        sweep_overlay(write(tmp_path, text))
