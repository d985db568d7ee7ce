# SPDX-License-Identifier: Apache-2.0
"""Desired ZMP and swing-foot trajectories of a step (paper Sec. II, V, Fig. 4).

* ZMP: in single support it moves from the stance sole's heel to its toe; in double support it
  is handed from the rear foot's toe (Q1) to the front foot's heel (Q2). Walking in place
  (no forward progress), heel and toe collapse onto the sole centre.
* Swing foot: a quintic in time for the horizontal motion and a lift-and-land profile for the
  height, so the foot lifts off and lands with zero velocity and acceleration.
"""

from __future__ import annotations

import numpy as np

__all__ = ["quintic", "swing_foot", "zmp_single_support", "zmp_double_support"]


def quintic(s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk blend ``b(s) = 10 s^3 - 15 s^4 + 6 s^5`` on s in [0, 1] and its first two
    derivatives (with respect to s): zero slope and curvature at both ends."""
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    b = s**3 * (10 - 15 * s + 6 * s**2)
    db = 30 * s**2 * (1 - s) ** 2
    ddb = 60 * s * (1 - s) * (1 - 2 * s)
    return b, db, ddb


def zmp_single_support(heel_xy: np.ndarray, toe_xy: np.ndarray, phase: np.ndarray | float):
    """Desired ZMP (x, y) at ``phase`` in [0, 1] of a single support: heel to toe, linearly."""
    phase = np.clip(np.asarray(phase, dtype=float), 0.0, 1.0)[..., None]
    return (1 - phase) * np.asarray(heel_xy) + phase * np.asarray(toe_xy)


def zmp_double_support(q1_xy: np.ndarray, q2_xy: np.ndarray, phase: np.ndarray | float):
    """Desired ZMP at ``phase`` in [0, 1] of a double support: from Q1 (rear toe) to Q2 (front
    heel), linearly (the triangle of Fig. 7 when the step moves)."""
    return zmp_single_support(q1_xy, q2_xy, phase)


def swing_foot(start_m: np.ndarray, end_m: np.ndarray, height_m: float, duration_s: float,
               t_s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """Swing-foot position and velocity (world, m and m/s) at times ``t_s`` in [0, duration].

    Horizontal: quintic blend from ``start`` to ``end``. Vertical: ``start_z + h * 64 s^3 (1-s)^3``
    on top of the blend of the two heights, which peaks at ``h`` above it mid-swing and has
    zero velocity at lift-off and touchdown.
    """
    if duration_s <= 0:
        raise ValueError(f"swing duration must be > 0, got {duration_s!r}")
    t = np.asarray(t_s, dtype=float)
    s = np.clip(t / duration_s, 0.0, 1.0)
    b, db, _ = quintic(s)
    start, end = np.asarray(start_m, float), np.asarray(end_m, float)
    pos = start + (end - start) * b[..., None]
    vel = (end - start) * (db / duration_s)[..., None]
    bump = 64.0 * s**3 * (1 - s) ** 3
    dbump = 64.0 * (3 * s**2 * (1 - s) ** 3 - 3 * s**3 * (1 - s) ** 2) / duration_s
    pos[..., 2] += height_m * bump
    vel[..., 2] += height_m * dbump
    return pos, vel
