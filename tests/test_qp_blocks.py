# SPDX-License-Identifier: Apache-2.0
"""The limits' blocks against brute force, and the solvers on hard contact QPs: corner forces
of a foot set under friction pyramids, a yaw-moment bound and a force floor, built here in
numpy (the QPs hypothesis and the closed loop found hard for ProxQP and OSQP)."""

import numpy as np
import pytest
from conftest import corner_wrench_map, friction_pyramid_rows
from hypothesis import example, given, settings
from hypothesis import strategies as st

from wbc.control.qp import blocks
from wbc.control.qp.solvers import ProxQpSolver, QpProblem, available_solvers, make_solver

TOL = 1e-6


@given(st.floats(-2, 2), st.floats(-5, 5))
def test_joint_limit_bounds_keep_a_joint_in_range(q, dq):
    """Brute force: hold any admissible acceleration for the horizon; the joint stays within
    its range and speed limit (when it started inside them)."""
    q_min, q_max, dq_max, horizon = -1.0, 1.5, 4.0, 0.05
    lo, up = blocks.acceleration_bounds_from_joint_limits(
        np.array([q]), np.array([dq]), np.array([q_min]), np.array([q_max]),
        np.array([dq_max]), 1e4, horizon)
    assert lo[0] <= up[0]
    # the bounds promise the state at the end of the horizon; they are attainable when
    # braking within the acceleration cap can reach the range and speed limits
    attainable = (q_min <= q <= q_max and abs(dq) <= dq_max
                  and q_min <= q + dq * horizon <= q_max)
    if not attainable:
        return
    for a in np.linspace(lo[0], up[0], 7):
        q_end = q + dq * horizon + 0.5 * a * horizon**2
        assert q_min - 1e-9 <= q_end <= q_max + 1e-9
        assert abs(dq + a * horizon) <= dq_max + 1e-9


def _corner_rows(points, mu, gamma_m):
    """``C f <= 0``: each corner's friction pyramid ``|f_x|, |f_y| <= mu f_z`` and the set's
    yaw moment about its centre within ``gamma_m`` times the normal force."""
    k = len(points)
    rows = list(friction_pyramid_rows(k, mu))
    center = points.mean(axis=0)
    yaw, fz = np.zeros(3 * k), np.zeros(3 * k)
    for i, p in enumerate(points):
        r = p - center
        yaw[3 * i:3 * i + 2] = [-r[1], r[0]]
        fz[3 * i + 2] = 1.0
    rows += [yaw - gamma_m * fz, -yaw - gamma_m * fz]
    return np.array(rows)


def _contact_qp(points, mu, f_min, wrench_target, weights=1.0):
    """A QP over the corner forces of a foot set: track a desired net force and moment (about
    the origin) in least squares, under the friction, yaw and force-floor rows."""
    k = points.shape[0]
    g_map = corner_wrench_map(points)
    H = g_map.T @ g_map * weights + 1e-3 * np.eye(3 * k)
    g = -g_map.T @ wrench_target * weights
    C = _corner_rows(points, mu, 0.02)
    lb = np.tile([-np.inf, -np.inf, f_min], k)
    return QpProblem(H, g, np.zeros((0, 3 * k)), np.zeros(0), C, np.full(len(C), -np.inf),
                     np.zeros(len(C)), lb, np.full(3 * k, np.inf))


SOLVERS = available_solvers()


@pytest.mark.parametrize("solver", SOLVERS)
@settings(max_examples=15, deadline=None)
@given(mu=st.floats(0.2, 1.2), f_min=st.floats(0.0, 20.0),
       target=st.lists(st.floats(-300, 300), min_size=6, max_size=6),
       seed=st.integers(0, 10_000))
# cases hypothesis found: ProxQP needs ~100 iterations; OSQP stalls at tight tolerances
@example(mu=1.0, f_min=1e-5, target=[0.0, 0.0, 0.0, 0.0, 132.0, 0.0], seed=0)
@example(mu=1.0, f_min=1.0, target=[166.0, 230.0, 1.0, 1.0, 6.0, -8.0], seed=300)
@example(mu=0.5, f_min=1e-06, target=[0.0, 0.0, 0.0, 120.0, 0.0, 0.0], seed=0)  # ProxQP: 874
@example(mu=1.0, f_min=1e-06, target=[0.0, 0.0, 0.0, 0.0, 109.0, 0.0], seed=0)  # 2335-2861
@example(mu=1.0, f_min=1.0, target=[0.0, 0.0, 0.0, 0.0, 5.0, 0.0], seed=120)  # OSQP stalled
@example(mu=0.921875, f_min=5.960464477539063e-08, target=[0.0, 1.0, 0.0, 52.0, 0.0, 0.0],
         seed=480)  # ProxQP's retry at rho 1e-8: 772 iterations, some runs over 1000
