"""Grasp quality as GraspIt! computes it: the L1 grasp wrench space of point contacts with friction.

Each contact i contributes ``n_edges`` unit-normal-force friction-cone edges
``f_ij = n_i + mu_i (cos a_j t1_i + sin a_j t2_i)``, ``a_j = 2 pi j / n_edges``, and the edge wrench
``w_ij = (f_ij, (p_i - center) x f_ij / max_radius)`` (6,). The L1 grasp wrench space is the convex hull
of all edge wrenches (Ferrari & Canny 1992; GraspIt! src/gws.cpp). The grasp is force closure iff the
origin lies strictly inside the hull; epsilon-L1 is then the distance from the origin to the nearest
hull facet, volume-L1 is the hull's 6-D volume.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

# Origin counts as strictly inside only if it is at least this far from every facet (wrench units).
_INSIDE_TOL = 1e-9
_PARALLEL_TOL = 1e-6


def contact_tangents(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """GraspIt!'s tangent frame per contact.

    Args:
        normals: (N, 3) unit inward normals.
    Returns:
        t1, t2: (N, 3) each; t1 = normalize(n x e_x) (n x e_z when n is parallel to e_x), t2 = n x t1.
    """
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    t1 = np.cross(n, [1.0, 0.0, 0.0])
    parallel = np.linalg.norm(t1, axis=1) < _PARALLEL_TOL
    t1[parallel] = np.cross(n[parallel], [0.0, 0.0, 1.0])
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    return t1, np.cross(n, t1)


def edge_wrenches(positions, normals, tangents1, tangents2, mu, center, max_radius,
                  n_edges: int = 8) -> np.ndarray:
    """Friction-cone edge wrenches of N contacts.

    Args:
        positions: (N, 3) contact points [m]; normals, tangents1, tangents2: (N, 3) orthonormal frames
        (normal pointing into the object); mu: scalar or (N,) friction coefficients;
        center: (3,) torque reference (object centre of mass) [m]; max_radius: torque scale [m] (> 0).
    Returns:
        (N * n_edges, 6) wrenches (force [N per unit normal force], torque / max_radius [N]).
    """
    p = np.asarray(positions, dtype=float).reshape(-1, 3)
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    mu = np.broadcast_to(np.asarray(mu, dtype=float), (len(p),))
    a = 2.0 * np.pi * np.arange(n_edges) / n_edges
    # (N, E, 3) edge forces.
    f = (n[:, None, :] + mu[:, None, None]
         * (np.cos(a)[None, :, None] * np.asarray(tangents1, dtype=float).reshape(-1, 1, 3)
            + np.sin(a)[None, :, None] * np.asarray(tangents2, dtype=float).reshape(-1, 1, 3)))
    r = p - np.asarray(center, dtype=float).reshape(3)
    tau = np.cross(r[:, None, :], f) / float(max_radius)
    return np.concatenate([f, tau], axis=2).reshape(-1, 6)


def wrench_space_quality(wrenches: np.ndarray) -> tuple[float, float, bool]:
    """(epsilon_l1, volume_l1, force_closure) of the convex hull of (M, 6) wrenches.

    Degenerate sets (fewer than 7 points, not spanning 6-D, non-finite) give (0.0, 0.0, False).
    """
    w = np.asarray(wrenches, dtype=float)
    if w.ndim != 2 or w.shape[1] != 6 or len(w) < 7 or not np.all(np.isfinite(w)):
        return 0.0, 0.0, False
    try:
        hull = ConvexHull(w)
    except (QhullError, ValueError):
        return 0.0, 0.0, False
    # hull.equations rows (normal (6,), offset): normal . x + offset <= 0 inside, normals unit length.
    distances = -hull.equations[:, 6]
    min_distance = float(distances.min())
    force_closure = min_distance > _INSIDE_TOL
    return (min_distance if force_closure else 0.0), float(hull.volume), force_closure


def grasp_quality(positions, normals, mu, center, max_radius,
                  n_edges: int = 8) -> tuple[float, float, bool]:
    """GraspIt!'s epsilon-L1 and volume-L1 of a set of point contacts with friction.

    Args:
        positions: (N, 3) contact points [m]; normals: (N, 3) unit normals pointing into the object,
        same frame; mu: scalar or (N,) Coulomb friction; center: (3,) object centre of mass [m];
        max_radius: largest distance from the centre of mass to the object surface [m];
        n_edges: friction-cone edges per contact.
    Returns:
        (epsilon_l1, volume_l1, force_closure): epsilon 0.0 unless force closure; volume 0.0 when the
        wrenches do not span 6-D. Degenerate input gives (0.0, 0.0, False), never an exception.
    """
    try:
        p = np.asarray(positions, dtype=float).reshape(-1, 3)
        n = np.asarray(normals, dtype=float).reshape(-1, 3)
        mu_arr = np.asarray(mu, dtype=float)
        if (len(p) == 0 or len(p) != len(n) or n_edges < 1 or not max_radius > 0
                or mu_arr.size not in (1, len(p))):
            return 0.0, 0.0, False
        norms = np.linalg.norm(n, axis=1, keepdims=True)
        if not np.all(norms > 1e-12):
            return 0.0, 0.0, False
        n = n / norms
        t1, t2 = contact_tangents(n)
        w = edge_wrenches(p, n, t1, t2, mu_arr.reshape(-1), center, max_radius, n_edges)
    except ValueError:
        return 0.0, 0.0, False
    return wrench_space_quality(w)
