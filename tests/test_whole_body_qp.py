# SPDX-License-Identifier: Apache-2.0
"""The assembled whole-body QP: dynamics consistency, constraint satisfaction at random states,
agreement between solvers on recorded ticks, and a closed-form case end to end."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gait.step_plan import MoveCommand
from wbc.control.controller import BalanceController, BalanceParams
from wbc.control.qp.formulation import (
    QpWeights,
    TickQuantities,
    build_whole_body_qp,
    recover_torques,
)
from wbc.control.qp.solvers import available_solvers, make_solver
from wbc.sim import Simulator
from wbc.sim.push import Push

SOLVERS = available_solvers()


@pytest.fixture(scope="module")
def recorded(spec, robot):
    """Ticks of a standing run with a push, then of single supports while walking in place:
    (q, v, quantities, problem, layout)."""
    sim = Simulator(spec, robot.joint_names,
                    pushes=(Push(force_n=60.0, start_s=0.05, duration_s=0.1),))
    sim.reset(robot.nominal_configuration())
    ctrl = BalanceController(robot, BalanceParams(), None, sim.control_period_s)
    ctrl.reset(sim.measure())
    ticks = []
    for i in range(250):
        cmd = ctrl.compute(sim.measure())
        if i % 25 == 0:
            t = ctrl.last_quantities.copy()
            problem, layout = build_whole_body_qp(t, ctrl.weights)
            ticks.append((ctrl.log_row()["est_q"].copy(), ctrl.log_row()["est_v"].copy(), t,
                          problem, layout))
        sim.step(cmd.torque_nm)
    # and ticks of single support while walking in place: one foot's forces fixed at zero
    sim = Simulator(spec, robot.joint_names)
    sim.reset(robot.nominal_configuration())
    ctrl = BalanceController(robot, BalanceParams(), None, sim.control_period_s)
    ctrl.reset(sim.measure())
    ctrl.start_walking(MoveCommand(step_s=0.5, double_support_s=0.1))
    for i in range(1100):
        cmd = ctrl.compute(sim.measure())
        if i >= 850 and i % 50 == 0:
            t = ctrl.last_quantities.copy()
            assert not t.contact_active.all()
            problem, layout = build_whole_body_qp(t, ctrl.weights)
            ticks.append((ctrl.log_row()["est_q"].copy(), ctrl.log_row()["est_v"].copy(), t,
                          problem, layout))
        sim.step(cmd.torque_nm)
    return ticks


def test_recovered_torques_reproduce_rnea(robot, recorded):
    model, data = robot.model, robot.model.createData()
    solver = make_solver("proxqp")
    for q, v, t, problem, layout in recorded:
        x = solver.solve(problem).x
        tau = recover_torques(t, layout, x)
        qdd, f = x[layout.qdd], x[layout.f]
        rnea = pin.rnea(model, data, q, v, qdd).copy()
        rnea[6:] += np.asarray(model.damping)[6:] * v[6:]
        generalized_contact = t.contact_jacobian.T @ f
        expected = rnea - generalized_contact
        np.testing.assert_allclose(tau, expected[6:], atol=1e-8 * max(1.0, np.abs(expected).max()))
        # and the floating base is unactuated
        assert np.abs(expected[:6]).max() < 1e-6 * max(1.0, np.abs(rnea).max())


@pytest.mark.parametrize("solver", SOLVERS)
def test_every_solver_returns_the_same_solution(recorded, solver):
    reference = make_solver("daqp" if "daqp" in SOLVERS else "proxqp")
    other = make_solver(solver)
    for _, _, _, problem, _ in recorded:
        x_ref = reference.solve(problem).x
        result = other.solve(problem)
        assert result.ok, result.status
        np.testing.assert_allclose(result.x, x_ref, atol=1e-5 * max(1.0, np.abs(x_ref).max()))


@pytest.mark.parametrize("solver", SOLVERS)
def test_solutions_satisfy_friction_unilateral_polygon_and_torque_bounds(recorded, solver):
    s = make_solver(solver)
    for _, _, t, problem, layout in recorded:
        x = s.solve(problem).x
        f = x[layout.f].reshape(-1, 3)
        assert np.all(f[t.contact_active, 2] >= t.f_min_n - 1e-6)
        np.testing.assert_allclose(f[~t.contact_active], 0.0, atol=1e-8)  # a foot in the air
        assert np.all(np.abs(f[:, :2]) <= t.mu * f[:, 2:3] + 1e-6)
        tau = recover_torques(t, layout, x)
        assert np.all(np.abs(tau) <= t.torque_max + 1e-6)
        # the ZMP-convention moment of the forces is M_cmpl (plus the feedback correction)
        cop_rows = (t.contact_points[:, :2] - t.zmp_des[:2]).T
        np.testing.assert_allclose(cop_rows @ f[:, 2], x[layout.m_cmpl] + t.cmpl_feedback,
                                   atol=1e-6)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000), scale=st.floats(0.0, 1.0))
def test_qp_at_random_states_respects_its_bounds(robot, recorded, seed, scale):
    """Perturb a recorded tick's numbers (targets, bounds, M_stab) at random; any solution of
    the resulting QP still meets friction, unilateral, polygon and torque bounds."""
    rng = np.random.default_rng(seed)
    _, _, t, _, _ = recorded[len(recorded) // 2]
    t = dataclasses.replace(
        t,
        m_stab=t.m_stab + scale * rng.normal(size=2) * 80.0,
        foot_acc_des=t.foot_acc_des + scale * rng.normal(size=t.foot_acc_des.size),
        upper_body_acc_des=scale * rng.normal(size=3) * 5.0,
        posture_acc_des=scale * rng.normal(size=t.posture_acc_des.size) * 5.0,
        mu=float(rng.uniform(0.3, 1.0)),
        f_min_n=float(rng.uniform(0.0, 10.0)),
    )
    problem, layout = build_whole_body_qp(t, QpWeights())
    result = make_solver("proxqp").solve(problem)
    assert result.ok, result.status
    x = result.x
    f = x[layout.f].reshape(-1, 3)
    assert np.all(f[:, 2] >= t.f_min_n - 1e-6)
    assert np.all(np.abs(f[:, :2]) <= t.mu * f[:, 2:3] + 1e-6)
    tau = recover_torques(t, layout, x)
    assert np.all(np.abs(tau) <= t.torque_max + 1e-6)
    cop = t.contact_points[:, :2].T @ f[:, 2] / f[:, 2].sum()
    assert np.all(cop >= t.contact_points[:, :2].min(axis=0) - 1e-9)
    assert np.all(cop <= t.contact_points[:, :2].max(axis=0) + 1e-9)


def _rigid_box_tick(m_stab, zmp_des, feedback=(0.0, 0.0)):
    """A floating rigid box (no joints) on four corners, its state and Jacobians by hand."""
    mass, inertia, height = 10.0, np.diag([0.2, 0.3, 0.4]), 0.5
    com = np.array([0.0, 0.0, height])
    corners = np.array([[0.1, 0.05, 0], [0.1, -0.05, 0], [-0.1, 0.05, 0], [-0.1, -0.05, 0.0]])
    jc = np.zeros((12, 6))
    for i, p in enumerate(corners):
        r = p - com
        jc[3 * i : 3 * i + 3, :3] = np.eye(3)
        jc[3 * i : 3 * i + 3, 3:] = -np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    mass_matrix = np.zeros((6, 6))
    mass_matrix[:3, :3] = mass * np.eye(3)
    mass_matrix[3:, 3:] = inertia
    bias = np.array([0, 0, mass * 9.81, 0, 0, 0])
    t = TickQuantities(
        mass_matrix=mass_matrix, bias=bias, contact_points=corners, contact_jacobian=jc,
        foot_jacobian=np.eye(6), foot_drift=np.zeros(6), foot_acc_des=np.zeros(6),
        foot_corner_slices=[slice(0, 4)], foot_centers=np.array([[0.0, 0.0, 0.0]]),
        contact_active=np.ones(4, bool),
        centroidal_map=mass_matrix.copy(), centroidal_drift=np.zeros(6),
        upper_body_jacobian=np.c_[np.zeros((3, 3)), np.eye(3)], upper_body_drift=np.zeros(3),
        upper_body_acc_des=np.zeros(3), posture_acc_des=np.zeros(0),
        joint_acc_lower=np.zeros(0), joint_acc_upper=np.zeros(0), torque_max=np.zeros(0),
        zmp_des=np.asarray(zmp_des, float), m_stab=np.asarray(m_stab, float),
        m_pend_ref=np.zeros(2), m_wheel_ref=np.zeros(2), m_pend_limit=np.full(2, 1e3),
        m_wheel_lower=np.full(2, -1e3), m_wheel_upper=np.full(2, 1e3),
        flywheel_map=mass_matrix[3:].copy(), flywheel_drift=np.zeros(3),
        cmpl_feedback=np.asarray(feedback, float), com_height_force_des=0.0,
        yaw_momentum_rate_des=0.0, mu=0.7, f_min_n=0.0, yaw_gamma_m=0.05)
    return t, mass, corners, com


@pytest.mark.parametrize("solver", SOLVERS)
def test_closed_form_rigid_box(solver):
    """A box at rest: the forces are fixed by statics (CoP under the CoM, min-norm spread),
    so M_cmpl = m g (c - z) - delta exactly, the flywheel part is zero, and the pendulum part
    is the weighted remainder W_s (M_stab - M_cmpl) / (W_s + w_p)."""
    w = QpWeights()
    m_stab, zmp, delta = np.array([3.0, -2.0]), np.array([0.02, -0.01]), np.array([0.5, 0.2])
    t, mass, corners, com = _rigid_box_tick(m_stab, zmp, delta)
    problem, layout = build_whole_body_qp(t, w, hard_contacts=True)
    x = make_solver(solver).solve(problem).x
    weight = mass * 9.81
    m_cmpl = weight * (com[:2] - zmp) - delta
    np.testing.assert_allclose(x[layout.m_cmpl], m_cmpl, atol=1e-5)
    np.testing.assert_allclose(x[layout.m_wheel], 0.0, atol=1e-5)
    np.testing.assert_allclose(x[layout.m_pend], w.split * (m_stab - m_cmpl) / (w.split + w.pend_ref),
                               atol=1e-5)
    # min-norm vertical forces with the CoP under the CoM: f = P^T (P P^T)^-1 [W, W cx, W cy]
    p = np.vstack([np.ones(4), corners[:, 0], corners[:, 1]])
    fz = p.T @ np.linalg.solve(p @ p.T, weight * np.array([1.0, com[0], com[1]]))
    f = x[layout.f].reshape(-1, 3)
    np.testing.assert_allclose(f[:, 2], fz, atol=1e-4)
    np.testing.assert_allclose(f[:, :2], 0.0, atol=1e-4)
    np.testing.assert_allclose(x[layout.qdd], 0.0, atol=1e-6)


@pytest.mark.parametrize("solver", SOLVERS)
def test_a_ground_reaction_moment_limit_bounds_m_cmpl(solver):
    """The paper's Fig. 14 limit: with M_cmpl bounded tighter than statics needs, the QP puts
    M_cmpl on the bound (the box then accelerates) and the dynamics still hold."""
    m_stab, zmp, delta = np.array([3.0, -2.0]), np.array([0.02, -0.01]), np.array([0.5, 0.2])
    t, mass, _corners, com = _rigid_box_tick(m_stab, zmp, delta)
    free = mass * 9.81 * (com[:2] - zmp) - delta            # (-2.46, 0.78) Nm unbounded
    t = dataclasses.replace(t, m_cmpl_lower=np.array([-1.0, -1.0]),
                            m_cmpl_upper=np.array([1.0, 1.0]))
    # the box is its own stance foot: a soft contact task lets it accelerate
    problem, layout = build_whole_body_qp(t, QpWeights(), hard_contacts=False)
    x = make_solver(solver).solve(problem).x
    assert free[0] < -1.0
    assert x[layout.m_cmpl][0] == pytest.approx(-1.0, abs=1e-4)  # on its bound
    assert abs(x[layout.m_cmpl][1]) <= 1.0 + 1e-6
    np.testing.assert_allclose(problem.A @ x, problem.b, atol=1e-6)
    assert abs(x[layout.qdd][4]) > 1e-3  # the box pitches: the moment is not made by the ground


def test_a_reused_assembler_follows_a_new_friction_coefficient(recorded):
    """The controller keeps one WholeBodyQp; its friction rows must follow TickQuantities.mu."""
    from wbc.control.qp.formulation import WholeBodyQp

    _, _, t, _, _ = recorded[len(recorded) // 2]
    qp = WholeBodyQp(t.mass_matrix.shape[0], t.contact_points.shape[0],
                     len(t.foot_corner_slices), 0.9, QpWeights())
    qp.build(t)
    low = dataclasses.replace(t, mu=0.05, m_stab=t.m_stab + np.array([60.0, 0.0]))
    x = make_solver("daqp" if "daqp" in SOLVERS else "proxqp").solve(qp.build(low)).x
    f = x[qp.layout.f].reshape(-1, 3)
    assert np.all(np.abs(f[:, :2]) <= 0.05 * f[:, 2:3] + 1e-6)


def test_flywheel_without_a_swinging_leg_is_exact(robot):
    """The angular momentum of the body less one leg, about the whole CoM: its map against
    a per-body sum, its drift against a finite difference along the motion."""
    controller = BalanceController(robot, BalanceParams(), None, 0.001)
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(3)
    q = robot.nominal_configuration()
    v = rng.normal(size=model.nv) * 0.5
    leg = set(controller._leg_joints(model, robot.feet[0].ankle))

    def rest_momentum(q_):
        pin.forwardKinematics(model, data, q_, v)
        com = pin.centerOfMass(model, data, q_, v).copy()
        total = np.zeros(3)
        for joint in range(1, model.njoints):
            if joint not in leg:
                h = data.oMi[joint].act(model.inertias[joint] * data.v[joint])
                total += h.angular - np.cross(com, h.linear)
        return total

    ag = pin.ccrba(model, data, q, v).copy()
    com, com_vel = data.com[0].copy(), data.hg.linear / robot.mass_kg
    pin.computeCentroidalMomentumTimeVariation(model, data, q, v, np.zeros(model.nv))
    fly_map, fly_drift = controller._flywheel_without_legs(
        q, v, ag[3:6], data.dhg.angular.copy(), com, com_vel, [0])
    np.testing.assert_allclose(fly_map @ v, rest_momentum(q), atol=1e-10)
    h = 1e-6
    rate = (rest_momentum(pin.integrate(model, q, v * h)) - rest_momentum(q)) / h
    np.testing.assert_allclose(fly_drift, rate, atol=1e-4)
