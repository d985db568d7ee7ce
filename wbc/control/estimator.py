# SPDX-License-Identifier: Apache-2.0
"""Floating-base state estimation from what a real robot measures: IMU and joint encoders,
with the six-axis sensors telling which feet are on the ground.

* Orientation (:class:`ImuTiltFilter`): the IMU's gyro integrated, its tilt corrected towards
  the accelerometer's gravity direction (a complementary filter, time constant
  ``tilt_time_constant_s``), after taking out the IMU's own acceleration as the leg kinematics
  see it - walking and pushes would otherwise tilt the sensed gravity by a degree or more.
  An integral term on the same correction estimates the gyro's bias (Mahony et al., "Nonlinear
  complementary filters on the special orthogonal group", IEEE TAC 2008): without it a bias b
  leaves a steady tilt error of b x ``tilt_time_constant_s`` and a false angular velocity b.
* Before the gyro is used it is checked against the rate the joint encoders give for the
  loaded stance feet (``gyro_check``, :class:`wbc.control.supervisors.GyroCheck`): a spike
  is replaced by the legs' rate for as long as it lasts.
* Upper-body inclination (paper Sec. III): the estimated tilt of the upper body,
  :attr:`BaseEstimate.upper_body_tilt_rad`, and the horizontal displacement x_err = h theta of
  an inverted pendulum of height h tilted by it, :meth:`BaseEstimate.pendulum_displacement_m`.
* Position and linear velocity: leg kinematics from each foot in contact, whose sole is
  assumed not to slip, weighted by the feet's vertical forces. A foot's anchor is taken where
  it touches down, from the base of the same tick (the feet already held give it; with none,
  the base moves on at its velocity): an anchor from the previous tick's base put every
  landing one tick of travel behind, a drift of about 0.5 mm per step at 2 km/h. For
  ``touchdown_settle_s`` after its touchdown a foot is followed, not held, while another foot
  holds the base: a foot that lands a little early, still moving forward, slides on its impact
  (about 1 mm at 1.55 km/h with the 45 degree stance), and holding it from the first tick put
  that slide into the base's estimate at every step. With compliant soles (rubber bushes of
  known vertical stiffness) the foot above the bush sits lower than its anchor by the
  measured vertical force over the stiffness. In flight (no foot loaded) the centre of mass
  is integrated under gravity alone from lift-off, and the base put where the legs hold it
  relative to the CoM.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from gait.lipm import GRAVITY_M_S2
from wbc.control.estimator_kernels import finish_estimate, leg_odometry, tilt_filter_step
from wbc.control.measurement import Measurement
from wbc.control.robot_model import RobotModel
from wbc.control.small_math import (
    clamp,
    cross3,
)

if TYPE_CHECKING:
    from wbc.control.supervisors.sensors import GyroCheck

__all__ = ["BaseEstimate", "ImuTiltFilter", "KinematicInertialEstimator", "tilt_of"]

_LWA = pin.LOCAL_WORLD_ALIGNED
DEFAULT_GYRO_BIAS_GAIN_PER_S2 = 0.25
"""Default integral gain k_i of the gyro-bias estimate (1/s^2): with the default tilt time
constant of 1 s critically damped, a bias error decaying as (1 + t / 2 s) exp(-t / 2 s);
see :class:`ImuTiltFilter`."""
DEFAULT_GYRO_CALIBRATION_S = 0.5
"""Default duration of the gyro's power-on calibration (s), see :class:`ImuTiltFilter`."""


def tilt_of(rot_world: np.ndarray) -> np.ndarray:
    """Tilt (rad) of a frame from upright, world frame: (x, y) of e_z x z_axis, the axis of the
    tilt scaled by the sine of its angle - for small tilts (roll about world x, pitch about
    world y). The same convention as the controller's upper-body tilt."""
    return np.array([-rot_world[1, 2], rot_world[0, 2]])


