"""HandSimulator: placement and discards, kinematic close, evaluation, divergence, rendering."""
import numpy as np
import pytest

from pbd_grasp.sim import HandSimulator, SimParams
from pbd_grasp.sim.scene import TABLE_TOP_Z
from pbd_grasp.vocabulary import (
    DISCARDED_REACH,
    DISCARDED_TABLE,
    FORCE_CLOSURE,
    PLACED,
    SIMULATION_ERROR,
    Approach,
    ObjectPlacement,
    TablePose,
)

DISC = np.array([np.pi / 3, 0.0, 0.0, 0.0])  # precision disc preshape: fingers 120 deg apart, open
OPEN = np.zeros(4)  # two-finger-thumb preshape: F1/F2 opposite F3, open
FROM_ABOVE = Approach(0.0, 0.0, 0.0, 0.25)
FINGERTIPS_M = 0.06  # precision retraction (6 x 10 mm): the open fingertips meet the orange's flanks


def orange_sim(pose=TablePose(0.0, 0.0)):
    return HandSimulator([ObjectPlacement("orange", pose), ObjectPlacement("mug", TablePose(0.3, 0.2))])


def test_hand_moves_to_just_before_contact():
    sim = orange_sim()
    assert sim.place_hand(FROM_ABOVE, DISC) == PLACED
    palm, _ = sim.palm_pose()
    assert palm[2] < TABLE_TOP_Z + 0.04 + 0.25 - 0.05  # it moved in from the standoff
    assert len(sim.contacts().mu) == 0  # ... but stopped short of touching
    sim.retract(-0.002)  # two more millimetres and it touches
    assert len(sim.contacts().mu) > 0


def test_a_hand_placed_into_the_table_is_discarded():
    sim = HandSimulator([ObjectPlacement("zip_disc_box", TablePose(0.0, 0.0))])
    # From the side the palm (62 mm half length) is lower than the 45 mm box is high.
    assert sim.place_hand(Approach(np.pi / 2, 0.0, np.pi / 2, 0.25), np.zeros(4)) == DISCARDED_TABLE
    # Slightly from below the table top: the start itself is under the table.
    assert sim.place_hand(Approach(1.8, 0.0, 0.0, 0.25), np.zeros(4)) == DISCARDED_TABLE


def test_an_object_beyond_the_arm_is_out_of_reach():
    sim = HandSimulator([ObjectPlacement("orange", TablePose(0.0, -0.38))])  # teacher's edge
    assert sim.place_hand(Approach(np.pi / 2, -np.pi / 2, 0.0, 0.35), DISC) == DISCARDED_REACH
    assert sim.place_hand(FROM_ABOVE, DISC) == PLACED


def test_the_arm_reach_is_measured_at_the_wrist_behind_the_palm():
    # Shoulder beside the table at +y: an approach from the far side (-y) starts farther from it.
    params = SimParams(wrist_offset_m=0.076, reach_m=0.70)
    sim = HandSimulator([ObjectPlacement("rice_box", TablePose(0.0, 0.0))], "detailed", params=params)
    far, near = Approach(np.pi / 4, -np.pi / 2, 0.0, 0.25), Approach(np.pi / 4, np.pi / 2, 0.0, 0.25)
    centre = np.array([0.0, 0.0, TABLE_TOP_Z + 0.095])
    u = np.array([0.0, -np.sin(np.pi / 4), np.cos(np.pi / 4)])
    expected = np.linalg.norm(centre + (0.25 + 0.076) * u - np.array(params.arm_base_m))
    assert sim.arm_distance_m(far) == pytest.approx(expected, abs=1e-9) and expected > 0.70
    assert sim.place_hand(far, OPEN) == DISCARDED_REACH and "reach" in sim.placement_message
    assert sim.arm_distance_m(near) < 0.70 and sim.place_hand(near, OPEN) == PLACED
    # Off (the default reach of 1 m at the palm) nothing at the table centre is out of reach.
    default = HandSimulator([ObjectPlacement("rice_box", TablePose(0.0, 0.0))], "detailed")
    assert default.place_hand(far, OPEN) == PLACED


