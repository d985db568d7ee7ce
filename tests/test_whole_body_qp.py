# SPDX-License-Identifier: Apache-2.0
"""The whole-body QP: the reduced QP (equalities eliminated) against the full one built
independently in numpy, dynamics consistency with Pinocchio's RNEA, the contact cones at the
solution, agreement between solvers on recorded ticks, flight, and a closed-form case."""

import copy
import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from conftest import balance_loop, corner_wrench_map, friction_pyramid_rows
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from gait.step_plan import MoveCommand
from wbc.control.controller import BalanceController
from wbc.control.dynamics import RobotDynamics
from wbc.control.qp.formulation import QpWeights, WholeBodyQp
from wbc.control.qp.solvers import available_solvers, make_solver
from wbc.control.stabilizer import WHEEL_FROM_LDOT
from wbc.sim.push import Push

SOLVERS = available_solvers()


@dataclasses.dataclass
class Tick:
    """A recorded tick: the state, the QP object as the controller left it, its problem."""

    q: np.ndarray
    v: np.ndarray
    qp: WholeBodyQp
    problem: object


def _snapshot(ctrl: BalanceController) -> Tick:
    qp = copy.deepcopy(ctrl.qp)
    return Tick(ctrl.report.est_q.copy(), ctrl.report.est_v.copy(), qp, qp.problem().copy())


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
    sim, ctrl = balance_loop(spec, robot)
    ctrl.start_walking(MoveCommand(step_s=0.5, double_support_s=0.1))
    for i in range(1100):
        cmd = ctrl.compute(sim.measure())
        if i >= 850 and i % 50 == 0:
            tick = _snapshot(ctrl)
            assert not tick.qp.contact.all()
            ticks.append(tick)
        sim.step(cmd.torque_nm)
    return ticks


@pytest.fixture(scope="module")
def paused(spec, robot):
    """A controller stopped after a tick of a pushed stand."""
    _, ctrl = balance_loop(spec, robot, (Push(force_n=60.0, start_s=0.05, duration_s=0.1),), 120)
    return ctrl


def _reference_solver():
    return make_solver("daqp" if "daqp" in SOLVERS else "proxqp")


def test_the_reduced_qp_is_the_full_qp_with_its_equalities_eliminated(recorded):
    """The full QP (every foot's wrench, the split's moments, the 10 equalities; built in
    numpy) solved by two solvers that take equalities, against the reduced QP's solution
    mapped back; and the reduced cost equal to the full one along the map."""
    for t in recorded:
        full, lay = t.qp.full_problem()
        y = _reference_solver().solve(t.problem).x
        sol = t.qp.expand(y)
        x = np.r_[sol.qdd, sol.wrench.ravel(), sol.split]
        np.testing.assert_allclose(full.A @ x, full.b, atol=1e-7 * max(1.0, np.abs(full.b).max()))
        for name in ("proxqp", "daqp"):
            if name in SOLVERS:
                x_full = make_solver(name).solve(full).x
                np.testing.assert_allclose(x, x_full, atol=2e-5 * max(1.0, np.abs(x).max()))
        # cost along the map x = T y + t: 1/2 y'Hy + g'y equals the full cost less a constant
        rng = np.random.default_rng(0)
        y1, y2 = y + rng.normal(size=y.size), y - rng.normal(size=y.size)
        xs = []
        for yy in (y1, y2):
            s = t.qp.expand(yy)
            xs.append(np.r_[s.qdd, s.wrench.ravel(), s.split])
        def full_cost(xx):
            return 0.5 * xx @ full.H @ xx + full.g @ xx
        def reduced_cost(yy):
            return 0.5 * yy @ t.problem.H @ yy + t.problem.g @ yy
        assert (reduced_cost(y1) - reduced_cost(y2)) == pytest.approx(
            full_cost(xs[0]) - full_cost(xs[1]), rel=1e-8)


def test_recovered_torques_reproduce_rnea(robot, recorded):
    model, data = robot.model, robot.model.createData()
    for t in recorded:
        sol = t.qp.expand(_reference_solver().solve(t.problem).x)
        rnea = pin.rnea(model, data, t.q, t.v, sol.qdd).copy()
        rnea[6:] += np.asarray(model.damping)[6:] * t.v[6:]
        expected = rnea - t.qp.Jc.T @ sol.wrench.ravel()
        np.testing.assert_allclose(sol.tau, expected[6:], atol=1e-8 * max(1.0, np.abs(expected).max()))
        assert np.abs(expected[:6]).max() < 1e-6 * max(1.0, np.abs(rnea).max())  # unactuated


