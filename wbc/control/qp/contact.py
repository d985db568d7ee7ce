# SPDX-License-Identifier: Apache-2.0
"""The contact wrench cone of a flat sole: which 6-D wrenches its ground can apply.

A foot's contact is one wrench ``w = (f, tau)`` at its sole centre, in the sole's frame (m, N,
Nm). The ground can apply it when it is the sum of forces at the sole's corners, each within
its friction pyramid (``|f_x|, |f_y| <= mu f_z``, the corner formulation's). That set is a polyhedral cone, the
contact wrench cone of Caron, Pham and Nakamura (ICRA 2015): for a rectangle centred on the
reference point, 16 faces (``|f_x|, |f_y| <= mu f_z``; the centre of pressure within the
sole, ``|tau_x| <= Y f_z``, ``|tau_y| <= X f_z``; 8 on the yaw moment), their Eq. 13.

:func:`contact_wrench_cone` computes the faces for any convex sole (the G1's soles are
trapezoids, and the sole centre of either robot is under the ankle, not in the middle) from
the cone's generators, exactly, once per robot: every 5 generators that span a hyperplane
with all the others on one side give a face. :func:`sole_contact_rows` adds what the corner
formulation had besides friction: a floor on the normal force and a bound on the yaw moment
(``|tau_z| <= gamma f_z``), and drops the faces those make redundant.

Tested against a linear program over the corner forces (a wrench passes the rows iff corner
forces realize it) and against Caron's closed form on a centred rectangle.
"""

from __future__ import annotations

import itertools

import numpy as np

__all__ = ["centre_of_pressure", "cone_generators", "contact_wrench_cone", "rectangle_cwc",
           "sole_contact_rows"]


def cone_generators(corners_m: np.ndarray, mu: float) -> np.ndarray:
    """(4k, 6) the wrenches at the origin of the k corners' friction-pyramid edges
    ``(+-mu, +-mu, 1)`` (the pyramid ``|f_x|, |f_y| <= mu f_z``): ``(f, c x f)``."""
    corners = np.asarray(corners_m, float).reshape(-1, 3)
    edges = np.array([[mu, mu, 1.0], [mu, -mu, 1.0], [-mu, mu, 1.0], [-mu, -mu, 1.0]])
    out = []
    for c in corners:
        for f in edges:
            out.append(np.r_[f, np.cross(c, f)])
    return np.array(out)


def contact_wrench_cone(corners_m: np.ndarray, mu: float, tol: float = 1e-9) -> np.ndarray:
    """The faces of the cone spanned by :func:`cone_generators`: rows ``a`` with ``a . w <= 0``
    for exactly the wrenches the corners can apply (unit rows, deduplicated).

    Args:
        corners_m: (k, 3) the sole's corners in the sole frame (z = 0, the sole's plane).
        mu: friction coefficient of the pyramids.
    """
    gens = cone_generators(corners_m, mu)
    scale = np.abs(gens).max(axis=0)
    scale[scale == 0.0] = 1.0
    unit = gens / scale  # columns of comparable size: moments are forces times centimetres
    subsets = np.array(list(itertools.combinations(range(len(unit)), 5)))
    _, sing, vt = np.linalg.svd(unit[subsets])  # (s, 5, 6) -> the normal of each 5-span
    spans = sing[:, -1] > tol * sing[:, 0]
    normals = vt[spans, -1, :]
    side = normals @ unit.T
    on_one_side = np.all(side <= tol, axis=1) | np.all(side >= -tol, axis=1)
    normals, side = normals[on_one_side], side[on_one_side]
    normals *= np.where(np.all(side <= tol, axis=1), 1.0, -1.0)[:, None]
    rows = normals / scale  # back to the wrench's units: a . w with w unscaled
    rows /= np.linalg.norm(rows, axis=1, keepdims=True)
    rounded = np.round(rows, 9)
    _, first = np.unique(rounded, axis=0, return_index=True)
    return rows[np.sort(first)]


