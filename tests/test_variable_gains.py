# SPDX-License-Identifier: Apache-2.0
"""Variable posture-stabilizing gains (paper Eq. 13-28, Fig. 16) against brute-force
propagation of the pendulum (fine RK4) and scipy's matrix exponential."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from gait import lipm
from gait.variable_gains import (
    critical_damping_pend_gains,
    cycle_transition,
    cyclic_basis,
    dcm_stabilizing_moment,
    divergent_gains_from_pd,
    divergent_rows,
    divergent_split,
    fixed_gains,
    gait_variable_gains,
    holding_gains,
    holding_moment,
    holding_ratio,
    jumping_pendulum_summary,
    jumping_vertical_profile,
    pd_gains_from_dcm_gain,
    simulate_jumping_pendulum,
    transition_matrices,
    transitions_to_end,
    variable_gains,
)

G, H, M, DT = 9.81, 0.8, 50.0, 1e-3
W0 = math.sqrt(G / H)
STANCE, FLIGHT = 0.4, 0.2


def _rk4(x, v, accel, t0, t1, steps):
    """Fine RK4 of x'' = accel(t, x, v) from t0 to t1."""
    h = (t1 - t0) / steps
    t = t0
    for _ in range(steps):
        k1 = (v, accel(t, x, v))
        k2 = (v + h / 2 * k1[1], accel(t + h / 2, x + h / 2 * k1[0], v + h / 2 * k1[1]))
        k3 = (v + h / 2 * k2[1], accel(t + h / 2, x + h / 2 * k2[0], v + h / 2 * k2[1]))
        k4 = (v + h * k3[1], accel(t + h, x + h * k3[0], v + h * k3[1]))
        x += h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v += h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        t += h
    return x, v


def _tick(state, zdd, moment=0.0, substeps=20):
    """One tick of Eq. 15 with z'' and M_pend held (RK4; independent of transition_matrices)."""
    a, u = (G + zdd) / H, moment / (M * H)
    return np.array(_rk4(float(state[0]), float(state[1]), lambda t, x, v: a * x + u,
                         0.0, DT, substeps))


def _propagate(zdd, k0, state, moments=()):
    """From the state at tick k0 to tick N = len(zdd); ``moments`` for the first ticks."""
    s = np.asarray(state, float)
    for i, k in enumerate(range(k0, len(zdd))):
        s = _tick(s, zdd[k], moments[i] if i < len(moments) else 0.0)
    return s


def _jump_cycle_zdd():
    return jumping_vertical_profile((np.arange(round((STANCE + FLIGHT) / DT)) + 0.5) * DT,
                                    STANCE, FLIGHT, G) - G


@pytest.fixture(scope="module")
def jump():
    """One jump cycle as both the current and the cyclic gait."""
    zdd = _jump_cycle_zdd()
    A, B = transition_matrices(zdd, H, M, DT, G)
    basis = cyclic_basis(A)
    return zdd, A, B, basis


# --- Eq. 13-14 -------------------------------------------------------------------------------

def test_eq13_components_are_the_lipm_exponentials():
    rng = np.random.default_rng(1)
    x0, v0 = rng.uniform(-0.1, 0.1), rng.uniform(-0.5, 0.5)
    p0, q0 = divergent_split(x0, v0, W0)
    x, v, t = x0, v0, 0.0
    for _ in range(8):
        x, v = _rk4(x, v, lambda _t, x, _v: W0**2 * x, t, t + 0.125, 500)
        t += 0.125
        p, q = divergent_split(x, v, W0)
        assert p == pytest.approx(p0 * math.exp(-W0 * t), rel=1e-8, abs=1e-12)
        assert q == pytest.approx(q0 * math.exp(W0 * t), rel=1e-8)


@pytest.mark.parametrize("rate", [0.5, 2.0, W0, 6.0])
def test_eq14_dcm_feedback_decays_q_at_its_rate(rate):
    k_q = -M * G * (1.0 + rate / W0)
    assert k_q == pytest.approx(-lipm.dcm_gain(M, G, rate, W0))
    pd = pd_gains_from_dcm_gain(k_q, W0)
    x0, v0 = 0.05, -0.2
    q0 = divergent_split(x0, v0, W0)[1]
    x, v = _rk4(x0, v0, lambda _t, x, v: W0**2 * x + (pd.k_x * x + pd.k_v * v) / (M * H),
                0.0, 1.0, 4000)
    assert divergent_split(x, v, W0)[1] == pytest.approx(q0 * math.exp(-rate), rel=1e-8)
    assert dcm_stabilizing_moment(k_q, 0.1) == pytest.approx(pd.k_x * 0.1)


def test_critical_damping_is_pure_dcm_feedback_only_at_w0():
    at_w0 = critical_damping_pend_gains(M, H, W0, G)
    ref = pd_gains_from_dcm_gain(-2.0 * M * G, W0)
    assert (at_w0.k_x, at_w0.k_v) == pytest.approx((ref.k_x, ref.k_v))
    lipm_pd = lipm.critical_damping_gains(M, H, 2.0, G)
    pend_pd = critical_damping_pend_gains(M, H, 2.0, G)
    assert (pend_pd.k_x, pend_pd.k_v) == pytest.approx((-lipm_pd.k_x, -lipm_pd.k_v))
    k_p, k_q = divergent_gains_from_pd(pend_pd, W0)
    assert k_p == pytest.approx(-M * H * (W0 - 2.0) ** 2 / 2)
    assert k_q == pytest.approx(-M * H * (W0 + 2.0) ** 2 / 2)
    k_p0, _ = divergent_gains_from_pd(at_w0, W0)
    assert k_p0 == pytest.approx(0.0, abs=1e-9)


@given(st.floats(-2000, 2000), st.floats(-500, 500), st.floats(0.5, 10))
def test_pd_and_divergent_gains_describe_the_same_moment(k_x, k_v, w0):
    k_p, k_q = divergent_gains_from_pd(lipm.PdGains(k_x, k_v), w0)
    x, v = 0.03, -0.4
    p, q = divergent_split(x, v, w0)
    assert k_p * p + k_q * q == pytest.approx(k_x * x + k_v * v, abs=1e-9)


# --- Eq. 16 ----------------------------------------------------------------------------------

def _expm_zoh(zdd, dt):
    a = (G + zdd) / H
    c = np.array([[0.0, 1.0, 0.0], [a, 0.0, 1.0 / (M * H)], [0.0, 0.0, 0.0]])
    e = expm(c * dt)
    return e[:2, :2], e[:2, 2]


@pytest.mark.parametrize("zdd", [15.0, 3.0, 0.0, -G, -G + 1e-9, -G - 1e-9, -G - 20.0])
def test_eq16_matches_expm_and_rk4(zdd):
    for dt in (1e-3, 0.05):
        A, B = transition_matrices([zdd], H, M, dt, G)
        A_ref, B_ref = _expm_zoh(zdd, dt)
        np.testing.assert_allclose(A[0], A_ref, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(B[0], B_ref, rtol=1e-12, atol=1e-18)
        assert np.linalg.det(A[0]) == pytest.approx(1.0, abs=1e-12)
    a = (G + zdd) / H
    A, B = transition_matrices([zdd], H, M, 0.05, G)
    for state, moment in (((1.0, 0.0), 0.0), ((0.0, 1.0), 0.0), ((0.0, 0.0), 10.0)):
        end = _rk4(*state, lambda _t, x, _v, u=moment: a * x + u / (M * H), 0.0, 0.05, 200)
        np.testing.assert_allclose(end, A[0] @ state + B[0] * moment, rtol=1e-10, atol=1e-14)


def test_eq16_flight_is_exactly_the_double_integrator():
    A, B = transition_matrices([-G, -G], H, M, DT, G)
    np.testing.assert_array_equal(A[1], [[1.0, DT], [0.0, 1.0]])
    np.testing.assert_allclose(B[1], np.array([DT**2 / 2, DT]) / (M * H), rtol=1e-15)


@settings(max_examples=50)
@given(st.floats(-40.0, 40.0), st.floats(1e-4, 0.05))
def test_eq16_matches_expm_everywhere(zdd, dt):
    A, B = transition_matrices([zdd], H, M, dt, G)
    A_ref, B_ref = _expm_zoh(zdd, dt)
    np.testing.assert_allclose(A[0], A_ref, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(B[0], B_ref, rtol=1e-10, atol=1e-16)


# --- Eq. 17-18 -------------------------------------------------------------------------------

def test_eq17_18_cyclic_basis_diagonalizes_the_cycle(jump):
    _, A, _, basis = jump
    phi, gamma, gamma_inv = basis
    np.testing.assert_allclose(phi, cycle_transition(A), rtol=1e-14)
    lam = basis.eigenvalues
    assert lam[0] < 1.0 < lam[1]
    assert lam[0] * lam[1] == pytest.approx(1.0, rel=1e-10)
    np.testing.assert_allclose(phi @ gamma, gamma @ np.diag(lam), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(gamma @ gamma_inv, np.eye(2), atol=1e-12)
    np.testing.assert_allclose(gamma_inv[:, 0], 1.0)  # p, q in metres
    assert gamma_inv[0, 1] < 0 < gamma_inv[1, 1]  # like Eq. 13: p = x - c x', q = x + c' x'


def test_eq18_reduces_to_eq13_at_constant_height():
    n = 400
    A, _ = transition_matrices(np.zeros(n), H, M, DT, G)
    basis = cyclic_basis(A)
    np.testing.assert_allclose(basis.gamma_inv, [[1.0, -1.0 / W0], [1.0, 1.0 / W0]],
                               rtol=1e-9)
    for col, sign in zip(basis.gamma.T, (-1.0, 1.0), strict=True):  # directions (1, -+w0)
        assert col[1] / col[0] == pytest.approx(sign * W0, rel=1e-9)
    np.testing.assert_allclose(basis.eigenvalues, np.exp([-W0 * n * DT, W0 * n * DT]),
                               rtol=1e-9)


def test_cyclic_basis_rejects_a_gait_without_divergence():
    A, _ = transition_matrices(np.full(100, -G - 5.0), H, M, DT, G)  # an oscillator
    with pytest.raises(ValueError, match="complex|straddle"):
        cyclic_basis(A)


# --- Eq. 19-27 -------------------------------------------------------------------------------

def test_eq19_backward_sweep_matches_the_products(jump):
    _, A, _, basis = jump
    n = A.shape[0]
    to_end = transitions_to_end(A)
    rows = divergent_rows(A, basis.gamma_inv)
    for j in (0, 1, 250, 399, 400, 450, n - 1, n):
        product = np.eye(2)
        for k in range(j, n):
            product = A[k] @ product
        np.testing.assert_allclose(to_end[j], product, rtol=1e-11)
        np.testing.assert_allclose(rows[j], basis.gamma_inv[1] @ product, rtol=1e-11)


KS = (0, 123, 300, 398, 400, 500, 598, 599)  # stance, lift-off, flight, the last tick


@pytest.mark.parametrize("k", KS)
def test_eq24_alpha_is_the_brute_force_holding_ratio(jump, k):
    zdd, _, _, basis = jump
    rows = divergent_rows(transition_matrices(zdd, H, M, DT, G)[0], basis.gamma_inv)
    q_from_k = basis.gamma_inv[1] @ _propagate(zdd, k, (1.0, 0.0))
    q_from_k1 = basis.gamma_inv[1] @ _propagate(zdd, k + 1, (1.0, 0.0))
    alpha = holding_ratio(rows)[k]
    assert alpha == pytest.approx(q_from_k1 / q_from_k, rel=1e-9)
    if zdd[k] == -G:
        assert alpha == pytest.approx(1.0, abs=1e-12)  # in flight (1, 0) stays put
    else:
        assert alpha < 1.0


@pytest.mark.parametrize("k", KS)
def test_eq25_holding_moment_keeps_q_at_n_as_if_held(jump, k):
    zdd, A, B, basis = jump
    rows = divergent_rows(A, basis.gamma_inv)
    q_row = basis.gamma_inv[1]
    held = (0.07, 0.0)
    m_hold = holding_moment(rows, B, k, held)
    q_pushed = q_row @ _propagate(zdd, k, held, [m_hold])
    q_held = q_row @ _propagate(zdd, k + 1, held)  # the state simply stayed for one tick
    assert q_pushed == pytest.approx(q_held, rel=1e-8)
    state = (0.03, -0.25)  # any state: q_N^{k+1} = alpha q_N^k (Eq. 25 with Eq. 24)
    m_hold = holding_gains(rows, B)[k] @ state
    q_free = q_row @ _propagate(zdd, k, state)
    q_pushed = q_row @ _propagate(zdd, k, state, [m_hold])
    assert q_pushed == pytest.approx(holding_ratio(rows)[k] * q_free, rel=1e-8)


@pytest.mark.parametrize("k", KS)
def test_eq26_27_gains_shrink_q_at_n_by_alpha_prime(jump, k):
    zdd, A, B, basis = jump
    rate = 2.5
    gains = variable_gains(A, B, basis.gamma_inv, rate, DT)
    rows = gains.rows
    q_row = basis.gamma_inv[1]
    state = (-0.04, 0.3)
    m_stab = gains.k_x[k] * state[0] + gains.k_v[k] * state[1]
    m_hold = holding_gains(rows, B)[k] @ state
    q_free = q_row @ _propagate(zdd, k, state)
    q_stab = q_row @ _propagate(zdd, k, state, [m_stab])
    q_hold = q_row @ _propagate(zdd, k, state, [m_hold])
    assert q_stab / q_free == pytest.approx(gains.alpha_prime[k], rel=1e-8)
    assert q_stab / q_hold == pytest.approx(math.exp(-rate * DT), rel=1e-8)  # alpha'/alpha
    assert gains.alpha_prime[k] == pytest.approx(gains.alpha[k] * math.exp(-rate * DT))


def test_eq27_normalized_divergent_component_decays_at_lambda(jump):
    """Closed loop over the whole cycle: q~(k) = r(k) x_k / r(k)_x decays as e^{-lambda t}."""
    zdd, A, B, basis = jump
    rate = 3.0
    gains = variable_gains(A, B, basis.gamma_inv, rate, DT)
    rows = gains.rows
    s = np.array([0.1, 0.5])
    q0 = rows[0] @ s / rows[0, 0]
    for k in range(len(zdd)):
        s = _tick(s, zdd[k], gains.k_x[k] * s[0] + gains.k_v[k] * s[1], substeps=4)
        q = rows[k + 1] @ s / rows[k + 1, 0]
        if k % 50 == 49:
            assert q == pytest.approx(q0 * math.exp(-rate * (k + 1) * DT), rel=1e-7)


@pytest.mark.parametrize("rate", [0.5, 2.0, W0])
def test_constant_height_gains_are_constant_pure_dcm_feedback(rate):
    n = 500
    gains = gait_variable_gains(np.zeros(n), H, M, DT, rate, zdd_cyclic_m_s2=np.zeros(300))
    k_q = gains.k_x[0]
    # constant over the whole step, right up to N (the rows are left eigenvectors of each A)
    np.testing.assert_allclose(gains.k_x, k_q, rtol=1e-10)
    np.testing.assert_allclose(gains.k_v, k_q / W0, rtol=1e-10)
    e = math.exp(W0 * DT)
    exact = -M * G * (1.0 - math.exp(-(W0 + rate) * DT)) * e / (e - 1.0)
    assert k_q == pytest.approx(exact, rel=1e-9)
    assert k_q == pytest.approx(-M * G * (1.0 + rate / W0), rel=(W0 + rate) * DT)
    assert k_q < 0 and gains.k_v[0] < 0  # restoring: against the error in Eq. 15's sign
    A, B = transition_matrices([0.0], H, M, DT, G)
    closed = A[0] + np.outer(B[0], [gains.k_x[0], gains.k_v[0]])
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(closed).real),
                               np.sort(np.exp([-W0 * DT, -rate * DT])), rtol=1e-9)


def test_fixed_gains_eq28_make_a_constant_critically_damped_loop(jump):
    zdd = jump[0]
    wn = 3.0
    gains = fixed_gains(zdd, M, H, wn, G)
    np.testing.assert_allclose((G + zdd) / H + gains.k_x / (M * H), -wn**2, atol=1e-10)
    np.testing.assert_allclose(gains.k_v, -2.0 * M * H * wn)
    assert gains.k_x[-1] == pytest.approx(-M * H * wn**2)  # flight


# --- Fig. 16 ---------------------------------------------------------------------------------

def test_jumping_profile_has_mean_g_and_a_flight():
    t = (np.arange(60000) + 0.5) * 1e-5
    fz = jumping_vertical_profile(t, STANCE, FLIGHT, G)
    assert fz.mean() == pytest.approx(G, rel=1e-6)
    assert np.all(fz[t >= STANCE] == 0.0) and np.all(fz[t < STANCE] > 0.0)


@pytest.fixture(scope="module")
def fig16():
    log = simulate_jumping_pendulum()
    return log, jumping_pendulum_summary(log)


def test_fig16_log_is_consistent(fig16):
    log, summary = fig16
    n = log["time_s"].size
    assert n == 5 * 600
    for key in ("x_pend_m", "xdot_pend_m_s", "m_pend_nm", "f_pend_n", "k_x", "k_v"):
        for method in ("variable", "fixed"):
            assert log[f"{key}_{method}"].shape == (n,)
    assert all(isinstance(v, float) for v in summary.values())
    assert log["x_pend_m_variable"][0] == log["x_pend_m_fixed"][0] == pytest.approx(0.1)
    m = log["m_pend_nm_fixed"]  # the controller's law was applied
    np.testing.assert_allclose(m, log["k_x_fixed"] * log["x_pend_m_fixed"]
                               + log["k_v_fixed"] * log["xdot_pend_m_s_fixed"])


@pytest.mark.parametrize("method", ["variable", "fixed"])
def test_fig16_k_x_follows_the_vertical_force(fig16, method):
    assert fig16[1][f"k_x_force_corr_{method}"] > 0.9


def test_fig16_k_v_drops_in_flight_only_for_the_proposed_method(fig16):
    log, s = fig16
    assert s["k_v_flight_over_stance_variable"] < 0.5
    assert np.ptp(log["k_v_fixed"]) == 0.0


def test_fig16_fixed_gain_moment_changes_sign_in_flight(fig16):
    s = fig16[1]
    assert s["m_pend_stance_sign_fixed"] == s["m_pend_stance_sign_variable"] == -1.0
    assert s["m_pend_flight_against_stance_nm_fixed"] > 1.0  # Nm, opposite to its stance sign
    assert s["m_pend_flight_against_stance_nm_variable"] < 0.0  # keeps its restoring sign


@pytest.mark.parametrize("method", ["variable", "fixed"])
def test_fig16_both_methods_converge(fig16, method):
    s = fig16[1]
    assert s[f"last_cycle_max_abs_x_m_{method}"] < 3e-3
    assert s[f"final_abs_x_m_{method}"] < 0.01 * s[f"x0_m_{method}"]


def test_fig16_horizontal_forces_are_similar(fig16):
    assert fig16[1]["f_pend_corr_variable_fixed"] > 0.9


@pytest.mark.parametrize("rate", [1.0, 2.0])
def test_fig16_flight_k_v_drop_grows_as_lambda_falls(rate):
    s = jumping_pendulum_summary(simulate_jumping_pendulum(convergence_rate_rad_s=rate,
                                                           n_cycles=2, substeps=2))
    assert s["k_v_flight_mean_abs_variable"] == pytest.approx(rate * M * H, rel=1e-3)
    assert s["k_v_flight_over_stance_variable"] < 0.3
    assert s["final_abs_x_m_variable"] < s["x0_m_variable"]


# --- bad input -------------------------------------------------------------------------------

def test_bad_input_is_rejected():
    with pytest.raises(ValueError):
        transition_matrices([0.0], -0.8, M, DT)
    with pytest.raises(ValueError):
        transition_matrices([0.0], H, M, 0.0)
    with pytest.raises(ValueError):
        transition_matrices([[0.0]], H, M, DT)
    with pytest.raises(ValueError):
        transition_matrices([np.nan], H, M, DT)
    with pytest.raises(ValueError):
        divergent_split(0.0, 0.0, 0.0)
    with pytest.raises(ValueError):
        cycle_transition(np.zeros((3, 3, 3)))
    with pytest.raises(ValueError):
        simulate_jumping_pendulum(stance_s=0.4005, n_cycles=1)
    A, B = transition_matrices(np.zeros(10), H, M, DT)
    with pytest.raises(ValueError):
        variable_gains(A, B, cyclic_basis(A).gamma_inv, -1.0, DT)
    with pytest.raises(ValueError):
        variable_gains(A, B[:5], cyclic_basis(A).gamma_inv, 1.0, DT)