@pytest.mark.parametrize("solver", SOLVERS)
def test_every_solver_returns_the_same_solution(recorded, solver):
    reference = make_solver("proxqp" if solver == "daqp" else "daqp" if "daqp" in SOLVERS
                            else "proxqp")
    other = make_solver(solver)
    for t in recorded:
        y_ref = reference.solve(t.problem).x
        result = other.solve(t.problem)
        assert result.ok, result.status
        np.testing.assert_allclose(result.x, y_ref, atol=1e-5 * max(1.0, np.abs(y_ref).max()))


def _realizable_by_corners(qp: WholeBodyQp, k: int, wrench_world: np.ndarray) -> bool:
    """Whether corner forces in their friction pyramids, each at least f_min, realize the
    foot's wrench (a linear program over the corners, in the sole frame)."""
    rot = qp.sole_rot[k]
    w = np.r_[rot.T @ wrench_world[:3], rot.T @ wrench_world[3:]]
    corners = qp.sole_corners_m[k]
    n = 3 * len(corners)
    A = corner_wrench_map(corners)
    rows = friction_pyramid_rows(len(corners), qp.mu)
    res = linprog(np.zeros(n), A_ub=rows, b_ub=np.full(len(rows), 1e-7), A_eq=A,
                  b_eq=w, bounds=[(None, None)] * n, method="highs")
    return res.status == 0


@pytest.mark.parametrize("solver", SOLVERS)
def test_solutions_are_wrenches_the_corners_can_make_within_the_torque_limits(recorded, solver):
    s = make_solver(solver)
    for t in recorded:
        sol = t.qp.expand(s.solve(t.problem).x)
        for k in range(t.qp.n_feet):
            if t.qp.contact[k]:
                assert _realizable_by_corners(t.qp, k, sol.wrench[k])
                assert sol.wrench[k, 2] >= t.qp.f_min_n * 4 - 1e-6
                assert abs(sol.wrench[k, 5]) <= t.qp.gamma_m * sol.wrench[k, 2] + 1e-6
            else:
                np.testing.assert_array_equal(sol.wrench[k], 0.0)  # a foot in the air
        assert np.all(np.abs(sol.tau) <= t.qp.tau_max + 1e-6)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000), scale=st.floats(0.0, 1.0))
def test_qp_at_random_states_respects_its_constraints(paused, seed, scale):
    """Perturb a tick's numbers (targets, friction, M_stab) at random through the tasks' and
    constraints' own updates; any solution still has wrenches the corners can make and
    torques within their limits."""
    qp = copy.deepcopy(paused.qp)
    rng = np.random.default_rng(seed)
    dyn = paused.dynamics
    qp.tasks["split"].update(paused.report.m_stab + scale * rng.normal(size=2) * 80.0)
    qp.tasks["feet"].target[:] += scale * rng.normal(size=qp.tasks["feet"].n_rows)
    qp.tasks["upper_body"].update(dyn.upper_body_jacobian, dyn.upper_body_drift,
                                  scale * rng.normal(size=3) * 5.0)
    qp.tasks["posture"].update(scale * rng.normal(size=qp.nv - 6) * 5.0)
    qp.set_friction(float(rng.uniform(0.3, 1.0)))
    result = make_solver("proxqp").solve(qp.problem())
    assert result.ok, result.status
    sol = qp.expand(result.x)
    for k in range(qp.n_feet):
        assert _realizable_by_corners(qp, k, sol.wrench[k])
    assert np.all(np.abs(sol.tau) <= qp.tau_max + 1e-6)