@dataclass
class BaseEstimate:
    """Estimated Pinocchio configuration ``q`` and velocity ``v``, and feet in contact.

    Attributes:
        imu_rotation_world: IMU frame to world.
        upper_body_tilt_rad: the upper body's tilt from upright (rad), :func:`tilt_of`
            convention: (roll, pitch) about the world's x and y axes for small angles.
        gyro_bias_rad_s: the gyro bias the filter has estimated (rad/s, IMU frame).
    """

    q: np.ndarray
    v: np.ndarray
    contact: np.ndarray
    imu_rotation_world: np.ndarray
    upper_body_tilt_rad: np.ndarray = field(default_factory=lambda: np.zeros(2))
    gyro_bias_rad_s: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def pendulum_displacement_m(self, height_m: float) -> np.ndarray:
        """Sec. III: the inclination error treated as the horizontal displacement (m, world
        x and y) of an inverted pendulum of height ``height_m`` (m) leaning with the upper body:
        h sin(pitch) forward, -h sin(roll) sideways (a positive roll leans towards -y)."""
        roll, pitch = self.upper_body_tilt_rad
        return height_m * np.array([pitch, -roll])


class RunningMedian:
    """The median of every sample so far, per component, in O(log n) per sample (two heaps
    per component): the same number as ``np.median(samples, axis=0)``, without keeping and
    sorting the samples at every tick."""

    def __init__(self, size: int):
        self._low = [[] for _ in range(size)]   # max-heaps (negated) of the lower halves
        self._high = [[] for _ in range(size)]  # min-heaps of the upper halves

    def add(self, sample) -> None:
        for low, high, value in zip(self._low, self._high, sample):
            if low and value > -low[0]:
                heapq.heappush(high, value)
            else:
                heapq.heappush(low, -value)
            if len(low) > len(high) + 1:
                heapq.heappush(high, -heapq.heappop(low))
            elif len(high) > len(low):
                heapq.heappush(low, -heapq.heappop(high))

    @property
    def count(self) -> int:
        return len(self._low[0]) + len(self._high[0])

    def median(self) -> np.ndarray:
        return np.array([-low[0] if len(low) > len(high) else 0.5 * (high[0] - low[0])
                         for low, high in zip(self._low, self._high)])


