# SPDX-License-Identifier: Apache-2.0
"""ZMP equations of the reduced models the gait generator uses (paper Sec. II, VI; refs [3][4]).

The walking generator calls :func:`pendulum_zmp` (through :mod:`gait.phases`), the inverse of
the three-mass model's ZMP, and :func:`angular_momentum_rate_point_masses` for the model's own
angular momentum rate, which is part of the gait the controller realizes; the running
generator and its cyclic gait :func:`feet_momentum_pivot`, the same model over a moving CoM. The forward forms (:func:`zmp_point_masses`, :func:`zmp_lipm`,
:func:`zmp_three_mass`, :func:`zmp_pendulum_flywheel`) are reference forms used by the tests,
checked there against Newton-Euler sums of the ground moment.

All positions and accelerations in the world frame (m, m/s^2), ground at z = 0, x horizontal.
"""

from __future__ import annotations

import numpy as np

from gait.lipm import GRAVITY_M_S2

__all__ = ["angular_momentum_rate_point_masses", "feet_momentum_pivot", "pendulum_zmp",
           "straight_com_path", "zmp_lipm", "zmp_pendulum_flywheel", "zmp_point_masses",
           "zmp_three_mass"]


def zmp_point_masses(masses_kg: np.ndarray, positions_m: np.ndarray, accelerations_m_s2: np.ndarray,
                     gravity_m_s2: float = GRAVITY_M_S2) -> np.ndarray:
    """ZMP (x, y) of point masses: where the moment of gravity and inertia forces has no
    horizontal component,
    ``p = sum m_i (r_i (z_i'' + g) - z_i r_i'') / sum m_i (z_i'' + g)`` for r in (x, y).

    Reference form (used by the tests, and by :func:`zmp_three_mass` and
    :func:`zmp_pendulum_flywheel`, as the independent check of the reduced models' ZMP).

    Args:
        masses_kg: (n,); positions_m, accelerations_m_s2: (n, 3) (arrays, or tuples of floats).
    """
    m = np.asarray(masses_kg, float)
    r, a = np.atleast_2d(positions_m), np.atleast_2d(accelerations_m_s2)
    vertical = m * (a[:, 2] + gravity_m_s2)
    num = (r[:, :2] * vertical[:, None] - m[:, None] * r[:, 2:3] * a[:, :2]).sum(axis=0)
    return num / vertical.sum()


def zmp_lipm(x_m, xddot_m_s2, height_m: float, gravity_m_s2: float = GRAVITY_M_S2):
    """Linear inverted pendulum: ``p = x - (h / g) x''``.

    Reference form of the LIPM's ZMP (used by the tests as the constant-height case of
    :func:`zmp_point_masses`; the generator uses its inverse ``x'' = w0^2 (x - p)``)."""
    return np.asarray(x_m) - height_m / gravity_m_s2 * np.asarray(xddot_m_s2)


def zmp_three_mass(pendulum_mass_kg: float, pendulum_pos_m, pendulum_acc_m_s2,
                   foot_mass_kg: float, feet_pos_m, feet_acc_m_s2,
                   gravity_m_s2: float = GRAVITY_M_S2) -> np.ndarray:
    """The three-mass model: the inverted pendulum's mass plus one mass per foot whose motion
    is known from the feet trajectories (refs [3][4]).

    Reference form of the three-mass model's ZMP (used by the tests as the independent check
    of :func:`pendulum_zmp`, its inverse, and of the generator's desired ZMP)."""
    masses = np.r_[pendulum_mass_kg, foot_mass_kg, foot_mass_kg]
    pos = np.vstack([pendulum_pos_m, feet_pos_m])
    acc = np.vstack([pendulum_acc_m_s2, feet_acc_m_s2])
    return zmp_point_masses(masses, pos, acc, gravity_m_s2)


def zmp_pendulum_flywheel(mass_kg: float, com_m, com_acc_m_s2, wheel_inertia_kgm2,
                          wheel_angular_acc_rad_s2, gravity_m_s2: float = GRAVITY_M_S2):
    """Inverted pendulum plus flywheel (Sec. VI-C): the flywheel's angular momentum rate
    ``J theta''`` (about y for x, about x for y) shifts the ZMP by ``-J theta'' / (m (z'' + g))``
    along x and by ``+J theta'' / (m (z'' + g))`` along y.

    Reference form of Sec. VI-C's pendulum-plus-flywheel ZMP (used only by the tests, which
    check it against a Newton-Euler sum with the flywheel's momentum rate)."""
    c, a = np.asarray(com_m, float), np.asarray(com_acc_m_s2, float)
    j = np.asarray(wheel_inertia_kgm2, float) * np.asarray(wheel_angular_acc_rad_s2, float)
    fz = mass_kg * (a[2] + gravity_m_s2)
    base = zmp_point_masses([mass_kg], c[None], a[None], gravity_m_s2)
    # j = (J_x theta_x'', J_y theta_y''): L_y rate moves p_x back, L_x rate moves p_y forward
    return base + np.array([-j[1], j[0]]) / fz


