# SPDX-License-Identifier: Apache-2.0
"""Constraint and cost blocks of the whole-body QP, as pure functions of numbers.

Each returns rows over one group of variables (the contact forces, or the joint
accelerations), so a test can call it with numbers and no robot. The forces are stacked as
``f = [f_0; f_1; ...]``, a 3-D force per contact point, in the world frame.
Rows come as ``(C, lower, upper)`` meaning ``lower <= C x <= upper``.

These are the reference forms: the QP's objects (:mod:`wbc.control.qp.formulation`) write
some of them (the yaw-moment, ground-moment and torque rows) in place, in their own rows, and
``tests/test_qp_rows.py`` checks that they write the same numbers.
"""

from __future__ import annotations

import numpy as np

from wbc.control.small_math import clamp

__all__ = [
    "acceleration_bounds_from_joint_limits",
    "cop_moment_rows",
    "friction_pyramid",
    "normal_force_bounds",
    "tangent_basis",
    "torque_limit_rows",
    "wheel_moment_bounds",
    "yaw_moment_rows",
]

INF = np.inf


def tangent_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents orthogonal to ``normal`` (and to each other)."""
    n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, helper)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def friction_pyramid(mu: float, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linearized friction cone per contact: ``|f . t_k| <= mu f . n`` for both tangents.

    Args:
        mu: friction coefficient (> 0).
        normals: (k, 3) contact normals (pointing out of the ground, into the foot).

    Returns:
        ``(C, lower, upper)`` with 4 rows per contact over the 3k forces: ``C f <= 0``.
    """
    if mu <= 0:
        raise ValueError(f"friction coefficient must be > 0, got {mu!r}")
    normals = np.atleast_2d(normals)
    k = normals.shape[0]
    c = np.zeros((4 * k, 3 * k))
    for i, n in enumerate(normals):
        n = n / np.linalg.norm(n)
        t1, t2 = tangent_basis(n)
        for r, row in enumerate((t1 - mu * n, -t1 - mu * n, t2 - mu * n, -t2 - mu * n)):
            c[4 * i + r, 3 * i : 3 * i + 3] = row
    return c, np.full(4 * k, -INF), np.zeros(4 * k)


def normal_force_bounds(f_min_n: float, n_contacts: int, active: np.ndarray | None = None
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Box bounds on the stacked forces for horizontal ground: ``f_z >= f_min`` per active
    contact (the unilateral constraint, keeping the CoP strictly inside the polygon), and
    zero force at inactive contacts.

    Returns:
        ``(lower, upper)`` of length 3 * n_contacts.
    """
    if f_min_n < 0:
        raise ValueError(f"f_min must be >= 0, got {f_min_n!r}")
    active = np.ones(n_contacts, bool) if active is None else np.asarray(active, bool)
    lower = np.full(3 * n_contacts, -INF)
    upper = np.full(3 * n_contacts, INF)
    lower[2::3] = np.where(active, f_min_n, 0.0)
    for i in np.flatnonzero(~active):
        lower[3 * i : 3 * i + 3] = 0.0
        upper[3 * i : 3 * i + 3] = 0.0
    return lower, upper


def cop_moment_rows(points_world: np.ndarray, zmp_world: np.ndarray) -> np.ndarray:
    """Rows giving the ground-reaction moment about the desired ZMP, in ZMP convention.

    For contact points on the ground plane (z equal to the ZMP's), the moment of the vertical
    forces about the desired ZMP, expressed as ``f_z`` times the shift of the centre of
    pressure: ``M_x = sum (p_ix - z_x) f_iz`` and ``M_y = sum (p_iy - z_y) f_iz``. This is
    M_cmpl of the paper (Sec. IV-V), and ``-M_y``/``+M_x`` of the usual moment vector.

    Returns:
        (2, 3k) matrix over the stacked forces.
    """
    points = np.atleast_2d(points_world)
    rows = np.zeros((2, 3 * points.shape[0]))
    rows[0, 2::3] = points[:, 0] - zmp_world[0]
    rows[1, 2::3] = points[:, 1] - zmp_world[1]
    return rows


def yaw_moment_rows(points_world: np.ndarray, center_world: np.ndarray, gamma_m: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bounded yaw moment of one foot: ``|sum (r_i x f_i)_z| <= gamma * sum f_iz``.

    Args:
        points_world: (k, 3) the foot's contact points.
        center_world: the point the yaw moment is taken about (the sole centre).
        gamma_m: yaw-moment coefficient (m), e.g. mu times a fraction of the sole size.

    Returns:
        ``(C, lower, upper)`` with 2 rows over the foot's 3k forces: ``C f <= 0``.
    """
    points = np.atleast_2d(points_world)
    k = points.shape[0]
    yaw = np.zeros(3 * k)
    for i, p in enumerate(points):
        r = p - center_world
        yaw[3 * i : 3 * i + 3] = [-r[1], r[0], 0.0]  # (r x f)_z = r_x f_y - r_y f_x
    fz = np.zeros(3 * k)
    fz[2::3] = 1.0
    c = np.vstack([yaw - gamma_m * fz, -yaw - gamma_m * fz])
    return c, np.full(2, -INF), np.zeros(2)


def torque_limit_rows(mass_rows: np.ndarray, bias_rows: np.ndarray, contact_jac_rows: np.ndarray,
                      torque_max: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Recovered joint torques within their limits.

    The actuated rows of ``M qdd + h = tau + J^T f`` give ``tau = M_j qdd + h_j - J_j^T f``;
    with ``x = [qdd; f]`` this is ``|[M_j, -J_j^T] x + h_j| <= tau_max``.

    Args:
        mass_rows: (nj, nv) actuated rows of the mass matrix.
        bias_rows: (nj,) actuated entries of the bias forces h.
        contact_jac_rows: (3k, nj) the actuated columns of the stacked contact Jacobian.
        torque_max: (nj,) limits (Nm).
    """
    c = np.hstack([mass_rows, -contact_jac_rows.T])
    return c, -torque_max - bias_rows, torque_max - bias_rows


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
