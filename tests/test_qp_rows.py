# SPDX-License-Identifier: Apache-2.0
"""The QP's tasks and constraints write the same rows as the pure block functions of
``wbc.control.qp.blocks`` (the reference forms), and own disjoint rows by name."""

from __future__ import annotations

import numpy as np
import pytest

from wbc.control.qp import blocks
from wbc.control.qp.formulation import QpWeights, WholeBodyQp
from wbc.control.qp.rows import Bound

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


def test_each_object_writes_into_its_own_rows_of_the_stacks(qp):
    """What an object writes through its views lands in the QP's arrays at its rows (and
    columns, for a bound), and nowhere else."""
    kinds = ((qp.equalities, ("A", "b"), (qp.A, qp.b)), (qp.inequalities, ("C", "l", "u"),
             (qp.C, qp.l, qp.u)), (qp.tasks, ("Q", "r"), (qp.Q, qp.r)))
    for objects, names, stacks in kinds:
        for stack in stacks:
            stack[...] = 0.0
        for i, obj in enumerate(objects.values(), start=1):
            for name in names:
                getattr(obj, name)[...] = i
        for i, obj in enumerate(objects.values(), start=1):
            for stack in stacks:
                assert np.all(stack[obj.rows] == i), obj.name
    qp.lb[:], qp.ub[:] = 0.0, 0.0
    for i, bound in enumerate(qp.bounds.values(), start=1):
        Bound.update(bound, -float(i), float(i))  # the views (unilateral has its own update)
    owner = np.zeros(qp.layout.n)
    for i, bound in enumerate(qp.bounds.values(), start=1):
        owner[bound.cols] = i
    np.testing.assert_array_equal(qp.ub, owner)
    np.testing.assert_array_equal(qp.lb, -owner)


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
    # independently: a corner in contact pushes with at least f_min and is free sideways,
    # a corner in the air carries nothing
    bound.update(3.0, np.array(pattern))
    for i, down in enumerate(pattern):
        lb, ub = bound.lb[3 * i : 3 * i + 3], bound.ub[3 * i : 3 * i + 3]
        if down:
            assert lb[2] == 3.0 and np.all(np.isinf(lb[:2])) and np.all(np.isinf(ub))
        else:
            assert np.all(lb == 0.0) and np.all(ub == 0.0)


def test_friction_rows_match_the_block_function(qp):
    qp.set_friction(0.4)
    con = qp.inequalities["friction"]
    c, lo, up = blocks.friction_pyramid(0.4, np.tile([0.0, 0.0, 1.0], (8, 1)))
    np.testing.assert_array_equal(con.C[:, qp.layout.f], c)
    np.testing.assert_array_equal(con.u, up)
    np.testing.assert_array_equal(con.l, lo)
    # independently: on flat ground the rows hold exactly when |f_x|, |f_y| <= mu f_z at
    # every corner
    rng = np.random.default_rng(4)
    x = np.zeros(qp.layout.n)
    for _ in range(200):
        forces = rng.normal(size=(8, 3)) * (1.0, 1.0, 2.0)
        x[qp.layout.f] = forces.ravel()
        inside = np.all(np.abs(forces[:, :2]) <= 0.4 * forces[:, 2:3])
        assert bool(np.all(con.C @ x <= con.u + 1e-12)) == inside


def test_torque_rows_match_the_block_function(qp):
    rng = np.random.default_rng(5)
    m = rng.normal(size=(NV, NV))
    m = m @ m.T
    h, jc = rng.normal(size=NV), rng.normal(size=(24, NV))
    tau_max = rng.uniform(10.0, 100.0, NV - 6)
    con = qp.inequalities["torque"]
    con.update(m, h, jc.T, tau_max)
    c, lo, up = blocks.torque_limit_rows(m[6:], h[6:], jc[:, 6:], tau_max)
    lay = qp.layout
    np.testing.assert_allclose(con.C[:, : lay.f.stop], c, atol=1e-15)
    np.testing.assert_allclose(con.l, lo, atol=1e-12)
    np.testing.assert_allclose(con.u, up, atol=1e-12)
    assert not np.any(con.C[:, lay.f.stop :])


def test_a_task_cost_is_its_weighted_squared_error(qp):
    rng = np.random.default_rng(2)
    task = qp.tasks["upper_body"]
    jac, drift, target = rng.normal(size=(3, NV)), rng.normal(size=3), rng.normal(size=3)
    task.update(jac, drift, target)
    x = rng.normal(size=qp.layout.n)
    expected = 0.5 * QpWeights().upper_body * np.sum((jac @ x[:NV] + drift - target) ** 2)
    assert task.cost(x) == pytest.approx(expected, rel=1e-12)


def test_a_weight_set_per_tick_reaches_the_assembled_qp(qp):
    """The feet task weighed per foot (a stance foot's rows 1e4, a swing foot's lower): the
    assembled cost 1/2 x'Hx + g'x + const equals the sum of the tasks' own costs at any x,
    before and after the change; a constant task refuses a new weight."""
    rng = np.random.default_rng(4)
    for task in qp.tasks.values():
        if not task.constant:
            task.update(rng.normal(size=(task.n_rows, NV)), rng.normal(size=task.n_rows),
                        rng.normal(size=task.n_rows))
    for name in ("split", "pendulum_ref"):
        qp.tasks[name].update(rng.normal(size=qp.tasks[name].n_rows))
    x, y = rng.normal(size=qp.layout.n), rng.normal(size=qp.layout.n)

    def assembled_difference():  # cost(x) - cost(y) from H and g, and from the tasks
        p = qp.problem()
        quad = lambda z: 0.5 * z @ p.H @ z + p.g @ z
        tasks = sum(t.cost(x) - t.cost(y) for t in qp.tasks.values())
        return quad(x) - quad(y), tasks

    before, tasks_before = assembled_difference()
    assert before == pytest.approx(tasks_before, rel=1e-9)
    feet = qp.tasks["feet"]
    feet.set_weight(np.repeat([QpWeights().contact, QpWeights().swing], 6))
    after, tasks_after = assembled_difference()
    assert after == pytest.approx(tasks_after, rel=1e-9)
    assert after != pytest.approx(before, rel=1e-6)  # the change did reach H and g
    with pytest.raises(ValueError, match="constant"):
        qp.tasks["posture"].set_weight(1.0)
