# SPDX-License-Identifier: Apache-2.0
"""What crosses the boundary between a robot (real or simulated) and the controller."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Command", "ForceTorque", "GroundTruth", "Measurement"]


@dataclass
class ForceTorque:
    """A six-axis force/torque sensor reading, in the sensor's frame.

    Attributes:
        force_n: the ground reaction transmitted to the foot through the sensor (N): +z pushes
            the foot up when standing.
        torque_nm: moment of that force about the sensor's origin (Nm).
    """

    force_n: np.ndarray
    torque_nm: np.ndarray


@dataclass
class Measurement:
    """What a real controller sees at one tick.

    Attributes:
        time_s: time since start (s).
        joint_pos_rad, joint_vel_rad_s: encoders, in the controller's joint order.
        gyro_rad_s: IMU angular velocity, IMU frame (rad/s).
        accel_m_s2: IMU specific force, IMU frame (m/s^2; +g upward when at rest).
        ft_left, ft_right: six-axis sensor readings.
    """

    time_s: float
    joint_pos_rad: np.ndarray
    joint_vel_rad_s: np.ndarray
    gyro_rad_s: np.ndarray
    accel_m_s2: np.ndarray
    ft_left: ForceTorque
    ft_right: ForceTorque


@dataclass
class GroundTruth:
    """Simulator state a real controller cannot see; for logs, checks and tests only.

    Attributes:
        q, v: Pinocchio configuration and velocity.
        com_world: centre of mass (m).
        com_vel_world: centre-of-mass velocity (m/s).
        imu_quat_wxyz: orientation of the IMU frame in the world.
        upper_body_inclination_rad: tilt of the upper body from vertical (rad).
        contact_force_world: summed contact force on each foot, (2, 3) left then right (N).
        sole_center_world: centre of each sole's contact plane, (2, 3) left then right (m).
    """

    q: np.ndarray
    v: np.ndarray
    com_world: np.ndarray
    com_vel_world: np.ndarray
    imu_quat_wxyz: np.ndarray
    upper_body_inclination_rad: float
    contact_force_world: np.ndarray
    sole_center_world: np.ndarray


@dataclass
class Command:
    """Controller output: joint torques (Nm) in the controller's joint order."""

    torque_nm: np.ndarray
