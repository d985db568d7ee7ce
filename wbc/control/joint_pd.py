# SPDX-License-Identifier: Apache-2.0
"""A stiff joint PD that holds a fixed pose: no balance control. For harness checks."""

from __future__ import annotations

import numpy as np

from wbc.control.measurement import Command, Measurement

__all__ = ["JointPdController"]


class JointPdController:
    """tau = kp (q_ref - q) - kd qdot, clipped to the torque limits.

    Args:
        q_ref_rad: joint targets (rad), controller joint order.
        kp_nm_rad, kd_nms_rad: stiffness (Nm/rad) and damping (Nm s/rad).
        torque_max_nm: torque limit per joint (Nm).
    """

    def __init__(self, q_ref_rad, kp_nm_rad: float, kd_nms_rad: float, torque_max_nm):
        self.q_ref = np.asarray(q_ref_rad, dtype=float)
        self.kp, self.kd = float(kp_nm_rad), float(kd_nms_rad)
        self.torque_max = np.asarray(torque_max_nm, dtype=float)
        self._tau = np.zeros_like(self.q_ref)

    def reset(self, measurement: Measurement) -> None:
        self._tau[:] = 0.0

    def compute(self, measurement: Measurement) -> Command:
        q, dq = measurement.joint_pos_rad, measurement.joint_vel_rad_s
        tau = self.kp * (self.q_ref - q) - self.kd * dq
        self._tau = np.clip(np.nan_to_num(tau), -self.torque_max, self.torque_max)
        return Command(torque_nm=self._tau)

    report = None
    """No tick report: a joint PD has nothing to say beyond its torques."""
