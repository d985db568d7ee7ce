# SPDX-License-Identifier: Apache-2.0
"""The assembled whole-body QP: dynamics consistency, constraint satisfaction at random states,
agreement between solvers on recorded ticks, and a closed-form case end to end."""

import contextlib
import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from conftest import balance_loop
from hypothesis import given, settings
from hypothesis import strategies as st

from gait.step_plan import MoveCommand
from wbc.control.controller import BalanceController
from wbc.control.dynamics import RobotDynamics
from wbc.control.qp.formulation import QpWeights, WholeBodyQp, recover_torques
from wbc.control.qp.solvers import available_solvers, make_solver
from wbc.control.stabilizer import WHEEL_FROM_LDOT
from wbc.sim.push import Push

SOLVERS = available_solvers()


@dataclasses.dataclass
class Tick:
    """A recorded tick: the state, the QP and the numbers its constraints were built from."""

    q: np.ndarray
    v: np.ndarray
    problem: object
    layout: object
    mass_matrix: np.ndarray
    bias: np.ndarray
    contact_jacobian: np.ndarray
    contact_points: np.ndarray
    contact_active: np.ndarray
    zmp_des: np.ndarray
    cmpl_feedback: np.ndarray
    torque_max: np.ndarray
    mu: float
    f_min_n: float


def _snapshot(ctrl: BalanceController) -> Tick:
    dyn = ctrl.dynamics
    return Tick(ctrl.report.est_q.copy(), ctrl.report.est_v.copy(), ctrl.last_problem.copy(),
                ctrl.qp.layout, dyn.mass_matrix.copy(), dyn.bias.copy(),
                dyn.corner_jacobian.copy(), dyn.corner_points.copy(),
                ctrl.qp.bounds["unilateral"].ub[2::3] > 0.0, ctrl.zmp_des.copy(),
                ctrl.report.cmpl_feedback.copy(), ctrl.torque_max.copy(), ctrl.p.mu,
                ctrl.p.f_min_n)


@pytest.fixture(scope="module")
def recorded(spec, robot):
    """Ticks of a standing run with a push, then of single supports while walking in place."""
    sim, ctrl = balance_loop(spec, robot, (Push(force_n=60.0, start_s=0.05, duration_s=0.1),))
    ticks = []
    for i in range(250):
        cmd = ctrl.compute(sim.measure())
        if i % 25 == 0:
            ticks.append(_snapshot(ctrl))
        sim.step(cmd.torque_nm)
    # and ticks of single support while walking in place: one foot's forces fixed at zero
    sim, ctrl = balance_loop(spec, robot)
    ctrl.start_walking(MoveCommand(step_s=0.5, double_support_s=0.1))
    for i in range(1100):
        cmd = ctrl.compute(sim.measure())
        if i >= 850 and i % 50 == 0:
            tick = _snapshot(ctrl)
            assert not tick.contact_active.all()
            ticks.append(tick)
        sim.step(cmd.torque_nm)
    return ticks


@pytest.fixture(scope="module")
def paused(spec, robot):
    """A controller stopped after a tick of a pushed stand, its QP objects as it left them."""
    _, ctrl = balance_loop(spec, robot, (Push(force_n=60.0, start_s=0.05, duration_s=0.1),), 120)
    return ctrl


@contextlib.contextmanager
def restored(qp: WholeBodyQp):
    """The QP as it is; what the caller writes into it is undone afterwards."""
    arrays = [qp.A, qp.b, qp.C, qp.l, qp.u, qp.Q, qp.r, qp.lb, qp.ub]
    saved = [a.copy() for a in arrays]
    mu = qp.inequalities["friction"].mu
    try:
        yield qp
    finally:
        for a, s in zip(arrays, saved):
            np.copyto(a, s)
        qp.inequalities["friction"].mu = mu


def _torques(t: Tick, x: np.ndarray) -> np.ndarray:
    return recover_torques(t.mass_matrix, t.bias, t.contact_jacobian, t.layout, x)


def test_recovered_torques_reproduce_rnea(robot, recorded):
    model, data = robot.model, robot.model.createData()
    solver = make_solver("proxqp")
    for t in recorded:
        x = solver.solve(t.problem).x
        tau = _torques(t, x)
        qdd, f = x[t.layout.qdd], x[t.layout.f]
        rnea = pin.rnea(model, data, t.q, t.v, qdd).copy()
        rnea[6:] += np.asarray(model.damping)[6:] * t.v[6:]
        expected = rnea - t.contact_jacobian.T @ f
        np.testing.assert_allclose(tau, expected[6:], atol=1e-8 * max(1.0, np.abs(expected).max()))
        # and the floating base is unactuated
        assert np.abs(expected[:6]).max() < 1e-6 * max(1.0, np.abs(rnea).max())


