# SPDX-License-Identifier: Apache-2.0
"""Faults injected into a closed loop: sensors that lie for a while, a QP solver that fails.

A :class:`Fault` is active over ``[start_s, start_s + duration_s)`` of simulated time. The
sensor kinds change what :meth:`wbc.sim.Simulator.measure` returns; ``qp_fail`` wraps the
controller's solver (:class:`FailingSolver`). A scenario sets one in its ``[fault]`` table.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from wbc.control.measurement import ForceTorque, Measurement
from wbc.control.qp.solvers import QpResult
from wbc.errors import ConfigError

__all__ = ["FAULT_KINDS", "FailingSolver", "Fault"]

FAULT_KINDS = {
    "ft_zero": "a six-axis sensor reads zero (force and torque)",
    "imu_spike": "the gyro and accelerometer readings jump by gyro_rad_s and accel_m_s2 per axis",
    "encoder_nan": "every joint position and velocity reads NaN",
    "qp_fail": "the QP solver fails (no solution) at every tick",
}


@dataclass(frozen=True)
class Fault:
    """One fault.

    Attributes:
        kind: one of :data:`FAULT_KINDS` (empty: no fault).
        start_s, duration_s: when and how long (s, simulated time).
        foot: ``ft_zero``'s sensor: ``left``, ``right`` or ``both``.
        gyro_rad_s, accel_m_s2: ``imu_spike``'s jump on each axis.
    """

    kind: str = ""
    start_s: float = 0.0
    duration_s: float = 0.0
    foot: str = "left"
    gyro_rad_s: float = 5.0
    accel_m_s2: float = 50.0

    def __post_init__(self):
        if self.kind and self.kind not in FAULT_KINDS:
            raise ConfigError(f"unknown fault kind {self.kind!r}; valid: {sorted(FAULT_KINDS)}")
        if self.foot not in ("left", "right", "both"):
            raise ConfigError(f"fault.foot={self.foot!r}: expected left, right or both")
        for name in ("start_s", "duration_s", "gyro_rad_s", "accel_m_s2"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value)):
                raise ConfigError(f"fault.{name}={value!r}: expected a finite number")
            object.__setattr__(self, name, float(value))
        if self.start_s < 0 or self.duration_s < 0:
            raise ConfigError(f"fault start_s={self.start_s}, duration_s={self.duration_s}: "
                              "expected >= 0")

    def active(self, time_s: float) -> bool:
        """Whether the fault is on at ``time_s`` (with 1e-9 s of slack for tick times)."""
        return bool(self.kind) and (self.start_s - 1e-9 <= time_s
                                    < self.start_s + self.duration_s - 1e-9)

    def corrupt(self, m: Measurement) -> Measurement:
        """``m`` as the faulty sensors read it (``m`` itself when the fault is not a sensor
        fault or not active)."""
        if self.kind in ("", "qp_fail") or not self.active(m.time_s):
            return m
        if self.kind == "encoder_nan":
            nan = np.full_like(m.joint_pos_rad, np.nan)
            return Measurement(m.time_s, nan, nan.copy(), m.gyro_rad_s, m.accel_m_s2,
                               m.ft_left, m.ft_right)
        if self.kind == "imu_spike":
            return Measurement(m.time_s, m.joint_pos_rad, m.joint_vel_rad_s,
                               m.gyro_rad_s + self.gyro_rad_s, m.accel_m_s2 + self.accel_m_s2,
                               m.ft_left, m.ft_right)
        zero = ForceTorque(np.zeros(3), np.zeros(3))
        left = zero if self.foot in ("left", "both") else m.ft_left
        right = zero if self.foot in ("right", "both") else m.ft_right
        return Measurement(m.time_s, m.joint_pos_rad, m.joint_vel_rad_s, m.gyro_rad_s,
                           m.accel_m_s2, left, right)


class FailingSolver:
    """A QP solver that fails while ``fault`` is active at ``now()`` (simulated time) and is
    ``inner`` otherwise: the controller's failure path under test, then its recovery."""

    def __init__(self, inner, fault: Fault, now: Callable[[], float]):
        self.inner, self.fault, self._now = inner, fault, now
        self.name = getattr(inner, "name", "solver")
        self.injected = 0  # ticks failed on purpose

    def solve(self, problem) -> QpResult:
        if self.fault.active(self._now()):
            self.injected += 1
            return QpResult(None, False, "injected fault", 0.0)
        return self.inner.solve(problem)