def pendulum_zmp(zmp_des: np.ndarray, pendulum_mass_kg: float, foot_mass_kg: float,
                 feet_pos_m: np.ndarray, feet_acc_m_s2: np.ndarray,
                 gravity_m_s2: float = GRAVITY_M_S2) -> np.ndarray:
    """The ZMP the three-mass model's pendulum must have so that the whole model's ZMP is
    ``zmp_des`` (n, 2), given the feet masses' positions and accelerations (n, 2, 3).

    Inverts :func:`gait.reduced_models.zmp_three_mass` for a pendulum at constant height:
    ``m_p g p_pend = p_des F_z - sum_f m_f (r_f (z_f'' + g) - z_f r_f'')`` with
    ``F_z = m_p g + sum_f m_f (z_f'' + g)``.
    """
    lift = feet_acc_m_s2[..., 2] + gravity_m_s2                                   # (n, 2)
    feet_moment = (feet_pos_m[..., 0, :2] * lift[..., 0:1] + feet_pos_m[..., 1, :2] * lift[..., 1:2]
                   - feet_pos_m[..., 0, 2:3] * feet_acc_m_s2[..., 0, :2]
                   - feet_pos_m[..., 1, 2:3] * feet_acc_m_s2[..., 1, :2])
    weight = pendulum_mass_kg * gravity_m_s2
    fz = weight + foot_mass_kg * (lift[..., 0] + lift[..., 1])
    return (zmp_des * fz[..., None] - foot_mass_kg * feet_moment) / weight


def angular_momentum_rate_point_masses(masses_kg: np.ndarray, positions_m: np.ndarray,
                                       accelerations_m_s2: np.ndarray) -> np.ndarray:
    """Rate of the angular momentum (Nm, world axes) of point masses about their centre of
    mass: ``sum m_i (r_i - c) x r_i''``.

    The velocity terms cancel (``d/dt (r_i - c) x m_i v_i = (v_i - c') x m_i v_i + ...`` sums to
    zero because ``sum m_i v_i = m c'``), so positions and accelerations are enough. In the
    three-mass model a swinging foot's mass, moving relative to the model's CoM, makes this
    nonzero: the desired ZMP already includes it, so the controller's flywheel moment is the
    robot's momentum rate beyond it (Sec. VI-C). Given velocities instead of accelerations it
    is the angular momentum itself (N m s), ``sum m_i (r_i - c) x r_i'``: the CoM's velocity
    drops out the same way.

    Args:
        masses_kg: (n,); positions_m, accelerations_m_s2: (n, 3) (arrays, or tuples of floats).
    """
    # plain floats: the generator calls this every tick for 3 masses, where numpy's per-call
    # overhead is most of the cost (np.cross: 24 us, this: 6 us); sequences of floats are
    # taken as they are
    m = masses_kg if isinstance(masses_kg, tuple) else np.asarray(masses_kg, float).tolist()
    r = positions_m if isinstance(positions_m, tuple) else np.atleast_2d(positions_m).tolist()
    a = (accelerations_m_s2 if isinstance(accelerations_m_s2, tuple)
         else np.atleast_2d(accelerations_m_s2).tolist())
    total = sum(m)
    cx = sum(mi * ri[0] for mi, ri in zip(m, r)) / total
    cy = sum(mi * ri[1] for mi, ri in zip(m, r)) / total
    cz = sum(mi * ri[2] for mi, ri in zip(m, r)) / total
    lx = ly = lz = 0.0
    for mi, (x, y, z), (ax, ay, az) in zip(m, r, a):
        dx, dy, dz = x - cx, y - cy, z - cz
        lx += mi * (dy * az - dz * ay)
        ly += mi * (dz * ax - dx * az)
        lz += mi * (dx * ay - dy * ax)
    return np.array([lx, ly, lz])


