# SPDX-License-Identifier: Apache-2.0
"""Short closed-loop runs of the balance controller on the full humanoid in MuJoCo, and its
fault handling."""

import copy

import numpy as np
import pytest
from conftest import balance_loop

from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.control.estimator import KinematicInertialEstimator
from wbc.control.joint_pd import JointPdController
from wbc.errors import ConfigError
from wbc.control.qp.solvers import QpResult
from wbc.sim import Simulator
from wbc.sim.push import Push


def _run(name, *overrides, solver=None):
    return run_scenario(apply_overrides(load_scenario(name), list(overrides)), solver=solver)


def test_stand_short():
    result = _run("stand", "duration_s=3.0")
    assert result.passed, result.summary["criteria"]
    assert result.summary["com_drift_m"] < 0.005
    assert result.summary["qp_failures"] == 0


@pytest.mark.parametrize("direction_deg", [0.0, 90.0])
def test_stand_push_recovers_without_a_step(direction_deg):
    result = _run("stand-push", "duration_s=3.2", f"push.direction_deg={direction_deg}")
    s = result.summary
    assert result.passed, s["criteria"]
    assert s["steps"] == []
    assert s["criteria"]["recover_within_s"]["value"] < 2.0
    # the push really disturbed the robot (the upper body, returned to upright as stiffly as
    # walking's, peaks at 0.5-0.7 deg), and the ground reaction did the work
    assert s["max_inclination_deg"] > 0.3
    axis = 0 if direction_deg == 0.0 else 1
    assert s["split"]["peak_m_cmpl_nm"][axis] > 10.0


def test_the_upper_bodys_pitch_return_has_gains_of_its_own():
    """stand-push sets the forward and backward return (``wheel_pitch_kp``, ``wheel_pitch_kd``)
    to 400 / 40 and the sideways one (``wheel_kp``, ``wheel_kd``) to 100 / 20: a push from
    behind tilts the upper body 5 times less than with the pitch at 25 / 10, while a side push
    does not see the pitch gains at all and does see the roll ones."""
    def peak(*overrides):
        result = _run("stand-push", "duration_s=3.2", *overrides)
        assert result.passed, result.summary["criteria"]
        return result.summary["max_inclination_deg"]

    soft_pitch = ("stabilizer.wheel_pitch_kp=25", "stabilizer.wheel_pitch_kd=10")
    assert peak() < 0.3 * peak(*soft_pitch)  # 0.68 against 3.48 deg
    side = "push.direction_deg=90"
    assert peak(side) == pytest.approx(peak(side, *soft_pitch), abs=1e-3)
    assert peak(side, "stabilizer.wheel_kp=25", "stabilizer.wheel_kd=10") > (
        1.5 * peak(side))  # 2.60 against 1.17 deg
    with pytest.raises(ConfigError, match="wheel_pitch_kp"):
        _run("stand-push", "stabilizer.wheel_pitch_kp=stiff")


def test_saturating_push_clips_m_cmpl_and_uses_pendulum_and_flywheel():
    result = _run("stand-push-saturate", "duration_s=3.5")
    s, log = result.summary, result.log
    assert result.passed, s["criteria"]
    assert s["split"]["peak_cmpl_saturation"] >= 0.95
    # the ground reaction's centre of pressure goes to the polygon's edge and not beyond
    # (the contact wrench cones), whatever M_cmpl's share of the planned bound
    assert 0.9 < s["split"]["peak_cop_edge_fraction"] <= 1.0
    fz = log["contact_force_world"][:, :, 2].sum(axis=1)
    inside = (log["cop_cmd"] >= log["support_box"][:, 0] - 1e-9) & (
        log["cop_cmd"] <= log["support_box"][:, 1] + 1e-9)
    assert np.all(inside[fz > 20.0])
    # while M_cmpl sits at the polygon's bound (the centre of pressure at the sole's edge: a
    # contact row active), it stays clipped there and the remainder of M_stab is carried by
    # the pendulum and flywheel parts
    at_bound = (log["m_cmpl"][:, 0] >= 0.95 * log["cmpl_upper"][:, 0]) & (log["active_contact"] > 0)
    assert at_bound.sum() > 50
    weight = 49.9 * 9.81
    edge = 0.13 - log["zmp_des"][at_bound, 0]  # toe edge ahead of the desired ZMP
    assert np.all(log["m_cmpl"][at_bound, 0] <= weight * edge * 1.05)
    split = log["m_cmpl"] + log["m_pend"] + log["m_wheel"]
    np.testing.assert_allclose(split[at_bound], log["m_stab"][at_bound], atol=1.0)
    # Eq. 2: the model ZMP moment M_stab - M_cmpl is what the QP's pendulum and flywheel
    # variables realize (solution entries of their own, not the logged difference), up to
    # the residual of the split, a weighted task (0.15 Nm at most of 59 Nm measured)
    solved = log["qp_failed"] == 0
    peak = np.abs(log["m_stab"]).max()
    np.testing.assert_allclose((log["m_pend"] + log["m_wheel"])[solved],
                               (log["m_stab"] - log["m_cmpl"])[solved], atol=0.01 * peak)


def test_bush_compensation_restores_the_posture_on_compliant_soles():
    """Sec. V, last paragraph: on rubber bushes the deformation computed from the desired
    wrench is compensated; without it the robot settles tilted after the push."""
    on = _run("stand-push-bush", "duration_s=3.5")
    off = _run("stand-push-bush", "duration_s=3.5", "contact.bush_compensation=false")
    assert on.passed, on.summary["criteria"]
    assert not off.summary["fell"]
    assert off.summary["final_inclination_deg"] > 2 * on.summary["final_inclination_deg"]
    assert max(on.summary["split"]["cmpl_tracking_rms_nm"]) < 1.0


