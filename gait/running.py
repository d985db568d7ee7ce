# SPDX-License-Identifier: Apache-2.0
"""The vertical motion of a running gait (paper Sec. VII, VIII-B): a half-sine vertical
ground-reaction force over each support, zero in flight, the CoM ballistic in between.

One cycle of ``support_s + flight_s`` starts at touchdown. The force per unit mass is the
profile of :func:`gait.variable_gains.jumping_vertical_profile` (its mean over a cycle is g,
so the vertical impulse of a cycle is ``m g T`` and the motion is periodic), and the CoM
height, velocity and acceleration follow from it in closed form: the touchdown velocity is
``-g T_flight / 2`` and the lift-off velocity ``+g T_flight / 2``, the flight a parabola
symmetric about its apex.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gait.lipm import GRAVITY_M_S2
from gait.variable_gains import jumping_vertical_profile

__all__ = ["RunningVerticalMotion"]


@dataclass(frozen=True)
class RunningVerticalMotion:
    """The periodic vertical CoM motion of running.

    Attributes:
        mass_kg: the robot's mass.
        support_s: duration of one support (s), > 0.
        flight_s: duration of one flight (s), >= 0 (0: a bouncing walk).
        touchdown_height_m: CoM height at each touchdown (m).
        g: gravity (m/s^2).
    """

    mass_kg: float
    support_s: float
    flight_s: float
    touchdown_height_m: float
    g: float = GRAVITY_M_S2

    def __post_init__(self):
        if not (self.mass_kg > 0 and self.support_s > 0 and self.flight_s >= 0
                and self.touchdown_height_m > 0):
            raise ValueError(
                f"need mass_kg > 0, support_s > 0, flight_s >= 0 and touchdown_height_m > 0, got "
                f"{self.mass_kg}, {self.support_s}, {self.flight_s}, {self.touchdown_height_m}")

    @property
    def period_s(self) -> float:
        return self.support_s + self.flight_s

    @property
    def peak_force_n(self) -> float:
        """The half sine's peak (N), mid-support: ``pi m g T / (2 T_support)``."""
        return float(self.force_n(0.5 * self.support_s))

    @property
    def touchdown_velocity_m_s(self) -> float:
        return -0.5 * self.g * self.flight_s

    def force_n(self, t_s) -> np.ndarray:
        """Vertical ground-reaction force (N) at times ``t_s`` (s from a touchdown)."""
        return self.mass_kg * jumping_vertical_profile(t_s, self.support_s, self.flight_s, self.g)

    def acceleration_m_s2(self, t_s) -> np.ndarray:
        """CoM vertical acceleration ``F/m - g`` (m/s^2); ``-g`` in flight."""
        return jumping_vertical_profile(t_s, self.support_s, self.flight_s, self.g) - self.g

    def _phase(self, t_s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Time since the cycle's touchdown, whether in support, and the time into support
        (capped at its end)."""
        phase = np.mod(np.asarray(t_s, float), self.period_s)
        return phase, phase < self.support_s, np.minimum(phase, self.support_s)

    @property
    def _sine_velocity_m_s(self) -> float:
        """The half sine's velocity scale ``(F_peak / m) T_support / pi`` (m/s)."""
        return self.peak_force_n / self.mass_kg * self.support_s / math.pi

    def velocity_m_s(self, t_s) -> np.ndarray:
        """CoM vertical velocity (m/s)."""
        phase, support, t_in = self._phase(t_s)
        ts, g, v0 = self.support_s, self.g, self.touchdown_velocity_m_s
        v_support = v0 + self._sine_velocity_m_s * (1.0 - np.cos(math.pi * t_in / ts)) - g * t_in
        return np.where(support, v_support, -v0 - g * (phase - ts))

    def height_m(self, t_s) -> np.ndarray:
        """CoM height (m)."""
        phase, support, t_in = self._phase(t_s)
        ts, g, v0, z0 = self.support_s, self.g, self.touchdown_velocity_m_s, self.touchdown_height_m
        amplitude = self._sine_velocity_m_s
        z_support = (z0 + v0 * t_in + amplitude * (t_in - ts / math.pi * np.sin(math.pi * t_in / ts))
                     - 0.5 * g * t_in**2)
        z_liftoff = z0 + v0 * ts + amplitude * ts - 0.5 * g * ts**2
        tau = phase - ts
        return np.where(support, z_support, z_liftoff - v0 * tau - 0.5 * g * tau**2)

    def apex_height_m(self) -> float:
        """The CoM's highest point, mid-flight (m)."""
        return float(self.height_m(self.support_s + 0.5 * self.flight_s))
