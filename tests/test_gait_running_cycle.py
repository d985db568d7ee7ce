# SPDX-License-Identifier: Apache-2.0
"""The cyclic running gait (gait/running_cycle.py) against independent integrations of its
own model and the laws it must obey: ballistic flight, the vertical impulse of a cycle, a
periodic orbit, the return of a perturbed start, a continuous ZMP and feet that land at rest."""

import numpy as np
import pytest
from scipy.integrate import quad

from gait.running_cycle import RunningCycle

CYCLE = RunningCycle(speed_m_s=6.0 / 3.6, support_s=0.26, flight_s=0.1, width_m=0.16,
                     touchdown_height_m=0.70, mass_kg=49.9)


def _rk4_step(cycle, state, zmp, stiffness, substeps=20):
    """One step of x'' = a (x - p) per axis, RK4 with ``substeps`` per tick, ``a`` from
    ``stiffness(t, k)`` (time, tick) and the ZMP held over each tick."""
    s = np.array(state, float).T.copy()  # (2 states, 2 axes)
    h = cycle.dt_s / substeps
    tick = [0]

    def deriv(t, s, p):
        return np.stack([s[1], stiffness(t, tick[0]) * (s[0] - p)])

    for k in range(cycle.step_ticks):
        p, tick[0] = zmp[k], k
        for i in range(substeps):
            t = k * cycle.dt_s + i * h
            k1 = deriv(t, s, p)
            k2 = deriv(t + h / 2, s + h / 2 * k1, p)
            k3 = deriv(t + h / 2, s + h / 2 * k2, p)
            k4 = deriv(t + h, s + h * k3, p)
            s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return s.T


def _held_stiffness(cycle):
    a = cycle.stiffness
    return lambda t, k: a[k]


def test_flight_is_ballistic_and_its_zmp_carries_no_moment():
    n_s = CYCLE.support_ticks
    assert np.all(CYCLE.stiffness[n_s:] == 0.0)  # z'' = -g exactly: a = (g + z'') / z = 0
    assert np.all(CYCLE.stiffness[:n_s] > 0.0)
    A, b = CYCLE.transitions
    np.testing.assert_array_equal(b[n_s:], 0.0)  # the ZMP has no effect in flight
    # the pendulum's horizontal motion in flight is a straight line in time
    s = CYCLE.cyclic_start.T.copy()
    zmp = CYCLE.zmp()
    xs = []
    for k in range(CYCLE.step_ticks):
        s = A[k] @ s + np.outer(b[k], zmp[k])
        xs.append(s[0].copy())
    flight = np.array(xs[n_s:])
    np.testing.assert_allclose(np.diff(flight, 2, axis=0), 0.0, atol=1e-12)


def test_the_vertical_impulse_of_a_step_is_m_g_t():
    period = CYCLE.support_s + CYCLE.flight_s
    impulse, _ = quad(lambda t: float(CYCLE.vertical.force_n(t)), 0.0, period, points=[CYCLE.support_s])
    assert impulse == pytest.approx(CYCLE.mass_kg * CYCLE.g * period, rel=1e-9)
    assert 2.0 < CYCLE.peak_force_bw() < 2.6  # the paper's running: 2-2.6 times the weight


@pytest.mark.parametrize("speed_kmh", [3.0, 6.0, 10.0])
def test_the_cyclic_gait_is_periodic(speed_kmh):
    """From the cyclic start, an RK4 integration of the model (held stiffness and ZMP per
    tick) ends one stride ahead, forward, and mirrored, sideways, to 1e-6."""
    cycle = RunningCycle(speed_m_s=speed_kmh / 3.6, support_s=0.26, flight_s=0.1,
                         width_m=0.16, touchdown_height_m=0.70, mass_kg=49.9)
    start = cycle.cyclic_start
    end = _rk4_step(cycle, start, cycle.zmp(), _held_stiffness(cycle))
    np.testing.assert_allclose(end[0], start[0] + (cycle.step_length_m, 0.0), atol=1e-6)
    np.testing.assert_allclose(end[1], -start[1] - (cycle.width_m, 0.0), atol=1e-6)
    # the tick-wise held stiffness against the continuous one: the grid is fine enough
    continuous = _rk4_step(cycle, start, cycle.zmp(),
                           lambda t, k: cycle.vertical.force_n(t) / cycle.mass_kg
                           / cycle.vertical.height_m(t), substeps=4)
    np.testing.assert_allclose(continuous, end, atol=2e-4)


