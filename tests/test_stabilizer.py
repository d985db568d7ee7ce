# SPDX-License-Identifier: Apache-2.0
"""The paper's stabilizer formulas against independent computations."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from gait.lipm import critical_damping_gains, dcm, dcm_gain, natural_frequency
from wbc.control.stabilizer import (
    ModelPendulum,
    moment_split_references,
    stabilizing_moment,
    wheel_moment_from_angular_momentum_rate,
)

M, H, G = 50.0, 0.74, 9.81


def test_critical_damping_gains_give_a_double_pole():
    wn = 3.5
    gains = critical_damping_gains(M, H, wn)
    w0 = natural_frequency(H)
    # closed loop x'' = w0^2 x - (Kx x + Kv x') / (m h) as a state matrix
    a = np.array([[0.0, 1.0], [w0**2 - gains.k_x / (M * H), -gains.k_v / (M * H)]])
    np.testing.assert_allclose(np.linalg.eigvals(a), [-wn, -wn], atol=1e-6)


def test_eq1_pd_moment_and_no_overshoot():
    gains = critical_damping_gains(M, H, 4.0)
    assert stabilizing_moment(gains, np.array([0.01, -0.02]), np.array([0.1, 0.0])) == \
        pytest.approx([gains.k_x * 0.01 + gains.k_v * 0.1, -gains.k_x * 0.02])
    w0 = natural_frequency(H)

    def rhs(_, s):
        return [s[1], w0**2 * s[0] - stabilizing_moment(gains, s[0], s[1]) / (M * H)]

    sol = solve_ivp(rhs, (0, 3), [0.05, 0.0], max_step=1e-3)
    assert np.all(sol.y[0] >= -1e-9)  # critically damped: no overshoot
    assert abs(sol.y[0, -1]) < 1e-3


def test_dcm_gain_decays_at_the_requested_rate():
    w0, rate = natural_frequency(H), 2.0
    kq = dcm_gain(M, G, rate, w0)
    # Eq. 13/14: q' = w0 (q - M / (m g)) with M = Kq q  ->  q' = -rate q
    assert w0 * (1.0 - kq / (M * G)) == pytest.approx(-rate)
    assert dcm(0.1, 0.2, w0) == pytest.approx(0.1 + 0.2 / w0)


def test_model_pendulum_eq3_against_the_matrix_exponential():
    w0 = natural_frequency(H)
    pend = ModelPendulum(M, H, w0, critical_damping_gains(M, H, 1.0))
    m_pend = np.array([5.0, -3.0])
    dt, n = 1e-4, 5000
    for _ in range(n):
        pend.step(m_pend, dt)
    # x'' = w0^2 x + u / (m h): exact solution from rest with constant input
    a = np.array([[0, 1, 0], [w0**2, 0, 1], [0, 0, 0]])
    for axis in range(2):
        exact = expm(a * dt * n) @ np.array([0.0, 0.0, m_pend[axis] / (M * H)])
        assert pend.x[axis] == pytest.approx(exact[0], rel=2e-3)
        assert pend.xdot[axis] == pytest.approx(exact[1], rel=2e-3)


def test_model_pendulum_own_stabilization_converges():
    w0 = natural_frequency(H)
    pend = ModelPendulum(M, H, w0, critical_damping_gains(M, H, 1.5))
    pend.x[:] = [0.05, -0.02]
    for _ in range(8000):
        pend.step(pend.stabilizing_moment(), 1e-3)
    assert np.abs(pend.x).max() < 1e-3


def test_wheel_moment_sign_matches_the_lipm_with_flywheel():
    """m h x'' = m g (x - p) - M_wheel: a positive L_y rate pushes the CoM back (-x)."""
    m = wheel_moment_from_angular_momentum_rate(np.array([1.0, 2.0, 3.0]))
    np.testing.assert_allclose(m, [2.0, -1.0])


def test_split_references_follow_the_two_rules():
    zeros = np.zeros(2)
    lo, hi = np.full(2, -10.0), np.full(2, 10.0)
    # within the polygon: no model ZMP at all
    r = moment_split_references(np.array([5.0, -5.0]), lo, hi, zeros, zeros, zeros, 0.01,
                                np.full(2, 100.0))
    np.testing.assert_allclose(r.m_model_zmp_predicted, 0.0)
    np.testing.assert_allclose(r.m_pend_ref, 0.0)
    np.testing.assert_allclose(r.m_wheel_ref, 0.0)
    # a sudden excess: Eq. 2, and its high-frequency part goes to the flywheel first
    r = moment_split_references(np.array([30.0, 0.0]), lo, hi, zeros, zeros, zeros, 0.01,
                                np.full(2, 100.0))
    assert r.m_model_zmp_predicted[0] == pytest.approx(20.0)
    assert r.m_wheel_ref[0] > r.m_pend_ref[0] > 0
    assert r.m_wheel_ref[0] + r.m_pend_ref[0] == pytest.approx(20.0)
    # a sustained excess moves to the pendulum (low frequency) ...
    state = zeros
    for _ in range(2000):
        r = moment_split_references(np.array([30.0, 0.0]), lo, hi, zeros, zeros, state, 0.01,
                                    np.full(2, 100.0))
        state = r.m_model_zmp_lowpass
    assert r.m_pend_ref[0] == pytest.approx(20.0, rel=1e-3)
    # ... unless friction refuses it: then the flywheel takes the rest (Eq. 12)
    r = moment_split_references(np.array([30.0, 0.0]), lo, hi, zeros, zeros, state, 0.01,
                                np.full(2, 5.0))
    assert r.m_pend_ref[0] == pytest.approx(5.0)
    assert r.m_wheel_ref[0] == pytest.approx(15.0, rel=1e-3)
