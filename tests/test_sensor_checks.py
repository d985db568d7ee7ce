# SPDX-License-Identifier: Apache-2.0
"""The sensor checks tick by tick on made-up readings: the gyro against the legs' rate
(:class:`GyroCheck`), a six-axis sensor reading nothing under a foot in support
(:class:`ForceSensorCheck`). In closed loop: tests/test_fault_injection.py."""

from __future__ import annotations

import numpy as np
import pytest

from wbc.control.balance_params import EstimatorParams
from wbc.control.measurement import ForceTorque, Measurement
from wbc.control.supervisors import ForceSensorCheck, GyroCheck

BIAS = np.array([0.01, -0.02, 0.0])


def _check() -> GyroCheck:
    return GyroCheck.from_params(EstimatorParams())


def _feed(check, rates, legs, bias=BIAS):
    """Each tick's reading out of ``check`` for readings ``rates`` (n, 3) plus ``bias``,
    with the legs' rates ``legs`` (``None``: no loaded foot down)."""
    return np.array([check.check(g + bias, bias, l, 0.001 * i)
                     for i, (g, l) in enumerate(zip(rates, legs))])


def test_a_spike_with_a_foot_down_is_replaced_by_the_legs_rate_while_it_lasts():
    n, spike = 400, slice(100, 300)  # 200 ticks: ten times the rejection without the legs
    true = np.column_stack([0.3 * np.sin(np.arange(n) * 0.01), np.zeros(n), np.zeros(n)])
    read = true.copy()
    read[spike] += 5.0
    legs = true + 0.05  # the legs' rate a little off, as a rolling sole makes it
    check = _check()
    used = np.array([check.check(r + BIAS, BIAS, l, 0.001 * i)
                     for i, (r, l) in enumerate(zip(read, legs))])
    agree = EstimatorParams().gyro_kinematics_agree_ticks  # then believed once it agrees
    held = slice(100, 300 + agree - 1)  # this long
    np.testing.assert_allclose(used[held] - BIAS, legs[held])  # the legs' rate throughout
    outside = np.r_[0:100, 300 + agree - 1:n]
    np.testing.assert_allclose(used[outside] - BIAS, read[outside])  # believed otherwise
    assert check.rejected == 200 + agree - 1


def test_without_a_foot_down_the_last_good_rate_is_held_for_a_while_only():
    check = _check()
    rates = np.zeros((60, 3))
    rates[10:] += 5.0  # a step change that lasts: believed after reject_max_ticks
    used = _feed(check, rates, [None] * 60)
    limit = EstimatorParams().gyro_reject_max_ticks
    np.testing.assert_allclose(used[10:10 + limit], np.tile(BIAS, (limit, 1)))
    np.testing.assert_allclose(used[10 + limit:], rates[10 + limit:] + BIAS)
    assert check.rejected == limit


def test_a_spike_that_outlasts_a_flight_is_rejected_from_the_landing_on():
    check = _check()
    rates = np.zeros((80, 3))
    rates[10:70] += 5.0  # 60 ticks: 30 in the air, 30 on a loaded foot
    legs = [None] * 40 + [np.zeros(3)] * 40
    used = _feed(check, rates, legs)
    limit = EstimatorParams().gyro_reject_max_ticks
    np.testing.assert_allclose(used[10:10 + limit], np.tile(BIAS, (limit, 1)))  # held
    np.testing.assert_allclose(used[10 + limit:40], rates[10 + limit:40] + BIAS)  # believed
    np.testing.assert_allclose(used[40:], np.tile(BIAS, (40, 1)))  # the legs' from the landing
    agree = EstimatorParams().gyro_kinematics_agree_ticks
    assert check.rejected == limit + 30 + agree - 1


def test_a_slow_drift_away_from_the_legs_is_caught_at_the_onset_and_held_to_agreement():
    p = EstimatorParams(gyro_kinematics_onset_rad_s=4.0)  # off by default
    check = GyroCheck.from_params(p)
    drift = np.linspace(0.0, 6.0, 601)  # 10 rad/s^2: never a jump in one tick
    rates = np.column_stack([np.zeros(601), drift, np.zeros(601)])
    _feed(check, rates, [np.zeros(3)] * 601)
    first = int(np.argmax(drift > p.gyro_kinematics_onset_rad_s))
    assert check.rejected == 601 - first
    back = np.column_stack([np.zeros(601), drift[::-1], np.zeros(601)])
    check_back = GyroCheck.from_params(p)
    check_back._lying = True  # mid-lie: believed again only within the agreement
    _feed(check_back, back, [np.zeros(3)] * 601)
    assert check_back.rejected == int(np.sum(drift[::-1] > p.gyro_kinematics_agree_rad_s)) + (
        p.gyro_kinematics_agree_ticks - 1)


