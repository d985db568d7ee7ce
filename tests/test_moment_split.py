# SPDX-License-Identifier: Apache-2.0
"""The moment split's bound on the model pendulum's moment (wbc.control.moment_split): the QP's
``M_pend`` limits follow the planned vertical force while running, are the full friction bound
``mu m g h`` again once walking (a gait with no vertical-force schedule), and zero with ground
reaction control only."""

from types import SimpleNamespace

import numpy as np
import pytest

from gait.lipm import GRAVITY_M_S2, critical_damping_gains, natural_frequency
from wbc.control.balance_params import StabilizerParams
from wbc.control.moment_split import MomentSplit
from wbc.control.qp.formulation import _Limits
from wbc.control.stabilizer import ModelPendulum

MASS, HEIGHT, MU = 50.0, 0.8, 0.7


def _split(model_zmp: bool) -> tuple[MomentSplit, SimpleNamespace]:
    omega = natural_frequency(HEIGHT)
    pendulum = ModelPendulum(MASS, HEIGHT, omega, critical_damping_gains(MASS, HEIGHT, 1.5))
    split = MomentSplit(StabilizerParams(model_zmp=model_zmp), MU, MASS, HEIGHT, pendulum,
                        np.array([1.0, 1.0]), 0.001)
    stale = _Limits("pendulum", np.full(2, -99.0), np.full(2, 99.0))  # not yet written
    qp = SimpleNamespace(constraints={"pendulum": stale})
    return split, qp


def _gait(ratio):
    return SimpleNamespace(vertical_force_ratio=lambda: ratio)


def test_the_pendulum_bound_follows_the_run_and_is_whole_again_walking():
    split, qp = _split(model_zmp=True)
    full = MU * MASS * GRAVITY_M_S2 * HEIGHT
    limits = qp.constraints["pendulum"]
    split._pendulum_limit(qp, _gait(None))  # standing or walking
    np.testing.assert_allclose(limits.upper, full)
    np.testing.assert_allclose(limits.lower, -full)
    for ratio in (1.8, 0.3, 0.0):  # running: support, landing, flight
        assert split._pendulum_limit(qp, _gait(ratio)) == pytest.approx([full * ratio] * 2)
        np.testing.assert_allclose(limits.upper, full * ratio)
    split._pendulum_limit(qp, _gait(None))  # the run handed over to walking
    np.testing.assert_allclose(limits.upper, full)
    np.testing.assert_allclose(limits.lower, -full)


def test_ground_reaction_control_only_leaves_the_pendulum_no_moment():
    split, qp = _split(model_zmp=False)
    for ratio in (None, 1.0, 0.0):
        split._pendulum_limit(qp, _gait(ratio))
        np.testing.assert_array_equal(qp.constraints["pendulum"].upper, 0.0)
        np.testing.assert_array_equal(qp.constraints["pendulum"].lower, 0.0)


def test_the_moment_limit_never_leaves_the_qp_an_empty_band():
    """With a 20 mm moment limit the ground moment's band is the limit's where the support
    box reaches that far from the desired ZMP, and the box's own where the desired ZMP lies
    further outside it (an empty band made the QP infeasible after a changed step landed)."""
    from wbc.control.split import _CMPL_HI, _CMPL_LO, _SIZE, _polygon_bound

    corners = np.array([[-0.09, -0.05, 0.0], [0.13, -0.05, 0.0], [0.13, 0.05, 0.0],
                        [-0.09, 0.05, 0.0]])
    active = np.ones(4, bool)
    weight, margin, limit = 500.0, 0.01, 0.02
    bound = np.array([margin, limit, weight, 1.0, 0.0])
    out = np.zeros(_SIZE)
    _polygon_bound(corners, active, np.array([0.0, 0.0]), bound, out)  # inside: the limit
    np.testing.assert_allclose(out[_CMPL_LO:_CMPL_LO + 2], [-weight * limit] * 2)
    np.testing.assert_allclose(out[_CMPL_HI:_CMPL_HI + 2], [weight * limit] * 2)
    _polygon_bound(corners, active, np.array([0.2, 0.0]), bound, out)  # 70 mm beyond the toe
    lo, hi = out[_CMPL_LO], out[_CMPL_HI]
    assert lo <= hi  # a band the QP can meet
    assert lo == pytest.approx(weight * (-0.09 + margin - 0.2))  # the box's own
    assert hi == pytest.approx(weight * (0.13 - margin - 0.2))
    assert out[_CMPL_LO + 1] == pytest.approx(-weight * limit)  # y keeps the limit
