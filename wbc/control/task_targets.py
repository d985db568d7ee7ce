# SPDX-License-Identifier: Apache-2.0
"""The QP terms stage of a tick: each acceleration task's target, and the joints' limits as
acceleration bounds, from the gait's reference and the robot's state.

Targets are PD laws on the task's error with the reference's acceleration as feed-forward:
the feet (a stance foot held where it landed, a swing foot along the gait's trajectory), the
upper body's orientation (upright, the gait's yaw) and the posture (the standing one); the
general tasks (the CoM height, the yaw momentum, a scenario's own) are
:mod:`wbc.control.terms`'. The gains are :class:`~wbc.control.balance_params.QpTaskGains`'s
and, for the upper body's return to upright, :class:`~wbc.control.balance_params.
StabilizerParams`'s.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from gait.reference import GaitReference
from wbc.control.balance_params import BalanceParams
from wbc.control.dynamics import RobotDynamics
from wbc.control.estimator import tilt_of
from wbc.control.qp import blocks
from wbc.control.qp.formulation import QpWeights, WholeBodyQp
from wbc.control.small_math import pitch_rotation, yaw_of, yaw_rotation

__all__ = ["TaskTargets"]


class TaskTargets:
    """Writes the tasks' targets into a :class:`WholeBodyQp` every tick.

    Args:
        params: the balance settings: the tasks' gains and joint-limit horizon (``qp``), the
            upper body's return (``stabilizer.wheel_*``), the bush (``contact``) and how deep
            a late foot reaches (``supervisors.late_touchdown_depth_m``).
        weights: the feet task's weights (``contact``, ``swing``).
        q_nominal: the standing configuration (the posture's target).
        q_min, q_max, dq_max: the joints' position (rad) and speed (rad/s) limits.
        n_feet: how many feet.
    """

    def __init__(self, params: BalanceParams, weights: QpWeights,
                 q_nominal: np.ndarray, q_min: np.ndarray, q_max: np.ndarray,
                 dq_max: np.ndarray, n_feet: int):
        self.p, self.weights, self.contact = params.qp, weights, params.contact
        self.compensate_bush = params.contact.bush and params.contact.bush_compensation
        self.late_depth_m = params.supervisors.late_touchdown_depth_m
        self.q_nominal, self.q_min, self.q_max, self.dq_max = q_nominal, q_min, q_max, dq_max
        flight = params.qp.upper_body_flight_weight
        self._upper_body_weights = (weights.upper_body,
                                    weights.upper_body if flight is None else flight)
        self._foot_acc = np.zeros(6 * n_feet)
        self.target_pos = np.zeros((n_feet, 3))  # the feet task's last position targets
        # the upper body's return: about roll and yaw wheel_kp / wheel_kd, about pitch
        # wheel_pitch_* (else the same)
        wheel = params.stabilizer
        self._wheel_gains = wheel.wheel_kp, wheel.wheel_kd
        self._pitch_gains = (
            wheel.wheel_kp if wheel.wheel_pitch_kp is None else wheel.wheel_pitch_kp,
            wheel.wheel_kd if wheel.wheel_pitch_kd is None else wheel.wheel_pitch_kd)
        self.reset()

    def reset(self) -> None:
        n_feet = self.target_pos.shape[0]
        self._force_des = np.zeros((n_feet, 3))  # the last solution's wrenches, for the bush
        self._moment_des = np.zeros((n_feet, 2))
        self._weighted_for: np.ndarray | None = None  # the contacts the feet task weighs
        self._upper_body_in_flight: bool | None = None  # which weight the upper body has

    def set_desired_wrench(self, wrench: np.ndarray) -> None:
        """The solved wrenches (feet, 6): on compliant soles the stance targets are offset by
        the bush deformation they cause (only the bush compensation needs it)."""
        if self.compensate_bush:
            self._force_des[:] = wrench[:, :3]
            self._moment_des[:] = wrench[:, 3:5]

    def write_feet(self, qp: WholeBodyQp, dyn: RobotDynamics, ref: GaitReference,
                   contact: np.ndarray, late_s: np.ndarray, holds: list[pin.SE3]) -> None:
        """The feet task: a PD on each sole's pose, stance feet to where they are held
        (``holds``), a swing foot along the gait's trajectory with its velocity and
        acceleration as feed-forward (a late one, ``late_s`` not NaN, on down below its
        planned landing); while the gait stands on rigid ground, the feet's velocity damped
        only: a pull to the holds would ask every tick for an acceleration the ground never
        lets happen, as the contact settles by a fraction of a millimetre, and the QP would
        pay for it elsewhere (the upper body stood tilted after a step-out)."""
        p = self.p
        acc = self._foot_acc.reshape(-1, 6)  # a view: (foot, [linear; angular])
        np.multiply(dyn.foot_velocity.reshape(-1, 6), -p.foot_kd, out=acc)
        target_pos = self.target_pos
        hold_pose = self.compensate_bush or ref.phase != "stand"
        for k in range(acc.shape[0]):
            if contact[k] and not hold_pose:
                target_pos[k] = dyn.foot_position[k]
                continue
            if contact[k]:
                target = self._stance_target(k, holds[k])
                target_pos[k], target_rot = target.translation, target.rotation
            elif not math.isnan(late_s[k]):  # late: on down below the planned landing
                target_pos[k] = ref.feet_pos_m[k] - (0.0, 0.0, self.late_depth_m)
                target_rot = _sole_rotation(ref, k)
            else:  # swing: the gait's trajectory, its velocity and acceleration feed-forward
                target_pos[k], target_rot = ref.feet_pos_m[k], _sole_rotation(ref, k)
                acc[k, :3] += ref.feet_acc_m_s2[k] + p.foot_kd * ref.feet_vel_m_s[k]
                acc[k, 5] += ref.feet_yaw_acc_rad_s2[k] + p.foot_kd * ref.feet_yaw_rate_rad_s[k]
            acc[k, 3:] -= p.foot_kp * pin.log3(dyn.foot_pose[k].rotation @ target_rot.T)
        acc[:, :3] -= p.foot_kp * (dyn.foot_position - target_pos)
        feet = qp.tasks["feet"]
        feet.update(dyn.foot_jacobian, dyn.foot_drift, self._foot_acc)
        if not np.array_equal(contact, self._weighted_for):  # only when a foot lands or lifts
            feet.set_weight(np.repeat(np.where(contact, self.weights.contact,
                                               self.weights.swing), 6))
            self._weighted_for = np.array(contact, bool)

    def _stance_target(self, k: int, hold: pin.SE3) -> pin.SE3:
        """Stance-foot target; with bush compensation lowered and tilted by the deformation
        the desired wrench causes (Sec. V, last paragraph)."""
        if not self.compensate_bush:
            return hold
        sink = self._force_des[k, 2] / self.contact.bush_vertical_stiffness_n_m
        tilt = self._moment_des[k] / self.contact.bush_tilt_stiffness_nm_rad
        # the sole stays flat; the foot above the bush is moved by the bush's deformation,
        # so the rigid model's sole frame is commanded that much lower and tilted the other way
        rot = pin.exp3(np.array([-tilt[0], -tilt[1], 0.0])) @ hold.rotation
        return pin.SE3(rot, hold.translation - np.array([0.0, 0.0, sink]))

    def write_upper_body(self, qp: WholeBodyQp, dyn: RobotDynamics, ref: GaitReference
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The upper body's orientation task (the gait's tilt, upright unless its model's
        flywheel turns it, and the gait's yaw; its acceleration feed-forward); returns its
        tilt (rad, :func:`tilt_of`), angular velocity (rad/s, world) and the task's angular
        acceleration (rad/s^2, world), which the flywheel's return follows."""
        rot, rate = dyn.upper_body_rotation, dyn.upper_body_rate
        tilt = tilt_of(rot)
        yaw_err = math.remainder(yaw_of(rot) - ref.body_yaw_rad, math.tau)
        kp, kd = self._wheel_gains
        kp_pitch, kd_pitch = self._pitch_gains
        tilt_des, rate_des = ref.upper_body_tilt_rad, ref.upper_body_tilt_rate_rad_s
        acc_des = ref.upper_body_tilt_acc_rad_s2
        acc = np.array([acc_des[0] + kp * (tilt_des[0] - tilt[0]) + kd * (rate_des[0] - rate[0]),
                        acc_des[1] + kp_pitch * (tilt_des[1] - tilt[1])
                        + kd_pitch * (rate_des[1] - rate[1]),
                        -kp * yaw_err - kd * (rate[2] - ref.body_yaw_rate_rad_s)])
        task = qp.tasks["upper_body"]
        in_flight = not ref.contact.any()
        if in_flight is not self._upper_body_in_flight:  # only when the gait lands or lifts
            task.set_weight(self._upper_body_weights[in_flight])
            self._upper_body_in_flight = in_flight
        task.update(dyn.upper_body_jacobian, dyn.upper_body_drift, acc)
        return tilt, rate, acc

    def write_joints(self, qp: WholeBodyQp, q: np.ndarray, v: np.ndarray) -> None:
        """The joints' limits as acceleration bounds and the posture (the standing one)."""
        p, joint = self.p, qp.constraints["joint"]
        blocks.acceleration_bounds_into(q[7:], v[6:], self.q_min, self.q_max, self.dq_max,
                                        p.joint_acc_max_rad_s2, p.joint_limit_horizon_s,
                                        joint.lower, joint.upper)
        qp.tasks["posture"].update(p.posture_kp * (self.q_nominal[7:] - q[7:]) - p.posture_kd * v[6:])


def _sole_rotation(ref: GaitReference, k: int) -> np.ndarray:
    """Foot ``k``'s planned sole orientation: its yaw, turned to the ground's slope."""
    rotation = yaw_rotation(ref.feet_yaw_rad[k])
    pitch = float(ref.feet_pitch_rad[k])
    return rotation if pitch == 0.0 else rotation @ pitch_rotation(pitch)
