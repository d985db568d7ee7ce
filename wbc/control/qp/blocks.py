# SPDX-License-Identifier: Apache-2.0
"""Limits of the whole-body QP as pure functions of numbers: a joint's range and speed as
acceleration bounds, the upper body's as flywheel moment bounds (a test calls them with
numbers and no robot). Compiled (numba): the ``_into`` forms write into arrays the caller
keeps and are what the tick calls. The contact's rows are in :mod:`wbc.control.qp.contact`."""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["acceleration_bounds_from_joint_limits", "acceleration_bounds_into",
           "wheel_moment_bounds_into"]


@njit(cache=True)
def acceleration_bounds_into(q, dq, q_min, q_max, dq_max, ddq_max, horizon_s, lower, upper):
    """:func:`acceleration_bounds_from_joint_limits`, written into ``lower`` and ``upper``."""
    t = horizon_s
    for i in range(q.size):
        pos_lo = 2.0 * (q_min[i] - q[i] - dq[i] * t) / (t * t)
        pos_hi = 2.0 * (q_max[i] - q[i] - dq[i] * t) / (t * t)
        vel_lo = (-dq_max[i] - dq[i]) / t
        vel_hi = (dq_max[i] - dq[i]) / t
        lo = min(max(max(pos_lo, vel_lo), -ddq_max), ddq_max)
        hi = min(max(min(pos_hi, vel_hi), -ddq_max), ddq_max)
        if lo > hi:
            lo = hi = 0.5 * (lo + hi)
        lower[i], upper[i] = lo, hi


def acceleration_bounds_from_joint_limits(
    q: np.ndarray, dq: np.ndarray, q_min: np.ndarray, q_max: np.ndarray, dq_max: np.ndarray,
    ddq_max: float, horizon_s: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Joint position and speed limits as bounds on the joint accelerations.

    A constant acceleration over ``horizon_s`` must not carry the joint past its range
    (``q + dq T + ddq T^2 / 2 <= q_max``) nor past its speed limit (``|dq + ddq T| <= dq_max``);
    the bounds are clipped to ``+-ddq_max`` and kept consistent (lower <= upper) so that a
    joint already past a limit is braked rather than made infeasible.
    """
    q = np.asarray(q, float)
    lower, upper = np.empty_like(q), np.empty_like(q)
    acceleration_bounds_into(q, np.asarray(dq, float), np.asarray(q_min, float),
                             np.asarray(q_max, float), np.asarray(dq_max, float),
                             float(ddq_max), float(horizon_s), lower, upper)
    return lower, upper


@njit(cache=True)
def wheel_moment_bounds_into(angle_rad, rate_rad_s, angle_max_rad, rate_max_rad_s,
                             inertia_kgm2, horizon_s, moment_max_nm, lower, upper):
    """Bounds on the flywheel moment (the upper body's rotation, Sec. VI-C) from the upper
    body's angle and rate range, written into ``lower`` and ``upper`` (Nm): the joints' rule
    (:func:`acceleration_bounds_from_joint_limits`) on the angle, scaled by the upper body's
    inertia and capped at ``moment_max_nm``."""
    t = horizon_s
    for i in range(angle_rad.size):
        a, r = angle_rad[i], rate_rad_s[i]
        lo = max(2.0 * (-angle_max_rad - a - r * t) / (t * t), (-rate_max_rad_s - r) / t)
        hi = min(2.0 * (angle_max_rad - a - r * t) / (t * t), (rate_max_rad_s - r) / t)
        mid = 0.5 * (lo + hi)
        lo, hi = min(lo, mid), max(hi, mid)  # consistent past a limit
        lower[i] = min(max(lo * inertia_kgm2[i], -moment_max_nm), moment_max_nm)
        upper[i] = min(max(hi * inertia_kgm2[i], -moment_max_nm), moment_max_nm)


