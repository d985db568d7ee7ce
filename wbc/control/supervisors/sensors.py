# SPDX-License-Identifier: Apache-2.0
"""Sensor readings the controller can trust: a non-finite reading or a gyro spike is
replaced, counted and logged, never passed on."""

from __future__ import annotations

import logging
import math

import numpy as np

from wbc.control.balance_params import EstimatorParams
from wbc.control.estimator_kernels import check_readings
from wbc.control.measurement import ForceTorque, Measurement

__all__ = ["SensorGuard"]

log = logging.getLogger(__name__)


class SensorGuard:
    """Replaces each non-finite reading by the previous one (zero before there is one), a
    non-finite time by the previous one plus the control period, and a gyro rate that
    jumped by more than ``gyro_jump_max_rad_s`` in one tick by the last good rate (for at
    most ``gyro_reject_max_ticks`` ticks in a row: a real rate change is believed after
    that). :attr:`faults` counts the readings replaced.

    Args:
        dt_s: the control period.
        gyro_jump_max_rad_s, gyro_reject_max_ticks: the spike test.
    """

    def __init__(self, dt_s: float, gyro_jump_max_rad_s: float, gyro_reject_max_ticks: int):
        self.dt = dt_s
        self.gyro_jump_max_rad_s = gyro_jump_max_rad_s
        self.gyro_reject_max_ticks = gyro_reject_max_ticks
        self.reset(None)

    @classmethod
    def from_params(cls, params: EstimatorParams, dt_s: float) -> SensorGuard:
        """From the estimator's settings."""
        return cls(dt_s, params.gyro_jump_max_rad_s, params.gyro_reject_max_ticks)

    def reset(self, measurement: Measurement | None) -> None:
        self.faults = 0
        self._last = measurement
        self._gyro_rejected = 0  # gyro readings rejected in a row as spikes

    def clean(self, m: Measurement) -> Measurement:
        """``m``, or a copy of it with its faults replaced."""
        arrays = (m.joint_pos_rad, m.joint_vel_rad_s, m.gyro_rad_s, m.accel_m_s2,
                  m.ft_left.force_n, m.ft_left.torque_nm, m.ft_right.force_n, m.ft_right.torque_nm)
        prev = self._last
        # one check for all of them (a sum is finite only if every term is)
        finite, jump = check_readings(*arrays, m.gyro_rad_s if prev is None else prev.gyro_rad_s,
                                      prev is not None)
        if finite and math.isfinite(m.time_s):
            m = self._without_gyro_spike(m, jump)
            self._last = m
            return m
        self.faults += 1
        log.warning("non-finite sensor reading at t=%s s: using the previous one", m.time_s)
        olds = (() if prev is None else
                (prev.joint_pos_rad, prev.joint_vel_rad_s, prev.gyro_rad_s, prev.accel_m_s2,
                 prev.ft_left.force_n, prev.ft_left.torque_nm, prev.ft_right.force_n,
                 prev.ft_right.torque_nm))
        fixed = [np.where(np.isfinite(new), new, old if prev is not None else 0.0)
                 for new, old in zip(arrays, olds or [0.0] * len(arrays))]
        time_s = m.time_s if math.isfinite(m.time_s) else (
            prev.time_s + self.dt if prev is not None else 0.0)
        clean = Measurement(time_s, *fixed[:4], ForceTorque(fixed[4], fixed[5]),
                            ForceTorque(fixed[6], fixed[7]))
        self._last = clean
        return clean

    def _without_gyro_spike(self, m: Measurement, jump: float) -> Measurement:
        """``m``, or with the last good gyro rate where its rate jumped by ``jump`` (rad/s)
        beyond ``gyro_jump_max_rad_s`` in one tick."""
        prev = self._last
        if prev is None:
            return m
        if jump <= self.gyro_jump_max_rad_s or self._gyro_rejected >= self.gyro_reject_max_ticks:
            self._gyro_rejected = 0
            return m
        self._gyro_rejected += 1
        self.faults += 1
        if self._gyro_rejected == 1:
            log.warning("gyro spike at t=%.3f s (%.2f rad/s in one tick): using the last "
                        "good rate", m.time_s, jump)
        return Measurement(m.time_s, m.joint_pos_rad, m.joint_vel_rad_s, prev.gyro_rad_s,
                           m.accel_m_s2, m.ft_left, m.ft_right)