@pytest.mark.parametrize("solver", SOLVERS)
def test_in_flight_no_foot_carries_a_wrench_and_the_momentum_follows_gravity(paused, solver):
    """Both feet in the air: no wrench, no ground moment, and the centroidal momentum rate
    is gravity's, whatever the split asks for."""
    qp = copy.deepcopy(paused.qp)
    dyn = paused.dynamics
    qp.set_state(dyn.mass_matrix, dyn.bias, dyn.foot_jacobian, np.zeros(2, bool),
                 dyn.foot_rotation, dyn.foot_position, paused.zmp_des, np.zeros(2))
    qp.tasks["split"].update(np.array([30.0, -20.0]))  # a moment the ground cannot give
    result = make_solver(solver).solve(qp.problem())
    assert result.ok, result.status
    sol = qp.expand(result.x)
    np.testing.assert_array_equal(sol.wrench, 0.0)
    np.testing.assert_allclose(sol.m_cmpl, 0.0, atol=1e-9)
    rate = dyn.centroidal_map @ sol.qdd + dyn.centroidal_drift
    weight = paused.mass * 9.81
    np.testing.assert_allclose(rate[:3], [0.0, 0.0, -weight], atol=1e-6 * weight)
    np.testing.assert_allclose(rate[3:], 0.0, atol=1e-5)


def _rigid_box_qp(m_stab, zmp_des, feedback=(0.0, 0.0), m_cmpl_bounds=None, rigid=True):
    """A floating rigid box (no joints) standing on its bottom face, its state and Jacobian by
    hand, written into the QP as the controller writes its own; ``rigid``: its contact task
    weighs so much that the box stands as on a hard contact."""
    mass, inertia, height = 10.0, np.diag([0.2, 0.3, 0.4]), 0.5
    com = np.array([0.0, 0.0, height])
    corners = np.array([[0.1, 0.05, 0], [0.1, -0.05, 0], [-0.1, 0.05, 0], [-0.1, -0.05, 0.0]])
    # the sole centre at the origin below the CoM: [v_p; w] = [v_c - (p - c) x w; w]
    jac = np.zeros((6, 6))
    jac[:3, :3] = np.eye(3)
    jac[:3, 3:] = pin.skew(np.zeros(3) - com)
    jac[3:, 3:] = np.eye(3)
    mass_matrix = np.zeros((6, 6))
    mass_matrix[:3, :3] = mass * np.eye(3)
    mass_matrix[3:, 3:] = inertia
    bias = np.array([0, 0, mass * 9.81, 0, 0, 0])
    qp = WholeBodyQp(6, [corners], 0.7, QpWeights(), f_min_n=0.0, gamma_m=0.05)
    qp.set_state(mass_matrix, bias, jac, np.ones(1, bool), np.eye(3)[None], np.zeros((1, 3)),
                 np.asarray(zmp_des, float), np.asarray(feedback, float))
    qp.set_flywheel(WHEEL_FROM_LDOT @ mass_matrix[3:], np.zeros(2))
    qp.tasks["feet"].update(jac, np.zeros(6), np.zeros(6))
    qp.tasks["feet"].set_weight(1e9 if rigid else QpWeights.contact)  # rigid: it cannot move
    qp.constraints["flywheel_range"].update(mass_matrix[3:5], np.zeros(2), np.full(2, -1e3),
                                            np.full(2, 1e3))
    qp.constraints["pendulum"].update(np.full(2, -1e3), np.full(2, 1e3))
    if m_cmpl_bounds is not None:
        qp.constraints["ground_moment_limit"].update(*m_cmpl_bounds)
    qp.tasks["split"].update(np.asarray(m_stab, float))
    qp.tasks["com_height"].update(mass_matrix[2:3], np.zeros(1), np.zeros(1))
    qp.tasks["yaw_momentum"].update(mass_matrix[5:6], np.zeros(1), np.zeros(1))
    qp.tasks["upper_body"].update(np.c_[np.zeros((3, 3)), np.eye(3)], np.zeros(3), np.zeros(3))
    return qp, mass, com


