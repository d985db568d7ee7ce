# SPDX-License-Identifier: Apache-2.0
"""The upper-body inclination (paper Sec. III) estimated from a noisy, biased IMU, against the
ground truth: the tilt filter on synthetic data of a known rotation, the closed loop in MuJoCo
with the simulator's IMU error model, and the scenario keys that set that model.

The IMU errors are those of a BMI088-class MEMS IMU (Bosch BST-BMI088-DS001, as quoted in
robotics configurations: gyro rate noise density 0.014 deg/s/sqrt(Hz), zero-rate offset
+-1 deg/s typical; accelerometer noise density 160-175 ug/sqrt(Hz), zero-g offset 20 mg
typical before calibration), sampled at the 1 kHz control rate.

The inclination error is the angle between the estimated and the true up direction seen from
the body (R^T e_z): what gravity makes observable; a heading error rotates the world-frame tilt
vector but is not an inclination error.
"""

import copy
import functools
import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from conftest import balance_loop
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from wbc.app.runner import run_scenario
from wbc.app.scenario import Scenario, apply_overrides, load_scenario
from wbc.control.estimator import (
    BaseEstimate,
    ImuTiltFilter,
    KinematicInertialEstimator,
    tilt_of,
)
from wbc.control.joint_pd import JointPdController
from wbc.errors import ConfigError
from wbc.sim import ImuNoise, Simulator
from wbc.sim.push import Push

G = 9.81
DT = 0.001  # IMU sample = control period (s)
GYRO_STD = math.radians(0.014) / math.sqrt(DT)  # 7.7e-3 rad/s per sample (density / sqrt(dt))
ACCEL_STD = 175e-6 * G / math.sqrt(DT)  # 0.054 m/s^2 per sample
# 0.57, -0.46, 0.29 deg/s: inside the +-1 deg/s typical zero-rate offset
GYRO_BIAS = np.array([0.010, -0.008, 0.005])
# about 1-2 mg: what a per-unit calibration leaves of the 20 mg typical offset. A horizontal
# accelerometer bias cannot be told from a tilt by any IMU-only filter: it sets a floor of
# |b_xy| / g = 1.4 mrad (0.08 deg) on the inclination error
ACCEL_BIAS = np.array([0.010, -0.010, 0.020])

TILT_AMPLITUDE_RAD = math.radians(5.0)
# the floor, with the z bias leaning into the horizontal by up to the 5 deg tilt
ACCEL_FLOOR_RAD = (np.linalg.norm(ACCEL_BIAS[:2]) + ACCEL_BIAS[2] * math.sin(TILT_AMPLITUDE_RAD)) / G
# noise on top of the floor: per axis sqrt((N_a / g)^2 / (2 tau) + N_g^2 tau / 2) = 0.2 mrad
# for tau = 1 s; the bounds leave 2.5 (rms) and 7 (peak) of that for the two axes together
RMS_BOUND_RAD = ACCEL_FLOOR_RAD + 0.5e-3
PEAK_BOUND_RAD = ACCEL_FLOOR_RAD + 1.5e-3


def _inclination_error_rad(rot_est: np.ndarray, rot_true: np.ndarray) -> np.ndarray:
    """Angle (rad) between the estimated and true up directions in the body frame, for (n, 3, 3)
    stacks (or single 3x3) of body-to-world rotations."""
    up_est, up_true = rot_est[..., 2, :], rot_true[..., 2, :]
    return np.arcsin(np.clip(np.linalg.norm(np.cross(up_est, up_true), axis=-1), 0.0, 1.0))


# -- the tilt filter on a known rotation history ------------------------------------------------