@pytest.mark.parametrize("solver", SOLVERS)
def test_every_solver_returns_the_same_solution(recorded, solver):
    # against another solver (an active-set one, where it is not the one under test)
    reference = make_solver("daqp" if "daqp" in SOLVERS and solver != "daqp" else "proxqp")
    other = make_solver(solver)
    for t in recorded:
        x_ref = reference.solve(t.problem).x
        result = other.solve(t.problem)
        assert result.ok, result.status
        np.testing.assert_allclose(result.x, x_ref, atol=1e-5 * max(1.0, np.abs(x_ref).max()))


@pytest.mark.parametrize("solver", SOLVERS)
def test_solutions_satisfy_friction_unilateral_polygon_and_torque_bounds(recorded, solver):
    s = make_solver(solver)
    for t in recorded:
        lay = t.layout
        x = s.solve(t.problem).x
        f = x[lay.f].reshape(-1, 3)
        assert np.all(f[t.contact_active, 2] >= t.f_min_n - 1e-6)
        np.testing.assert_allclose(f[~t.contact_active], 0.0, atol=1e-8)  # a foot in the air
        assert np.all(np.abs(f[:, :2]) <= t.mu * f[:, 2:3] + 1e-6)
        assert np.all(np.abs(_torques(t, x)) <= t.torque_max + 1e-6)
        # the ZMP-convention moment of the forces is M_cmpl (plus the feedback correction)
        cop_rows = (t.contact_points[:, :2] - t.zmp_des[:2]).T
        np.testing.assert_allclose(cop_rows @ f[:, 2], x[lay.m_cmpl] + t.cmpl_feedback,
                                   atol=1e-6)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000), scale=st.floats(0.0, 1.0))
def test_qp_at_random_states_respects_its_bounds(paused, seed, scale):
    """Perturb a tick's numbers (targets, friction, the force floor, M_stab) at random
    through the tasks' and constraints' own updates; any solution of the resulting QP still
    meets friction, unilateral, polygon and torque bounds."""
    with restored(paused.qp) as qp:
        _perturbed_qp_respects_its_bounds(paused, qp, np.random.default_rng(seed), scale)


def _perturbed_qp_respects_its_bounds(paused, qp, rng, scale):
    dyn = paused.dynamics
    mu, f_min = float(rng.uniform(0.3, 1.0)), float(rng.uniform(0.0, 10.0))
    qp.tasks["split"].update(paused.report.m_stab + scale * rng.normal(size=2) * 80.0)
    feet = qp.tasks["feet"]
    feet.r += scale * rng.normal(size=feet.n_rows)
    qp.tasks["upper_body"].update(dyn.upper_body_jacobian, dyn.upper_body_drift,
                                  scale * rng.normal(size=3) * 5.0)
    qp.tasks["posture"].update(scale * rng.normal(size=qp.tasks["posture"].n_rows) * 5.0)
    qp.set_friction(mu)
    qp.bounds["unilateral"].update(f_min, np.ones(8, bool))
    result = make_solver("proxqp").solve(qp.problem())
    assert result.ok, result.status
    x, lay = result.x, qp.layout
    f = x[lay.f].reshape(-1, 3)
    assert np.all(f[:, 2] >= f_min - 1e-6)
    assert np.all(np.abs(f[:, :2]) <= mu * f[:, 2:3] + 1e-6)
    tau = recover_torques(dyn.mass_matrix, dyn.bias, dyn.corner_jacobian, lay, x)
    assert np.all(np.abs(tau) <= paused.torque_max + 1e-6)
    points = dyn.corner_points
    cop = points[:, :2].T @ f[:, 2] / f[:, 2].sum()
    assert np.all(cop >= points[:, :2].min(axis=0) - 1e-9)
    assert np.all(cop <= points[:, :2].max(axis=0) + 1e-9)