def test_a_fixed_hand_is_placed_for_the_believed_pose_and_stays_there():
    bottle = lambda pose: HandSimulator([ObjectPlacement("bottle", pose)], "detailed")  # noqa: E731
    side = Approach(np.pi / 2, 0.0, 0.0, 0.25)
    nominal = bottle(TablePose(0.0, 0.0))
    assert nominal.place_hand(side, OPEN) == PLACED
    palm, quat = nominal.palm_pose()
    # The bottle really stands 40 mm farther from the palm (-x): a fixed hand stays where it was for
    # (0, 0), a re-approaching one follows the bottle (at most to the believed centre, where its search ends).
    moved = bottle(TablePose(-0.04, 0.0))
    assert moved.place_hand(side, OPEN, believed_pose=TablePose(0.0, 0.0), fixed_hand=True) == PLACED
    np.testing.assert_allclose(moved.palm_pose()[0], palm, atol=1e-12)
    np.testing.assert_allclose(moved.palm_pose()[1], quat, atol=1e-12)
    assert moved.object_pose("bottle").x == pytest.approx(-0.04)
    assert moved.place_hand(side, OPEN, believed_pose=TablePose(0.0, 0.0)) == PLACED
    assert palm[0] - moved.palm_pose()[0][0] > 0.03
    # A bottle that stands where the fixed hand is: inside the hand, refused.
    inside = bottle(TablePose(0.03, 0.0))
    assert inside.place_hand(side, OPEN, believed_pose=TablePose(0.0, 0.0), fixed_hand=True) == DISCARDED_REACH
    assert "inside the hand" in inside.placement_message


def test_object_scale_resizes_the_target_and_keeps_it_on_the_table():
    import mujoco

    scaled = HandSimulator([ObjectPlacement("rice_box", TablePose(0.0, 0.0))], "detailed",
                           params=SimParams(object_scale=(0.8, 1.0, 1.2)))
    m, d = scaled.model, scaled.data
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "rice_box")
    box = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "rice_box")
    np.testing.assert_allclose(m.geom_size[box], [0.056, 0.03, 0.114])
    assert m.body_subtreemass[body] == pytest.approx(0.5)  # the same contents
    assert d.xpos[body][2] - 0.114 == pytest.approx(TABLE_TOP_Z)  # the bottom rests on the table
    with pytest.raises(ValueError, match="uniform scale"):
        HandSimulator([ObjectPlacement("mug", TablePose(0.0, 0.0))], "primitive",
                      params=SimParams(object_scale=(0.8, 1.0, 1.2)))


def test_believed_pose_shifts_the_approach():
    sim = orange_sim()
    sim.place_hand(Approach(0.0, 0.0, 0.0, 0.25), DISC)
    true_palm, _ = sim.palm_pose()
    sim.place_hand(Approach(0.0, 0.0, 0.0, 0.25), DISC, believed_pose=TablePose(0.2, 0.0))
    believed_palm, _ = sim.palm_pose()
    assert believed_palm[0] - true_palm[0] == pytest.approx(0.2, abs=1e-9)


def test_kinematic_precision_disc_on_the_orange_is_force_closure_on_the_pads():
    sim = orange_sim()
    assert sim.place_hand(FROM_ABOVE, DISC) == PLACED
    sim.retract(FINGERTIPS_M)
    outcome = sim.kinematic_close(DISC)
    assert outcome.outcome == FORCE_CLOSURE
    assert outcome.epsilon_l1 > 0.3 and outcome.volume_l1 > 1.0
    assert set(outcome.contacts.bodies) == {"f1_distal", "f2_distal", "f3_distal"}
    # The object stayed where it was (held fixed) and the normals point into it.
    assert sim.object_pose("orange") == TablePose(0.0, 0.0, 0.0)
    centre = sim.data.xipos[sim._target_body]
    inward = np.einsum("ij,ij->i", centre - outcome.contacts.positions_m, outcome.contacts.normals)
    assert np.all(inward > 0)
    assert outcome.wall_time_s < 0.05


def test_kinematic_close_without_object_in_reach_fails():
    sim = orange_sim()  # the hand stays at its home pose, far from everything
    outcome = sim.kinematic_close(DISC)
    assert outcome.outcome == "failed" and outcome.epsilon_l1 == 0.0
    np.testing.assert_allclose(outcome.final_q_rad[1:], sim.model.jnt_range[1, 1])  # fully closed


def test_kinematic_wrap_counts_the_palm_the_approach_stopped_just_before():
    sim = HandSimulator([ObjectPlacement("bottle", TablePose(0.0, 0.0))])
    assert sim.place_hand(Approach(np.pi / 2, 0.0, 0.0, 0.25), OPEN) == PLACED
    palm = sim.palm_pose()[0]
    outcome = sim.kinematic_close(OPEN)
    assert outcome.outcome == FORCE_CLOSURE and "palm" in outcome.contacts.bodies
    np.testing.assert_allclose(sim.palm_pose()[0], palm, atol=1e-12)  # hand back where it stopped