@pytest.mark.parametrize("speed_kmh", [3.0, 10.0])
def test_the_cycle_with_the_feet_masses_is_periodic_about_their_pivot(speed_kmh):
    """With the feet's masses the CoM moves about the pivot, ZMP plus the feet's offset
    (zero in flight, within its bound, nonzero in support): from the cyclic start an RK4
    integration about it ends one stride ahead, forward, and mirrored, sideways; the same
    cycle without them has no offset and another start."""
    args = dict(speed_m_s=speed_kmh / 3.6, support_s=0.26, flight_s=0.1, width_m=0.16,
                touchdown_height_m=0.70, mass_kg=49.9)
    cycle = RunningCycle(**args, foot_mass_kg=2.6, foot_com_height_m=0.0)
    pivot, n_s = cycle.pivot_offset, cycle.support_ticks
    np.testing.assert_array_equal(pivot[n_s:], 0.0)
    assert np.all(np.abs(pivot) <= cycle.max_pivot_offset_m) and np.abs(pivot[:n_s, 0]).max() > 0.01
    start = cycle.cyclic_start
    end = _rk4_step(cycle, start, cycle.zmp() + pivot, _held_stiffness(cycle))
    np.testing.assert_allclose(end[0], start[0] + (cycle.step_length_m, 0.0), atol=1e-6)
    np.testing.assert_allclose(end[1], -start[1] - (cycle.width_m, 0.0), atol=1e-6)
    alone = RunningCycle(**args)
    np.testing.assert_array_equal(alone.pivot_offset, 0.0)
    assert np.abs(alone.cyclic_start - start).max() > 1e-3


@pytest.mark.parametrize("seed", range(4))
def test_a_perturbed_start_returns_to_the_cycle_within_two_steps(seed):
    rng = np.random.default_rng(seed)
    start = CYCLE.cyclic_start + rng.uniform(-1, 1, (2, 2)) * [[0.01, 0.05], [0.005, 0.03]]
    s = start
    for _ in range(2):  # each step's ZMP from the boundary condition, integrated by RK4
        step = CYCLE.step(s)
        assert np.all(np.abs(step.zmp_shift) < np.asarray(CYCLE.zmp_shift_max_m))  # unclipped
        end = _rk4_step(CYCLE, s, step.zmp, _held_stiffness(CYCLE))
        np.testing.assert_allclose(end, step.state_end, atol=1e-9)
        s = CYCLE.next_start_from_end(end)
    np.testing.assert_allclose(s, CYCLE.cyclic_start, atol=1e-9)
    # Eq. 18's one-step boundary condition: the divergent component at the step's end is the
    # cycle's, and what is left decays by the convergent eigenvalue every step
    target = CYCLE.cyclic_end_relative_to_this_foot() @ CYCLE.basis.gamma_inv[1]
    step = CYCLE.step(start, boundary_steps=1)
    np.testing.assert_allclose(step.divergent_end, target, atol=1e-9)
    s1 = CYCLE.next_start(step)
    s2 = CYCLE.next_start(CYCLE.step(s1, boundary_steps=1))
    e1, e2 = (np.abs(x - CYCLE.cyclic_start).max() for x in (s1, s2))
    assert e2 == pytest.approx(CYCLE.convergence_per_step * e1, rel=0.05)
    # and without a boundary condition its divergent component grows by the divergent
    # eigenvalue every step
    free = CYCLE.step(start, boundary_steps=0).divergent_end - target
    initial = (start - CYCLE.cyclic_start) @ CYCLE.basis.gamma_inv[1]
    np.testing.assert_allclose(free, CYCLE.basis.eigenvalues[1] * initial, rtol=1e-9)
    assert CYCLE.basis.eigenvalues[1] > 3.0


