# SPDX-License-Identifier: Apache-2.0
"""The running gait's vertical motion (gait/running.py) against a brute-force integration
of its own force profile and the laws it must obey."""

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from gait.running import RunningVerticalMotion

MOTION = RunningVerticalMotion(mass_kg=49.9, support_s=0.26, flight_s=0.1,
                               touchdown_height_m=0.70)


def test_flight_is_ballistic():
    t = np.linspace(MOTION.support_s + 1e-6, MOTION.period_s - 1e-6, 101)
    assert np.all(MOTION.force_n(t) == 0.0)
    assert np.all(MOTION.acceleration_m_s2(t) == -MOTION.g)
    # and the flight's height is a parabola of curvature -g
    z = MOTION.height_m(t)
    second = np.polyfit(t, z, 2)[0] * 2.0
    assert second == pytest.approx(-MOTION.g, rel=1e-9)


def test_acceleration_is_the_force_over_the_mass_less_gravity():
    t = np.linspace(0.0, 2 * MOTION.period_s, 997)
    np.testing.assert_allclose(MOTION.acceleration_m_s2(t),
                               MOTION.force_n(t) / MOTION.mass_kg - MOTION.g, atol=1e-12)


def test_vertical_impulse_of_a_cycle_is_m_g_T():
    impulse, _ = quad(MOTION.force_n, 0.0, MOTION.period_s, points=[MOTION.support_s], limit=200)
    assert impulse == pytest.approx(MOTION.mass_kg * MOTION.g * MOTION.period_s, rel=1e-10)


def test_closed_form_matches_a_brute_force_integration_and_is_periodic():
    def rhs(t, state):  # Newton on the ground reaction alone
        return [state[1], float(MOTION.force_n(t)) / MOTION.mass_kg - MOTION.g]

    t_end = 3 * MOTION.period_s
    t_eval = np.linspace(0.0, t_end, 301)
    sol = solve_ivp(rhs, (0.0, t_end), [MOTION.touchdown_height_m, MOTION.touchdown_velocity_m_s],
                    t_eval=t_eval, rtol=1e-11, atol=1e-12, max_step=1e-3)
    assert np.allclose(sol.y[0], MOTION.height_m(t_eval), atol=1e-8)
    assert np.allclose(sol.y[1], MOTION.velocity_m_s(t_eval), atol=1e-7)
    # after each cycle the state returns (to 1e-6, as the running gait's tests ask)
    for k in (1, 2, 3):
        i = np.argmin(np.abs(t_eval - k * MOTION.period_s))
        assert abs(sol.y[0][i] - MOTION.touchdown_height_m) < 1e-6
        assert abs(sol.y[1][i] - MOTION.touchdown_velocity_m_s) < 1e-6


def test_lift_off_and_apex():
    lift = MOTION.velocity_m_s(MOTION.support_s - 1e-12)
    assert lift == pytest.approx(0.5 * MOTION.g * MOTION.flight_s, rel=1e-9)
    apex_t = MOTION.support_s + 0.5 * MOTION.flight_s
    assert MOTION.velocity_m_s(apex_t) == pytest.approx(0.0, abs=1e-12)
    rise = MOTION.apex_height_m() - MOTION.height_m(MOTION.support_s)
    assert rise == pytest.approx(0.5 * MOTION.g * (0.5 * MOTION.flight_s) ** 2, rel=1e-9)
    # the peak force of 0.36 s steps with 0.1 s of flight: 2.17 times the weight
    assert MOTION.peak_force_n / (MOTION.mass_kg * MOTION.g) == pytest.approx(
        np.pi * 0.36 / (2 * 0.26))


def test_bad_settings_are_named():
    with pytest.raises(ValueError, match="flight_s >= 0"):
        RunningVerticalMotion(mass_kg=50.0, support_s=0.3, flight_s=-0.1, touchdown_height_m=0.7)
