# SPDX-License-Identifier: Apache-2.0
"""The contract every acceleration term keeps (wbc.control.terms): rows of its declared size,
finite, its Jacobian the derivative of its task-space velocity with respect to ``v``, its
drift the velocity's rate along ``q' = v`` at zero acceleration, and for a position task the
Jacobian the derivative of its position: each against finite differences on a state away
from the nominal one. The built-in tasks of the paper's structure (the feet, the upper body,
the flywheel) are checked the same way on the rigid-body quantities they read."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from wbc.app.scenario import apply_overrides, load_scenario
from wbc.control.balance_params import BalanceParams
from wbc.control.dynamics import RobotDynamics
from wbc.control.qp.formulation import QpWeights
from wbc.control.robot_model import RobotModel
from wbc.control.stabilizer import WHEEL_FROM_LDOT
from wbc.control.terms import FramePositionTask, TickState, default_terms

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "extend" / "hand_position.py"
EPS = 1e-6


@pytest.fixture(scope="module", params=["biped130", "g1"])
def robot(request):
    scenario = load_scenario("stand")
    if request.param == "g1":
        scenario = apply_overrides(scenario, ["robot=g1"])
    return RobotModel(scenario.robot_spec())


@pytest.fixture(scope="module")
def state(robot):
    """A moving state away from the nominal one (every joint off, the base turning)."""
    rng = np.random.default_rng(7)
    q = robot.nominal_configuration()
    q = pin.integrate(robot.model, q, rng.normal(size=robot.nv) * 0.2)
    v = rng.normal(size=robot.nv) * 0.8
    return q, v


def _terms(robot):
    spec = importlib.util.spec_from_file_location("hand_position", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    forearm = {"biped130": "l_forearm"}.get(robot.spec.name, robot.model.frames[-1].name)
    tables = {"hand": {"kind": "frame_position", "frame": forearm, "offset_m": [0.0, 0.02, -0.2],
                       "target_offset_m": [0.1, 0.0, 0.0]}}
    if robot.spec.name == "biped130":  # the example's frames are biped130's
        tables["left_hand"] = {"kind": "hand_position", "side": "left"}
    return default_terms(robot, BalanceParams().qp, QpWeights(), tables)


def _dynamics(robot, q, v) -> RobotDynamics:
    dyn = RobotDynamics(robot, np.zeros(robot.nv - 6))
    dyn.update(q, v)
    return dyn


def _rows(robot, term, q, v):
    dyn = _dynamics(robot, q, v)
    tick = TickState(q, v, dyn, ref=None, com_ref=np.zeros(3))
    term.reset(tick)
    if term.name == "com_height":  # its target needs a reference: a still one at the CoM
        from types import SimpleNamespace
        tick.ref = SimpleNamespace(com_acc_m_s2=np.zeros(3), com_vel_m_s=np.zeros(3))
    return term.rows(tick)


def test_every_term_has_finite_rows_of_its_declared_size(robot, state):
    q, v = state
    for term in _terms(robot):
        J, drift, acc = _rows(robot, term, q, v)
        assert J.shape == (term.n_rows, robot.nv), term.name
        assert np.shape(drift) == (term.n_rows,) and np.shape(acc) == (term.n_rows,), term.name
        assert np.isfinite(J).all() and np.isfinite(drift).all() and np.isfinite(acc).all()
        assert np.all(np.asarray(term.weight) > 0), term.name


def test_every_terms_jacobian_and_drift_against_finite_differences(robot, state):
    q, v = state
    model = robot.model
    for term in _terms(robot):
        J, drift, _ = _rows(robot, term, q, v)
        # J = d(velocity)/dv: velocity is linear in v
        dv = np.random.default_rng(1).normal(size=robot.nv)
        dvel = (term.velocity(robot, q, v + EPS * dv) - term.velocity(robot, q, v - EPS * dv))
        np.testing.assert_allclose(J @ dv, dvel / (2 * EPS), rtol=1e-5, atol=1e-6,
                                   err_msg=term.name)
        # drift = d(J(q) v)/dt along q' = v, at zero acceleration
        ahead, behind = pin.integrate(model, q, EPS * v), pin.integrate(model, q, -EPS * v)
        rate = (term.velocity(robot, ahead, v) - term.velocity(robot, behind, v)) / (2 * EPS)
        np.testing.assert_allclose(drift, rate, rtol=1e-4, atol=1e-5, err_msg=term.name)
        if isinstance(term, FramePositionTask):  # J v = d(position)/dt
            pos = (term.position_at(robot, ahead) - term.position_at(robot, behind)) / (2 * EPS)
            np.testing.assert_allclose(J @ v, pos, rtol=1e-5, atol=1e-6, err_msg=term.name)


def test_the_paper_structures_tasks_rows_against_finite_differences(robot, state):
    """The feet's, the upper body's and the flywheel's rows, as RobotDynamics gives them."""
    q, v = state
    model = robot.model
    ahead, behind = pin.integrate(model, q, EPS * v), pin.integrate(model, q, -EPS * v)
    dyn, dyn_a, dyn_b = (_dynamics(robot, x, v) for x in (q, ahead, behind))
    for name, rows, velocity in (
            ("feet", lambda d: (d.foot_jacobian, d.foot_drift), lambda d: d.foot_jacobian @ v),
            ("upper body", lambda d: (d.upper_body_jacobian, d.upper_body_drift),
             lambda d: d.upper_body_jacobian @ v),
            ("flywheel", lambda d: (WHEEL_FROM_LDOT @ d.centroidal_map[3:6],
                                    WHEEL_FROM_LDOT @ d.centroidal_drift[3:6]),
             lambda d: WHEEL_FROM_LDOT @ d.centroidal_map[3:6] @ v)):
        J, drift = (np.array(x) for x in rows(dyn))
        rate = (velocity(dyn_a) - velocity(dyn_b)) / (2 * EPS)
        np.testing.assert_allclose(drift, rate, rtol=1e-4, atol=1e-5, err_msg=name)
    # the feet's velocity is their pose's rate (LOCAL_WORLD_ALIGNED): positions by FD
    positions = [np.concatenate([dd.foot_pose[k].translation for k in range(len(robot.feet))])
                 for dd in (dyn_a, dyn_b)]
    linear = np.concatenate([dyn.foot_jacobian[6 * k:6 * k + 3] @ v
                             for k in range(len(robot.feet))])
    np.testing.assert_allclose(linear, (positions[0] - positions[1]) / (2 * EPS), rtol=1e-5,
                               atol=1e-6)
