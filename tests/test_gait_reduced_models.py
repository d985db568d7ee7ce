# SPDX-License-Identifier: Apache-2.0
"""ZMP equations of the reduced models against Newton-Euler sums of the ground moment."""

import numpy as np
import pytest

from gait.reduced_models import (
    angular_momentum_rate_point_masses,
    feet_momentum_pivot,
    pendulum_zmp,
    zmp_lipm,
    zmp_pendulum_flywheel,
    zmp_point_masses,
    zmp_three_mass,
)

G = 9.81


def _ground_moment_about(p, masses, pos, acc, ldot=(0.0, 0.0, 0.0)):
    """Horizontal moment about ground point p of the ground reaction that makes the masses
    move as given (Newton-Euler): sum (r_i - p) x m_i (a_i + g e_z) + L_dot."""
    p3 = np.array([p[0], p[1], 0.0])
    total = np.array(ldot, float)
    for m, r, a in zip(masses, pos, acc):
        total += np.cross(r - p3, m * (a + np.array([0, 0, G])))
    return total[:2]


@pytest.mark.parametrize("seed", range(5))
def test_point_mass_zmp_cancels_the_horizontal_moment(seed):
    rng = np.random.default_rng(seed)
    m = rng.uniform(1, 30, 3)
    pos = np.c_[rng.uniform(-0.3, 0.3, (3, 2)), rng.uniform(0.05, 1.0, 3)]
    acc = rng.normal(size=(3, 3))
    p = zmp_point_masses(m, pos, acc)
    np.testing.assert_allclose(_ground_moment_about(p, m, pos, acc), 0.0, atol=1e-9)
    p3 = zmp_three_mass(m[0], pos[0], acc[0], 2.0, pos[1:], acc[1:])
    np.testing.assert_allclose(
        _ground_moment_about(p3, [m[0], 2.0, 2.0], pos, acc), 0.0, atol=1e-9)


def test_lipm_is_the_single_mass_at_constant_height():
    x, xdd, h = 0.03, 0.8, 0.74
    p = zmp_point_masses([50.0], [[x, 0.0, h]], [[xdd, 0.0, 0.0]])
    assert zmp_lipm(x, xdd, h) == pytest.approx(p[0])


def test_flywheel_shifts_the_zmp_by_its_momentum_rate():
    m, c, a = 50.0, np.array([0.01, -0.02, 0.74]), np.array([0.3, -0.2, 0.5])
    j, alpha = np.array([1.6, 2.0]), np.array([3.0, -4.0])
    p = zmp_pendulum_flywheel(m, c, a, j, alpha)
    ldot = np.array([j[0] * alpha[0], j[1] * alpha[1], 0.0])
    np.testing.assert_allclose(_ground_moment_about(p, [m], [c], [a], ldot), 0.0, atol=1e-9)


