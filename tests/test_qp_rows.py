# SPDX-License-Identifier: Apache-2.0
"""The QP's tasks and constraints write the same rows as the pure block functions of
``wbc.control.qp.blocks`` (the reference forms), and own disjoint rows by name."""

from __future__ import annotations

import numpy as np
import pytest

from wbc.control.qp import blocks
from wbc.control.qp.formulation import QpWeights, WholeBodyQp

CORNER_ROWS = [slice(0, 4), slice(4, 8)]
NV = 25


@pytest.fixture
def qp() -> WholeBodyQp:
    return WholeBodyQp(NV, CORNER_ROWS, 0.7, QpWeights())


def _points(rng) -> np.ndarray:
    return rng.normal(size=(8, 3)) * 0.1


def test_rows_are_disjoint_and_cover_each_stack(qp):
    for stack, objects in ((qp.A, qp.equalities), (qp.C, qp.inequalities), (qp.Q, qp.tasks)):
        covered = np.zeros(stack.shape[0], int)
        for obj in objects.values():
            covered[obj.rows] += 1
        assert np.all(covered == 1)


def test_yaw_moment_rows_match_the_block_function(qp):
    rng = np.random.default_rng(0)
    points, centers, gamma = _points(rng), rng.normal(size=(2, 3)) * 0.1, 0.03
    con = qp.inequalities["yaw_moment"]
    con.update(points, centers, gamma)
    f0 = NV
    for k, sl in enumerate(CORNER_ROWS):
        c, lo, up = blocks.yaw_moment_rows(points[sl], centers[k], gamma)
        np.testing.assert_array_equal(con.C[2 * k : 2 * k + 2, f0 + 3 * sl.start : f0 + 3 * sl.stop], c)
        np.testing.assert_array_equal(con.l[2 * k : 2 * k + 2], lo)
        np.testing.assert_array_equal(con.u[2 * k : 2 * k + 2], up)
    # nothing outside the foot's own forces
    mask = np.zeros_like(con.C, bool)
    for k, sl in enumerate(CORNER_ROWS):
        mask[2 * k : 2 * k + 2, f0 + 3 * sl.start : f0 + 3 * sl.stop] = True
    assert not np.any(con.C[~mask])


def test_ground_moment_rows_match_the_block_function(qp):
    rng = np.random.default_rng(1)
    points, zmp, delta = _points(rng), rng.normal(size=2) * 0.05, rng.normal(size=2)
    eq = qp.equalities["ground_moment"]
    eq.update(points, zmp, delta)
    lay = qp.layout
    np.testing.assert_allclose(eq.A[:, lay.f], blocks.cop_moment_rows(points, zmp), atol=0)
    np.testing.assert_array_equal(eq.A[:, lay.m_cmpl], -np.eye(2))
    np.testing.assert_array_equal(eq.b, delta)


@pytest.mark.parametrize("pattern", [[True] * 8, [True] * 4 + [False] * 4,
                                     [False] * 4 + [True] * 4])
def test_unilateral_bounds_match_the_block_function(qp, pattern):
    bound = qp.bounds["unilateral"]
    for f_min in (3.0, 0.0, 7.5):
        bound.update(f_min, np.array(pattern))
        lower, upper = blocks.normal_force_bounds(f_min, 8, np.array(pattern))
        np.testing.assert_array_equal(bound.lb, lower)
        np.testing.assert_array_equal(bound.ub, upper)
    with pytest.raises(ValueError, match="f_min"):
        bound.update(-1.0, np.array(pattern))


def test_friction_rows_match_the_block_function(qp):
    qp.set_friction(0.4)
    con = qp.inequalities["friction"]
    c, lo, up = blocks.friction_pyramid(0.4, np.tile([0.0, 0.0, 1.0], (8, 1)))
    np.testing.assert_array_equal(con.C[:, qp.layout.f], c)
    np.testing.assert_array_equal(con.u, up)
    np.testing.assert_array_equal(con.l, lo)


def test_a_task_cost_is_its_weighted_squared_error(qp):
    rng = np.random.default_rng(2)
    task = qp.tasks["upper_body"]
    jac, drift, target = rng.normal(size=(3, NV)), rng.normal(size=3), rng.normal(size=3)
    task.update(jac, drift, target)
    x = rng.normal(size=qp.layout.n)
    expected = 0.5 * QpWeights().upper_body * np.sum((jac @ x[:NV] + drift - target) ** 2)
    assert task.cost(x) == pytest.approx(expected, rel=1e-12)
