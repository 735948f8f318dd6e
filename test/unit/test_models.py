"""The MuJoCo models: every scene steps cleanly, the BH8-280 finger coupling and breakaway, pad forces,
models/scene.xml (the viewer scene) and the geom groups."""
import mujoco
import numpy as np
import pytest

from pbd_grasp.infra.resources import share_path
from pbd_grasp.sim import HandSimulator, SimParams
from pbd_grasp.sim.scene import table_to_world
from pbd_grasp.vocabulary import JOINT_NAMES, OBJECTS, PLACED, VARIANTS, Approach, ObjectPlacement, TablePose

LAYOUT = {"rice_box": (-0.25, 0.12, 0.3), "zip_disc_box": (0.05, 0.25, -0.4), "mug": (0.28, 0.15, 1.2),
          "bottle": (0.0, -0.1, 0.0), "orange": (0.30, -0.15, 0.0)}
ALL = [ObjectPlacement(n, TablePose(*p)) for n, p in LAYOUT.items()]


def assert_no_warnings(data: mujoco.MjData) -> None:
    assert not any(w.number for w in data.warning), [w.number for w in data.warning]


def assert_objects_on_the_table(positions) -> None:
    """Objects stay at their LAYOUT place (nothing fell through or jumped away); positions: name -> (x, y)."""
    for name, (x, y, _) in LAYOUT.items():
        px, py = positions[name]
        assert abs(px - x) < 0.1 and abs(py - y) < 0.1, (name, px, py)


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
    assert_no_warnings(sim.data)
    assert np.all(np.isfinite(state.joint_positions_rad))
    poses = {name: sim.object_pose(name) for name in LAYOUT}
    assert_objects_on_the_table({name: (pose.x, pose.y) for name, pose in poses.items()})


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
    sim = HandSimulator([ObjectPlacement("rice_box", TablePose(0.0, 0.0))], params=SimParams(breakaway=True))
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


def test_without_breakaway_the_distal_keeps_a_third_of_the_proximal_at_any_force():
    # As above, but breakaway off (the default, the paper's model): the 1:3 relation stays.
    assert SimParams().breakaway is False
    sim = HandSimulator([ObjectPlacement("rice_box", TablePose(0.0, 0.0))])
    assert sim.place_hand(Approach(np.pi / 2, np.pi / 2, 0.0, 0.25), np.zeros(4)) == PLACED
    pressed = 0.0
    for _ in range(1500):
        q = sim.step(np.array([0.0, 0.3, 0.3, 0.3])).joint_positions_rad
        pressed = max(pressed, float(sim.data.sensordata[3:6].max()))
    assert pressed > 2 * sim.params.breakaway_force_n  # pressed well past the breakaway force
    np.testing.assert_allclose(q[[2, 4, 6]], q[[1, 3, 5]] / 3, atol=5e-3)
    # The kinematic close is GraspIt!'s auto-grasp, whose Barrett fingers break away either way.
    closes = []
    for breakaway in (True, False):
        kin = HandSimulator([ObjectPlacement("rice_box", TablePose(0.0, 0.0))],
                            params=SimParams(breakaway=breakaway))
        kin.place_hand(Approach(np.pi / 2, np.pi / 2, 0.0, 0.25), np.zeros(4))
        kin.kinematic_close(np.zeros(4))
        closes.append(kin.state().joint_positions_rad)
    np.testing.assert_array_equal(closes[0], closes[1])
    assert np.any(closes[1][[2, 4, 6]] > closes[1][[1, 3, 5]] / 3 + 0.05)  # a distal closed on past 1:3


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


# ---------------------------------------------------------------- models/scene.xml and geom groups
def scene_xml_model(tmp_path, monkeypatch) -> mujoco.MjModel:
    """models/scene.xml, loaded from another working directory (its includes resolve from the file)."""
    monkeypatch.chdir(tmp_path)
    return mujoco.MjModel.from_xml_path(str(share_path("models", "scene.xml")))


def test_scene_xml_holds_the_hand_and_the_five_objects_resting_at_the_layout(tmp_path, monkeypatch):
    model = scene_xml_model(tmp_path, monkeypatch)
    palm = model.body("palm")
    assert palm.mocapid[0] == 0 and model.nmocap == 1
    for joint in JOINT_NAMES:
        model.joint(joint)  # KeyError if missing
    assert model.nu == 7 and model.nsensor == 6
    for name, (x, y, phi) in LAYOUT.items():
        body = model.body(name)
        joint = model.jnt_type[body.jntadr[0]]
        assert body.jntnum[0] == 1 and joint == mujoco.mjtJoint.mjJNT_FREE, name
        pos, quat = table_to_world(TablePose(x, y, phi), name, "primitive")
        adr = model.jnt_qposadr[body.jntadr[0]]
        np.testing.assert_allclose(model.qpos0[adr:adr + 3], pos, atol=1e-9, err_msg=name)
        np.testing.assert_allclose(model.qpos0[adr + 3:adr + 7], quat, atol=1e-9, err_msg=name)


def test_scene_xml_steps_one_second_of_random_controls_without_warnings(tmp_path, monkeypatch):
    model = scene_xml_model(tmp_path, monkeypatch)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    low, high = model.actuator_ctrlrange.T
    steps = round(1.0 / model.opt.timestep)
    for _ in range(steps):
        data.ctrl[:] = rng.uniform(low, high)
        mujoco.mj_step(model, data)
    assert data.time == pytest.approx(1.0)
    assert_no_warnings(data)
    assert np.all(np.isfinite(data.qpos))
    assert_objects_on_the_table({name: data.body(name).xpos[:2] for name in LAYOUT})
    for name in LAYOUT:  # still resting: within 1 mm of the rest height
        assert data.body(name).xpos[2] == pytest.approx(model.body(name).pos[2], abs=1e-3), name


def test_scene_xml_table_cam_renders_as_the_simulator_does(tmp_path, monkeypatch):
    model = scene_xml_model(tmp_path, monkeypatch)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with mujoco.Renderer(model, height=480, width=640) as renderer:
        renderer.update_scene(data, camera="table_cam")
        image = renderer.render()
    np.testing.assert_array_equal(image, HandSimulator(ALL, "primitive").render("table_cam", 640, 480))


@pytest.mark.parametrize("which", ["scene.xml", "primitive", "detailed"])
def test_geom_groups_separate_what_is_seen_from_what_collides(which, tmp_path, monkeypatch):
    """Group 2: seen only (contype = conaffinity = 0); group 3: collision only (not rendered by
    default); geoms that are both seen and touched: objects group 0, hand group 1."""
    model = scene_xml_model(tmp_path, monkeypatch) if which == "scene.xml" else HandSimulator(ALL, which).model
    palm = model.body("palm").id
    for g in range(model.ngeom):
        name, group = model.geom(g).name, model.geom_group[g]
        collides = model.geom_contype[g] != 0 or model.geom_conaffinity[g] != 0
        assert collides == (group != 2), (name, group)
        root = model.body_rootid[model.geom_bodyid[g]]
        if root == palm:
            assert group == 1, name
        elif model.body(root).name in OBJECTS:
            assert group == 0, name
        else:  # the cell: floor, table, legs seen only; the table-top plane collision only
            assert group in (2, 3), name