def test_pendulum_zmp_inverts_the_three_mass_zmp():
    """The pendulum's ZMP the generator plans makes the whole three-mass model's ZMP the
    desired one, with the feet moving at random."""
    rng = np.random.default_rng(7)
    m_p, m_f, h = 46.7, 1.6, 0.78
    for _ in range(20):
        zmp_des = rng.normal(size=2) * 0.1
        feet_pos = np.c_[rng.normal(size=(2, 2)) * 0.2, rng.uniform(0.0, 0.1, 2)]
        feet_acc = rng.normal(size=(2, 3)) * 5.0
        p_pend = pendulum_zmp(zmp_des[None], m_p, m_f, feet_pos[None], feet_acc[None])[0]
        x = rng.normal(size=2) * 0.1
        acc = 9.81 / h * (x - p_pend)  # the pendulum's LIPM acceleration under that ZMP
        zmp = zmp_three_mass(m_p, np.r_[x, h], np.r_[acc, 0.0], m_f, feet_pos, feet_acc)
        np.testing.assert_allclose(zmp, zmp_des, atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_angular_momentum_rate_is_the_derivative_of_the_momentum_about_the_com(seed):
    """Against central differences of L = sum m_i (r_i - c) x v_i along random cubics."""
    rng = np.random.default_rng(seed)
    m = rng.uniform(1, 30, 3)
    coeffs = rng.normal(size=(4, 3, 3))  # r_i(t) = sum_k c_k t^k

    def motion(t):
        pos = sum(coeffs[k] * t**k for k in range(4))
        vel = sum(k * coeffs[k] * t ** (k - 1) for k in range(1, 4))
        acc = sum(k * (k - 1) * coeffs[k] * t ** (k - 2) for k in range(2, 4))
        return pos, vel, acc

    def momentum(t):
        pos, vel, _ = motion(t)
        com = (m[:, None] * pos).sum(axis=0) / m.sum()
        com_vel = (m[:, None] * vel).sum(axis=0) / m.sum()
        return (m[:, None] * np.cross(pos - com, vel - com_vel)).sum(axis=0)

    t, h = 0.3, 1e-5
    pos, _, acc = motion(t)
    numeric = (momentum(t + h) - momentum(t - h)) / (2 * h)
    np.testing.assert_allclose(angular_momentum_rate_point_masses(m, pos, acc), numeric,
                               rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("seed", range(4))
def test_feet_pivot_is_where_the_three_masses_zmp_goes(seed):
    """feet_momentum_pivot: its rate is the three masses' angular momentum rate about their
    CoM (angular_momentum_rate_point_masses), and a CoM that moves about the pivot,
    x'' = a (x - (p + d)), puts the three masses' Newton-Euler ZMP on p."""
    rng = np.random.default_rng(seed)
    m, m_f, n = 50.0, 2.6, 6
    com = np.c_[rng.uniform(-0.2, 0.2, (n, 2)), rng.uniform(0.6, 0.8, n)]
    com_acc_z = rng.uniform(-5.0, 15.0, n)
    feet = np.c_[rng.uniform(-0.4, 0.4, (n, 2, 2)), rng.uniform(0.0, 0.15, (n, 2, 1))]
    feet_acc = rng.normal(scale=20.0, size=(n, 2, 3))
    p = rng.uniform(-0.1, 0.1, (n, 2))
    a = (G + com_acc_z) / com[:, 2]
    # the CoM's horizontal acceleration depends on d, d on it (through the pendulum mass):
    # iterate to the fixed point, which the model's own d must reproduce
    com_acc = np.c_[np.zeros((n, 2)), com_acc_z]
    for _ in range(60):
        rate, d = feet_momentum_pivot(m, m_f, com, com_acc, feet, feet_acc, np.ones(n, bool))
        com_acc[:, :2] = a[:, None] * (com[:, :2] - p - d)
    for k in range(n):
        pend = (m * com[k] - m_f * feet[k].sum(axis=0)) / (m - 2 * m_f)
        pend_acc = (m * com_acc[k] - m_f * feet_acc[k].sum(axis=0)) / (m - 2 * m_f)
        masses, pos = [m - 2 * m_f, m_f, m_f], np.vstack([pend, feet[k]])
        acc = np.vstack([pend_acc, feet_acc[k]])
        np.testing.assert_allclose(rate[k], angular_momentum_rate_point_masses(
            np.array(masses), pos, acc), atol=1e-9)
        np.testing.assert_allclose(zmp_point_masses(np.array(masses), pos, acc), p[k],
                                   atol=1e-9)


def test_feet_pivot_is_bounded_and_zero_off_the_ground():
    """Where the ground does not carry the rate (flight), the rate and the pivot are zero;
    the pivot is clipped to its bound and the rate carried is what the clipped pivot
    carries, m (g + z'') d."""
    m, m_f = 50.0, 2.6
    com = np.array([[0.0, 0.0, 0.7]] * 3)
    com_acc = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -9.0], [0.0, 0.0, 0.0]])
    feet = np.array([[[0.3, 0.08, 0.0], [-0.3, -0.08, 0.05]]] * 3)
    feet_acc = np.array([[[0.0, 0.0, 0.0], [40.0, 0.0, 10.0]]] * 3)
    rate, d = feet_momentum_pivot(m, m_f, com, com_acc, feet, feet_acc,
                                  np.array([True, True, False]), max_offset_m=0.05)
    np.testing.assert_array_equal(rate[2], 0.0)
    np.testing.assert_array_equal(d[2], 0.0)
    assert np.all(np.abs(d) <= 0.05 + 1e-15)
    assert abs(d[1, 0]) == pytest.approx(0.05)  # 0.81 m/s^2 of support: clipped
    for k in range(2):
        force = m * (G + com_acc[k, 2])
        assert rate[k, 1] == pytest.approx(d[k, 0] * force)
        assert rate[k, 0] == pytest.approx(-d[k, 1] * force)
    zero, _ = feet_momentum_pivot(m, 0.0, com, com_acc, feet, feet_acc, np.ones(3, bool))
    np.testing.assert_allclose(zero, 0.0, atol=1e-12)
