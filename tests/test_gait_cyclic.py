# SPDX-License-Identifier: Apache-2.0
"""The cyclic gait returns to its initial state after a cycle, and the boundary condition
(CasADi) brings a gait starting from rest onto it."""

import numpy as np
import pytest

from gait.cyclic import (
    BoundaryConditionSolver,
    cyclic_dcm,
    dcm_end_of_samples,
    step_zmp_samples,
)
from gait.divergent import dcm_step
from gait.lipm import natural_frequency
from gait.step_plan import MoveCommand, plan_steps

W0, DT = natural_frequency(0.74), 0.005


def _feet(command, n):
    steps = plan_steps(command, n, width_m=0.16)
    return [np.array([0.0, 0.08])] + [np.array([s.x_m, s.y_m]) for s in steps]


def _step_samples(centers, k, command, heel_toe):
    direction = np.array([1.0, 0.0]) if command.forward_speed_m_s else np.zeros(2)
    return step_zmp_samples(centers[k], centers[k + 1], heel_toe, direction,
                            command.double_support_s, command.step_s - command.double_support_s,
                            DT)


@pytest.mark.parametrize("speed, heel_toe", [(0.0, 0.0), (1.55 / 3.6, 0.04)])
def test_cyclic_gait_returns_shifted_after_one_cycle(speed, heel_toe):
    command = MoveCommand(forward_speed_m_s=speed, step_s=0.5, double_support_s=0.1)
    centers = _feet(command, 6)
    cycle = np.vstack([_step_samples(centers, k, command, heel_toe)[0] for k in (2, 3)])
    shift = centers[4] - centers[2]
    q = cyclic_dcm(cycle, shift, W0, DT)  # cyclic DCM at the cycle start (world)
    q_sim = q.copy()
    for z in cycle:  # brute force, one sample at a time
        q_sim = dcm_step(q_sim, z, W0, DT)
    np.testing.assert_allclose(q_sim, q + shift, atol=1e-9)


def test_casadi_boundary_solution_matches_the_closed_form():
    solver = BoundaryConditionSolver(max_shift_m=0.1)
    rng = np.random.default_rng(0)
    for _ in range(50):
        q_end, target = rng.normal(size=2) * 0.05, rng.normal(size=2) * 0.05
        sens = float(rng.uniform(0.5, 3.0))
        result = solver.solve(q_end, sens, target)
        assert result.solved
        np.testing.assert_allclose(result.zmp_shift, solver.closed_form(q_end, sens, target),
                                   atol=1e-7)


def _walk(command, heel_toe, q, n_steps, solver):
    """Replan every step: shift the single-support ZMP so the step ends on the cyclic DCM."""
    centers = _feet(command, n_steps + 4)
    errors = []
    for k in range(n_steps):
        zmp, single = _step_samples(centers, k, command, heel_toe)
        cycle = np.vstack([_step_samples(centers, j, command, heel_toe)[0] for j in (k + 1, k + 2)])
        target = cyclic_dcm(cycle, centers[k + 3] - centers[k + 1], W0, DT)
        q_end0 = dcm_end_of_samples(q, zmp, W0, DT)
        sens = float(dcm_end_of_samples(np.zeros(2), np.ones((zmp.shape[0], 1)), W0, DT,
                                        weights=single.astype(float))[0])
        shift = solver.solve(q_end0, sens, target).zmp_shift
        for z in zmp + single[:, None] * shift:
            q = dcm_step(q, z, W0, DT)
        errors.append(float(np.linalg.norm(q - target)))
    return errors


def test_from_rest_walking_in_place_lands_on_the_cyclic_gait():
    command = MoveCommand(step_s=0.5, double_support_s=0.1)
    errors = _walk(command, 0.0, np.zeros(2), 8, BoundaryConditionSolver(max_shift_m=0.1))
    assert max(errors) < 1e-4  # the first step already ends on the cyclic DCM, and stays


def test_a_perturbed_forward_gait_returns_to_the_cyclic_gait():
    command = MoveCommand(forward_speed_m_s=1.55 / 3.6, step_s=0.5, double_support_s=0.1)
    centers = _feet(command, 3)
    cycle = np.vstack([_step_samples(centers, j, command, 0.04)[0] for j in (0, 1)])
    q0 = cyclic_dcm(cycle, centers[2] - centers[0], W0, DT) + np.array([0.02, -0.01])
    errors = _walk(command, 0.04, q0, 8, BoundaryConditionSolver(max_shift_m=0.1))
    assert max(errors) < 1e-4


def test_beyond_the_sole_the_shift_saturates_and_the_error_grows():
    """ZMP modulation alone cannot absorb a large error: what step changes are for (Sec. VI)."""
    command = MoveCommand(forward_speed_m_s=1.55 / 3.6, step_s=0.5, double_support_s=0.1)
    errors = _walk(command, 0.04, np.zeros(2), 3, BoundaryConditionSolver(max_shift_m=0.1))
    assert errors[2] > errors[1] > errors[0] > 0.1
