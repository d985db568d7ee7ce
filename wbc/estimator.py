# SPDX-License-Identifier: Apache-2.0
"""Floating-base state estimation from what a real robot measures: IMU and joint encoders,
with the six-axis sensors telling which feet are on the ground.

* Orientation: the IMU's gyro integrated, its tilt corrected towards the accelerometer's
  gravity direction (a complementary filter, time constant ``tilt_time_constant_s``), after
  taking out the IMU's own acceleration as the leg kinematics see it - walking and pushes
  would otherwise tilt the sensed gravity by a degree or more.
* Position and linear velocity: leg kinematics from each foot in contact, whose sole is
  assumed not to slip, weighted by the feet's vertical forces. A foot's anchor is taken where
  it touches down. With compliant soles (rubber bushes of known vertical stiffness) the foot
  above the bush sits lower than its anchor by the measured vertical force over the stiffness.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.measurement import Measurement
from wbc.robot_model import RobotModel
from wbc.state_map import quat_wxyz_to_matrix

__all__ = ["BaseEstimate", "KinematicInertialEstimator"]

GRAVITY_M_S2 = 9.81


@dataclass
class BaseEstimate:
    """Estimated Pinocchio configuration ``q`` and velocity ``v``, and feet in contact."""

    q: np.ndarray
    v: np.ndarray
    contact: np.ndarray
    imu_rotation_world: np.ndarray


def _cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _quat_mul(a: tuple, b: tuple) -> tuple:
    """Hamilton product of (w, x, y, z) quaternions, in plain floats (cheap at this size)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def _quat_from_rotvec(x: float, y: float, z: float) -> tuple:
    """Unit quaternion (w, x, y, z) of the rotation vector (x, y, z) (rad)."""
    angle = math.sqrt(x * x + y * y + z * z)
    if angle < 1e-12:
        return (1.0, 0.5 * x, 0.5 * y, 0.5 * z)
    s = math.sin(0.5 * angle) / angle
    return (math.cos(0.5 * angle), s * x, s * y, s * z)


