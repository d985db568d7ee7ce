# SPDX-License-Identifier: Apache-2.0
"""Stepping out of a stand: when a standing robot's divergent component leaves its feet.

Standing, the ground reaction, the model pendulum and the flywheel hold a push as long as the
divergent component (capture point) ``xi = c + c' / w0`` stays within the support polygon: the
centre of pressure can then still bring it back (the 0-step capture region of the linear
inverted pendulum; Koolen et al., IJRR 2012). Once it is beyond the polygon by more than a
margin no moment of the feet can, and the robot must step. :func:`dcm_beyond_polygon_m` says
how far it is beyond; :func:`swing_foot_for` which foot steps.

Frames: world, x forward, y left, z up; positions in metres.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import ConvexHull

__all__ = ["dcm_beyond_polygon_m", "polygon_edges", "swing_foot_for"]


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


def swing_foot_for(dcm_xy: np.ndarray, feet: np.ndarray, vertical_force_n: np.ndarray) -> int:
    """Which foot steps (0 left, 1 right) to catch a divergent component at ``dcm_xy``.

    The feet are ``(2, 3)`` poses (x, y, yaw). In the frame of the feet's mean heading, a
    divergent component beyond a foot's side is caught by that foot stepping outward (the
    other one would have to cross over: the legs never cross); between the feet's lines
    (a push from the front or behind) the foot with less vertical force ``vertical_force_n``
    (N, left and right) steps: it is the one the weight leaves sooner."""
    feet = np.asarray(feet, float)
    yaw = math.atan2(float(np.sin(feet[:, 2]).sum()), float(np.cos(feet[:, 2]).sum()))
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