class ImuTiltFilter:
    """IMU orientation from gyro and accelerometer, with gyro-bias estimation.

    Per update of period dt (s), with b the bias estimate and R the IMU-to-world rotation:

    1. integrate the corrected rate: R <- R exp((gyro - b) dt);
    2. the sensed up direction in the world, u = LP(R accel) - a_imu (a_imu: the IMU's own
       acceleration if known; LP: a first-order low-pass of time constant
       ``specific_force_time_constant_s``, the one a_imu comes through, so that the two are
       compared in phase), is used only while |u| is within 20 % of g. Its error
       e = (u_y, -u_x, 0) / |u| (rad for small angles) is the world rotation taking u onto e_z;
    3. proportional correction R <- exp(e dt / tau) R, tau = ``tilt_time_constant_s``;
    4. integral correction b <- b - k_i R^T e dt, clipped to +-``gyro_bias_max_rad_s`` per axis,
       k_i = ``gyro_bias_gain_per_s2``, only while the IMU is nearly unaccelerated and slowly
       turning (| |u| - g | < ``bias_gate_accel_m_s2`` and |gyro - b| <
       ``bias_gate_rate_rad_s``): during pushes and impacts the residual acceleration in u
       would otherwise be integrated as bias.

    Per horizontal axis, for small angles and a constant gyro bias beta, the tilt error d obeys
    d'' + d' / tau + k_i d = 0 (damping ratio 1 / (2 tau sqrt(k_i))): with k_i = 0 it settles
    at d = beta tau; with k_i > 0 it decays (at the rate 1 / (2 tau) once k_i >= 1 / (4 tau^2))
    and b converges to beta. Only the bias about the axes that are horizontal is observable
    from gravity: an upright IMU's yaw-rate bias stays unestimated (it turns the heading, not
    the tilt).

    Power-on calibration: for the first ``calibration_s`` after :meth:`reset` the robot is
    taken to stand, and the bias estimate is the running median of the gyro readings
    less the rate the leg kinematics give for feet that do not turn (``rate_reference`` of
    :meth:`update`; all three axes, yaw included); the integral term takes over from there.
    The integral term alone would need several tilt time constants to find the bias, the tilt
    off by up to beta tau meanwhile. With k_i = 0 and ``calibration_s`` = 0 this is the plain
    complementary filter.

    Args:
        tilt_time_constant_s: how fast the tilt follows the accelerometer (s).
        gyro_bias_gain_per_s2: k_i, the integral gain (1/s^2: rad/s of bias correction per
            rad of tilt error and per second); 0 turns bias estimation off.
        gyro_bias_max_rad_s: bound of the bias estimate per axis (rad/s).
        calibration_s: how long after a reset the robot stands (feet flat, not turning) for
            the gyro's power-on calibration (s); 0 = none.
        calibration_settle_s: the calibration ignores its first part (s): the robot settling
            on its soles, a rotation the kinematics do not see.
        bias_gate_accel_m_s2: the integral term runs while the sensed up vector's norm is
            within this of g (m/s^2).
        bias_gate_rate_rad_s: ... and while the corrected rate is below this (rad/s).
        specific_force_time_constant_s: low-pass of the accelerometer's specific force in
            the world (s; 0 = none), to match the low-pass of ``acc_imu_world``. Unmatched,
            the difference of a raw and a low-passed acceleration is a high-pass of it, whose
            impacts the 20 % gate cuts out unevenly: at 3 km/h the tilt settled 26 mrad off.
    """

    def __init__(self, tilt_time_constant_s: float = 1.0,
                 gyro_bias_gain_per_s2: float = DEFAULT_GYRO_BIAS_GAIN_PER_S2,
                 gyro_bias_max_rad_s: float = 0.1,
                 calibration_s: float = DEFAULT_GYRO_CALIBRATION_S,
                 calibration_settle_s: float = 0.05,
                 bias_gate_accel_m_s2: float = 0.3,
                 bias_gate_rate_rad_s: float = 0.15,
                 specific_force_time_constant_s: float = 0.0):
        self.tilt_time_constant_s = tilt_time_constant_s
        self.specific_force_time_constant_s = specific_force_time_constant_s
        self.gyro_bias_gain_per_s2 = gyro_bias_gain_per_s2
        self.gyro_bias_max_rad_s = gyro_bias_max_rad_s
        self.calibration_s = calibration_s
        self.calibration_settle_s = calibration_settle_s
        self.bias_gate_accel_m_s2 = bias_gate_accel_m_s2
        self.bias_gate_rate_rad_s = bias_gate_rate_rad_s
        self._quat = np.array([1.0, 0.0, 0.0, 0.0])  # (w, x, y, z)
        self.rotation = np.eye(3)
        self.gyro_bias_rad_s = np.zeros(3)
        self.elapsed_s = 0.0
        self._gyro_samples = RunningMedian(3)
        self._sf_world, self._sf_valid = np.zeros(3), np.zeros(1)
        self._no_acceleration = np.zeros(3)

    def reset(self, rotation: np.ndarray, gyro_bias_rad_s: np.ndarray | None = None) -> None:
        """Start at the IMU-to-world ``rotation`` with a bias estimate (default zero, rad/s);
        the power-on calibration starts again."""
        self.rotation = np.array(rotation, float)
        xyzw = pin.Quaternion(self.rotation).coeffs()
        self._quat[:] = (xyzw[3], xyzw[0], xyzw[1], xyzw[2])
        self.gyro_bias_rad_s = (np.zeros(3) if gyro_bias_rad_s is None
                                else np.array(gyro_bias_rad_s, float))
        self.elapsed_s = 0.0
        self._gyro_samples = RunningMedian(3)
        self._sf_valid[0] = 0.0

    @property
    def quat_wxyz(self) -> tuple:
        """The orientation as a unit quaternion (w, x, y, z)."""
        return tuple(self._quat.tolist())

    @property
    def calibrating(self) -> bool:
        """Whether the power-on calibration is still running."""
        return self.elapsed_s < self.calibration_s

    @property
    def tilt_rad(self) -> np.ndarray:
        """The IMU frame's tilt (rad), :func:`tilt_of` convention."""
        return tilt_of(self.rotation)

    def corrected_rate(self, gyro: np.ndarray) -> np.ndarray:
        """The gyro reading less the estimated bias (rad/s, IMU frame)."""
        return np.asarray(gyro, float) - self.gyro_bias_rad_s

    def update(self, gyro: np.ndarray, accel: np.ndarray, dt: float,
               acc_imu_world: np.ndarray | None = None,
               rate_reference: np.ndarray | None = None, estimate_bias: bool = True) -> None:
        """One step: gyro (rad/s) and accelerometer (m/s^2) in the IMU frame, period dt (s),
        the IMU's own acceleration ``acc_imu_world`` (m/s^2, world) or ``None`` for zero.

        ``rate_reference`` (rad/s, IMU frame): the true rate as known otherwise (the leg
        kinematics of a standing robot), used by the power-on calibration: the running
        median of ``gyro - rate_reference`` (``gyro`` alone without one). ``estimate_bias=False``
        holds the bias estimate (the integral term) for this step."""
        calibrating = self.calibrating
        if calibrating and self.elapsed_s >= self.calibration_settle_s:
            self._gyro_samples.add(np.subtract(gyro, 0.0 if rate_reference is None
                                               else rate_reference).tolist())
            # the running median, not the mean: the first ticks on the ground (the contact
            # settling, which the kinematics do not see) read as large outliers
            self.gyro_bias_rad_s = clamp(self._gyro_samples.median(),
                                           -self.gyro_bias_max_rad_s, self.gyro_bias_max_rad_s)
        self.rotation = np.empty((3, 3))  # a new one: an estimate keeps the last
        tilt_filter_step(self._quat, self.gyro_bias_rad_s, self._sf_world, self._sf_valid,
                         self.rotation, np.asarray(gyro, float), np.asarray(accel, float), dt,
                         self._no_acceleration if acc_imu_world is None else acc_imu_world,
                         self.tilt_time_constant_s, self.specific_force_time_constant_s,
                         self.gyro_bias_gain_per_s2, self.gyro_bias_max_rad_s,
                         self.bias_gate_accel_m_s2, self.bias_gate_rate_rad_s,
                         bool(estimate_bias and not calibrating))
        self.elapsed_s += max(dt, 0.0)


