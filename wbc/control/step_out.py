# SPDX-License-Identifier: Apache-2.0
"""Stepping out of a stand: when a standing robot's divergent component leaves its feet.

Standing, the ground reaction, the model pendulum and the flywheel hold a push as long as the
divergent component (capture point) ``xi = c + c' / w0`` stays within the support polygon: the
centre of pressure can then still bring it back (the 0-step capture region of the linear
inverted pendulum; Koolen et al., IJRR 2012). Once it is beyond the polygon by more than a
margin no moment of the feet can, and the robot must step. :func:`dcm_beyond_polygon_m` says
how far it is beyond; :func:`swing_foot_for` which foot steps; :func:`one_step_gain_m`
whether a step reaches further along the push than the feet do (sideways it does not: the
feet's polygon reaches as far as the stepping foot can land in the time a step takes).

Frames: world, x forward, y left, z up; positions in metres.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import ConvexHull

__all__ = ["dcm_beyond_polygon_m", "feet_heading", "one_step_gain_m", "polygon_edges", "ray_distance",
           "step_region_distance_m", "swing_foot_for"]


def polygon_edges(points_xy: np.ndarray) -> np.ndarray:
    """The convex hull of ``points_xy`` (k, 2) as half-planes ``(k, 3)`` rows ``[a, b, c]``
    with ``a x + b y + c <= 0`` inside and ``(a, b)`` a unit normal (scipy's Qhull)."""
    return ConvexHull(np.asarray(points_xy, float)).equations


def dcm_beyond_polygon_m(dcm_xy: np.ndarray, edges: np.ndarray) -> float:
    """Signed distance (m) of the point ``dcm_xy`` beyond the polygon of ``edges``
    (:func:`polygon_edges`): negative inside (minus the distance to the nearest edge),
    positive outside (the distance beyond the farthest edge line it crosses, at most the
    Euclidean distance to the polygon)."""
    return float(np.max(edges[:, :2] @ np.asarray(dcm_xy, float)[:2] + edges[:, 2]))


def feet_heading(feet: np.ndarray) -> float:
    """The feet's mean heading (rad) of their ``(k, 3)`` poses (x, y, yaw)."""
    feet = np.asarray(feet, float)
    return math.atan2(float(np.sin(feet[:, 2]).sum()), float(np.cos(feet[:, 2]).sum()))


def swing_foot_for(dcm_xy: np.ndarray, feet: np.ndarray, vertical_force_n: np.ndarray) -> int:
    """Which foot steps (0 left, 1 right) to catch a divergent component at ``dcm_xy``.

    The feet are ``(2, 3)`` poses (x, y, yaw). In the frame of the feet's mean heading, a
    divergent component beyond a foot's side is caught by that foot stepping outward (the
    other one would have to cross over: the legs never cross); between the feet's lines
    (a push from the front or behind) the foot with less vertical force ``vertical_force_n``
    (N, left and right) steps: it is the one the weight leaves sooner."""
    feet = np.asarray(feet, float)
    yaw = feet_heading(feet)
    lateral = np.array([-math.sin(yaw), math.cos(yaw)])  # the feet frame's y axis (left)
    middle = feet[:, :2].mean(axis=0)
    y_dcm = float(lateral @ (np.asarray(dcm_xy, float)[:2] - middle))
    y_left = float(lateral @ (feet[0, :2] - middle))
    y_right = float(lateral @ (feet[1, :2] - middle))
    if y_dcm >= y_left:
        return 0
    if y_dcm <= y_right:
        return 1
    return 0 if vertical_force_n[0] < vertical_force_n[1] else 1


def ray_distance(points_xy: np.ndarray, center_xy: np.ndarray, direction_rad: float) -> float:
    """How far (m) the ray from ``center_xy`` along the unit vector at ``direction_rad`` runs
    inside the convex hull of ``points_xy`` (k, 2) before it leaves it; ``center_xy`` inside.

    Not the hull's support function ``max_i (p_i - c) . u``: a capture point must lie in the
    region, not only project into its reach (for a diagonal push the support function of a
    0.3 m x 0.1 m step box reaches twice as far as the box does along the ray)."""
    u = np.array([math.cos(direction_rad), math.sin(direction_rad)])
    # the hull's facets n . x + b <= 0 (unit outward normals n)
    facets = ConvexHull(np.asarray(points_xy, float)).equations
    slack = -(facets[:, :2] @ np.asarray(center_xy, float) + facets[:, 2])
    if np.any(slack < -1e-12):
        raise ValueError(f"the ray's origin {center_xy!r} is outside the hull")
    along = facets[:, :2] @ u
    return float(np.min(slack[along > 1e-12] / along[along > 1e-12]))


def step_region_distance_m(sole_xy: np.ndarray, reach_m, decay: float,
                           direction_rad: float) -> float:
    """How far (m) along ``direction_rad`` a capture point may start and still be caught by
    one step (the 1-step capture region of the LIPM, Koolen et al., IJRR 2012): with the
    centre of pressure held over the point the capture point rests over until the touchdown
    ``t_1`` and the landing anywhere in the box of half-sides ``reach_m`` (along, across)
    about the nominal one, the region is ``S + e^{-w t_1} B`` (``S``: the sole's corners
    ``sole_xy`` (k, 2) about the resting point; ``decay`` = ``e^{-w t_1}``); the distance is
    where the ray from the resting point leaves it (:func:`ray_distance`)."""
    box = np.array([[sx, sy] for sx in (-1.0, 1.0) for sy in (-1.0, 1.0)]) * (
        decay * np.asarray(reach_m, float))
    region = (np.asarray(sole_xy, float)[:, None, :] + box[None, :, :]).reshape(-1, 2)
    return ray_distance(region, np.zeros(2), direction_rad)


def one_step_gain_m(direction_rad: float, corners_xy: np.ndarray, stepping_foot: int,
                    heading_rad: float, reach_m, decay: float) -> float:
    """How much further (m) one step reaches along ``direction_rad`` (world) than the
    standing feet: :func:`step_region_distance_m` less where the ray from the feet's middle
    leaves their polygon (both in the frame of the feet's ``heading_rad``, as
    :class:`wbc.app.capture.DirectionalBound` counts them for a robot at rest: the stepping
    foot's sole about the feet's middle along them and the sole's middle across).

    Args:
        corners_xy: (2 k, 2) both soles' corners (world; the left foot's first).
        stepping_foot: 0 left, 1 right (:func:`swing_foot_for`).
        reach_m: the step limits' half-sides (along, across the feet; m).
        decay: ``e^{-w t_1}``, ``t_1`` the shortest time to the step's touchdown.
    """
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    to_feet = np.array([[c, s], [-s, c]])  # world -> the feet's frame
    corners = np.asarray(corners_xy, float)
    corners = (corners - corners.mean(axis=0)) @ to_feet.T
    n = corners.shape[0] // 2
    a = direction_rad - heading_rad
    standing = ray_distance(corners, np.zeros(2), a)
    sole = corners[stepping_foot * n:(stepping_foot + 1) * n]
    rest = np.array([0.0, sole[:, 1].mean()])
    return step_region_distance_m(sole - rest, reach_m, decay, a) - standing
