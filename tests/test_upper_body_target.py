# SPDX-License-Identifier: Apache-2.0
"""The upper body's orientation task (wbc.control.task_targets.TaskTargets.write_upper_body):
it follows the gait's desired tilt with its acceleration as feed-forward, and weighs
``qp.upper_body_flight_weight`` while the gait plans no foot down."""

from types import SimpleNamespace

import numpy as np
import pytest

from wbc.control.balance_params import BalanceParams
from wbc.control.qp.formulation import QpWeights
from wbc.control.task_targets import TaskTargets


class _Task:
    """Records what the targets stage writes into a QP task."""

    def __init__(self):
        self.weights, self.acc = [], None

    def set_weight(self, weight):
        self.weights.append(weight)

    def update(self, jacobian, drift, acc):
        self.acc = np.array(acc)


def _targets(**qp):
    params = BalanceParams.from_tables({"qp": qp, "stabilizer": {"wheel_kp": 400.0,
                                                                 "wheel_kd": 40.0}})
    n = 3
    return TaskTargets(params, QpWeights(), np.zeros(7 + n), -np.ones(n), np.ones(n),
                       np.ones(n), 2)


def _ref(contact, tilt=(0.0, 0.0), rate=(0.0, 0.0), acc=(0.0, 0.0)):
    return SimpleNamespace(contact=np.array(contact), upper_body_tilt_rad=np.array(tilt),
                           upper_body_tilt_rate_rad_s=np.array(rate),
                           upper_body_tilt_acc_rad_s2=np.array(acc), body_yaw_rad=0.0,
                           body_yaw_rate_rad_s=0.0)


DYN = SimpleNamespace(upper_body_rotation=np.eye(3), upper_body_rate=np.zeros(3),
                      upper_body_jacobian=np.zeros((3, 5)), upper_body_drift=np.zeros(3))


def test_it_follows_the_desired_tilt_with_its_acceleration_as_feed_forward():
    targets, task = _targets(), _Task()
    qp = SimpleNamespace(tasks={"upper_body": task})
    tilt, rate, acc = targets.write_upper_body(qp, DYN, _ref([True, False], tilt=(0.01, -0.02),
                                                             rate=(0.1, 0.2), acc=(3.0, -4.0)))
    # upright and still now: acc_des + kp (tilt_des - 0) + kd (rate_des - 0)
    np.testing.assert_allclose(task.acc[:2], [3.0 + 400 * 0.01 + 40 * 0.1,
                                              -4.0 - 400 * 0.02 + 40 * 0.2])
    np.testing.assert_allclose(acc, task.acc)


@pytest.mark.parametrize("flight_weight", [None, 100.0])
def test_in_flight_the_upper_body_weighs_its_flight_weight(flight_weight):
    targets = _targets(**({} if flight_weight is None else
                          {"upper_body_flight_weight": flight_weight}))
    task = _Task()
    qp = SimpleNamespace(tasks={"upper_body": task})
    for contact in ([True, False], [True, False], [False, False], [False, False],
                    [False, True]):
        targets.write_upper_body(qp, DYN, _ref(contact))
    ground = QpWeights().upper_body
    flight = ground if flight_weight is None else flight_weight
    assert task.weights == [ground, flight, ground]  # written when it changes only


def test_a_flight_weight_that_is_not_positive_is_named():
    from wbc.errors import ConfigError
    with pytest.raises(ConfigError, match="qp.upper_body_flight_weight"):
        _targets(upper_body_flight_weight=0.0)