@pytest.mark.parametrize("solver", SOLVERS)
def test_in_flight_no_corner_carries_force_and_the_momentum_follows_gravity(paused, solver):
    """The QP of a robot in the air (every corner of both feet inactive, as in a running
    flight): every corner force is zero, and the centroidal momentum rate is gravity's, -m g
    linear and zero angular, to the solver's tolerance, whatever the split asks for."""
    dyn = paused.dynamics
    with restored(paused.qp) as qp:
        qp.bounds["unilateral"].update(paused.p.f_min_n, np.zeros(8, bool))
        # in the air the sensors' moment feedback has nothing to correct
        qp.equalities["ground_moment"].update(dyn.corner_points, paused.zmp_des, np.zeros(2))
        qp.tasks["split"].update(np.array([30.0, -20.0]))  # a moment the ground cannot give
        result = make_solver(solver).solve(qp.problem())
    assert result.ok, result.status
    x, lay = result.x, paused.qp.layout
    np.testing.assert_allclose(x[lay.f], 0.0, atol=1e-7)
    np.testing.assert_allclose(x[lay.m_cmpl], 0.0, atol=1e-6)  # no ground moment
    rate = dyn.centroidal_map @ x[lay.qdd] + dyn.centroidal_drift
    weight = paused.mass * 9.81
    np.testing.assert_allclose(rate[:3], [0.0, 0.0, -weight], atol=1e-6 * weight)
    np.testing.assert_allclose(rate[3:], 0.0, atol=1e-5)


def _rigid_box_qp(m_stab, zmp_des, feedback=(0.0, 0.0), hard_contacts=True,
                  m_cmpl_bounds=(-np.inf, np.inf)):
    """A floating rigid box (no joints) on four corners, its state and Jacobians by hand,
    written into the QP's tasks and constraints as the controller writes its own."""
    mass, inertia, height = 10.0, np.diag([0.2, 0.3, 0.4]), 0.5
    com = np.array([0.0, 0.0, height])
    corners = np.array([[0.1, 0.05, 0], [0.1, -0.05, 0], [-0.1, 0.05, 0], [-0.1, -0.05, 0.0]])
    jc = np.zeros((12, 6))
    for i, p in enumerate(corners):
        jc[3 * i : 3 * i + 3, :3] = np.eye(3)
        jc[3 * i : 3 * i + 3, 3:] = -pin.skew(p - com)
    mass_matrix = np.zeros((6, 6))
    mass_matrix[:3, :3] = mass * np.eye(3)
    mass_matrix[3:, 3:] = inertia
    bias = np.array([0, 0, mass * 9.81, 0, 0, 0])
    qp = WholeBodyQp(6, [slice(0, 4)], 0.7, QpWeights(), hard_contacts=hard_contacts)
    zero3, zero6 = np.zeros(3), np.zeros(6)
    qp.equalities["dynamics"].update(mass_matrix, bias, jc.T)
    feet = qp.equalities["stance_feet"] if hard_contacts else qp.tasks["feet"]
    feet.update(np.eye(6), zero6, zero6)
    qp.equalities["ground_moment"].update(corners, np.asarray(zmp_des, float),
                                          np.asarray(feedback, float))
    qp.equalities["flywheel"].update(WHEEL_FROM_LDOT @ mass_matrix[3:], zero3[:2])
    qp.inequalities["yaw_moment"].update(corners, [np.zeros(3)], 0.05)
    qp.inequalities["torque"].update(mass_matrix, bias, jc.T, np.zeros(0))
    qp.inequalities["flywheel_range"].update(mass_matrix[3:5], np.zeros(2), np.full(2, -1e3),
                                             np.full(2, 1e3))
    qp.bounds["joint"].update(np.zeros(0), np.zeros(0))
    qp.bounds["unilateral"].update(0.0, np.ones(4, bool))
    qp.bounds["pendulum"].update(-1e3, 1e3)
    qp.bounds["ground_moment_limit"].update(*m_cmpl_bounds)
    qp.tasks["split"].update(np.asarray(m_stab, float))
    qp.tasks["pendulum_ref"].update(np.zeros(2))
    qp.tasks["flywheel_ref"].update(np.zeros((2, 6)), np.zeros(2), np.zeros(2))
    qp.tasks["com_height"].update(mass_matrix[2:3], np.zeros(1), np.zeros(1))
    qp.tasks["yaw_momentum"].update(mass_matrix[5:6], np.zeros(1), np.zeros(1))
    qp.tasks["upper_body"].update(np.c_[np.zeros((3, 3)), np.eye(3)], zero3, zero3)
    qp.tasks["posture"].update(np.zeros(0))
    return qp, mass, corners, com


