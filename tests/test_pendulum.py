# SPDX-License-Identifier: Apache-2.0
"""The one pendulum model of both gait generators (gait.pendulum): a tick of
``x'' = a (x - p)`` against the matrix exponential, for a stance (a > 0), a flight (a = 0) and
a pull faster than gravity (a < 0); the ZMP's column against the step; and the walking
generator's pendulum against the closed form cosh / sinh over a whole second."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from gait.generator import PatternParams, WalkingPatternGenerator
from gait.pendulum import constant_height_transition, pendulum_step, pendulum_transitions
from gait.step_plan import MoveCommand, StepLimits

DT = 0.001


@pytest.mark.parametrize("stiffness", [16.0, 3.0, 0.0, -4.0, 1e-9])
def test_a_tick_is_the_exact_solution(stiffness):
    A, b = pendulum_transitions(np.array([stiffness]), DT)
    exact = expm(np.array([[0.0, 1.0], [stiffness, 0.0]]) * DT)  # of (x - p, x')
    np.testing.assert_allclose(A[0], exact, rtol=0, atol=1e-14)
    rng = np.random.default_rng(3)
    x, xdot, p = rng.normal(size=2), rng.normal(size=2), rng.normal(size=2)
    x1, xdot1 = pendulum_step(x, xdot, p, A[0])
    e1 = exact @ np.array([x - p, xdot])
    np.testing.assert_allclose(x1, p + e1[0], atol=1e-14)
    np.testing.assert_allclose(xdot1, e1[1], atol=1e-14)
    # the same tick as (x, x')_{k+1} = A (x, x')_k + b p, axis by axis
    for axis in range(2):
        state = A[0] @ np.array([x[axis], xdot[axis]]) + b[0] * p[axis]
        np.testing.assert_allclose(state, [x1[axis], xdot1[axis]], atol=1e-14)


def test_the_constant_height_transition_is_the_stance_case_of_the_ticks_transitions():
    for omega in (3.0, 4.0, 4.4):
        np.testing.assert_allclose(constant_height_transition(omega, DT),
                                   pendulum_transitions(np.array([omega**2]), DT)[0][0],
                                   rtol=1e-14, atol=1e-17)


def test_each_tick_of_the_walking_generator_is_the_closed_form_lipm():
    """Walking in place, 1.5 s: every tick moves the generator's pendulum from its state by
    ``x' = p + e cosh(w dT) + v sinh(w dT) / w`` over that tick's pendulum ZMP ``p``."""
    params = PatternParams(total_mass_kg=50.0, foot_mass_kg=3.0, foot_com_height_m=0.1,
                           com_height_m=0.62, width_m=0.16, limits=StepLimits())
    feet = np.array([[0.0, 0.08, 0.0], [0.0, -0.08, 0.0]])
    gen = WalkingPatternGenerator(params, DT, feet, np.zeros(2))
    gen.start(MoveCommand(step_s=0.5, double_support_s=0.1))
    w = gen.omega
    ch, sh = math.cosh(w * DT), math.sinh(w * DT)
    worst, kinds = 0.0, set()
    for _ in range(1500):
        kinds.add(gen.phase.kind)
        x, v, p = gen.x.copy(), gen.xdot.copy(), gen._pendulum_zmp_now(gen._row())
        gen.step(None)
        worst = max(worst, float(np.max(np.abs(gen.x - (p + (x - p) * ch + v * sh / w)))),
                    float(np.max(np.abs(gen.xdot - ((x - p) * w * sh + v * ch)))))
    assert {"walk"} <= kinds
    assert worst < 1e-15
