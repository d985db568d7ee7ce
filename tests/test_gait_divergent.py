# SPDX-License-Identifier: Apache-2.0
"""Eq. 6 against a brute-force simulation of the pendulum, and the generator's vectorized
(x, y) form of it against this reference form."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gait.cyclic import dcm_end_of_samples
from gait.divergent import dcm_after_steps, dcm_step
from gait.lipm import dcm, natural_frequency


@pytest.mark.parametrize("seed", range(5))
def test_eq6_matches_the_integrated_pendulum(seed):
    rng = np.random.default_rng(seed)
    w0, dt, k = natural_frequency(0.74), 0.01, 40
    zmp = rng.uniform(-0.05, 0.05, k)
    x0, v0 = rng.uniform(-0.02, 0.02), rng.uniform(-0.1, 0.1)

    state = np.array([x0, v0])
    for p in zmp:  # x'' = w0^2 (x - p) with p held over each step
        sol = solve_ivp(lambda _, s, p=p: [s[1], w0**2 * (s[0] - p)], (0, dt), state,
                        rtol=1e-12, atol=1e-14)
        state = sol.y[:, -1]
    expected = dcm(state[0], state[1], w0)
    assert dcm_after_steps(dcm(x0, v0, w0), zmp, w0, dt) == pytest.approx(expected, abs=1e-9)

    q = dcm(x0, v0, w0)
    for p in zmp:
        q = dcm_step(q, p, w0, dt)
    assert q == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_the_vectorized_xy_form_matches_eq6_per_axis(seed):
    rng = np.random.default_rng(seed)
    w0, dt, k = natural_frequency(0.78), 0.005, 120
    zmp, q0 = rng.uniform(-0.1, 0.1, (k, 2)), rng.uniform(-0.05, 0.05, 2)
    q_end = dcm_end_of_samples(q0, zmp, w0, dt)
    for axis in range(2):
        assert q_end[axis] == pytest.approx(dcm_after_steps(q0[axis], zmp[:, axis], w0, dt),
                                            abs=1e-12)