class KinematicInertialEstimator:
    """See the module docstring.

    Args:
        robot: the controller's model.
        contact_force_n: a foot is in contact above this vertical sensor force (N).
        tilt_time_constant_s: how fast the tilt follows the accelerometer (s).
        bush_stiffness_n_m: vertical stiffness of the sole bush, or ``None`` for rigid soles.
        acceleration_time_constant_s: low-pass of the IMU acceleration that is taken out of
            the accelerometer's reading before it corrects the tilt (s).
        gyro_bias_gain_per_s2: integral gain of the gyro-bias estimate (1/s^2: rad/s of bias
            per rad of tilt error and second; 0 = no bias estimation), see
            :class:`ImuTiltFilter`.
        gyro_bias_max_rad_s: bound of the gyro-bias estimate per axis (rad/s).
        gyro_bias_stand_s: the bias integral runs once both feet have been in contact this
            long (s): while standing, not in the double supports of walking, where the
            acceleration taken out of the accelerometer leaves systematic tilt errors
            (walking forward: about 2 mrad) that it would take for bias.
        touchdown_settle_s: a landing foot is followed, not held, this long after its
            touchdown while another foot holds the base (s; 0 = held at once).
        gyro_calibration_s: how long after :meth:`reset` the robot stands for the gyro's
            power-on calibration (s; 0 = none), see :class:`ImuTiltFilter`; its reference is
            the IMU rate of the leg kinematics with the feet in contact held still. Not used
            with compliant soles (``bush_stiffness_n_m``): the bushes tilt under the settling
            load unseen by the kinematics, and the calibration would take that for bias.
        gyro_check: the gyro's reading checked against the legs' rate before it is used
            (:class:`wbc.control.supervisors.GyroCheck`; ``None``: taken as read).
        flat_floor: a landed foot's anchor is put at height 0 (the floor); off, at the
            height the legs give it where it touched down (ground off the flat floor).
    """

    def __init__(self, robot: RobotModel, contact_force_n: float = 30.0,
                 tilt_time_constant_s: float = 1.0, bush_stiffness_n_m: float | None = None,
                 acceleration_time_constant_s: float = 0.02,
                 gyro_bias_gain_per_s2: float = DEFAULT_GYRO_BIAS_GAIN_PER_S2,
                 gyro_bias_max_rad_s: float = 0.1,
                 gyro_calibration_s: float = DEFAULT_GYRO_CALIBRATION_S,
                 gyro_bias_stand_s: float = 0.5,
                 touchdown_settle_s: float = 0.02, flat_load_ratio: float = 0.6,
                 gyro_check: GyroCheck | None = None, flat_floor: bool = True):
        self.robot = robot
        self.flat_floor = flat_floor
        self.gyro_check = gyro_check
        self.touchdown_settle_s = touchdown_settle_s
        self.flat_load_ratio = flat_load_ratio
        self._touchdown_s = np.full(len(robot.feet), -math.inf)
        self.acceleration_time_constant_s = acceleration_time_constant_s
        self.bush_stiffness_n_m = bush_stiffness_n_m
        self.data = robot.model.createData()
        self.contact_force_n = contact_force_n
        self.tilt_time_constant_s = tilt_time_constant_s
        # the calibration's reference assumes feet that do not turn: on rubber bushes they do
        # (the bush tilts as it takes the load), which the rigid model does not see
        self.tilt_filter = ImuTiltFilter(
            tilt_time_constant_s, gyro_bias_gain_per_s2, gyro_bias_max_rad_s,
            0.0 if bush_stiffness_n_m else gyro_calibration_s,
            specific_force_time_constant_s=acceleration_time_constant_s)
        self.gyro_bias_stand_s = gyro_bias_stand_s
        self._stand_s = 0.0
        self._anchor_pos = np.zeros((2, 3))
        self._contact = [True, True]
        self._last_time = None
        self._q = pin.neutral(robot.model)
        self._frames = ([robot.imu_frame, robot.upper_body_frame]
                        + [f.sole_center for f in robot.feet])
        self._v = np.zeros(robot.nv)
        self._vel_imu_world, self._vel_imu_valid = np.zeros(3), np.zeros(1)
        self._acc_imu_world = np.zeros(3)
        self._q_rel = pin.neutral(robot.model)
        self._v_rel = np.zeros(robot.nv)
        self._rot_base = np.eye(3)
        self._com_flight = None  # in flight: the CoM's position, world
        self._com_vel_forces = None  # the CoM velocity carried by the measured forces, world
        self._flat_state = None  # the last loaded tick's base rotation, rates and joints
        self._weight_n = robot.mass_kg * GRAVITY_M_S2
        n_feet = len(robot.feet)  # the leg odometry kernel's inputs, written per tick
        self._sole_rel, self._sole_vel_rel = np.zeros((n_feet, 3)), np.zeros((n_feet, 3))
        self._sole_omega_rel = np.zeros((n_feet, 3))
        self._fz, self._sums = np.zeros(n_feet), np.zeros(9)
        self._in_contact, self._held = np.zeros(n_feet, bool), np.zeros(n_feet, bool)

    def reset(self, measurement: Measurement, q_initial: np.ndarray) -> BaseEstimate:
        """Start from a known initial configuration (the robot's pose at power-on)."""
        model = self.robot.model
        pin.framesForwardKinematics(model, self.data, q_initial)
        self.tilt_filter.reset(self.data.oMf[self.robot.imu_frame].rotation)
        for k, foot in enumerate(self.robot.feet):
            self._anchor_pos[k] = self.data.oMf[foot.sole_center].translation
        self._contact = [True, True]
        self._touchdown_s[:] = -math.inf
        self._stand_s = 0.0
        self._last_time = measurement.time_s
        self._q = q_initial.copy()
        self._rot_base = self.data.oMi[1].rotation.copy()  # the free flyer's orientation
        self._v = np.zeros(self.robot.nv)
        self._vel_imu_valid[0] = 0.0
        self._acc_imu_world = np.zeros(3)
        self._com_flight = None
        self._com_vel_forces = None
        self._flat_state = None
        if self.gyro_check is not None:
            self.gyro_check.reset()
        return self.update(measurement)

    def update(self, measurement: Measurement) -> BaseEstimate:
        robot, data = self.robot, self.data
        dt = 0.0 if self._last_time is None else measurement.time_s - self._last_time
        self._last_time = measurement.time_s
        rot_imu_rel, imu_rel, imu_vel_rel = self._leg_kinematics(measurement)
        omega_imu_rel = imu_vel_rel.angular
        fz = (float(measurement.ft_left.force_n[2]), float(measurement.ft_right.force_n[2]))
        contact = (fz[0] > self.contact_force_n, fz[1] > self.contact_force_n)

        filt = self.tilt_filter
        fz_array = np.array(fz)
        rate_ref = (self._stance_imu_rate(rot_imu_rel, omega_imu_rel, fz_array,
                                          np.array(contact)) if filt.calibrating else None)
        gyro = measurement.gyro_rad_s
        if self.gyro_check is not None:  # the feet that carry most of the weight do not turn
            loaded = fz_array > self.gyro_check.load_ratio * self._weight_n
            legs_rate = (self._stance_imu_rate(rot_imu_rel, omega_imu_rel, fz_array, loaded)
                         if loaded.any() else None)
            gyro = self.gyro_check.check(gyro, filt.gyro_bias_rad_s, legs_rate,
                                         measurement.time_s)
        # the bias integral only while standing: walking leaves systematic errors in the
        # acceleration taken out of the accelerometer, which it would take for bias
        self._stand_s = self._stand_s + dt if all(contact) else 0.0
        filt.update(gyro, measurement.accel_m_s2, dt, self._acc_imu_world,
                    rate_reference=rate_ref,
                    estimate_bias=self._stand_s >= self.gyro_bias_stand_s)
        held = self._hold_feet(measurement.time_s, fz, contact)
        n_feet = len(robot.feet)
        rot_base, omega_world, sums = np.empty((3, 3)), np.empty(3), self._sums
        leg_odometry(filt.rotation, gyro - filt.gyro_bias_rad_s, rot_imu_rel,
                     omega_imu_rel, self._sole_rel, self._sole_vel_rel, self._fz,
                     self._in_contact, held, self._anchor_pos, self.bush_stiffness_n_m or 0.0,
                     rot_base, omega_world, sums)
        rot_imu = filt.rotation
        velocity, total = sums[0:3], float(sums[3])
        position, anchored = sums[4:7], float(sums[7])
        landed = [(k, self._sole_rel[k].copy()) for k in range(n_feet)
                  if contact[k] and not held[k]]  # anchored (again) where this tick's base puts it
        self._contact[:] = contact
        q, v = self._q.copy(), self._v.copy()
        coasting = self._rot_base @ self._v[:3] if dt > 0 else np.zeros(3)
        lin_world = velocity / total if total > 0.0 else coasting  # airborne: coast
        if anchored > 0.0:
            q[:3] = position / anchored
        else:  # no foot held since the last tick: the base moves on at its last velocity
            q[:3] = self._q[:3] + coasting * dt
        if dt > 0:
            self._carry_com_velocity(measurement, rot_base, omega_world, lin_world, total, dt)
        if total == 0.0 and dt > 0:  # in flight: the CoM is ballistic, the base follows it
            q[:3], lin_world = self._ballistic_base(rot_base, omega_world, dt)
        else:
            self._com_flight = None
        for k, r in landed:  # touchdown or settling: anchor where this tick's base puts it
            self._anchor_pos[k] = q[:3] + r
            if self.flat_floor:
                self._anchor_pos[k, 2] = 0.0
        self._rot_base = rot_base
        q[7:] = measurement.joint_pos_rad
        v[6:] = measurement.joint_vel_rad_s
        tilt = np.empty(2)
        finish_estimate(rot_base, lin_world, omega_world, imu_rel, imu_vel_rel.linear,
                        data.oMf[robot.upper_body_frame].rotation, dt,
                        self.acceleration_time_constant_s, self._vel_imu_world,
                        self._vel_imu_valid, self._acc_imu_world, q, v, tilt)
        self._q, self._v = q, v
        return BaseEstimate(q=q, v=v, contact=np.array(contact), imu_rotation_world=rot_imu,
                            upper_body_tilt_rad=tilt, gyro_bias_rad_s=filt.gyro_bias_rad_s.copy())

    def _leg_kinematics(self, measurement: Measurement):
        """The legs' kinematics with the base at the origin (everything in the base frame):
        the IMU's orientation, position and velocity (LOCAL_WORLD_ALIGNED) relative to it;
        the soles' positions and velocities are kept for the gyro check and the odometry."""
        robot, model, data = self.robot, self.robot.model, self.data
        q_rel, v_rel = self._q_rel, self._v_rel
        q_rel[7:] = measurement.joint_pos_rad
        v_rel[6:] = measurement.joint_vel_rad_s
        pin.forwardKinematics(model, data, q_rel, v_rel)
        for frame in self._frames:
            pin.updateFramePlacement(model, data, frame)
        for k, foot in enumerate(robot.feet):  # once a tick, for the gyro check and the odometry
            sole_vel = pin.getFrameVelocity(model, data, foot.sole_center, _LWA)
            self._sole_rel[k] = data.oMf[foot.sole_center].translation
            self._sole_vel_rel[k], self._sole_omega_rel[k] = sole_vel.linear, sole_vel.angular
        base_imu = data.oMf[robot.imu_frame]
        return (base_imu.rotation, base_imu.translation,
                pin.getFrameVelocity(model, data, robot.imu_frame, _LWA))

    def _hold_feet(self, now: float, fz: tuple[float, ...], contact: tuple[bool, ...]
                   ) -> np.ndarray:
        """Which feet hold the base (in contact since the last tick and settled, or settling
        with no settled foot): the base where each one's anchor puts it, weighted by its
        load; every foot in contact gives the velocity. Also keeps each sole's position and
        velocity relative to the base (from :meth:`_leg_kinematics`), for the odometry."""
        n_feet = len(self.robot.feet)
        for k in range(n_feet):
            if contact[k] and not self._contact[k]:
                self._touchdown_s[k] = now
        settled = [contact[k] and self._contact[k]
                   and now - self._touchdown_s[k] >= self.touchdown_settle_s - 1e-9
                   for k in range(n_feet)]
        any_settled = any(settled)
        held = self._held
        for k in range(n_feet):
            held[k] = contact[k] and self._contact[k] and (settled[k] or not any_settled)
            self._fz[k], self._in_contact[k] = fz[k], contact[k]
        return held

    def _carry_com_velocity(self, measurement: Measurement, rot_base: np.ndarray,
                            omega_world: np.ndarray, base_vel_world: np.ndarray,
                            total_fz_n: float, dt: float) -> None:
        """The CoM's world velocity as the six-axis sensors' forces carry it (m a = F + m g):
        taken from the leg kinematics while the feet carry more than ``flat_load_ratio`` of
        the weight (the soles flat and loaded: the kinematics hold), carried by the
        measured forces from there, through a lift-off whose rolling sole the kinematics
        take for a moving base (at 6 km/h the base's velocity just after lift-off was 60 mm/s
        off, 1.2 mm of drift a flight; carried, 42 mm/s and 0.8 mm)."""
        if total_fz_n >= self.flat_load_ratio * self._weight_n:
            # remembered, and turned into a CoM velocity only when the load drops
            self._flat_state = (rot_base, omega_world, base_vel_world, self._q_rel.copy(),
                                self._v_rel.copy())
            self._com_vel_forces = None
            return
        model, data = self.robot.model, self.data
        force = np.zeros(3)  # in flight none (the sensors read only their soles' inertia)
        if total_fz_n > 0.0:  # this tick's joints, before the flat tick's are put in data
            for foot, ft in zip(self.robot.feet, (measurement.ft_left, measurement.ft_right)):
                pin.updateFramePlacement(model, data, foot.ft_sensor)
                force += rot_base @ (data.oMf[foot.ft_sensor].rotation @ ft.force_n)
        if self._com_vel_forces is None:
            if self._flat_state is None:  # never flat and loaded yet: the kinematics as they are
                pin.centerOfMass(model, data, self._q_rel, self._v_rel)
                rot, omega, base_vel = rot_base, omega_world, base_vel_world
            else:
                rot, omega, base_vel, q_rel, v_rel = self._flat_state
                pin.centerOfMass(model, data, q_rel, v_rel)
            c_rel = rot @ data.com[0]
            self._com_vel_forces = base_vel + cross3(omega, c_rel) + rot @ data.vcom[0]
        self._com_vel_forces = self._com_vel_forces + dt * (
            force / self.robot.mass_kg + np.array([0.0, 0.0, -GRAVITY_M_S2]))

    def _ballistic_base(self, rot_base: np.ndarray, omega_world: np.ndarray, dt: float
                        ) -> tuple[np.ndarray, np.ndarray]:
        """In flight no foot tells where the base is, but the centre of mass falls freely at
        the velocity :meth:`_carry_com_velocity` carries (gravity alone now), from where the
        last estimate put it at lift-off; the base (position and world velocity, m and m/s)
        is where the legs put it relative to the CoM (the joints' share of the CoM's position
        and velocity, with the base fixed)."""
        model, data = self.robot.model, self.data
        pin.centerOfMass(model, data, self._q_rel, self._v_rel)
        c_rel, cdot_rel = rot_base @ data.com[0], rot_base @ data.vcom[0]
        com_vel = self._com_vel_forces
        if self._com_flight is None:  # lift-off: the CoM where the last estimate puts it
            self._com_flight = self._q[:3] + c_rel
        self._com_flight = self._com_flight + com_vel * dt
        return self._com_flight - c_rel, com_vel - (cross3(omega_world, c_rel) + cdot_rel)

    def _stance_imu_rate(self, rot_imu_rel: np.ndarray, omega_imu_rel: np.ndarray,
                         fz: np.ndarray, contact: np.ndarray) -> np.ndarray | None:
        """The IMU's angular velocity (rad/s, IMU frame) the joint encoders give if the feet
        in contact do not turn (force-weighted over them), or ``None`` with no foot down: what
        an exact gyro would read while the robot stands."""
        rates = [rot_imu_rel.T @ (omega_imu_rel - self._sole_omega_rel[k])
                 for k in range(len(contact)) if contact[k]]
        if not rates:
            return None
        weights = [fz[k] for k in range(len(contact)) if contact[k]]
        return sum(w * r for w, r in zip(weights, rates)) / sum(weights)