def _synthetic_run(filt: ImuTiltFilter, *, duration_s=30.0, with_rate_reference=False, seed=1):
    """Feed ``filt`` the IMU readings of a 5 deg roll and pitch sinusoid (0.25 and 0.15 Hz)
    with a slow turn (0.05 rad/s), about the IMU's own origin (no linear acceleration), with
    the noise and bias above. Returns time (s), inclination error (rad), bias estimate (rad/s)."""
    t = np.arange(0.0, duration_s + DT / 2, DT)
    rot = Rotation.from_euler("ZYX", np.c_[0.05 * t,
                                           TILT_AMPLITUDE_RAD * np.sin(2 * np.pi * 0.15 * t + 1.0),
                                           TILT_AMPLITUDE_RAD * np.sin(2 * np.pi * 0.25 * t)])
    rate = (rot[:-1].inv() * rot[1:]).as_rotvec() / DT  # body rate from sample k-1 to k
    mats = rot.as_matrix()
    rng = np.random.default_rng(seed)
    filt.reset(mats[0])
    err, bias = np.zeros(t.size), np.zeros((t.size, 3))
    for k in range(1, t.size):
        gyro = rate[k - 1] + GYRO_BIAS + GYRO_STD * rng.standard_normal(3)
        accel = mats[k].T @ np.array([0.0, 0.0, G]) + ACCEL_BIAS + ACCEL_STD * rng.standard_normal(3)
        filt.update(gyro, accel, DT, rate_reference=rate[k - 1] if with_rate_reference else None)
        err[k] = _inclination_error_rad(filt.rotation, mats[k])
        bias[k] = filt.gyro_bias_rad_s
    return t, err, bias


@pytest.mark.parametrize("matched, error_min_rad, error_max_rad",
                         [(True, 0.0, 1e-6), (False, 5e-3, 1.0)])
def test_a_specific_force_low_passed_as_the_imu_acceleration_leaves_no_tilt_bias(
        matched, error_min_rad, error_max_rad):
    """Walking-like IMU acceleration: a 15 ms impact (-4 m/s^2 forward, +5 m/s^2 up, outside
    the filter's 20 % gate) every 0.36 s, made up by a steady push between impacts; the IMU's
    own acceleration comes low-passed at 20 ms, as the estimator's does. Low-passing the
    accelerometer the same way, the two cancel exactly; unmatched, their difference (a
    high-pass of the acceleration) is gated unevenly and the tilt settles off (12 mrad here)."""
    filt = ImuTiltFilter(1.0, gyro_bias_gain_per_s2=0.0, calibration_s=0.0,
                         specific_force_time_constant_s=0.02 if matched else 0.0)
    filt.reset(np.eye(3))
    t = np.arange(0.0, 20.0, DT)
    impact = (t % 0.36) < 0.015
    acc = np.zeros((t.size, 3))
    acc[impact] = (-4.0, 0.0, 5.0)
    acc[~impact] = np.array([4.0, 0.0, -5.0]) * 0.015 / (0.36 - 0.015)
    acc_low_passed, tilt = np.zeros(3), np.zeros((t.size, 2))
    for k in range(t.size):
        acc_low_passed = acc_low_passed + DT / (DT + 0.02) * (acc[k] - acc_low_passed)
        filt.update(np.zeros(3), acc[k] + np.array([0.0, 0.0, G]), DT, acc_low_passed)
        tilt[k] = filt.tilt_rad
    settled = np.abs(tilt[t > 10.0]).max()
    assert error_min_rad <= settled <= error_max_rad


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x**2)))


def test_bias_estimation_tracks_a_sinusoidal_tilt_to_the_accelerometer_floor():
    """k_i = 0.25 / s^2 with tau = 1 s is critically damped: the bias error decays as
    (1 + t / 2 s) exp(-t / 2 s), below 0.1 % of the bias after 15 s, from when it is judged."""
    t, err, bias = _synthetic_run(ImuTiltFilter(1.0, gyro_bias_gain_per_s2=0.25, calibration_s=0.0))
    late = t >= 15.0
    assert _rms(err[late]) < RMS_BOUND_RAD
    assert err[late].max() < PEAK_BOUND_RAD
    # the bias about the two (nearly) horizontal axes converges to the true one; the yaw-rate
    # bias is barely observable with a 5 deg tilt and is not asserted
    np.testing.assert_allclose(bias[late, :2].mean(axis=0), GYRO_BIAS[:2], atol=0.5e-3)


