# SPDX-License-Identifier: Apache-2.0
"""Leg odometry of the estimator against exact kinematics: the base moves at a constant
velocity over a stance foot held still (inverse kinematics with Pinocchio), the other foot
swings with it and touches down; its anchor must be where it lands."""

import numpy as np
import pinocchio as pin
import pytest

from wbc.control.estimator import KinematicInertialEstimator
from wbc.control.measurement import ForceTorque, Measurement

DT = 1e-3
SPEED = np.array([0.5, 0.1, 0.0])  # m/s, world


def _leg_v(model, robot, k) -> np.ndarray:
    """The velocity indices of foot ``k``'s leg (the joints from the foot up to the base)."""
    joint = model.frames[robot.feet[k].ankle].parentJoint
    out = []
    while joint > 1:
        out += range(model.joints[joint].idx_v, model.joints[joint].idx_v + model.joints[joint].nv)
        joint = model.parents[joint]
    return np.array(sorted(out))


def _hold_foot(model, data, robot, q, k, target: pin.SE3) -> np.ndarray:
    """``q`` with foot ``k``'s leg joints moved so that its sole is at ``target``."""
    cols = _leg_v(model, robot, k)
    frame = robot.feet[k].sole_center
    q = q.copy()
    for _ in range(20):
        pin.framesForwardKinematics(model, data, q)
        err = pin.log6(data.oMf[frame].actInv(target)).vector
        if np.abs(err).max() < 1e-12:
            break
        jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL)[:, cols]
        dv = np.zeros(model.nv)
        dv[cols] = np.linalg.solve(jac, err)
        q = pin.integrate(model, q, dv)
    return q


def _odometry_only(robot) -> KinematicInertialEstimator:
    """An estimator whose orientation is the gyro's alone (exact here: the base does not
    turn), so that what is tested is the leg odometry (the synthetic start from rest at full
    speed would otherwise tilt the accelerometer's correction)."""
    return KinematicInertialEstimator(robot, tilt_time_constant_s=1e9, gyro_calibration_s=0.0)


def _measurement(t, q, q_prev, loaded):
    joint_vel = (q[7:] - q_prev[7:]) / DT
    fz = [500.0 if down else 0.0 for down in loaded]
    ft = [ForceTorque(np.array([0.0, 0.0, f]), np.zeros(3)) for f in fz]
    return Measurement(t, q[7:].copy(), joint_vel, np.zeros(3), np.array([0.0, 0.0, 9.81]),
                       ft[0], ft[1])


def test_a_landing_foot_is_anchored_where_it_lands(robot):
    model, data = robot.model, robot.model.createData()
    q0 = robot.nominal_configuration()
    est = _odometry_only(robot)
    pin.framesForwardKinematics(model, data, q0)
    stance = data.oMf[robot.feet[1].sole_center].copy()  # the right foot holds
    est.reset(_measurement(0.0, q0, q0, (True, True)), q0)
    q_prev, q = q0, q0
    ticks = 40
    for i in range(1, ticks + 1):
        q = q_prev.copy()
        q[:3] = q0[:3] + SPEED * i * DT  # the base moves on; the left leg rides with it
        q = _hold_foot(model, data, robot, q, 1, stance)
        landing = i == ticks
        est.update(_measurement(i * DT, q, q_prev, (landing, True)))
        q_prev = q
    pin.framesForwardKinematics(model, data, q)
    landed = data.oMf[robot.feet[0].sole_center].translation
    # one tick of travel is SPEED * DT = 0.5 mm: the anchor is far closer than that
    np.testing.assert_allclose(est._anchor_pos[0, :2], landed[:2], atol=1e-6)
    assert np.linalg.norm(SPEED[:2]) * DT > 100 * 1e-6
    # and the base estimate follows the truth
    np.testing.assert_allclose(est._q[:3], q[:3], atol=1e-6)


