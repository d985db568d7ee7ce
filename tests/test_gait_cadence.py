# SPDX-License-Identifier: Apache-2.0
"""The speed schedule of the step duration and the stance's knee bend (gait/cadence.py),
against the robot's own kinematics (Pinocchio) and the scenario loader."""

import math

import numpy as np
import pinocchio as pin
import pytest

from gait.cadence import leg_reach, stance_knee_for_step, step_duration_for_speed
from gait.step_plan import MoveCommand, StepLimits
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.control.robot_model import RobotModel
from wbc.errors import ConfigError


def test_step_duration_keeps_nominal_then_holds_the_length_then_the_shortest_step():
    limit = 0.3
    assert step_duration_for_speed(0.3, limit) == 0.5
    assert step_duration_for_speed(-0.3, limit) == 0.5
    # the speed where the nominal step reaches 90 % of the limit
    knee_speed = 0.9 * limit / 0.5
    assert step_duration_for_speed(knee_speed, limit) == pytest.approx(0.5)
    for speed in np.linspace(knee_speed + 1e-6, 0.9 * limit / 0.36, 7):
        step_s = step_duration_for_speed(speed, limit)
        assert speed * step_s == pytest.approx(0.9 * limit)  # the length is held
    assert step_duration_for_speed(0.8, limit) == 0.36
    # every scheduled command up to the limit's speed is valid
    for speed in np.linspace(0.0, limit / 0.36, 20):
        MoveCommand(forward_speed_m_s=speed, step_s=step_duration_for_speed(speed, limit),
                    double_support_s=0.1).validate(StepLimits(max_length_m=limit))


def test_step_duration_rejects_bad_settings():
    with pytest.raises(ValueError, match="min_step_s"):
        step_duration_for_speed(0.5, 0.3, nominal_step_s=0.3, min_step_s=0.4)
    with pytest.raises(ValueError, match="length_fraction"):
        step_duration_for_speed(0.5, 0.3, length_fraction=1.5)


def _ankle_from_hip(robot: RobotModel, knee_rad: float) -> np.ndarray:
    """The left ankle pitch axis relative to the hip pitch axis, in the pose with the knee
    bent by ``knee_rad`` and hip and ankle each taking half of it back."""
    model = robot.model
    data = model.createData()
    q = pin.neutral(model)
    hip, knee, ankle = (model.getJointId(j) for j in robot.spec.feet[0].pitch_joints)
    q[model.joints[hip].idx_q] = -0.5 * knee_rad
    q[model.joints[knee].idx_q] = knee_rad
    q[model.joints[ankle].idx_q] = -0.5 * knee_rad
    pin.forwardKinematics(model, data, q)
    return data.oMi[ankle].translation - data.oMi[hip].translation


def test_leg_reach_is_the_models_hip_to_ankle_distance(robot):
    thigh, shank = robot.leg_segments_m()
    for knee_deg in (0.0, 20.0, 30.0, 60.0, 120.0):
        distance = np.linalg.norm(_ankle_from_hip(robot, math.radians(knee_deg)))
        assert leg_reach(thigh, shank, math.radians(knee_deg)) == pytest.approx(distance, abs=1e-9)


def test_stance_knee_puts_a_half_step_at_the_minimum_knee_bend(robot):
    """At the returned stance, a foot half a step ahead at the stance's hip height is reached
    with the knee bent by exactly the minimum (brute force over the knee angle)."""
    thigh, shank = robot.leg_segments_m()
    min_knee = math.radians(21.5)
    for length in (0.22, 0.27, 0.30, 0.40):
        knee = stance_knee_for_step(length, thigh, shank, min_knee, nominal_knee_rad=0.0)
        hip_height = -_ankle_from_hip(robot, knee)[2]  # the ankle straight below the hip
        needed = math.hypot(hip_height, 0.5 * length)
        angles = np.linspace(0.0, math.pi / 2, 200001)
        reach = np.sqrt(thigh**2 + shank**2 + 2 * thigh * shank * np.cos(angles))
        straightest = angles[np.argmin(np.abs(reach - needed))]
        assert straightest == pytest.approx(min_knee, abs=1e-4)
    # never straighter than the nominal stance; longer steps need lower stances
    assert stance_knee_for_step(0.1, thigh, shank, min_knee, math.radians(30)) == math.radians(30)
    knees = [stance_knee_for_step(x, thigh, shank, min_knee, 0.0) for x in (0.2, 0.3, 0.4)]
    assert knees == sorted(knees)
    with pytest.raises(ValueError, match="beyond the legs' reach"):
        stance_knee_for_step(1.3, thigh, shank, min_knee, 0.0)


def test_walk_forward_schedules_cadence_and_stance_by_speed():
    base = load_scenario("walk-forward")
    default = base.gait_schedule
    assert default.command.step_s == 0.5  # 1.55 km/h: the nominal cadence
    # the scenario's stance keeps the knees bent by 36 deg at half a step's reach
    thigh, shank = RobotModel(base.robot_spec()).leg_segments_m()
    assert base.robot_spec().nominal_knee_rad == pytest.approx(stance_knee_for_step(
        default.step_length_m, thigh, shank, math.radians(36.0), math.radians(30.0)))
    assert base.robot_spec().nominal_knee_rad > math.radians(30.0)
    # with the default bound, 1.55 km/h keeps the nominal 30 deg stance
    nominal = apply_overrides(base, ["gait.min_knee_deg=21.5"])
    assert nominal.robot_spec().nominal_knee_rad == pytest.approx(math.radians(30.0))
    fast = apply_overrides(base, ["gait.speed_kmh=3.0"])
    assert fast.gait_schedule.command.step_s == pytest.approx(0.36)
    assert fast.gait_schedule.step_length_m == pytest.approx(0.3)
    assert fast.robot_spec().nominal_knee_rad > base.robot_spec().nominal_knee_rad
    lower = apply_overrides(base, ["gait.speed_kmh=3.0", "gait.min_knee_deg=45"])
    assert lower.robot_spec().nominal_knee_rad > fast.robot_spec().nominal_knee_rad
    explicit = apply_overrides(base, ["gait.speed_kmh=1.0", "gait.step_s=0.6"])
    assert explicit.gait_schedule.command.step_s == 0.6
    with pytest.raises(ConfigError, match="min_knee_deg"):
        apply_overrides(base, ["gait.min_knee_deg=95"])


def test_crouched_spec_keeps_the_soles_flat_under_the_hips(robot):
    spec = robot.spec.with_knee_bend(math.radians(45.0))
    crouched = RobotModel(spec)
    q = crouched.nominal_configuration()
    data = crouched.model.createData()
    pin.framesForwardKinematics(crouched.model, data, q)
    for foot in crouched.feet:
        sole = data.oMf[foot.sole_center]
        assert np.allclose(sole.rotation, np.eye(3), atol=1e-9)
    for foot in crouched.spec.feet:  # in the crouched spec's own pose: ankles below hips
        hip, ankle = (data.oMi[crouched.model.getJointId(j)].translation
                      for j in (foot.pitch_joints[0], foot.pitch_joints[2]))
        assert abs(hip[0] - ankle[0]) < 1e-9
        assert hip[2] - ankle[2] == pytest.approx(
            -_ankle_from_hip(crouched, math.radians(45.0))[2], abs=1e-12)
    assert spec.nominal_knee_rad == pytest.approx(math.radians(45.0))
    assert robot.spec.nominal_knee_rad == pytest.approx(math.radians(30.0))  # unchanged