@pytest.mark.parametrize("solver", SOLVERS)
def test_closed_form_rigid_box(solver):
    """A box at rest: the forces are fixed by statics (CoP under the CoM, min-norm spread),
    so M_cmpl = m g (c - z) - delta exactly, the flywheel part is zero, and the pendulum part
    is the weighted remainder W_s (M_stab - M_cmpl) / (W_s + w_p)."""
    w = QpWeights()
    m_stab, zmp, delta = np.array([3.0, -2.0]), np.array([0.02, -0.01]), np.array([0.5, 0.2])
    qp, mass, corners, com = _rigid_box_qp(m_stab, zmp, delta)
    lay = qp.layout
    x = make_solver(solver).solve(qp.problem()).x
    weight = mass * 9.81
    m_cmpl = weight * (com[:2] - zmp) - delta
    np.testing.assert_allclose(x[lay.m_cmpl], m_cmpl, atol=1e-5)
    np.testing.assert_allclose(x[lay.m_wheel], 0.0, atol=1e-5)
    np.testing.assert_allclose(x[lay.m_pend], w.split * (m_stab - m_cmpl) / (w.split + w.pend_ref),
                               atol=1e-5)
    # min-norm vertical forces with the CoP under the CoM: f = P^T (P P^T)^-1 [W, W cx, W cy]
    p = np.vstack([np.ones(4), corners[:, 0], corners[:, 1]])
    fz = p.T @ np.linalg.solve(p @ p.T, weight * np.array([1.0, com[0], com[1]]))
    f = x[lay.f].reshape(-1, 3)
    np.testing.assert_allclose(f[:, 2], fz, atol=1e-4)
    np.testing.assert_allclose(f[:, :2], 0.0, atol=1e-4)
    np.testing.assert_allclose(x[lay.qdd], 0.0, atol=1e-6)


@pytest.mark.parametrize("solver", SOLVERS)
def test_a_ground_reaction_moment_limit_bounds_m_cmpl(solver):
    """The paper's Fig. 14 limit: with M_cmpl bounded tighter than statics needs, the QP puts
    M_cmpl on the bound (the box then accelerates) and the dynamics still hold."""
    m_stab, zmp, delta = np.array([3.0, -2.0]), np.array([0.02, -0.01]), np.array([0.5, 0.2])
    # the box is its own stance foot: a soft contact task lets it accelerate
    qp, mass, _corners, com = _rigid_box_qp(m_stab, zmp, delta, hard_contacts=False,
                                            m_cmpl_bounds=(-1.0, 1.0))
    free = mass * 9.81 * (com[:2] - zmp) - delta            # (-2.46, 0.78) Nm unbounded
    problem, lay = qp.problem(), qp.layout
    x = make_solver(solver).solve(problem).x
    assert free[0] < -1.0
    assert x[lay.m_cmpl][0] == pytest.approx(-1.0, abs=1e-4)  # on its bound
    assert abs(x[lay.m_cmpl][1]) <= 1.0 + 1e-6
    np.testing.assert_allclose(problem.A @ x, problem.b, atol=1e-6)
    assert abs(x[lay.qdd][4]) > 1e-3  # the box pitches: the moment is not made by the ground
    assert qp.bounds["ground_moment_limit"].active(x)


def test_a_reused_qp_follows_a_new_friction_coefficient(paused):
    """The controller keeps one WholeBodyQp; its friction rows follow a new coefficient."""
    with restored(paused.qp) as qp:
        qp.set_friction(0.05)
        qp.tasks["split"].update(paused.report.m_stab + np.array([60.0, 0.0]))
        x = make_solver("daqp" if "daqp" in SOLVERS else "proxqp").solve(qp.problem()).x
    f = x[qp.layout.f].reshape(-1, 3)
    assert np.all(np.abs(f[:, :2]) <= 0.05 * f[:, 2:3] + 1e-6)


def test_the_cost_is_the_sum_of_the_tasks(paused):
    """H and g from the stacked rows equal the sum over tasks of w |J x - b|^2, task by task,
    and every task's rows are where its name says."""
    qp = paused.qp
    problem = qp.problem().copy()
    rng = np.random.default_rng(5)
    x = rng.normal(size=qp.layout.n)
    cost = 0.5 * x @ problem.H @ x + problem.g @ x
    zero = np.zeros_like(x)
    by_task = sum(t.cost(x) - t.cost(zero) for t in qp.tasks.values())
    assert cost == pytest.approx(by_task, rel=1e-9)
    assert {"split", "feet", "posture", "upper_body"} <= set(qp.tasks)
    assert np.shares_memory(qp.tasks["feet"].Q, qp.Q)
    # the active limits read in one pass agree with each object's own test
    x_solved = make_solver("proxqp").solve(problem).x
    active = qp.active_limits(x_solved)
    for name, c in {**qp.inequalities, **qp.bounds}.items():
        assert active[name] == c.active(x_solved), name


def _leg_joints(model, ankle_frame: int) -> list[int]:
    joints = [model.frames[ankle_frame].parentJoint]
    while model.parents[joints[-1]] > 1:
        joints.append(model.parents[joints[-1]])
    return joints


