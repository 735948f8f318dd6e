"""The human-to-Barrett mapping table (config/grasp_mapping.yaml) and planning with/without experience."""
import math

import numpy as np
import pytest
import yaml

from pbd_grasp.glove.hand_model import GRASP_TYPES
from pbd_grasp.grasp_recognition.classifier import GraspClassifier
from pbd_grasp.infra.resources import config_path
from pbd_grasp.planning import experience
from pbd_grasp.planning.mapping import GraspMapping, experience_lookup
from pbd_grasp.vocabulary import BARRETT_GRASPS, FORCE_CLOSURE, OBJECTS, GraspOutcome, TablePose

POSE = TablePose(0.05, -0.02, 0.4)
# docs/facts.md section 1: Cutkosky number -> (Barrett grasp, strategy)
EXPECTED = {1: ("wrap", "power"), 2: ("wrap", "power"), 3: ("wrap", "power"), 4: ("wrap", "power"),
            6: ("two_finger_thumb", "precision"), 9: ("two_finger_thumb", "precision"),
            11: ("precision_disc", "power"), 12: ("precision_disc", "precision"),
            13: ("precision_disc", "precision"), 14: ("precision_disc", "precision")}


def test_every_human_grasp_maps_as_the_documented_table_says():
    mapping = GraspMapping.load()
    for name, number in GRASP_TYPES.items():
        s = mapping.scheme(name)
        assert (s.barrett_grasp, s.strategy) == EXPECTED[number], name
        assert s.force_setpoint_n == 5.0 and s.duration_s == 5.0
        if s.strategy == "precision":
            assert s.retractions == 6 and s.retraction_distance_m > 0
        if s.barrett_grasp == "precision_disc":
            assert s.preshape_rad[0] == pytest.approx(math.pi / 3)  # fingers 120 deg apart
    assert {s.barrett_grasp for s in mapping.schemes.values()} == set(BARRETT_GRASPS)


def test_every_class_the_classifier_can_output_has_a_mapping():
    mapping = GraspMapping.load()
    for name in GraspClassifier.load().class_names:
        assert mapping.grasp_for_cutkosky(GRASP_TYPES[name]) == name


def test_without_experience_the_documented_default_approach_is_used(tmp_path):
    mapping = GraspMapping.load()
    lookup = experience_lookup(tmp_path / "none.sqlite")
    for obj in OBJECTS:
        plan = mapping.plan("large_diameter", obj, POSE, lookup)
        assert plan.approach_source == "default" and plan.expected_quality == 0.0
        assert plan.approach == mapping.defaults[(obj, "wrap")]
        if obj in ("rice_box", "mug", "bottle"):
            assert plan.approach.theta == pytest.approx(math.pi / 2)  # wraps from the side


def _learned_row(theta, quality, grasp="wrap", strategy="power", retraction_m=0.0):
    row = experience.outcome_row(GraspOutcome(FORCE_CLOSURE, epsilon_l1=quality, volume_l1=quality), strategy)
    row.update(job_key=f"job-{theta}-{grasp}", attempt=0, purpose=experience.LEARN, source_id=None,
               object="bottle", variant="detailed", grasp=grasp, strategy=strategy, mode="kinematic",
               theta_rad=theta, phi_rad=0.3, psi_rad=0.1, standoff_m=0.2, retraction_m=retraction_m,
               object_x_m=0.0, object_y_m=0.0, object_phi_rad=0.0, error_x_m=0.0, error_y_m=0.0,
               error_phi_rad=0.0, seed=0, sim_params="", code_version="test")
    return row


def test_the_best_learned_approach_comes_from_the_experience_database(tmp_path):
    db = tmp_path / "exp.sqlite"
    conn = experience.connect(db)
    experience.insert_rows(conn, [_learned_row(1.2, 0.10), _learned_row(1.4, 0.25)])
    conn.close()
    plan = GraspMapping.load().plan("small_diameter", "bottle", POSE, experience_lookup(db))
    assert plan.approach_source == "experience_db"
    assert (plan.approach.theta, plan.approach.phi, plan.expected_quality) == (1.4, 0.3, 0.25)
    other = GraspMapping.load().plan("tripod", "bottle", POSE, experience_lookup(db))
    assert other.approach_source == "default"  # nothing learned for the precision disc


def test_a_precision_plan_retracts_as_far_as_the_learned_grasp(tmp_path):
    db = tmp_path / "exp.sqlite"
    conn = experience.connect(db)
    experience.insert_rows(conn, [_learned_row(0.3, 0.4, "two_finger_thumb", "precision", retraction_m=0.03)])
    conn.close()
    mapping = GraspMapping.load()
    d = mapping.scheme("thumb_index_finger").retraction_distance_m
    plan = mapping.plan("thumb_index_finger", "bottle", POSE, experience_lookup(db))
    assert plan.approach_source == "experience_db"
    assert plan.scheme.retractions * d == pytest.approx(0.03)
    default = mapping.plan("thumb_index_finger", "bottle", POSE)
    assert default.scheme.retractions == mapping.scheme("thumb_index_finger").retractions


def test_unknown_grasp_object_or_number_is_named():
    mapping = GraspMapping.load()
    with pytest.raises(ValueError, match="'fist'"):
        mapping.plan("fist", "mug", POSE)
    with pytest.raises(ValueError, match="'banana'"):
        mapping.plan("tripod", "banana", POSE)
    with pytest.raises(ValueError, match="Cutkosky number 7"):
        mapping.grasp_for_cutkosky(7)
    with pytest.raises(ValueError, match="finite"):
        mapping.plan("tripod", "mug", TablePose(np.nan, 0.0))


def test_a_table_missing_a_grasp_or_with_a_bad_strategy_is_refused(tmp_path):
    doc = yaml.safe_load(config_path("grasp_mapping").read_text())
    missing = dict(doc, human_grasps={k: v for k, v in doc["human_grasps"].items() if k != "tripod"})
    (tmp_path / "a.yaml").write_text(yaml.safe_dump(missing))
    with pytest.raises(ValueError, match="missing \\['tripod'\\]"):
        GraspMapping.load(tmp_path / "a.yaml")
    bad = yaml.safe_load(config_path("grasp_mapping").read_text())
    bad["human_grasps"]["medium_wrap"]["strategy"] = "squeeze"
    (tmp_path / "b.yaml").write_text(yaml.safe_dump(bad))
    with pytest.raises(ValueError, match="medium_wrap.*strategy 'squeeze'"):
        GraspMapping.load(tmp_path / "b.yaml")