def test_the_desired_zmp_is_continuous_through_flight():
    zmp = CYCLE.zmp((0.02, -0.01))
    # the flight's line from the support's last ZMP to the next support's first one
    next_first = CYCLE.zmp()[0] + (CYCLE.step_length_m, -CYCLE.width_m)
    path = np.vstack([zmp, next_first])
    slope = np.abs(np.diff(path, axis=0)).max(axis=0)
    flight_ticks = CYCLE.step_ticks - CYCLE.support_ticks
    gap = np.abs(path[-1] - path[CYCLE.support_ticks - 1])
    # no jump larger than the flight's own per-tick advance of its straight line
    np.testing.assert_array_less(slope, gap / flight_ticks * 1.01 + 1e-12)


def test_swing_feet_land_at_rest_on_their_planned_points():
    feet = CYCLE.footsteps(4)
    duration = CYCLE.support_s + 2 * CYCLE.flight_s
    lift_off, landing = feet[0], feet[2]  # the left foot, from its support to its next one
    pos, vel = CYCLE.swing(lift_off, landing, 0.08, np.array([0.0, duration / 2, duration]))
    np.testing.assert_allclose(pos[0], [*lift_off, 0.0], atol=1e-12)
    np.testing.assert_allclose(pos[-1], [*landing, 0.0], atol=1e-12)
    np.testing.assert_allclose(vel[[0, -1]], 0.0, atol=1e-12)
    assert pos[1, 2] == pytest.approx(0.08)
    np.testing.assert_allclose(feet[1] - feet[0], [CYCLE.step_length_m, -CYCLE.width_m])


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="support_s"):
        RunningCycle(speed_m_s=1.0, support_s=0.0, flight_s=0.1, width_m=0.16,
                     touchdown_height_m=0.7, mass_kg=50.0)
    with pytest.raises(ValueError, match="whole number"):
        RunningCycle(speed_m_s=1.0, support_s=0.2605, flight_s=0.1, width_m=0.16,
                     touchdown_height_m=0.7, mass_kg=50.0)
    with pytest.raises(ValueError, match="steps must be 1 or 2"):
        CYCLE.boundary_shift(CYCLE.cyclic_start, steps=3)


def test_variable_gains_drop_k_v_in_flight_and_stabilize_the_cycle():
    """Fig. 16's pattern on the running cycle: Eq. 27's |K_v| is lower in flight than in
    support, Eq. 28's and Eq. 1's are constant; all three make the pendulum's error decay
    over the cycle (the closed-loop product of Eq. 16's A + B K over one step, from
    gait.variable_gains.transition_matrices, has both eigenvalues inside the unit circle)."""
    from gait.variable_gains import transition_matrices

    n_s = CYCLE.support_ticks
    t = (np.arange(CYCLE.step_ticks) + 0.5) * CYCLE.dt_s
    A, B = transition_matrices(CYCLE.vertical.acceleration_m_s2(t), CYCLE.touchdown_height_m,
                               CYCLE.mass_kg, CYCLE.dt_s)
    radius = {}
    for design in ("variable", "fixed", "critical"):
        gains = CYCLE.stabilizing_gains(design)
        assert np.all(np.isfinite(gains.k_x)) and np.all(np.isfinite(gains.k_v))
        closed = np.eye(2)
        for k in range(CYCLE.step_ticks):
            closed = (A[k] + np.outer(B[k], [gains.k_x[k], gains.k_v[k]])) @ closed
        radius[design] = np.abs(np.linalg.eigvals(closed)).max()
        if design == "variable":
            assert np.abs(gains.k_v[n_s:]).mean() < 0.6 * np.abs(gains.k_v[:n_s]).mean()
        else:
            np.testing.assert_allclose(gains.k_v, gains.k_v[0])
    assert max(radius.values()) < 0.5, radius
    with pytest.raises(ValueError, match="design must be"):
        CYCLE.stabilizing_gains("adaptive")
