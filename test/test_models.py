"""The MuJoCo models: every scene steps cleanly, the BH8-280 finger coupling and breakaway, pad forces."""
import mujoco
import numpy as np
import pytest

from pbd_grasp.resources import share_path
from pbd_grasp.sim import HandSimulator
from pbd_grasp.vocabulary import OBJECTS, PLACED, VARIANTS, Approach, ObjectPlacement, TablePose

LAYOUT = {"rice_box": (-0.25, 0.12, 0.3), "zip_disc_box": (0.05, 0.25, -0.4), "mug": (0.28, 0.15, 1.2),
          "bottle": (0.0, -0.1, 0.0), "orange": (0.30, -0.15, 0.0)}
ALL = [ObjectPlacement(n, TablePose(*p)) for n, p in LAYOUT.items()]


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("target", OBJECTS)
def test_scene_steps_one_second_of_random_torques_without_warnings(target, variant):
    sim = HandSimulator(ALL, variant, target)
    placed = sim.place_hand(Approach(0.0, 0.0, 0.0, 0.3), np.zeros(4))
    assert placed == PLACED
    rng = np.random.default_rng(OBJECTS.index(target))
    limits = np.array([1.0, 1.5, 1.5, 1.5])
    for _ in range(1000):
        state = sim.step(rng.uniform(-limits, limits))
    assert not sim.diverged
    assert not any(w.number for w in sim.data.warning), [w.number for w in sim.data.warning]
    assert np.all(np.isfinite(state.joint_positions_rad))
    # Objects stay on the table (nothing fell through or jumped away).
    for name, (x, y, _) in LAYOUT.items():
        pose = sim.object_pose(name)
        assert abs(pose.x - x) < 0.1 and abs(pose.y - y) < 0.1, (name, pose)


def free_hand():
    """A simulator with the hand at home, far from everything."""
    return HandSimulator([ObjectPlacement("orange", TablePose(0.3, -0.3))])


def test_distal_follows_one_third_of_proximal_while_free():
    sim = free_hand()
    checked = 0
    for tick in range(400):
        state = sim.step(np.array([0.0, 0.4, 0.3, 0.2]))
        if tick % 50 == 49:
            q = state.joint_positions_rad
            np.testing.assert_allclose(q[[2, 4, 6]], q[[1, 3, 5]] / 3, atol=2e-3)
            checked += 1
    assert state.q_rad[1] > 0.5  # the fingers really closed
    assert checked == 8


def test_breakaway_lets_the_distal_close_on_once_the_proximal_is_blocked():
    # The open hand from the side onto the rice box's wide face: the proximal links land on the face.
    sim = HandSimulator([ObjectPlacement("rice_box", TablePose(0.0, 0.0))])
    assert sim.place_hand(Approach(np.pi / 2, np.pi / 2, 0.0, 0.25), np.zeros(4)) == PLACED
    history = [sim.step(np.array([0.0, 0.3, 0.3, 0.3])).joint_positions_rad for _ in range(1500)]
    q_mid, q_end = history[700], history[-1]
    past = q_end[[2, 4, 6]] - q_end[[1, 3, 5]] / 3
    assert np.sum(past > 0.02) >= 2  # distal links past the 1:3 relation (they then meet the face)
    np.testing.assert_allclose(q_end[[1, 3, 5]], q_mid[[1, 3, 5]], atol=0.01)  # proximal stays blocked
    # Opening re-engages the coupling.
    for _ in range(1500):
        state = sim.step(np.array([0.0, -0.3, -0.3, -0.3]))
    q = state.joint_positions_rad
    np.testing.assert_allclose(q[[2, 4, 6]], q[[1, 3, 5]] / 3, atol=5e-3)


def test_a_known_weight_on_a_pad_reads_m_g_within_5_percent():
    # Hand alone, F3 rigid (joints removed), turned so that F3's pad faces up; a 0.2 kg block on it.
    spec = mujoco.MjSpec.from_file(str(share_path("models", "barrett_hand", "bh280.xml")))
    for name in ("f3", "f3_distal"):
        spec.delete(spec.actuator(name))
    for name in ("f3_coupling", "f3_lock"):
        spec.delete(spec.equality(name))
    for name in ("f3_proximal", "f3_distal"):
        spec.delete(spec.joint(name))
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10
    spec.option.timestep = 0.001
    # Turn the palm so that the pad's face (its -y axis; fingers open, distal offset 45 deg) is up.
    probe = spec.compile()
    probe_data = mujoco.MjData(probe)
    mujoco.mj_forward(probe, probe_data)
    pad_id = mujoco.mj_name2id(probe, mujoco.mjtObj.mjOBJ_GEOM, "f3_pad")
    face = -probe_data.geom_xmat[pad_id].reshape(3, 3)[:, 1]
    palm_rot = probe_data.xmat[mujoco.mj_name2id(probe, mujoco.mjtObj.mjOBJ_BODY, "palm")].reshape(3, 3)
    up_from_face = np.zeros(4)
    mujoco.mju_quatZ2Vec(up_from_face, palm_rot.T @ face)  # rotates palm-frame z onto the face normal
    palm = spec.body("palm")
    palm.pos, palm.quat = [0, 0, 0.5], up_from_face * [1, -1, -1, -1]  # inverse: face normal -> +z
    mass = 0.2
    block = spec.worldbody.add_body(name="block")
    block.add_freejoint()
    block.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.008, 0.008, 0.008], mass=mass,
                   contype=1, conaffinity=3)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    pad = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "f3_pad")
    assert data.geom_xmat[pad].reshape(3, 3)[2, 1] == pytest.approx(-1.0, abs=1e-6)  # pad face (-y) up
    top = data.geom_xpos[pad] + [0, 0, 0.0015 + 0.008]
    data.qpos[-7:-4] = top
    for _ in range(1000):
        mujoco.mj_step(model, data)
    reading = data.sensor("f3_pad").data[0]
    assert reading == pytest.approx(mass * 9.81, rel=0.05)
    assert data.sensor("f1_pad").data[0] == 0.0
