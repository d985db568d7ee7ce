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
from wbc.control.term_check import check_term, moving_state
from wbc.control.terms import TERM_KINDS, FramePositionTask, default_terms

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
    return moving_state(robot)


def _load_example():
    spec = importlib.util.spec_from_file_location("hand_position", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # registers the kind "hand_position"


def _tables(robot) -> dict:
    """One table per term kind there is (the library's and the example's)."""
    forearm = {"biped130": "l_forearm"}.get(robot.spec.name, robot.model.frames[-1].name)
    tables = {"hand": {"kind": "frame_position", "frame": forearm, "offset_m": [0.0, 0.02, -0.2],
                       "target_offset_m": [0.1, 0.0, 0.0]}}
    if robot.spec.name == "biped130":  # the example's frames are biped130's
        tables["left_hand"] = {"kind": "hand_position", "side": "left"}
    return tables


def _terms(robot):
    _load_example()
    qp = BalanceParams.from_tables({"qp": {"momentum_weight": 10.0}}).qp
    return default_terms(robot, qp, QpWeights(), _tables(robot))


def _dynamics(robot, q, v) -> RobotDynamics:
    dyn = RobotDynamics(robot, np.zeros(robot.nv - 6))
    dyn.update(q, v)
    return dyn


def test_every_term_kind_is_checked():
    """A kind registered without a table here would go unchecked: the list is every kind."""
    _load_example()
    robot = RobotModel(load_scenario("stand").robot_spec())
    assert {t["kind"] for t in _tables(robot).values()} == set(TERM_KINDS)


def test_every_term_keeps_its_contract(robot, state):
    """Rows of the declared size, finite, a positive weight; the Jacobian, the drift and (a
    position task's) J v against finite differences."""
    q, v = state
    checks = [check_term(term, robot, q, v) for term in _terms(robot)]
    assert {c.name for c in checks} >= {"com_height", "yaw_momentum", "liftoff_momentum",
                                          "hand"}
    for check in checks:
        assert check.ok(), str(check)
        assert check.jacobian_error < 1e-7 and check.drift_error < 1e-6, str(check)


class _WrongJacobian(FramePositionTask):
    def rows(self, state):
        J, drift, acc = super().rows(state)
        return 1.01 * J, drift, acc


class _WrongDrift(FramePositionTask):
    def rows(self, state):
        J, drift, acc = super().rows(state)
        return J, drift + 0.01 * (1.0 + np.abs(drift)), acc


def test_the_check_finds_a_term_that_breaks_its_contract(robot, state):
    q, v = state
    frame = robot.model.frames[-1].name
    wrong_j = check_term(_WrongJacobian("wrong_j", robot, frame), robot, q, v)
    assert not wrong_j.ok() and wrong_j.jacobian_error > 1e-3 and wrong_j.position_error > 1e-3
    wrong_d = check_term(_WrongDrift("wrong_d", robot, frame), robot, q, v)
    assert not wrong_d.ok() and wrong_d.drift_error > 1e-3 and wrong_d.jacobian_error < 1e-7
    nan = check_term(_WrongJacobian("nan", robot, frame, weight=float("nan")), robot, q, v)
    assert not nan.weight_positive and not nan.ok()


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


def test_the_liftoff_momentum_task_steers_to_the_plan_in_support_only(robot, state):
    """In support it asks L'_plan + k (L_plan - L) of the whole body's momentum about x and
    y (L from Pinocchio's centroidal momentum); in flight a zero rate."""
    from types import SimpleNamespace

    from wbc.control.terms import LiftOffMomentumTask, TickState
    q, v = state
    dyn = _dynamics(robot, q, v)
    task = LiftOffMomentumTask(10.0, 30.0)
    data = robot.model.createData()
    pin.computeCentroidalMomentum(robot.model, data, q, v)
    momentum = data.hg.angular[:2]
    ref = SimpleNamespace(contact=np.array([True, False]),
                          angular_momentum_rate_nm=np.array([5.0, -7.0, 1.0]),
                          angular_momentum_nms=np.array([0.2, -0.1, 0.0]))
    _, _, target = task.rows(TickState(q, v, dyn, ref))
    np.testing.assert_allclose(target, [5.0, -7.0] + 30.0 * ([0.2, -0.1] - momentum), rtol=1e-9)
    ref.contact = np.array([False, False])
    _, _, target = task.rows(TickState(q, v, dyn, ref))
    np.testing.assert_array_equal(target, 0.0)