def test_without_bias_estimation_the_tilt_stays_off_by_bias_times_tau():
    """The same data with k_i = 0: the plain complementary filter settles at |b_xy| tau
    (12.8 mrad = 0.73 deg), many times the bounds the bias estimation meets."""
    t, err, _ = _synthetic_run(ImuTiltFilter(1.0, gyro_bias_gain_per_s2=0.0, calibration_s=0.0))
    late = t >= 15.0
    assert _rms(err[late]) > 4 * RMS_BOUND_RAD
    assert np.mean(err[late]) == pytest.approx(np.linalg.norm(GYRO_BIAS[:2]) * 1.0, rel=0.1)


def test_power_on_calibration_removes_the_start_transient_and_finds_the_yaw_bias():
    """With the true rate as the calibration's reference (what the leg kinematics give a
    standing robot), the bias is known after 0.5 s on all three axes (the median of 450 noisy
    samples: about 0.45 mrad/s standard error), and the error stays within the bounds from
    t = 0."""
    filt = ImuTiltFilter(1.0, gyro_bias_gain_per_s2=0.25, calibration_s=0.5)
    t, err, bias = _synthetic_run(filt, duration_s=10.0, with_rate_reference=True)
    np.testing.assert_allclose(bias[t.searchsorted(0.5)], GYRO_BIAS, atol=1.5e-3)
    assert _rms(err) < RMS_BOUND_RAD
    assert err.max() < PEAK_BOUND_RAD
    # without the calibration, the same 10 s start with the transient of the integral term
    _, err_plain, _ = _synthetic_run(ImuTiltFilter(1.0, 0.25, calibration_s=0.0), duration_s=10.0)
    assert err_plain.max() > 3 * PEAK_BOUND_RAD


def test_pendulum_displacement_is_the_upper_body_lean_at_the_pendulum_height():
    """Sec. III: x_err = h theta is where a point at height h on the upper body's axis has
    moved horizontally, for any rotation (exactly, with the tilt_of convention)."""
    rng = np.random.default_rng(3)
    for rot in Rotation.random(20, random_state=rng).as_matrix():
        est = BaseEstimate(q=np.zeros(7), v=np.zeros(6), contact=np.ones(2, bool),
                           imu_rotation_world=rot, upper_body_tilt_rad=tilt_of(rot))
        np.testing.assert_allclose(est.pendulum_displacement_m(0.74), (rot @ [0, 0, 0.74])[:2],
                                   atol=1e-15)
    pitch_forward = Rotation.from_rotvec([0.0, 0.05, 0.0]).as_matrix()
    np.testing.assert_allclose(tilt_of(pitch_forward), [0.0, math.sin(0.05)], atol=1e-15)


# -- the simulator's IMU error model ------------------------------------------------------------


def _imu(sim):
    m = sim.measure()
    return m.gyro_rad_s, m.accel_m_s2


def test_imu_error_model_adds_the_bias_and_seeded_noise_of_the_given_size(spec, robot):
    q0 = robot.nominal_configuration()
    exact = Simulator(spec, robot.joint_names)
    exact.reset(q0)
    gyro0, accel0 = _imu(exact)
    for reading, name in ((gyro0, spec.gyro_sensor), (accel0, spec.accel_sensor)):
        adr = exact.model.sensor_adr[mujoco.mj_name2id(exact.model, mujoco.mjtObj.mjOBJ_SENSOR,
                                                       name)]
        np.testing.assert_array_equal(reading, exact.data.sensordata[adr : adr + 3])

    # bias only: exact reading + bias (the same state, so the same MuJoCo reading)
    biased = Simulator(spec, robot.joint_names,
                       imu_noise=ImuNoise(gyro_bias_rad_s=GYRO_BIAS, accel_bias_m_s2=ACCEL_BIAS))
    biased.reset(q0)
    gyro, accel = _imu(biased)
    np.testing.assert_allclose(gyro - gyro0, GYRO_BIAS, atol=1e-15)
    np.testing.assert_allclose(accel - accel0, ACCEL_BIAS, atol=1e-14)

    noise = ImuNoise(GYRO_STD, tuple(GYRO_BIAS), ACCEL_STD, tuple(ACCEL_BIAS), seed=11)
    noisy = Simulator(spec, robot.joint_names, imu_noise=noise)
    noisy.reset(q0)
    n = 4000
    samples = np.array([np.r_[_imu(noisy)] for _ in range(n)])  # a new draw per call
    std, mean = samples.std(axis=0), samples.mean(axis=0)
    # sample std of n normal draws: relative standard error 1 / sqrt(2 n) = 1.1 %
    np.testing.assert_allclose(std, np.r_[[GYRO_STD] * 3, [ACCEL_STD] * 3], rtol=0.05)
    assert np.all(np.abs(mean - np.r_[gyro0 + GYRO_BIAS, accel0 + ACCEL_BIAS])
                  < 4 * np.r_[[GYRO_STD] * 3, [ACCEL_STD] * 3] / math.sqrt(n))
    # seeded: a reset starts the same sequence again; another seed gives another one
    noisy.reset(q0)
    np.testing.assert_array_equal(np.r_[_imu(noisy)], samples[0])
    other = Simulator(spec, robot.joint_names, imu_noise=ImuNoise(GYRO_STD, seed=12))
    other.reset(q0)
    assert not np.allclose(_imu(other)[0], samples[0, :3])


