# SPDX-License-Identifier: Apache-2.0
"""Limits of the whole-body QP as pure functions of numbers: a joint's range and speed as
acceleration bounds, the upper body's as flywheel moment bounds (a test calls them with
numbers and no robot). The contact's rows are in :mod:`wbc.control.qp.contact`."""

from __future__ import annotations

import numpy as np

from wbc.control.small_math import clamp

__all__ = ["acceleration_bounds_from_joint_limits", "wheel_moment_bounds"]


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
    t = horizon_s
    pos_lo = 2.0 * (q_min - q - dq * t) / t**2
    pos_hi = 2.0 * (q_max - q - dq * t) / t**2
    vel_lo = (-dq_max - dq) / t
    vel_hi = (dq_max - dq) / t
    lower = clamp(np.maximum(pos_lo, vel_lo), -ddq_max, ddq_max)
    upper = clamp(np.minimum(pos_hi, vel_hi), -ddq_max, ddq_max)
    mid = 0.5 * (lower + upper)
    bad = lower > upper
    lower[bad] = mid[bad]
    upper[bad] = mid[bad]
    return lower, upper


def wheel_moment_bounds(angle_rad: np.ndarray, rate_rad_s: np.ndarray, angle_max_rad: float,
                        rate_max_rad_s: float, inertia_kgm2: np.ndarray, horizon_s: float,
                        moment_max_nm: float) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on the flywheel moment (the upper body's rotation, Sec. VI-C) from the upper
    body's angle and rate range: the same position/speed-to-acceleration rule as the joints
    (:func:`acceleration_bounds_from_joint_limits`), scaled by the upper body's inertia and
    capped at ``moment_max_nm``."""
    t = horizon_s
    angle, rate = np.asarray(angle_rad, float), np.asarray(rate_rad_s, float)
    lower = np.maximum(2.0 * (-angle_max_rad - angle - rate * t) / t**2, (-rate_max_rad_s - rate) / t)
    upper = np.minimum(2.0 * (angle_max_rad - angle - rate * t) / t**2, (rate_max_rad_s - rate) / t)
    mid = 0.5 * (lower + upper)
    lower, upper = np.minimum(lower, mid), np.maximum(upper, mid)  # consistent past a limit
    lower = clamp(lower * inertia_kgm2, -moment_max_nm, moment_max_nm)
    upper = clamp(upper * inertia_kgm2, -moment_max_nm, moment_max_nm)
    return lower, upper
