# SPDX-License-Identifier: Apache-2.0
"""What the robot gets when the QP fails: the last good torques for a few ticks, then a
damped hold of the standing posture; never a non-finite torque."""

from __future__ import annotations

import logging

import numpy as np

from wbc.control.balance_params import SupervisorParams
from wbc.control.measurement import Measurement
from wbc.control.small_math import clamp

__all__ = ["TorqueFallback"]

log = logging.getLogger(__name__)


class TorqueFallback:
    """Counts the failed ticks (:attr:`failures`) and gives their torques (Nm).

    Args:
        q_nominal_joints: the standing posture's joint angles (rad).
        torque_max_nm: the joints' torque limits.
        hold_ticks: how many failed ticks in a row get the last good torques.
        kp_nm_rad, kd_nms_rad: the posture hold's gains after that.
    """

    def __init__(self, q_nominal_joints: np.ndarray, torque_max_nm: np.ndarray,
                 hold_ticks: int, kp_nm_rad: float, kd_nms_rad: float):
        self.q_nominal, self.torque_max = q_nominal_joints, torque_max_nm
        self.hold_ticks, self.kp, self.kd = hold_ticks, kp_nm_rad, kd_nms_rad
        self.reset()

    @classmethod
    def from_params(cls, params: SupervisorParams, q_nominal_joints: np.ndarray,
                    torque_max_nm: np.ndarray) -> TorqueFallback:
        """From the supervisors' settings."""
        return cls(q_nominal_joints, torque_max_nm, params.fallback_hold_ticks,
                   params.fallback_kp_nm_rad, params.fallback_kd_nms_rad)

    def reset(self) -> None:
        self.failures = 0
        self.streak = 0  # failed ticks in a row
        self.good_torque: np.ndarray | None = None

    def failed(self, meas: Measurement, status: str) -> np.ndarray:
        """The torques of a tick whose QP failed (``status``: why)."""
        self.failures += 1
        self.streak += 1
        if self.streak == 1:
            log.warning("QP failed at t=%.3f s (%s): sending the fallback torques",
                        meas.time_s, status)
        if self.good_torque is not None and self.streak <= self.hold_ticks:
            return self.good_torque.copy()
        q_err = self.q_nominal - meas.joint_pos_rad
        tau = self.kp * q_err - self.kd * meas.joint_vel_rad_s
        return clamp(np.nan_to_num(tau), -self.torque_max, self.torque_max)

    def solved(self, meas: Measurement, torque_nm: np.ndarray) -> np.ndarray:
        """A solved tick's torques, clamped to the limits (and kept as the last good)."""
        if self.streak:
            log.warning("QP solved again at t=%.3f s after %d failed ticks", meas.time_s,
                        self.streak)
        self.streak = 0
        tau = clamp(torque_nm, -self.torque_max, self.torque_max)
        self.good_torque = tau
        return tau