def test_dynamic_fingertip_grasp_of_the_orange_holds_it():
    sim = orange_sim()
    sim.place_hand(FROM_ABOVE, OPEN)
    sim.retract(FINGERTIPS_M)
    for _ in range(1500):
        state = sim.step(np.array([0.0, 0.3, 0.3, 0.3]))
    outcome = sim.evaluate()
    assert outcome.outcome == FORCE_CLOSURE
    assert np.all(state.tactile_n > 0.5)  # the pads carry the grasp
    assert outcome.grasp_force_n > 1.0


def test_divergence_is_an_outcome_not_an_exception():
    sim = orange_sim()
    for _ in range(70):
        sim.step(np.array([np.nan, 0.0, 0.0, 0.0]))
    assert sim.diverged
    assert sim.evaluate().outcome == SIMULATION_ERROR


def test_bad_input_is_refused_with_a_clear_error():
    with pytest.raises(ValueError, match="teapot"):
        HandSimulator([ObjectPlacement("teapot", TablePose(0, 0))])
    with pytest.raises(ValueError, match="off the table"):
        HandSimulator([ObjectPlacement("mug", TablePose(1.5, 0))])
    sim = orange_sim()
    with pytest.raises(ValueError, match="preshape"):
        sim.place_hand(FROM_ABOVE, np.zeros(3))
    with pytest.raises(ValueError, match="not in the scene"):
        sim.move_object("bottle", TablePose(0, 0))


def test_move_object_moves_target_and_obstacles():
    sim = orange_sim()
    sim.move_object("orange", TablePose(-0.1, 0.05, 0.0))
    sim.move_object("mug", TablePose(0.2, -0.1, 1.0))
    assert sim.object_pose("orange").x == pytest.approx(-0.1)
    mug = sim.object_pose("mug")
    assert (mug.x, mug.y, mug.phi) == pytest.approx((0.2, -0.1, 1.0))


def test_camera_sees_each_object_where_camera_info_projects_it():
    objects = [ObjectPlacement("rice_box", TablePose(-0.2, 0.1)), ObjectPlacement("orange", TablePose(0.2, 0.0)),
               ObjectPlacement("bottle", TablePose(0.0, -0.15))]
    sim = HandSimulator(objects)
    image = sim.render("table_cam", 320, 240)
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    info = sim.camera_info("table_cam", 320, 240)
    camera_from_world = np.linalg.inv(info["world_from_camera"])
    colours = {}
    for o in objects:
        p = camera_from_world @ np.append(sim.data.xpos[sim._body[o.name]], 1.0)
        u, v, w = info["K"] @ p[:3]
        colours[o.name] = image[int(v / w), int(u / w)].astype(int)
    # rice box red-white, orange orange, bottle green: the dominant channel tells them apart.
    assert colours["orange"][0] > colours["orange"][2] + 80
    assert colours["bottle"][1] > colours["bottle"][0]
    assert len({tuple(c // 40) for c in colours.values()}) == 3


def test_snapshot_png_is_written(tmp_path):
    sim = orange_sim()
    sim.place_hand(FROM_ABOVE, DISC)
    sim.kinematic_close(DISC)
    path = tmp_path / "grasp.png"
    sim.snapshot_png(path, 320, 240)
    assert path.stat().st_size > 5000


@pytest.mark.parametrize("breakaway", [True, False])
def test_the_kinematic_close_breaks_away_unless_the_fixed_coupling_is_asked_for(breakaway):
    sim = HandSimulator([ObjectPlacement("mug", TablePose(0.0, 0.0))], params=SimParams(kinematic_breakaway=breakaway))
    spread = np.array([np.pi / 2, 0.0, 0.0, 0.0])  # from 45 deg above, F3's proximal link meets the mug's rim
    assert sim.place_hand(Approach(np.pi / 4, 0.0, np.pi / 2, 0.25), spread) == PLACED
    assert sim.kinematic_close(spread).outcome == FORCE_CLOSURE
    q = sim.state().joint_positions_rad
    proximal, distal = q[[1, 3, 5]], q[[2, 4, 6]]
    if breakaway:  # a proximal link blocked by the mug, its distal link closed on (GraspIt!'s BreakAwayDOF)
        assert np.any(distal > proximal / 3 + 0.05)
    else:  # every finger stopped as a whole: the distal joint at a third of its proximal one
        np.testing.assert_allclose(distal, proximal / 3, atol=1e-9)