class KinematicInertialEstimator:
    """See the module docstring.

    Args:
        robot: the controller's model.
        contact_force_n: a foot is in contact above this vertical sensor force (N).
        tilt_time_constant_s: how fast the tilt follows the accelerometer (s).
        bush_stiffness_n_m: vertical stiffness of the sole bush, or ``None`` for rigid soles.
        acceleration_time_constant_s: low-pass of the IMU acceleration that is taken out of
            the accelerometer's reading before it corrects the tilt (s).
    """

    def __init__(self, robot: RobotModel, contact_force_n: float = 30.0,
                 tilt_time_constant_s: float = 1.0, bush_stiffness_n_m: float | None = None,
                 acceleration_time_constant_s: float = 0.02):
        self.robot = robot
        self.acceleration_time_constant_s = acceleration_time_constant_s
        self.bush_stiffness_n_m = bush_stiffness_n_m
        self.data = robot.model.createData()
        self.contact_force_n = contact_force_n
        self.tilt_time_constant_s = tilt_time_constant_s
        self._rot_imu = np.eye(3)
        self._quat_imu = (1.0, 0.0, 0.0, 0.0)  # (w, x, y, z), IMU frame to world
        self._anchor_pos = np.zeros((2, 3))
        self._contact = np.ones(2, bool)
        self._last_time = None
        self._q = pin.neutral(robot.model)
        self._frames = [robot.imu_frame] + [f.sole_center for f in robot.feet]
        self._v = np.zeros(robot.nv)
        self._vel_imu_world = None
        self._acc_imu_world = np.zeros(3)

    def reset(self, measurement: Measurement, q_initial: np.ndarray) -> BaseEstimate:
        """Start from a known initial configuration (the robot's pose at power-on)."""
        model = self.robot.model
        pin.framesForwardKinematics(model, self.data, q_initial)
        self._rot_imu = self.data.oMf[self.robot.imu_frame].rotation.copy()
        xyzw = pin.Quaternion(self._rot_imu).coeffs()
        self._quat_imu = (float(xyzw[3]), float(xyzw[0]), float(xyzw[1]), float(xyzw[2]))
        for k, foot in enumerate(self.robot.feet):
            self._anchor_pos[k] = self.data.oMf[foot.sole_center].translation
        self._contact[:] = True
        self._last_time = measurement.time_s
        self._q = q_initial.copy()
        self._v = np.zeros(self.robot.nv)
        self._vel_imu_world = None
        self._acc_imu_world = np.zeros(3)
        return self.update(measurement)

    def _update_orientation(self, gyro: np.ndarray, accel: np.ndarray, dt: float) -> None:
        quat = _quat_mul(self._quat_imu, _quat_from_rotvec(*(float(g) * dt for g in gyro)))
        # specific force in the world, less the IMU's own acceleration (from the kinematic
        # velocity of the previous ticks): what remains is gravity's direction
        up = quat_wxyz_to_matrix(np.array(quat)) @ np.asarray(accel, float) - self._acc_imu_world
        norm = math.sqrt(float(up @ up))
        if 0.8 * GRAVITY_M_S2 < norm < 1.2 * GRAVITY_M_S2 and dt > 0:
            # the world direction the accelerometer calls up, pulled towards e_z
            up = up / norm
            gain = dt / self.tilt_time_constant_s
            quat = _quat_mul(_quat_from_rotvec(up[1] * gain, -up[0] * gain, 0.0), quat)
        n = math.sqrt(sum(c * c for c in quat))
        self._quat_imu = tuple(c / n for c in quat)
        self._rot_imu = quat_wxyz_to_matrix(np.array(self._quat_imu))

    def update(self, measurement: Measurement) -> BaseEstimate:
        robot, model, data = self.robot, self.robot.model, self.data
        dt = 0.0 if self._last_time is None else measurement.time_s - self._last_time
        self._last_time = measurement.time_s
        self._update_orientation(measurement.gyro_rad_s, measurement.accel_m_s2, dt)

        # leg kinematics with the base at the origin: everything below is in the base frame
        q_rel = pin.neutral(model)
        q_rel[7:] = measurement.joint_pos_rad
        v_rel = np.zeros(robot.nv)
        v_rel[6:] = measurement.joint_vel_rad_s
        pin.forwardKinematics(model, data, q_rel, v_rel)
        for frame in self._frames:
            pin.updateFramePlacement(model, data, frame)
        base_imu = data.oMf[robot.imu_frame]
        rot_base = self._rot_imu @ base_imu.rotation.T
        omega_imu_rel = pin.getFrameVelocity(model, data, robot.imu_frame,
                                             pin.LOCAL_WORLD_ALIGNED).angular
        omega_world = self._rot_imu @ measurement.gyro_rad_s - rot_base @ omega_imu_rel

        fz = np.array([measurement.ft_left.force_n[2], measurement.ft_right.force_n[2]])
        contact = fz > self.contact_force_n
        positions, velocities, weights = [], [], []
        for k, foot in enumerate(robot.feet):
            sole = data.oMf[foot.sole_center]
            p_rel, v_rel_foot = sole.translation, pin.getFrameVelocity(
                model, data, foot.sole_center, pin.LOCAL_WORLD_ALIGNED).linear
            if contact[k] and not self._contact[k]:  # touchdown: anchor where it landed
                self._anchor_pos[k] = self._q[:3] + pin.Quaternion(self._q[3:7]).matrix() @ p_rel
                self._anchor_pos[k, 2] = 0.0
            if contact[k]:
                r = rot_base @ p_rel
                anchor = self._anchor_pos[k].copy()
                if self.bush_stiffness_n_m:
                    anchor[2] -= fz[k] / self.bush_stiffness_n_m
                positions.append(anchor - r)
                w_x_r = np.array([omega_world[1] * r[2] - omega_world[2] * r[1],
                                  omega_world[2] * r[0] - omega_world[0] * r[2],
                                  omega_world[0] * r[1] - omega_world[1] * r[0]])
                velocities.append(-w_x_r - rot_base @ v_rel_foot)
                weights.append(fz[k])
        self._contact = contact
        q = self._q.copy()
        v = self._v.copy()
        if weights:
            total = sum(weights)
            q[:3] = sum(wk * p for wk, p in zip(weights, positions)) / total
            lin_world = sum(wk * vk for wk, vk in zip(weights, velocities)) / total
        else:  # airborne: coast on the last velocity
            lin_world = self._q_lin_world() if dt > 0 else np.zeros(3)
            q[:3] = self._q[:3] + lin_world * dt
        q[3:7] = pin.Quaternion(rot_base).normalized().coeffs()
        q[7:] = measurement.joint_pos_rad
        v[0:3] = rot_base.T @ lin_world
        v[3:6] = rot_base.T @ omega_world
        v[6:] = measurement.joint_vel_rad_s
        self._q, self._v = q, v
        self._track_imu_acceleration(base_imu.translation, rot_base, lin_world, omega_world,
                                     omega_imu_rel, dt)
        return BaseEstimate(q=q, v=v, contact=contact.copy(), imu_rotation_world=self._rot_imu)

    def _track_imu_acceleration(self, imu_rel: np.ndarray, rot_base: np.ndarray,
                                base_vel_world: np.ndarray, omega_world: np.ndarray,
                                omega_imu_rel: np.ndarray, dt: float) -> None:
        """Low-passed derivative of the IMU's world velocity (the base's, plus the rotation
        and the leg kinematics' share), the acceleration the accelerometer also senses."""
        data = self.data
        v_rel = pin.getFrameVelocity(self.robot.model, data, self.robot.imu_frame,
                                     pin.LOCAL_WORLD_ALIGNED).linear
        r = rot_base @ imu_rel
        vel = base_vel_world + _cross3(omega_world, r) + rot_base @ v_rel
        if self._vel_imu_world is not None and dt > 0:
            alpha = dt / (dt + self.acceleration_time_constant_s)
            self._acc_imu_world += alpha * ((vel - self._vel_imu_world) / dt - self._acc_imu_world)
        self._vel_imu_world = vel

    def _q_lin_world(self) -> np.ndarray:
        return pin.Quaternion(self._q[3:7]).matrix() @ self._v[:3]
