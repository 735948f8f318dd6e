"""Approach generators: the paper's grid sizes, geometry of the vectors, determinism, bad input."""
import math

import numpy as np
import pytest

from pbd_grasp.planning import approaches as A


def direction(a):
    """Unit vector from the centre of mass to the approach's start point, (3,)."""
    return np.array([math.sin(a.theta) * math.cos(a.phi), math.sin(a.theta) * math.sin(a.phi),
                     math.cos(a.theta)])


def test_paper_grid_has_1377_power_and_8262_precision_attempts():
    grid = A.spherical_grid()
    assert len(grid) == 9 * 17 * 9 == 1377
    assert len(grid) * len(A.retraction_distances(0.01)) == 8262
    assert len(set(grid)) == 1377  # no duplicated approach


def test_spherical_grid_is_equidistant_and_spans_pole_to_pole():
    grid = A.spherical_grid(n_theta=9, n_phi=17, n_psi=9)
    thetas = sorted({a.theta for a in grid})
    phis = sorted({a.phi for a in grid})
    assert thetas[0] == 0.0 and thetas[-1] == pytest.approx(math.pi)
    assert np.allclose(np.diff(thetas), math.pi / 8)
    assert np.allclose(np.diff(phis), 2 * math.pi / 17)
    assert phis[-1] < 2 * math.pi - 1e-9  # the periodic end point is not repeated


def test_cartesian_grid_aims_every_start_point_at_the_centre():
    grid = A.cartesian_grid(spacing_m=0.05, half_extent_m=0.15, n_psi=2, min_standoff_m=0.1)
    assert grid and all(a.standoff >= 0.1 for a in grid)
    points = {tuple(np.round(direction(a) * a.standoff, 9)) for a in grid}
    # Every kept start point lies on the 5 cm lattice, and the lattice points far enough are all there.
    lattice = 0.05 * np.arange(-3, 4)
    expected = {(round(x, 9) + 0.0, round(y, 9) + 0.0, round(z, 9) + 0.0)
                for x in lattice for y in lattice for z in lattice
                if math.sqrt(x * x + y * y + z * z) >= 0.1}
    assert {tuple(p + 0.0 for p in pt) for pt in points} == expected
    assert len(grid) == 2 * len(expected)


def test_random_displacements_are_deterministic_and_cover_the_cap():
    a = A.random_displacements(2000, seed=3, theta_max_rad=math.pi / 2)
    assert a == A.random_displacements(2000, seed=3, theta_max_rad=math.pi / 2)
    assert a != A.random_displacements(2000, seed=4, theta_max_rad=math.pi / 2)
    z = np.array([direction(x)[2] for x in a])
    assert z.min() >= -1e-12  # never below the equator of a theta <= 90 deg cap
    assert abs(z.mean() - 0.5) < 0.03  # uniform on the hemisphere: mean height 1/2


def test_retractions_are_multiples_of_the_step():
    assert np.allclose(A.retraction_distances(0.01, 6), [0.01, 0.02, 0.03, 0.04, 0.05, 0.06])


@pytest.mark.parametrize("call, word", [
    (lambda: A.spherical_grid(n_theta=0), "n_theta"),
    (lambda: A.spherical_grid(theta_range_rad=(1.0, 0.0)), "theta_range_rad"),
    (lambda: A.spherical_grid(standoff_m=-1), "standoff_m"),
    (lambda: A.cartesian_grid(spacing_m=0.0, half_extent_m=0.1), "spacing_m"),
    (lambda: A.random_displacements(5, 0, theta_max_rad=4.0), "theta_max_rad"),
    (lambda: A.retraction_distances(float("nan")), "retraction step"),
    (lambda: A.approach_from_offset(np.zeros(3), 0.0), "zero length"),
    (lambda: A.generate("helix"), "unknown approach generator"),
])
def test_bad_input_names_the_problem(call, word):
    with pytest.raises(ValueError, match=word):
        call()