def test_a_lie_confirmed_by_the_legs_is_held_through_a_flight_until_it_ends():
    check = _check()
    rates = np.zeros((120, 3))
    rates[10:100] += 5.0  # on a loaded foot 20 ticks, then 60 in the air, then landed
    legs = [np.zeros(3)] * 30 + [None] * 60 + [np.zeros(3)] * 30
    used = _feed(check, rates, legs)
    np.testing.assert_allclose(used[10:100], np.tile(BIAS, (90, 1)))  # never the spike
    assert check.rejected == 90 + EstimatorParams().gyro_kinematics_agree_ticks - 1
    # one tick of chance agreement at a lift-off does not end it
    check = _check()
    legs = [np.zeros(3)] * 29 + [np.full(3, 5.0)] + [None] * 60 + [np.zeros(3)] * 30
    used = _feed(check, rates, legs)
    assert np.all(np.abs(used[10:100] - BIAS) < 5.0 + 1e-9)
    np.testing.assert_allclose(used[30:90], np.tile(BIAS, (60, 1)))


def test_normal_disagreement_and_a_jump_that_the_legs_confirm_are_believed():
    check = _check()
    rates = np.zeros((50, 3))
    rates[20:, 0] = 3.0  # a real jump (a landing, say), the legs agree
    used = _feed(check, rates, list(rates + 0.5))  # and the legs 0.5 rad/s off throughout
    np.testing.assert_allclose(used, rates + BIAS)
    assert check.rejected == 0


def _ft(fz, torque=(0.0, 0.0, 0.0)):
    return ForceTorque(np.array([0.0, 0.0, fz]), np.array(torque, float))


def _measure(left: ForceTorque, right: ForceTorque) -> Measurement:
    return Measurement(1.0, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), left, right)


@pytest.mark.parametrize("support", [(True, True), (True, False)])
def test_a_dead_sensor_under_a_foot_in_support_takes_the_weight_the_other_leaves(support):
    check = ForceSensorCheck(weight_n=500.0, dt_s=0.001)
    check.check(_measure(_ft(250.0), _ft(250.0)), (True, True))  # both read
    right = _ft(180.0 if support[1] else 0.4, (1.0, -2.0, 0.0))
    quiet = _measure(_ft(0.0), right)
    for _ in range(4):  # a sole bouncing off the ground for 4 ms: believed
        assert check.check(quiet, support) is quiet
    out = check.check(quiet, support)  # the fifth: flagged, and the four before it counted
    expected = 500.0 - (180.0 if support[1] else 0.4)
    np.testing.assert_allclose(out.ft_left.force_n, [0.0, 0.0, expected])
    np.testing.assert_allclose(out.ft_left.torque_nm, 0.0)
    assert out.ft_right is right and check.flagged == 5
    live = _measure(_ft(300.0), right)
    assert check.check(live, support) is live and check.flagged == 5  # reads again


def test_both_dead_share_the_weight_and_a_live_or_swinging_foot_is_left_alone():
    check = ForceSensorCheck(weight_n=500.0, dt_s=0.001, dead_after_s=0.001)
    first = _measure(_ft(0.0), _ft(0.0))  # before any contact force: not judged yet
    assert check.check(first, (True, True)) is first and check.flagged == 0
    check.check(_measure(_ft(250.0), _ft(250.0)), (True, True))
    out = check.check(_measure(_ft(0.0), _ft(0.0)), (True, True))
    assert out.ft_left.force_n[2] == out.ft_right.force_n[2] == 250.0
    quiet = _measure(_ft(0.0), _ft(0.35))  # a swinging foot reads its sole's weight
    assert check.check(quiet, (False, True)) is quiet  # not in support: not looked at
    live = _measure(_ft(0.35), _ft(300.0))
    assert check.check(live, (True, True)) is live  # reads something: believed
    assert check.flagged == 1
