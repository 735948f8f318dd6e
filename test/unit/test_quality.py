"""grasp_quality on hand-derived contact sets (no simulator)."""
import numpy as np
import pytest

from pbd_grasp.robot.quality import contact_tangents, edge_wrenches, grasp_quality, wrench_space_quality

R = 0.04  # sphere radius [m]


def sphere_contacts(directions):
    """Contacts on a sphere of radius R at the origin: positions on the surface, normals inward."""
    d = np.asarray(directions, dtype=float)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return R * d, -d


TETRA = [[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]


def rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def test_frictionless_antipodal_is_not_force_closure():
    p, n = sphere_contacts([[1, 0, 0], [-1, 0, 0]])
    eps, vol, fc = grasp_quality(p, n, 0.0, np.zeros(3), R)
    assert (eps, vol, fc) == (0.0, 0.0, False)


def test_frictional_antipodal_on_sphere_is_not_force_closure():
    # Two point contacts cannot resist torque about the line joining them.
    p, n = sphere_contacts([[1, 0, 0], [-1, 0, 0]])
    eps, _, fc = grasp_quality(p, n, 1.0, np.zeros(3), R)
    assert not fc and eps == 0.0


def test_four_spread_frictional_contacts_on_sphere_are_force_closure():
    # On a sphere, torque about the centre comes only from the tangential (friction) forces at
    # radius R; four contacts at the corners of a tetrahedron give them in every direction.
    p, n = sphere_contacts(TETRA)
    eps, vol, fc = grasp_quality(p, n, 0.5, np.zeros(3), R)
    assert fc
    assert eps > 0.01 and vol > 0.0


def test_rigid_motion_with_tangents_leaves_quality_unchanged():
    p, n = sphere_contacts(TETRA)
    t1, t2 = contact_tangents(n)
    center = np.array([0.0, 0.0, 0.005])
    base = wrench_space_quality(edge_wrenches(p, n, t1, t2, 0.6, center, R))
    rot, shift = rotation([0.3, -1.0, 0.5], 1.1), np.array([0.4, -0.2, 0.9])
    moved = wrench_space_quality(edge_wrenches(
        p @ rot.T + shift, n @ rot.T, t1 @ rot.T, t2 @ rot.T, 0.6, rot @ center + shift, R))
    assert moved[2] == base[2] is True
    assert moved[0] == pytest.approx(base[0], rel=1e-9)
    assert moved[1] == pytest.approx(base[1], rel=1e-9)


def test_rotation_about_x_is_invariant_through_public_function():
    # GraspIt!'s tangent rule t1 = n x e_x commutes with rotations about e_x.
    p, n = sphere_contacts(TETRA)
    rot = rotation([1, 0, 0], 0.7)
    a = grasp_quality(p, n, 0.6, np.zeros(3), R)
    b = grasp_quality(p @ rot.T, n @ rot.T, 0.6, np.zeros(3), R)
    assert b[0] == pytest.approx(a[0], rel=1e-9) and b[1] == pytest.approx(a[1], rel=1e-9)


def test_adding_a_contact_never_decreases_quality():
    rng = np.random.default_rng(3)
    p, n = sphere_contacts(TETRA)
    previous = grasp_quality(p, n, 0.5, np.zeros(3), R)
    for _ in range(6):
        pn, nn = sphere_contacts(rng.normal(size=(1, 3)))
        p, n = np.vstack([p, pn]), np.vstack([n, nn])
        current = grasp_quality(p, n, 0.5, np.zeros(3), R)
        assert current[2]
        assert current[0] >= previous[0] - 1e-12
        assert current[1] >= previous[1] - 1e-12
        previous = current


def test_epsilon_is_bounded_by_the_unit_normal_force():
    # Every edge wrench has |force| >= 1, but the hull cannot reach farther than the largest wrench.
    p, n = sphere_contacts(TETRA)
    eps, _, _ = grasp_quality(p, n, 0.5, np.zeros(3), R)
    w = edge_wrenches(p, n, *contact_tangents(n), 0.5, np.zeros(3), R)
    assert eps < np.linalg.norm(w, axis=1).max()


@pytest.mark.parametrize("positions,normals,mu,radius", [
    (np.zeros((0, 3)), np.zeros((0, 3)), 0.5, R),                  # no contacts
    (np.zeros((3, 3)), np.tile([0, 0, 1.0], (3, 1)), 0.5, R),       # coincident contacts
    (np.ones((2, 3)), np.zeros((2, 3)), 0.5, R),                    # zero normals
    (np.ones((2, 3)), np.ones((3, 3)), 0.5, R),                     # mismatched shapes
    (np.full((4, 3), np.nan), np.ones((4, 3)), 0.5, R),             # NaN
    (sphere_contacts(TETRA)[0], sphere_contacts(TETRA)[1], 0.5, 0.0),  # bad radius
])
def test_degenerate_input_gives_zero_not_exception(positions, normals, mu, radius):
    assert grasp_quality(positions, normals, mu, np.zeros(3), radius) == (0.0, 0.0, False)


def test_normal_parallel_to_x_uses_z_for_the_tangent():
    t1, t2 = contact_tangents(np.array([[1.0, 0, 0], [0, 0, 1.0]]))
    np.testing.assert_allclose(np.linalg.norm(t1, axis=1), 1.0)
    np.testing.assert_allclose(t1[0], np.cross([1, 0, 0], [0, 0, 1]))
    np.testing.assert_allclose(np.einsum("ij,ij->i", t1, t2), 0.0, atol=1e-12)