def _tracking_rms_after(log, t0_s):
    late = log["time_s"] >= t0_s
    return float(np.sqrt(np.mean((log["m_act"][late] - log["m_cmpl"][late]) ** 2)))


def test_force_sensor_feedback_reduces_the_moment_tracking_error():
    """Sec. V: the damping feedback from the six-axis sensors makes M_act follow M_cmpl
    through the push and after it (the bushes' first loading at the start is the same
    either way, so the error is taken from the push on)."""
    with_fb = _run("stand-push-bush", "duration_s=3.0")
    without = _run("stand-push-bush", "duration_s=3.0", "stabilizer.cmpl_feedback_gain=0")
    push_s = with_fb.summary["params"]["push.start_s"]
    assert _tracking_rms_after(with_fb.log, push_s) < 0.9 * _tracking_rms_after(without.log, push_s)


def test_daqp_gives_the_same_push_response():
    a = _run("stand-push", "duration_s=2.0").summary
    b = _run("stand-push", "duration_s=2.0", solver="daqp").summary
    assert b["max_inclination_deg"] == pytest.approx(a["max_inclination_deg"], rel=1e-3)


def test_ground_reaction_only_does_not_recover_where_model_zmp_does():
    """Fig. 14's setting (``push-slow-steps``: 40 N while walking with 810 ms steps, the feet's
    moment limited to 20 mm): with model ZMP control the robot recovers; with ground reaction
    force control alone it falls. (Standing, this robot's ground reaction alone takes as much
    as model ZMP control: README, stand-push-saturate.)"""
    full = _run("push-slow-steps", "duration_s=7.8")
    grf = _run("push-slow-steps", "duration_s=7.8", "stabilizer.model_zmp=false")
    assert not full.summary["fell"] and full.passed, full.summary["criteria"]
    assert grf.summary["fell"]
    assert not grf.passed
    assert not grf.summary["criteria"]["recover_within_s"]["passed"]
    assert grf.summary["final_inclination_deg"] > 3 * full.summary["final_inclination_deg"]


def test_nan_sensor_is_counted_and_never_reaches_the_torque(spec, robot):
    sim, ctrl = balance_loop(spec, robot)
    meas = copy.deepcopy(sim.measure())
    meas.gyro_rad_s[1] = np.nan
    meas.joint_pos_rad[3] = np.inf
    tau = ctrl.compute(meas).torque_nm
    assert np.all(np.isfinite(tau))
    assert ctrl.sensor_faults == 1
    assert ctrl.report.sensor_faults == 1
    # the previous readings stood in: the QP solved (the torques are not the fallback's)
    assert not ctrl.report.qp_failed and ctrl.qp_failures == 0


def test_a_nan_timestamp_is_counted_and_the_controller_goes_on(spec, robot):
    """A non-finite time would make the estimator's dt NaN and poison its filters for good:
    it is replaced by the previous time plus the period, and the next ticks solve."""
    sim, ctrl = balance_loop(spec, robot)
    ctrl.compute(sim.measure())
    sim.step(ctrl.fallback.good_torque)
    meas = copy.deepcopy(sim.measure())
    meas.time_s = float("nan")
    assert np.all(np.isfinite(ctrl.compute(meas).torque_nm))
    assert ctrl.sensor_faults == 1
    for _ in range(30):
        sim.step(ctrl.compute(sim.measure()).torque_nm)
    assert ctrl.qp_failures == 0
    assert np.all(np.isfinite(ctrl.estimator.tilt_filter.rotation))


class _FailingSolver:
    name = "failing"

    def solve(self, problem):
        return QpResult(None, False, "injected failure", 0.0)


def test_solver_failure_falls_back_safely(spec, robot):
    sim, ctrl = balance_loop(spec, robot)
    good = ctrl.compute(sim.measure()).torque_nm
    ctrl.solver = _FailingSolver()
    for i in range(ctrl.p.supervisors.fallback_hold_ticks + 5):
        tau = ctrl.compute(sim.measure()).torque_nm
        assert np.all(np.isfinite(tau))
        assert np.all(np.abs(tau) <= ctrl.torque_max + 1e-9)
        if i == 0:
            np.testing.assert_allclose(tau, good)  # the last good torques first
    assert ctrl.qp_failures == ctrl.p.supervisors.fallback_hold_ticks + 5
    assert ctrl.report.qp_failed


def test_estimator_tracks_ground_truth_under_a_push(spec, robot):
    sim = Simulator(spec, robot.joint_names, pushes=(Push(force_n=30.0, start_s=0.3),))
    q0 = robot.nominal_configuration()
    sim.reset(q0)
    pd = JointPdController(q0[7:], 3000.0, 60.0, sim.actuator_torque_limits())
    est = KinematicInertialEstimator(robot)
    est.reset(sim.measure(), q0)
    worst = np.zeros(3)
    for _ in range(1000):
        meas = sim.measure()
        e, truth = est.update(meas), sim.truth()
        quat_err = 2 * np.linalg.norm(e.q[3:6] * np.sign(e.q[6]) - truth.q[3:6] * np.sign(truth.q[6]))
        worst = np.maximum(worst, [np.linalg.norm(e.q[:3] - truth.q[:3]),
                                   np.linalg.norm(e.v[:6] - truth.v[:6]), quat_err])
        sim.step(pd.compute(meas).torque_nm)
    assert worst[0] < 0.01   # base position, m
    assert worst[1] < 0.05   # base twist, m/s and rad/s
    assert worst[2] < 0.01   # orientation, rad