def test_estimator_reports_the_upper_body_inclination_and_calibrates_the_gyro(spec, robot):
    """A joint-PD robot on a noisy, biased IMU, settling onto its feet during the 0.5 s
    power-on calibration (whose reference is the leg kinematics with the feet held still),
    then pushed at 0.6 s."""
    noise = ImuNoise(GYRO_STD, tuple(GYRO_BIAS), ACCEL_STD, tuple(ACCEL_BIAS), seed=5)
    sim = Simulator(spec, robot.joint_names, pushes=(Push(force_n=30.0, start_s=0.6),),
                    imu_noise=noise)
    q0 = robot.nominal_configuration()
    sim.reset(q0)
    pd = JointPdController(q0[7:], 3000.0, 60.0, sim.actuator_torque_limits())
    est = KinematicInertialEstimator(robot)
    est.reset(sim.measure(), q0)
    data = robot.model.createData()
    errors = []
    for _ in range(1500):
        meas = sim.measure()
        e = est.update(meas)
        pin.framesForwardKinematics(robot.model, data, e.q)
        rot_est = data.oMf[robot.upper_body_frame].rotation
        np.testing.assert_allclose(e.upper_body_tilt_rad, tilt_of(rot_est), atol=1e-12)
        pin.framesForwardKinematics(robot.model, data, sim.truth().q)
        errors.append(_inclination_error_rad(rot_est, data.oMf[robot.upper_body_frame].rotation))
        sim.step(pd.compute(meas).torque_nm)
    # the power-on calibration found the bias, yaw included (the median of 450 noisy samples,
    # less what the feet turn in the soft contact: well under 1 mrad/s)
    np.testing.assert_allclose(e.gyro_bias_rad_s, GYRO_BIAS, atol=1.0e-3)
    errors = np.array(errors)
    assert _rms(errors) < RMS_BOUND_RAD
    assert errors.max() < PEAK_BOUND_RAD + 1.0e-3  # the push: 20 ms lag of the acceleration


# -- closed loop in MuJoCo ----------------------------------------------------------------------

_IMU_DEFAULTS = {"imu_gyro_noise_rad_s": 0.0, "imu_gyro_bias_rad_s": [0.0, 0.0, 0.0],
                 "imu_accel_noise_m_s2": 0.0, "imu_accel_bias_m_s2": [0.0, 0.0, 0.0],
                 "imu_seed": 0}


def _with_imu_keys(name: str) -> Scenario:
    """The scenario with the IMU keys present (zero: exact sensors), so that overrides can set
    them (overrides only set keys a scenario has)."""
    tree = copy.deepcopy(load_scenario(name).tree)
    tree["sim"].update(copy.deepcopy(_IMU_DEFAULTS))
    return Scenario(tree)


