# SPDX-License-Identifier: Apache-2.0
"""What a gait generator gives the controller every tick (:class:`GaitReference`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["GaitReference"]


@dataclass
class GaitReference:
    """The gait at one tick (world frame, SI units).

    ``com_*`` is the three-mass model's centre of mass, ``pendulum_*`` its pendulum (x, y),
    ``angular_momentum_rate_nm`` the model's angular momentum rate about its CoM (the feet's
    masses moving relative to it; Nm, world axes),
    ``zmp_m`` the desired ZMP, ``dcm_m`` the pendulum's divergent component; ``feet_*`` the
    sole centres (2, 3) and yaws (2,) of the left and right foot, ``landing_m`` where each foot
    stands or will land (2, 3: x, y, yaw); ``contact`` which feet support the robot;
    ``angular_momentum_nms`` the model's angular momentum about its CoM (N m s, world; zero
    where a generator does not give it); ``upper_body_tilt_*`` the upper body's desired tilt (rad, about world x and y, as
    :func:`wbc.control.estimator.tilt_of`), its rate and acceleration: the model's flywheel
    (zero: upright); ``swing_progress`` how far each foot is through its swing (0 at
    lift-off, 1 at the planned touchdown; NaN for a foot that does not swing or a generator
    that does not say) and ``swing_rate_per_s`` that progress's rate (1 / the swing's
    duration); ``landing_z_m`` the ground height each foot stands on or will land on (m, world;
    zero on the flat floor, else :class:`gait.ground.GroundOverlay`'s) and ``feet_pitch_rad``
    the slope each sole is turned to (rad about the sole's y axis, positive toe up);
    ``support_foot`` the foot that supports the current walking step's single support (-1
    standing, running or stopping), ``phase_time_s`` the time into that step and
    ``double_support_s``, ``single_support_s`` its two parts (NaN without a step).
    """

    time_s: float
    phase: str
    step_index: int
    com_m: np.ndarray
    com_vel_m_s: np.ndarray
    com_acc_m_s2: np.ndarray
    pendulum_m: np.ndarray
    pendulum_vel_m_s: np.ndarray
    dcm_m: np.ndarray
    zmp_m: np.ndarray
    feet_pos_m: np.ndarray
    feet_vel_m_s: np.ndarray
    feet_acc_m_s2: np.ndarray
    feet_yaw_rad: np.ndarray
    feet_yaw_rate_rad_s: np.ndarray
    feet_yaw_acc_rad_s2: np.ndarray
    contact: np.ndarray
    landing_m: np.ndarray
    body_yaw_rad: float
    body_yaw_rate_rad_s: float
    angular_momentum_rate_nm: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular_momentum_nms: np.ndarray = field(default_factory=lambda: np.zeros(3))
    upper_body_tilt_rad: np.ndarray = field(default_factory=lambda: np.zeros(2))
    upper_body_tilt_rate_rad_s: np.ndarray = field(default_factory=lambda: np.zeros(2))
    upper_body_tilt_acc_rad_s2: np.ndarray = field(default_factory=lambda: np.zeros(2))
    swing_progress: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))
    swing_rate_per_s: np.ndarray = field(default_factory=lambda: np.zeros(2))
    landing_z_m: np.ndarray = field(default_factory=lambda: np.zeros(2))
    feet_pitch_rad: np.ndarray = field(default_factory=lambda: np.zeros(2))
    support_foot: int = -1
    phase_time_s: float = math.nan
    double_support_s: float = math.nan
    single_support_s: float = math.nan
