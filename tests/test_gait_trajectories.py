# SPDX-License-Identifier: Apache-2.0
"""ZMP and swing-foot trajectories: boundary values, continuity, derivatives by finite
differences."""

import numpy as np
import pytest

from gait.trajectories import (
    quintic,
    swing_foot,
    zmp_double_support,
    zmp_single_support,
)


def test_quintic_derivatives_match_finite_differences():
    s = np.linspace(0.01, 0.99, 50)
    h = 1e-6
    _b, db, ddb = quintic(s)
    np.testing.assert_allclose((quintic(s + h)[0] - quintic(s - h)[0]) / (2 * h), db, atol=1e-6)
    np.testing.assert_allclose((quintic(s + h)[1] - quintic(s - h)[1]) / (2 * h), ddb, atol=1e-5)
    assert quintic(0.0)[0] == 0 and quintic(1.0)[0] == 1
    assert quintic(0.0)[1] == quintic(1.0)[1] == 0


def test_zmp_moves_heel_to_toe_then_is_handed_q1_to_q2():
    heel, toe = np.array([-0.07, 0.08]), np.array([0.11, 0.08])
    np.testing.assert_allclose(zmp_single_support(heel, toe, 0.0), heel)
    np.testing.assert_allclose(zmp_single_support(heel, toe, 1.0), toe)
    q2 = np.array([0.13, -0.08])  # next foot's heel
    np.testing.assert_allclose(zmp_double_support(toe, q2, 0.0), toe)  # continuous at the switch
    np.testing.assert_allclose(zmp_double_support(toe, q2, 0.5), 0.5 * (toe + q2))


def test_swing_foot_lifts_and_lands_with_zero_velocity():
    start, end = np.array([0.0, 0.08, 0.0]), np.array([0.2, 0.08, 0.0])
    t = np.linspace(0.0, 0.4, 401)
    pos, vel = swing_foot(start, end, 0.05, 0.4, t)
    np.testing.assert_allclose(pos[0], start, atol=1e-12)
    np.testing.assert_allclose(pos[-1], end, atol=1e-12)
    np.testing.assert_allclose(vel[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(vel[-1], 0.0, atol=1e-12)
    assert pos[200, 2] == pytest.approx(0.05)
    np.testing.assert_allclose(np.gradient(pos, t, axis=0)[1:-1], vel[1:-1], atol=2e-3)


def test_swing_foot_rejects_a_zero_duration():
    with pytest.raises(ValueError, match="0.0"):
        swing_foot(np.zeros(3), np.ones(3), 0.05, 0.0, 0.1)


def test_the_heel_to_toe_travel_is_one_rule_for_walking_and_running():
    """Proportional to the step up to its full length, then capped; a step backward gets the
    same travel the other way (a rule the running generator once lacked: its backward step
    ran heel to toe against the motion)."""
    from gait.trajectories import heel_toe_travel

    assert heel_toe_travel(0.1, 0.04, 0.2) == pytest.approx(0.02)
    assert heel_toe_travel(0.5, 0.04, 0.2) == pytest.approx(0.04)
    assert heel_toe_travel(-0.1, 0.04, 0.2) == pytest.approx(-0.02)
    assert heel_toe_travel(-0.5, 0.04, 0.2) == pytest.approx(-0.04)
    assert heel_toe_travel(0.1, 0.04, 0.0) == pytest.approx(0.04)  # no ramp: always full
