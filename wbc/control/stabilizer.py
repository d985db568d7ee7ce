# SPDX-License-Identifier: Apache-2.0
"""The paper's stability control in moments (Sec. III, IV, VI): the stabilizing moment from
the pendulum's displacement error, its split between ground reaction force control and model
ZMP control, and the model's inverted pendulum that model ZMP control accelerates.

All moments per horizontal axis (x, y) in the ZMP convention of :mod:`gait.lipm`: a moment
``M`` about the desired ZMP equals the vertical force times the shift of the centre of
pressure along that axis, and pushes the robot's centre of mass *against* that axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from numba import njit

from gait.lipm import PdGains

__all__ = [
    "ModelPendulum",
    "SplitReferences",
    "moment_split_references",
    "split_references_into",
    "stabilizing_moment",
    "wheel_moment_from_angular_momentum_rate",
]

# M_wheel (ZMP convention, x and y) from the centroidal angular momentum rate (world):
# M_x = +dL_y/dt, M_y = -dL_x/dt.
WHEEL_FROM_LDOT = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])


def wheel_moment_from_angular_momentum_rate(ldot_world: np.ndarray) -> np.ndarray:
    """The flywheel moment (ZMP convention) produced by a centroidal angular momentum rate
    (Nm, world): with it the LIPM reads ``m h x'' = m g (x - p) - M_wheel``."""
    return WHEEL_FROM_LDOT @ ldot_world


def stabilizing_moment(gains: PdGains, x_err_m: np.ndarray, xdot_err_m_s: np.ndarray
                       ) -> np.ndarray:
    """Eq. 1: M_stab = K_x x_err + K_v xdot_err (Nm, per horizontal axis)."""
    return gains.k_x * np.asarray(x_err_m) + gains.k_v * np.asarray(xdot_err_m_s)


class ModelPendulum:
    """The model's linear inverted pendulum that model ZMP control accelerates (Eq. 3-5).

    ``x'' = w0^2 x + M_pend / (m h)`` (Eq. 3) per horizontal axis, where ``M_pend`` is the
    moment the controller puts into the model: the part of M_stab the feet could not make
    (Eq. 4) plus the pendulum's own stabilizing term ``M_pend_stab`` (Eq. 5), which keeps it
    from diverging and which the real robot produces through the ground.

    Args:
        mass_kg, height_m, omega0: the pendulum (omega0 = sqrt(g / h)).
        gains: critical-damping gains of ``M_pend_stab = -(K_x x + K_v x')``.
    """

    def __init__(self, mass_kg: float, height_m: float, omega0: float, gains: PdGains):
        self.mass_kg, self.height_m, self.omega0 = mass_kg, height_m, omega0
        self.gains = gains
        self.x = np.zeros(2)
        self.xdot = np.zeros(2)

    def reset(self) -> None:
        self.x[:] = 0.0
        self.xdot[:] = 0.0

    def stabilizing_moment(self) -> np.ndarray:
        """M_pend_stab of Eq. 5 (Nm)."""
        return -(self.gains.k_x * self.x + self.gains.k_v * self.xdot)

    def acceleration(self, m_pend: np.ndarray) -> np.ndarray:
        """Eq. 3: x'' (m/s^2) under the moment ``m_pend`` (Nm)."""
        return self.omega0**2 * self.x + m_pend / (self.mass_kg * self.height_m)

    def step(self, m_pend: np.ndarray, dt_s: float) -> None:
        """Advance by ``dt_s`` under ``m_pend`` (semi-implicit Euler)."""
        self.xdot = self.xdot + self.acceleration(m_pend) * dt_s
        self.x = self.x + self.xdot * dt_s


@dataclass
class SplitReferences:
    """What the QP is asked to put into each part of the split (Nm, per axis)."""

    m_model_zmp_predicted: np.ndarray  # Eq. 2 with the polygon's bound
    m_pend_ref: np.ndarray
    m_wheel_ref: np.ndarray
    m_model_zmp_lowpass: np.ndarray


def moment_split_references(
    m_stab: np.ndarray, cmpl_lower: np.ndarray, cmpl_upper: np.ndarray,
    m_pend_stab: np.ndarray, m_wheel_return: np.ndarray, lowpass_state: np.ndarray,
    lowpass_alpha: float, pend_limit: np.ndarray,
) -> SplitReferences:
    """References of the pendulum and flywheel parts of the split (Sec. IV, VI-C).

    The feet take what the support polygon allows (``cmpl_lower <= M_cmpl <= cmpl_upper``);
    the rest, M_model_zmp = M_stab - clip(M_stab) (Eq. 2), goes to model ZMP control: its
    low-frequency part (a first-order low-pass with ``lowpass_alpha`` = dt / T) to the pendulum
    as far as friction allows (``|M_pend| <= pend_limit``), everything else - the
    high-frequency part and what friction refuses - to the flywheel (Eq. 12). The pendulum's
    own stabilizing term and the flywheel's return to upright are added to the references;
    the ground then generates them, as the paper requires.
    """
    f = lambda a: np.array(a, float).reshape(2)  # noqa: E731
    lowpass = f(lowpass_state)
    predicted, pend, wheel = np.empty(2), np.empty(2), np.empty(2)
    split_references_into(f(m_stab), f(cmpl_lower), f(cmpl_upper), f(m_pend_stab),
                          f(m_wheel_return), lowpass, float(lowpass_alpha), f(pend_limit),
                          predicted, pend, wheel)
    return SplitReferences(predicted, pend, wheel, lowpass)


@njit(cache=True)
def split_references_into(m_stab, cmpl_lower, cmpl_upper, m_pend_stab, m_wheel_return,
                          lowpass, lowpass_alpha, pend_limit, predicted, pend, wheel) -> None:
    """:func:`moment_split_references` in compiled form: writes ``predicted`` (M_model_zmp,
    Eq. 2), ``pend`` and ``wheel`` and advances ``lowpass`` in place."""
    for i in range(2):
        m_model_zmp = m_stab[i] - min(max(m_stab[i], cmpl_lower[i]), cmpl_upper[i])
        lowpass[i] += lowpass_alpha * (m_model_zmp - lowpass[i])
        p = min(max(m_pend_stab[i] + lowpass[i], -pend_limit[i]), pend_limit[i])
        predicted[i] = m_model_zmp
        pend[i] = p
        wheel[i] = m_model_zmp - (p - m_pend_stab[i]) + m_wheel_return[i]
