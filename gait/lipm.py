# SPDX-License-Identifier: Apache-2.0
"""The linear inverted pendulum (LIPM): natural frequency, divergent component, and the
critical-damping feedback gains the paper uses as its reference design (Sec. III).

Moments follow the paper's ZMP convention: a stabilizing moment ``M`` about the desired ZMP is
``M = m g dp``, with ``dp`` the shift of the ground reaction's centre of pressure along the
axis, so that the pendulum obeys ``x'' = w0^2 x - M / (m h)`` (compare Eq. 3, where the
model's pendulum is *accelerated* by the moment it is given: ``x'' = w0^2 x + M / (m h)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["PdGains", "critical_damping_gains", "dcm", "dcm_gain", "natural_frequency"]

GRAVITY_M_S2 = 9.81


def natural_frequency(height_m: float, gravity_m_s2: float = GRAVITY_M_S2) -> float:
    """w0 = sqrt(g / h) (rad/s) of a pendulum of height ``height_m``."""
    if height_m <= 0:
        raise ValueError(f"pendulum height must be > 0, got {height_m!r}")
    return math.sqrt(gravity_m_s2 / height_m)


def dcm(x_m: np.ndarray | float, xdot_m_s: np.ndarray | float, omega0: float):
    """Divergent component q = x + xdot / w0 (m), Eq. 13's second row.

    Used by the balance controller (the measured divergent component, and its error from the
    model's) and by the tests to read it off an independently integrated state; the
    generator writes ``x + xdot / w0`` inline in its per-sample loops."""
    return np.asarray(x_m) + np.asarray(xdot_m_s) / omega0


@dataclass(frozen=True)
class PdGains:
    """Gains of Eq. 1, M = K_x x + K_v xdot: K_x in N (Nm per m), K_v in N s."""

    k_x: float
    k_v: float


def critical_damping_gains(
    mass_kg: float, height_m: float, closed_loop_omega_rad_s: float,
    gravity_m_s2: float = GRAVITY_M_S2,
) -> PdGains:
    """Gains of Eq. 1 that make the LIPM's error critically damped.

    With ``x'' = w0^2 x - (K_x x + K_v x') / (m h)`` the closed loop is
    ``x'' + (K_v / m h) x' + (K_x / m h - w0^2) x = 0``; matching ``s^2 + 2 wn s + wn^2``:
    ``K_x = m h (w0^2 + wn^2)``, ``K_v = 2 m h wn``.
    """
    if closed_loop_omega_rad_s <= 0:
        raise ValueError(f"closed-loop frequency must be > 0, got {closed_loop_omega_rad_s!r}")
    omega0 = natural_frequency(height_m, gravity_m_s2)
    mh = mass_kg * height_m
    return PdGains(k_x=mh * (omega0**2 + closed_loop_omega_rad_s**2),
                   k_v=2.0 * mh * closed_loop_omega_rad_s)


def dcm_gain(mass_kg: float, gravity_m_s2: float, convergence_rate_rad_s: float,
             omega0: float) -> float:
    """K_q of Eq. 14, M = K_q q: with ``q' = w0 (q - M / (m g))`` the divergent component
    decays at ``convergence_rate_rad_s`` when ``K_q = m g (1 + rate / w0)``.

    Reference form of Eq. 14's gain (used by the tests as an independent check of the decay
    rate and of :func:`gait.variable_gains.pd_gains_from_dcm_gain`'s sign; the controller uses
    Eq. 1's :func:`critical_damping_gains`)."""
    return mass_kg * gravity_m_s2 * (1.0 + convergence_rate_rad_s / omega0)