_NOISY_PUSH = [
    "duration_s=3.5",
    f"sim.imu_gyro_noise_rad_s={GYRO_STD}",
    "sim.imu_gyro_bias_rad_s=" + ",".join(str(b) for b in GYRO_BIAS),
    f"sim.imu_accel_noise_m_s2={ACCEL_STD}",
    "sim.imu_accel_bias_m_s2=" + ",".join(str(b) for b in ACCEL_BIAS),
    "sim.imu_seed=7",
    # back below 0.5 deg (not the scenario's 0.2 deg) within 2 s: the controller holds the
    # estimated upper body and CoM, so the accelerometer floor of 0.08 deg leaves the true
    # upper body leaning by 0.2-0.35 deg (seen with accelerometer bias alone)
    "criteria.recover_below_deg=0.5",
]


def _upper_body_rotations(robot, qs: np.ndarray) -> np.ndarray:
    data = robot.model.createData()
    out = np.empty((len(qs), 3, 3))
    for i, q in enumerate(qs):
        pin.framesForwardKinematics(robot.model, data, q)
        out[i] = data.oMf[robot.upper_body_frame].rotation
    return out


def _closed_loop_errors(robot, log) -> np.ndarray:
    return _inclination_error_rad(_upper_body_rotations(robot, log["est_q"]),
                                  _upper_body_rotations(robot, log["q"]))


# the estimation error the push itself causes with exact sensors (the 20 ms low-pass of the
# IMU acceleration taken out of the accelerometer lags the push): 0.13-0.15 deg peak, 2.6 mrad
PUSH_TRANSIENT_RAD = 2.6e-3
CLOSED_LOOP_RMS_BOUND_RAD = ACCEL_FLOOR_RAD + 1.0e-3
CLOSED_LOOP_PEAK_BOUND_RAD = ACCEL_FLOOR_RAD + PUSH_TRANSIENT_RAD + 1.5e-3


def test_stand_push_on_a_noisy_biased_imu_recovers_and_tracks_the_inclination(robot):
    result = run_scenario(apply_overrides(_with_imu_keys("stand-push"), _NOISY_PUSH))
    s, log = result.summary, result.log
    assert s["params"]["sim.imu_gyro_bias_rad_s"] == list(GYRO_BIAS)
    # the readings the controller got carry the bias: the logged gyro less the true rate of
    # the IMU frame averages to it (standard error of the mean 0.13 mrad/s)
    data = robot.model.createData()
    true_rate = np.empty((len(log["q"]), 3))
    for i, (q, v) in enumerate(zip(log["q"], log["v"])):
        pin.forwardKinematics(robot.model, data, q, v)
        true_rate[i] = pin.getFrameVelocity(robot.model, data, robot.imu_frame, pin.LOCAL).angular
    np.testing.assert_allclose((log["gyro_rad_s"] - true_rate).mean(axis=0), GYRO_BIAS, atol=6e-4)
    assert result.passed, s["criteria"]
    assert not s["fell"] and s["steps"] == []
    # the push really tilted the robot (0.6-0.7 deg with the upper body returned as stiffly
    # as walking's, 3.4 deg with the soft 25 / 10)
    assert s["max_inclination_deg"] > 0.3

    err = _closed_loop_errors(robot, log)
    assert _rms(err) < CLOSED_LOOP_RMS_BOUND_RAD
    assert err.max() < CLOSED_LOOP_PEAK_BOUND_RAD
    # Sec. III's pendulum displacement error x_err = h theta (h: the CoM height, 0.74 m)
    h = float(robot.com_world(robot.nominal_configuration())[2])
    assert h * err.max() < 5e-3


def test_without_bias_estimation_the_same_push_is_not_recovered(robot, monkeypatch):
    """The same run with the plain complementary filter (no calibration, k_i = 0): the tilt
    estimate is off by about |b_xy| tau = 0.73 deg, and the controller leans the robot by
    more than that."""
    plain = functools.partial(KinematicInertialEstimator, gyro_bias_gain_per_s2=0.0,
                              gyro_calibration_s=0.0)
    monkeypatch.setattr("wbc.control.controller.KinematicInertialEstimator", plain)
    result = run_scenario(apply_overrides(_with_imu_keys("stand-push"), _NOISY_PUSH))
    assert not result.summary["criteria"]["recover_within_s"]["passed"]
    err = _closed_loop_errors(robot, result.log)
    assert _rms(err) > 3 * CLOSED_LOOP_RMS_BOUND_RAD