@pytest.mark.parametrize("ticks_in_air", [5, 60])
def test_a_landing_after_flight_is_anchored_from_the_ballistic_com(robot, ticks_in_air):
    """No foot loaded: the CoM flies on at its lift-off velocity (gravity alone), the base
    with it where the still joints hold it, and the landing feet are anchored from that
    base. The truth: single support at a constant base velocity, then a flight whose CoM
    keeps the lift-off CoM velocity (the leg's share of it included) horizontally."""
    model, data = robot.model, robot.model.createData()
    q0 = robot.nominal_configuration()
    est = _odometry_only(robot)
    pin.framesForwardKinematics(model, data, q0)
    stance = data.oMf[robot.feet[1].sole_center].copy()
    est.reset(_measurement(0.0, q0, q0, (True, True)), q0)
    q_prev = q0
    for i in range(1, 21):  # single support on the right foot: the velocity is known
        q = q_prev.copy()
        q[:3] = q0[:3] + SPEED * i * DT
        q = _hold_foot(model, data, robot, q, 1, stance)
        est.update(_measurement(i * DT, q, q_prev, (False, True)))
        q_last_stance, q_prev = q_prev, q
    # the CoM velocity at lift-off: the base's and the leg's share (the joints' rates)
    v = np.zeros(model.nv)
    v[:3] = SPEED
    v[6:] = (q_prev[7:] - q_last_stance[7:]) / DT
    pin.centerOfMass(model, data, q_prev, v)
    com_vel = data.vcom[0].copy()
    q_lift = q_prev.copy()
    for j in range(1, ticks_in_air + 2):  # both feet in the air, joints still; then landing
        q = q_lift.copy()
        q[:2] = q_lift[:2] + com_vel[:2] * j * DT
        q[2] = q_lift[2] + com_vel[2] * j * DT - 0.5 * 9.81 * (j * DT) ** 2
        loaded = (True, True) if j == ticks_in_air + 1 else (False, False)
        est.update(_measurement((20 + j) * DT, q, q_prev, loaded))
        q_prev = q
    pin.framesForwardKinematics(model, data, q)
    for k in range(2):
        sole = data.oMf[robot.feet[k].sole_center].translation
        np.testing.assert_allclose(est._anchor_pos[k, :2], sole[:2], atol=1e-5)


@pytest.mark.parametrize("settle_s, base_error_min_m, base_error_max_m",
                         [(0.02, 0.0, 1e-6), (0.0, 3e-4, 1.0)])
def test_a_landing_foot_that_slides_on_its_impact_is_followed_not_held(
        robot, settle_s, base_error_min_m, base_error_max_m):
    """The left foot touches down while the right one holds the base, slides 1 mm forward over
    the next 10 ms (an early touchdown still moving), then stays: followed during its settle
    time, it leaves the base's estimate exact and is anchored where it came to rest; held from
    its first tick (settle 0, the old estimator), the slide goes into the base's estimate."""
    model, data = robot.model, robot.model.createData()
    q0 = robot.nominal_configuration()
    est = KinematicInertialEstimator(robot, tilt_time_constant_s=1e9, gyro_calibration_s=0.0,
                                     touchdown_settle_s=settle_s)
    pin.framesForwardKinematics(model, data, q0)
    right = data.oMf[robot.feet[1].sole_center].copy()
    left = data.oMf[robot.feet[0].sole_center].copy()
    est.reset(_measurement(0.0, q0, q0, (True, True)), q0)
    q_prev, q = q0, q0
    for i in range(1, 42):  # the left foot in the air at tick 1, then down, sliding 10 ticks
        slide = min(max(i - 1, 0), 10) * 1e-4
        q = q_prev.copy()
        q[:3] = q0[:3] + SPEED * i * DT
        q = _hold_foot(model, data, robot, q, 1, right)
        target = left.copy()
        target.translation = left.translation + np.array([slide, 0.0, 0.0])
        q = _hold_foot(model, data, robot, q, 0, target)
        est.update(_measurement(i * DT, q, q_prev, (i >= 2, True)))
        q_prev = q
    error = float(np.linalg.norm(est._q[:2] - q[:2]))
    assert base_error_min_m <= error <= base_error_max_m
    if settle_s > 0:
        np.testing.assert_allclose(est._anchor_pos[0, :2], left.translation[:2] + [1e-3, 0.0],
                                   atol=1e-6)