def feet_momentum_pivot(total_mass_kg: float, foot_mass_kg: float, com_m: np.ndarray,
                        com_acc_m_s2: np.ndarray, feet_m: np.ndarray, feet_acc_m_s2: np.ndarray,
                        carried: np.ndarray, max_offset_m: float = np.inf
                        ) -> tuple[np.ndarray, np.ndarray]:
    """The three-mass model over a CoM path (Eq. 7-11's ``M_feet``, running): its angular
    momentum rate about the CoM and the pivot the CoM then moves about.

    The feet's masses ``foot_mass_kg`` sit at ``feet_m`` and the pendulum's, the rest, where
    the three have their CoM at ``com_m``; ``L' = sum m_i (r_i - c) x r_i''``. With the ground
    carrying ``L'`` (Newton-Euler about the ZMP ``p``, ground at z = 0),
    ``m z x'' = m (g + z'') (x - p) - L'_y`` and ``m z y'' = m (g + z'') (y - p_y) + L'_x``:
    the CoM moves as the pendulum ``x'' = a (x - (p + d))`` about the pivot ``p + d``,
    ``d = (L'_y, -L'_x) / (m (g + z''))``.

    Args:
        total_mass_kg, foot_mass_kg: the model's masses (kg).
        com_m, com_acc_m_s2: (n, 3) the CoM and its acceleration (world).
        feet_m, feet_acc_m_s2: (n, 2, 3) the feet's masses and their accelerations (world).
        carried: (n,) the ticks whose ``L'`` the ground carries (in support); elsewhere both
            are zero (in flight the model's flywheel takes the legs' swing).
        max_offset_m: ``|d|`` per axis at most this (m): where the vertical force is small
            (a running support's ends) the ground carries only ``m (g + z'') d`` of the
            horizontal ``L'``, the rest is the flywheel's.

    Returns:
        The carried ``L'`` (n, 3; Nm, world; its yaw part whole) and ``d`` (n, 2; m).
    """
    m, m_f = float(total_mass_kg), float(foot_mass_kg)
    com, com_acc = np.asarray(com_m, float), np.asarray(com_acc_m_s2, float)
    feet, feet_acc = np.asarray(feet_m, float), np.asarray(feet_acc_m_s2, float)
    m_p = m - 2.0 * m_f
    pend = (m * com - m_f * feet.sum(axis=1)) / m_p
    pend_acc = (m * com_acc - m_f * feet_acc.sum(axis=1)) / m_p
    rate = m_p * np.cross(pend - com, pend_acc)
    for k in range(feet.shape[1]):
        rate += m_f * np.cross(feet[:, k] - com, feet_acc[:, k])
    carried = np.asarray(carried, bool) & (m * (GRAVITY_M_S2 + com_acc[:, 2]) > 0.0)
    rate[~carried] = 0.0
    force = np.where(carried, m * (GRAVITY_M_S2 + com_acc[:, 2]), 1.0)
    pivot = np.clip(np.c_[rate[:, 1], -rate[:, 0]] / force[:, None], -max_offset_m, max_offset_m)
    rate[:, 1], rate[:, 0] = pivot[:, 0] * force, -pivot[:, 1] * force
    return rate, pivot


def straight_com_path(com_xy_m: np.ndarray, vel_xy_m_s: np.ndarray, t_s: np.ndarray,
                      heights: np.ndarray, stiffness_1_s2: np.ndarray, zmp_m: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The CoM path :func:`feet_momentum_pivot` is taken along before its pivot is known:
    horizontally from ``com_xy_m`` at the constant velocity ``vel_xy_m_s`` over the times
    ``t_s`` (n,), accelerating as the pendulum over the ZMP, ``a (x - p)`` (``a``:
    ``stiffness_1_s2`` (n,), ``p``: ``zmp_m`` (n, 2)); vertically the planned ``heights``
    (n, 3: height, vertical velocity, acceleration). Returns the CoM (n, 3; m) and its
    acceleration (n, 3; m/s^2), world."""
    heights = np.asarray(heights, float)
    com = np.empty((heights.shape[0], 3))
    com[:, :2] = np.asarray(com_xy_m, float) + np.outer(t_s, vel_xy_m_s)
    com[:, 2] = heights[:, 0]
    com_acc = np.empty_like(com)
    com_acc[:, :2] = np.asarray(stiffness_1_s2, float)[:, None] * (com[:, :2] - zmp_m)
    com_acc[:, 2] = heights[:, 2]
    return com, com_acc