# -- bad settings ---------------------------------------------------------------------------------


@pytest.mark.parametrize("assignment", [
    "sim.imu_gyro_bias_rad_s=0.01,0.0",
    "sim.imu_accel_bias_m_s2=0.01,abc,0",
    "sim.imu_accel_noise_m_s2=-0.1",
    "sim.imu_gyro_noise_rad_s=nan",
    "sim.imu_seed=-3",
])
def test_bad_imu_overrides_raise_config_error_naming_key_and_value(assignment):
    """Through ``--set``: caught when the override is parsed (wrong length, not a number) or
    when the run builds the simulator (out of range); either way before anything runs."""
    key, _, value = assignment.partition("=")
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")) as info:
        run_scenario(apply_overrides(_with_imu_keys("stand-push"), ["duration_s=0.01", assignment]))
    assert (value.split(",")[1] if "abc" in value else value) in str(info.value)


def test_bad_imu_settings_in_the_scenario_table_raise_config_error():
    tree = copy.deepcopy(load_scenario("stand-push").tree)
    tree["duration_s"] = 0.01
    for key, value, message in [
        ("imu_gyro_bias_rad_s", [0.01, 0.0, 0.0, 0.0], r"sim\.imu_gyro_bias_rad_s"),
        ("imu_gyro_noise_rad_s", -1e-3, r"sim\.imu_gyro_noise_rad_s=-0\.001"),
        ("imu_gyro_nosie_rad_s", 1e-3, r"sim\.imu_gyro_nosie_rad_s.*sim\.imu_gyro_noise_rad_s"),
        ("imu_seed", 1.5, r"sim\.imu_seed=1\.5"),
        ("imu_accel_bias_m_s2", "0.01,0,0", r"sim\.imu_accel_bias_m_s2='0\.01,0,0'"),
    ]:
        bad = copy.deepcopy(tree)
        bad["sim"][key] = value
        with pytest.raises(ConfigError, match=message):
            run_scenario(Scenario(bad))
    with pytest.raises(ConfigError, match="accel_noise_m_s2"):
        ImuNoise(accel_noise_m_s2=-0.5)
    with pytest.raises(ConfigError, match="gyro_bias_rad_s"):
        ImuNoise(gyro_bias_rad_s=(0.01, 0.0))
    with pytest.raises(ConfigError, match="gyro_noise_rad_s=True"):  # not a number here
        ImuNoise(gyro_noise_rad_s=True)
    with pytest.raises(ConfigError, match="accel_bias_m_s2='0.1,0,0'"):
        ImuNoise(accel_bias_m_s2="0.1,0,0")


def test_with_exact_sensors_the_power_on_calibration_finds_no_bias(spec, robot):
    """The robot settling on its soles in the first ticks rotates it in a way the leg
    kinematics do not see; the calibration must not take that for a gyro bias."""
    _, ctrl = balance_loop(spec, robot, ticks=700)  # past the 0.5 s calibration
    assert not ctrl.estimator.tilt_filter.calibrating
    assert np.abs(ctrl.estimator.tilt_filter.gyro_bias_rad_s).max() < 5e-5  # rad/s


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False)] * 3), min_size=1,
                max_size=60))
def test_running_median_is_numpys_median(samples):
    from wbc.control.estimator import RunningMedian

    median = RunningMedian(3)
    for i, sample in enumerate(samples):
        median.add(sample)
        np.testing.assert_allclose(median.median(), np.median(samples[: i + 1], axis=0),
                                   rtol=0, atol=1e-15)
    assert median.count == len(samples)


def test_quaternion_of_a_rotation_matches_pinocchio():
    from wbc.control.small_math import quat_wxyz_of_matrix

    rng = np.random.default_rng(4)
    for _ in range(200):
        rotation = pin.exp3(rng.normal(size=3) * rng.uniform(0.0, 3.1))
        x, y, z, w = pin.Quaternion(rotation).coeffs()
        ours = np.array(quat_wxyz_of_matrix(rotation))
        ours *= np.sign(ours @ [w, x, y, z])  # q and -q are the same rotation
        np.testing.assert_allclose(ours, [w, x, y, z], atol=1e-12)
