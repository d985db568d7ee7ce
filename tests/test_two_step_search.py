# SPDX-License-Identifier: Apache-2.0
"""The two-step search (gait.step_search.TwoStepSearch): its boundary model against a
brute-force simulation of the linear inverted pendulum under the ZMP it plans, a push one step
cannot catch caught in two, and its answer against a brute-force grid over the same choices."""

import math

import numpy as np
import pytest

from gait.step_search import StepSearch, TwoStepSearch

OMEGA = math.sqrt(9.81 / 0.70)
T_DB, DT = 0.1, 0.001
LIMITS = dict(dl=0.3, t=(0.25, 0.7), p=np.array([0.07, 0.035]))


def _simulate_lipm(q0, x0, segments):
    """Brute force: x'' = w^2 (x - p) integrated exactly over 0.1 ms sub-steps, the ZMP held
    over each; ``segments`` are (duration_s, zmp_at(t) -> (2,)). Returns the divergent
    component at the end."""
    x = np.asarray(x0, float)
    xdot = OMEGA * (np.asarray(q0, float) - x)
    h = 1e-4
    c, s = math.cosh(OMEGA * h), math.sinh(OMEGA * h)
    for duration, zmp_at in segments:
        n = round(duration / h)
        for i in range(n):
            p = zmp_at(i * h)
            e = x - p
            x, xdot = p + e * c + xdot * s / OMEGA, e * OMEGA * s + xdot * c
    return x + xdot / OMEGA


def _staircase(a, b):
    """The double support's ZMP as the generator plays it: held over each 1 ms tick."""
    k = round(T_DB / DT)
    return lambda t: a + (b - a) * min(math.floor(t / DT + 1e-9), k - 1) / k


def _problem(push_m_s):
    """Walking in place on the right foot (origin), the left foot to land at y = +0.16; a
    push from behind has moved the divergent component ``push_m_s / w`` forward."""
    return dict(q0=np.array([push_m_s / OMEGA, 0.03]), p_ss=np.zeros(2), a=np.zeros(2),
                l_nom=np.array([0.0, 0.16]), b_offset=np.zeros(2),
                l_next_nom=np.array([0.0, -0.16]), b_offset_next=np.zeros(2),
                q_offset_next=np.array([0.0, 0.03]))


def _solve(search, prob):
    return search.solve(**prob, t_nom=0.4, t_range=LIMITS["t"], t_next_nom=0.4,
                        t_next_range=LIMITS["t"],
                        dl_range=(np.array([-0.3, -0.1]), np.array([0.3, 0.1])),
                        dl_next_range=(np.array([-0.3, -0.1]), np.array([0.3, 0.1])),
                        p_next_max=LIMITS["p"])


def test_the_boundary_model_matches_a_brute_force_pendulum_simulation():
    search = TwoStepSearch(OMEGA, T_DB, DT)
    prob = _problem(0.6)
    r = _solve(search, prob)
    first = prob["l_nom"] + r.dL
    second = first + prob["l_next_nom"] + r.dL_next
    zmp_next = first + r.p_next
    q_end = _simulate_lipm(prob["q0"], np.zeros(2), [
        (r.t_ss, lambda t: prob["p_ss"]),
        (T_DB, _staircase(prob["a"], first + prob["b_offset"])),
        (r.t_next, lambda t: zmp_next),
        (T_DB, _staircase(zmp_next, second + prob["b_offset_next"])),
    ])
    # the divergent component's evolution does not depend on the CoM's start (x0 = 0 here)
    assert np.linalg.norm(q_end - (second + prob["q_offset_next"])) == pytest.approx(
        r.residual_m, abs=2e-4)


def test_a_push_one_step_cannot_catch_is_caught_in_two():
    prob = _problem(0.45)  # 0.12 m of divergent component ahead of the support foot
    one = StepSearch(OMEGA, T_DB, DT).solve(
        q0=prob["q0"], p_ss=prob["p_ss"], a=prob["a"], l_nom=prob["l_nom"],
        b_offset=prob["b_offset"], q_offset=np.array([0.0, -0.03]), t_nom=0.4, t_min=0.25,
        t_max=0.7, dl_min=np.array([-0.3, -0.1]), dl_max=np.array([0.3, 0.1]))
    two = _solve(TwoStepSearch(OMEGA, T_DB, DT), prob)
    assert one.residual_m > 0.05
    assert two.solved and two.residual_m < 1e-3
    assert two.dL[0] > 0.2 and two.dL_next[0] > 0.0  # both steps forward, with the push


def test_the_answer_is_no_worse_than_a_brute_force_grid():
    """Sagittal only (nothing lateral to do: y is held at its nominal): the NLP's cost against
    the best of a grid over the first landing, both durations, the second landing and the
    second support's ZMP."""
    prob = _problem(0.4)
    prob["q0"][1] = 0.0
    prob["q_offset_next"][1] = 0.0
    prob["l_nom"][1], prob["l_next_nom"][1] = 0.0, 0.0
    search = TwoStepSearch(OMEGA, T_DB, DT)
    r = _solve(search, prob)
    ramp = search._ramp

    def cost(d1, t1, d2, t2, pn):
        q0 = prob["q0"][0]
        first = d1
        q_land = q0 * np.exp(OMEGA * t1)
        e = math.exp(OMEGA * T_DB)
        q1 = e * q_land - (first - 0.0) * ramp
        second = first + d2
        zmp = first + pn
        q_land2 = zmp + (q1 - zmp) * np.exp(OMEGA * t2)
        q2 = e * q_land2 - zmp * (e - 1.0) - (second - zmp) * ramp
        res = (q2 - second) * np.exp(-OMEGA * (t1 + t2 + 2 * T_DB))  # as seen now
        return d1**2 + d2**2 + (t1 - 0.4) ** 2 + (t2 - 0.4) ** 2 + pn**2 + 1e6 * res**2

    grid = np.meshgrid(np.linspace(-0.3, 0.3, 25), np.linspace(0.25, 0.7, 19),
                       np.linspace(-0.3, 0.3, 25), np.linspace(0.25, 0.7, 19),
                       np.linspace(-0.07, 0.07, 7), indexing="ij")
    best = float(np.min(cost(*grid)))
    mine = cost(r.dL[0], r.t_ss, r.dL_next[0], r.t_next, r.p_next[0])
    assert r.solved
    assert mine <= best + 1e-6
    assert abs(r.dL[1]) < 1e-6 and abs(r.dL_next[1]) < 1e-6