@example(mu=0.2353022165799054, f_min=0.0, target=[-153.5, 219.6, 158.5, -113.2, 3.1, -295.1],
         seed=9776)  # OSQP: polishing failed at every tolerance
def test_any_solution_satisfies_friction_unilateral_and_polygon(solver, mu, f_min, target, seed):
    rng = np.random.default_rng(seed)
    points = np.c_[rng.uniform(-0.15, 0.15, (4, 2)), np.zeros(4)]
    target = np.array(target)
    target[2] = abs(target[2]) + 100.0
    problem = _contact_qp(points, mu, f_min, target)
    result = make_solver(solver).solve(problem)
    assert result.ok, result.status
    f = result.x.reshape(-1, 3)
    assert np.all(f[:, 2] >= f_min - TOL)
    assert np.all(np.abs(f[:, 0]) <= mu * f[:, 2] + TOL)
    assert np.all(np.abs(f[:, 1]) <= mu * f[:, 2] + TOL)
    # the centre of pressure of unilateral corner forces lies in their convex hull's box
    cop = points[:, :2].T @ f[:, 2] / f[:, 2].sum()
    assert np.all(cop >= points[:, :2].min(axis=0) - TOL)
    assert np.all(cop <= points[:, :2].max(axis=0) + TOL)
    assert max(problem.residuals(result.x).values()) <= TOL * max(1.0, np.abs(f).max())


def test_proxqps_retry_solves_degenerate_contact_qps_within_its_budget():
    """Contact QPs whose optimum is degenerate (a moment far beyond the sole, corners at zero
    force with their friction rows active): ProxQP's BCL update needed up to thousands of
    iterations for them; the cold retry without it solves each within its 1000, twice over
    (the count of one problem varies with where ProxSuite's memory lands), to the
    constraints' tolerance."""
    rng = np.random.default_rng(0)
    points = np.c_[rng.uniform(-0.15, 0.15, (4, 2)), np.zeros(4)]
    cases = [(1.0, 1e-6, [0.0, 0.0, 100.0, 0.0, 109.0, 0.0]),
             (0.921875, 5.960464477539063e-08, [0.0, 1.0, 100.0, 52.0, 0.0, 0.0]),
             (0.5, 1e-6, [0.0, 0.0, 100.0, 120.0, 0.0, 0.0]),
             (1.0, 1e-5, [0.0, 0.0, 100.0, 0.0, 132.0, 0.0])]
    for mu, f_min, target in cases:
        problem = _contact_qp(points, mu, f_min, np.array(target))
        for _ in range(2):
            result = make_solver("proxqp").solve(problem)
            assert result.ok, (mu, f_min, target, result.status)
            assert max(problem.residuals(result.x).values()) <= 1e-6


def test_proxqp_falls_back_to_an_exact_solve_where_its_retry_runs_out():
    """A contact QP asking two 110-125 Nm moments of 100 N (corners near zero force, friction
    rows active): ProxQP's cold retry did not finish it in four runs out of four; the solver
    still returns the optimum, DAQP's (to 1e-6). Starved of iterations, ProxQP hands it to
    DAQP and says so, and without the fallback it fails rather than answer wrong."""
    rng = np.random.default_rng(2537)
    points = np.c_[rng.uniform(-0.15, 0.15, (4, 2)), np.zeros(4)]
    problem = _contact_qp(points, 1.013163739194561, 6e-8,
                          np.array([0.0, 0.0, 100.0, 124.835, -109.268, 0.0]))
    exact = make_solver("daqp").solve(problem)
    result = make_solver("proxqp").solve(problem)
    assert result.ok and exact.ok
    np.testing.assert_allclose(result.x, exact.x, atol=1e-6)
    assert max(problem.residuals(result.x).values()) <= 1e-6
    # the fallback itself, where ProxQP surely cannot finish (one iteration, no retry budget)
    starved = ProxQpSolver(max_iter=1, retry_max_iter=1).solve(problem)
    assert starved.ok and starved.info == {"fallback": "daqp"}
    np.testing.assert_allclose(starved.x, exact.x, atol=1e-9)
    assert not ProxQpSolver(max_iter=1, retry_max_iter=1, fallback=False).solve(problem).ok


def test_proxqp_solves_a_hard_feasible_contact_qp():
    """Found by hypothesis: a feasible QP that needs about 100 ProxQP iterations, beyond the
    per-tick budget; the solver retries cold with a larger budget rather than failing."""
    rng = np.random.default_rng(0)
    points = np.c_[rng.uniform(-0.15, 0.15, (4, 2)), np.zeros(4)]
    problem = _contact_qp(points, 1.0, 1e-5, np.array([0.0, 0.0, 100.0, 0.0, 132.0, 0.0]))
    result = make_solver("proxqp").solve(problem)
    assert result.ok, result.status
    assert max(problem.residuals(result.x).values()) <= 1e-6
