# SPDX-License-Identifier: Apache-2.0
"""The one pendulum model both gait generators move (Eq. 15-16).

The model's horizontal CoM ``x`` (m, world x and y) over a ZMP ``p`` (m) held for a tick obeys
``x'' = a (x - p)`` with the stiffness ``a = (g + z'') / z`` (1/s^2): walking at a constant
height ``a = w0^2 = g / h`` (:mod:`gait.generator`), running with the height's planned
acceleration, ``a = 0`` in flight (:mod:`gait.running_generator`). Both integrate it exactly
over each tick, Eq. 16's zero-order hold: running by its ticks' transitions
(:func:`pendulum_transitions`, :func:`gait.variable_gains.transition_matrices`), walking by
the one of its constant height (:func:`constant_height_transition`, the ``a > 0`` case in
closed form), each tick by :func:`pendulum_step`.
"""

from __future__ import annotations

import math

import numpy as np

from gait.lipm import GRAVITY_M_S2
from gait.variable_gains import transition_matrices

__all__ = ["constant_height_transition", "pendulum_step", "pendulum_transitions"]


def pendulum_transitions(stiffness_1_s2: np.ndarray, dt_s: float
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 16's exact zero-order hold per tick of ``x'' = a (x - p)``, ``a`` the ticks'
    stiffnesses (n,) (1/s^2): the transitions ``A`` (n, 2, 2) of ``(x - p, x')`` and the
    ZMP's column ``b`` (n, 2) of ``(x, x')_{k+1} = A (x, x')_k + b p``."""
    A, _ = transition_matrices(np.asarray(stiffness_1_s2, float) - GRAVITY_M_S2, 1.0, 1.0,
                               dt_s)
    return A, np.stack([1.0 - A[:, 0, 0], -A[:, 1, 0]], axis=1)


def constant_height_transition(omega_rad_s: float, dt_s: float) -> np.ndarray:
    """The transition ``A`` (2, 2) of a tick at the constant stiffness ``a = w^2``:
    ``[[cosh(w dT), sinh(w dT) / w], [w sinh(w dT), cosh(w dT)]]``."""
    ch, sh = math.cosh(omega_rad_s * dt_s), math.sinh(omega_rad_s * dt_s)
    return np.array([[ch, sh / omega_rad_s], [omega_rad_s * sh, ch]])


def pendulum_step(x_m: np.ndarray, xdot_m_s: np.ndarray, zmp_m: np.ndarray, A: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """One tick of the pendulum over the ZMP ``zmp_m`` held, by the transition ``A`` (2, 2)
    of :func:`pendulum_transitions`: the next position (m) and velocity (m/s)."""
    e = x_m - zmp_m
    return (zmp_m + A[0, 0] * e + A[0, 1] * xdot_m_s, A[1, 0] * e + A[1, 1] * xdot_m_s)