def test_flywheel_without_a_swinging_leg_is_exact(robot):
    """The angular momentum of the body less one leg, about the whole CoM: its map against
    a per-body sum, its drift against a finite difference along the motion and against
    Pinocchio's centroidal quantities of a copy of the model with the leg massless."""
    model, data = robot.model, robot.model.createData()
    dynamics = RobotDynamics(robot, np.asarray(model.damping)[6:])
    rng = np.random.default_rng(3)
    q = robot.nominal_configuration()
    q[7:] += rng.normal(size=robot.n_joints) * 0.2
    v = rng.normal(size=model.nv) * 0.5
    leg = set(_leg_joints(model, robot.feet[0].ankle))

    def rest_momentum(q_):
        pin.forwardKinematics(model, data, q_, v)
        com = pin.centerOfMass(model, data, q_, v).copy()
        total = np.zeros(3)
        for joint in range(1, model.njoints):
            if joint not in leg:
                h = data.oMi[joint].act(model.inertias[joint] * data.v[joint])
                total += h.angular - np.cross(com, h.linear)
        return total

    dynamics.update(q, v)
    fly_map, fly_drift = dynamics.flywheel_without_legs([0])
    np.testing.assert_allclose(fly_map @ v, rest_momentum(q), atol=1e-10)
    h = 1e-6
    rate = (rest_momentum(pin.integrate(model, q, v * h)) - rest_momentum(q)) / h
    np.testing.assert_allclose(fly_drift, rate, atol=1e-4)
    # the massless-leg copy: the rest's momentum about its own CoM c', moved to the CoM c
    massless = pin.Model(model)
    for joint in leg:
        massless.inertias[joint] = pin.Inertia.Zero()
    mdata = massless.createData()
    a_rest = pin.ccrba(massless, mdata, q, v).copy()
    c_rest, p_rest, m_rest = mdata.com[0].copy(), mdata.hg.linear.copy(), mdata.mass[0]
    pin.computeCentroidalMomentumTimeVariation(massless, mdata, q, v, np.zeros(model.nv))
    r = c_rest - dynamics.com
    np.testing.assert_allclose(fly_map, a_rest[3:6] + pin.skew(r) @ a_rest[0:3], atol=1e-10)
    expected_drift = (mdata.dhg.angular + np.cross(p_rest / m_rest - dynamics.com_vel, p_rest)
                      + np.cross(r, mdata.dhg.linear))
    np.testing.assert_allclose(fly_drift, expected_drift, atol=1e-9)


def test_one_pass_dynamics_match_pinocchio_algorithms_one_by_one(robot):
    """RobotDynamics (one computeAllTerms) against crba, nonLinearEffects, ccrba,
    computeCentroidalMomentumTimeVariation and per-frame Jacobians called separately."""
    model, data = robot.model, robot.model.createData()
    damping = np.asarray(model.damping)[6:]
    dynamics = RobotDynamics(robot, damping)
    rng = np.random.default_rng(11)
    q = robot.nominal_configuration()
    q[7:] += rng.normal(size=robot.n_joints) * 0.2
    v = rng.normal(size=model.nv)
    dynamics.update(q, v)
    m = pin.crba(model, data, q)
    np.testing.assert_allclose(dynamics.mass_matrix, np.triu(m) + np.triu(m, 1).T, atol=1e-12)
    h = pin.nonLinearEffects(model, data, q, v).copy()
    h[6:] += damping * v[6:]
    np.testing.assert_allclose(dynamics.bias, h, atol=1e-12)
    np.testing.assert_allclose(dynamics.centroidal_map, pin.ccrba(model, data, q, v), atol=1e-12)
    pin.computeCentroidalMomentumTimeVariation(model, data, q, v, np.zeros(model.nv))
    np.testing.assert_allclose(dynamics.centroidal_drift, data.dhg.vector, atol=1e-10)
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    lwa = pin.LOCAL_WORLD_ALIGNED
    corners = [c for foot in robot.feet for c in foot.corners]
    np.testing.assert_allclose(dynamics.corner_points,
                               [data.oMf[c].translation for c in corners], atol=1e-12)
    np.testing.assert_allclose(
        dynamics.corner_jacobian,
        np.vstack([pin.getFrameJacobian(model, data, c, lwa)[:3] for c in corners]), atol=1e-12)
    for k, foot in enumerate(robot.feet):
        rows = slice(6 * k, 6 * k + 6)
        np.testing.assert_allclose(dynamics.foot_jacobian[rows],
                                   pin.getFrameJacobian(model, data, foot.sole_center, lwa))
        np.testing.assert_allclose(
            dynamics.foot_drift[rows],
            pin.getFrameClassicalAcceleration(model, data, foot.sole_center, lwa).vector,
            atol=1e-10)