@pytest.mark.parametrize("solver", SOLVERS)
def test_closed_form_rigid_box(solver):
    """A box at rest: its wrench is fixed by statics (the CoP under the CoM), so M_cmpl = m g
    (c - z) - delta exactly, the flywheel part is zero, and the pendulum part is the weighted
    remainder W_s (M_stab - M_cmpl) / (W_s + w_p)."""
    w = QpWeights()
    m_stab, zmp, delta = np.array([3.0, -2.0]), np.array([0.02, -0.01]), np.array([0.5, 0.2])
    qp, mass, com = _rigid_box_qp(m_stab, zmp, delta)
    sol = qp.expand(make_solver(solver).solve(qp.problem()).x)
    weight = mass * 9.81
    m_cmpl = weight * (com[:2] - zmp) - delta
    np.testing.assert_allclose(sol.m_cmpl, m_cmpl, atol=1e-4)
    np.testing.assert_allclose(sol.m_wheel, 0.0, atol=1e-4)
    np.testing.assert_allclose(sol.m_pend, w.split * (m_stab - m_cmpl) / (w.split + w.pend_ref),
                               atol=1e-4)
    np.testing.assert_allclose(sol.wrench[0], [0, 0, weight, 0, 0, 0], atol=1e-3)
    np.testing.assert_allclose(sol.qdd, 0.0, atol=1e-6)


@pytest.mark.parametrize("solver", SOLVERS)
def test_a_ground_reaction_moment_limit_bounds_m_cmpl(solver):
    """The paper's Fig. 14 limit: with M_cmpl bounded tighter than statics needs, the QP puts
    M_cmpl on the bound (the box then accelerates) and the dynamics still hold."""
    m_stab, zmp, delta = np.array([3.0, -2.0]), np.array([0.02, -0.01]), np.array([0.5, 0.2])
    qp, mass, com = _rigid_box_qp(m_stab, zmp, delta, m_cmpl_bounds=(np.full(2, -1.0),
                                                                     np.full(2, 1.0)), rigid=False)
    free = mass * 9.81 * (com[:2] - zmp) - delta  # (-2.46, 0.78) Nm unbounded
    y = make_solver(solver).solve(qp.problem()).x
    sol = qp.expand(y)
    assert free[0] < -1.0
    assert sol.m_cmpl[0] == pytest.approx(-1.0, abs=1e-4)  # on its bound
    assert abs(sol.m_cmpl[1]) <= 1.0 + 1e-6
    full, _ = qp.full_problem()
    x = np.r_[sol.qdd, sol.wrench.ravel(), sol.split]
    np.testing.assert_allclose(full.A @ x, full.b, atol=1e-6)
    assert abs(sol.qdd[4]) > 1e-3  # the box pitches: the moment is not made by the ground
    assert qp.active_limits(y)["ground_moment_limit"]


def test_a_reused_qp_follows_a_new_friction_coefficient(paused):
    qp = copy.deepcopy(paused.qp)
    qp.set_friction(0.05)
    qp.tasks["split"].update(paused.report.m_stab + np.array([60.0, 0.0]))
    sol = qp.expand(_reference_solver().solve(qp.problem()).x)
    for k in range(qp.n_feet):
        assert _realizable_by_corners(qp, k, sol.wrench[k])
        force = qp.sole_rot[k].T @ sol.wrench[k, :3]  # the pyramid's axes: the sole's
        assert np.all(np.abs(force[:2]) <= 0.05 * force[2] + 1e-6)
        assert np.abs(force[:2]).max() > 0.04 * force[2]  # and the push made it matter


def test_the_active_limits_say_which_rows_are_at_their_bounds(paused):
    qp = copy.deepcopy(paused.qp)
    problem = qp.problem()
    y = _reference_solver().solve(problem).x
    active = qp.active_limits(y)
    assert set(active) == set(qp.limit_names)
    cy = problem.C @ y
    at_limit = np.minimum(cy - problem.l, problem.u - cy) <= 1e-4
    assert active["contact"] == bool(at_limit[:2 * qp.cone_rows.shape[1]].any())
    # a posture target far out of reach puts a joint on its acceleration bound
    qp.tasks["posture"].update(np.full(qp.nv - 6, 1e6))
    qp.tasks["posture"].weight[:] = 1e3
    y = _reference_solver().solve(qp.problem()).x
    assert qp.active_limits(y)["joint"]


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
    for k, foot in enumerate(robot.feet):
        rows = slice(6 * k, 6 * k + 6)
        np.testing.assert_allclose(dynamics.foot_jacobian[rows],
                                   pin.getFrameJacobian(model, data, foot.sole_center, lwa))
        np.testing.assert_allclose(dynamics.foot_rotation[k], data.oMf[foot.sole_center].rotation)
        np.testing.assert_allclose(
            dynamics.foot_drift[rows],
            pin.getFrameClassicalAcceleration(model, data, foot.sole_center, lwa).vector,
            atol=1e-10)