def rectangle_cwc(half_length_m: float, half_width_m: float, mu: float) -> np.ndarray:
    """Caron, Pham and Nakamura's 16 rows ``a . w <= 0`` for a rectangle centred on the
    origin (their Eq. 13), for ``(f_x, f_y, f_z, tau_x, tau_y, tau_z)``."""
    X, Y = half_length_m, half_width_m
    rows = [[1, 0, -mu, 0, 0, 0], [-1, 0, -mu, 0, 0, 0], [0, 1, -mu, 0, 0, 0],
            [0, -1, -mu, 0, 0, 0],
            [0, 0, -Y, 1, 0, 0], [0, 0, -Y, -1, 0, 0], [0, 0, -X, 0, 1, 0],
            [0, 0, -X, 0, -1, 0]]
    # tau_z_min = -mu (X + Y) f_z + |Y f_x - mu tau_x| + |X f_y - mu tau_y| <= tau_z
    # tau_z <= tau_z_max = mu (X + Y) f_z - |Y f_x + mu tau_x| - |X f_y + mu tau_y|
    for s1, s2 in itertools.product((1, -1), repeat=2):
        rows.append([s1 * Y, s2 * X, -mu * (X + Y), -s1 * mu, -s2 * mu, -1])
    for s1, s2 in itertools.product((1, -1), repeat=2):
        rows.append([s1 * Y, s2 * X, -mu * (X + Y), s1 * mu, s2 * mu, 1])
    return np.array(rows, float)


def sole_contact_rows(corners_m: np.ndarray, mu: float, f_min_n: float, gamma_m: float
                      ) -> tuple[np.ndarray, np.ndarray]:
    """``(rows, upper)``: ``rows @ w <= upper`` for a sole's wrench ``w`` in its frame: the
    contact wrench cone, the yaw moment within ``gamma_m`` times the normal force and the
    normal force at least ``f_min_n`` (N, the whole sole's). Faces of the cone that the yaw
    bound makes redundant are left out (a linear program per face, once)."""
    from scipy.optimize import linprog

    cone = contact_wrench_cone(corners_m, mu)
    yaw = np.array([[0, 0, -gamma_m, 0, 0, 1.0], [0, 0, -gamma_m, 0, 0, -1.0]])
    floor = np.array([[0, 0, -1.0, 0, 0, 0]])
    keep = []
    for i, face in enumerate(cone):
        others = np.vstack([np.delete(cone, i, axis=0), yaw, np.array([[0, 0, 1.0, 0, 0, 0]])])
        bound = np.r_[np.zeros(len(others) - 1), 1.0]  # the others, and f_z <= 1
        best = linprog(-face, A_ub=others, b_ub=bound, bounds=[(None, None)] * 6,
                       method="highs")
        if best.status != 0 or -best.fun > 1e-9:  # the face cuts something: keep it
            keep.append(i)
    rows = np.vstack([cone[keep], yaw, floor])
    upper = np.r_[np.zeros(len(keep) + 2), -f_min_n]
    return rows, upper


def centre_of_pressure(sole_position: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """The centre of pressure (world x, y, m) on the ground of the feet's wrenches (nf, 6:
    force, moment at the sole centres ``sole_position``, world axes); NaN without a vertical
    force. (Plain floats: on two feet numpy's calls cost more than the arithmetic.)"""
    total = mx = my = 0.0
    # the moment about the ground point (x, y, 0) vanishes: tau + (p - c) x f = 0 in x and y
    for (px, py, pz), (fx, fy, fz, tx, ty, _) in zip(sole_position.tolist(), wrench.tolist()):
        total += fz
        mx += tx + py * fz - pz * fy
        my += ty + pz * fx - px * fz
    if total < 1e-6:
        return np.full(2, np.nan)
    return np.array([-my / total, mx / total])
