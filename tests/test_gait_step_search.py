# SPDX-License-Identifier: Apache-2.0
"""Step position and duration search: Eq. 34 against a brute-force simulation of the
discrete pendulum, the CasADi NLP against Eq. 34 with the duration held, and with the duration
free its boundary residual and limits."""

import math

import numpy as np
import pytest

from gait.divergent import dcm_step
from gait.lipm import natural_frequency
from gait.step_search import (
    StepSearch,
    dcm_after_step,
    double_support_ramp,
    step_offset_closed_form,
)

W0 = natural_frequency(0.78)
DT = 0.001
MASS = 46.7


def _brute_force_end(q0, m_pend, d_l, k_remain, k_db):
    """Eq. 6 one tick at a time: ZMP M/(m g) in the first tick (Eq. 33 as written), 0 until
    the double support, then rising to dL over it (Fig. 7)."""
    q = q0
    for k in range(k_remain + k_db):
        if k == 0:
            zmp = m_pend / (MASS * 9.81)
        elif k < k_remain:
            zmp = 0.0
        else:
            zmp = d_l * (k - k_remain) / k_db
        q = dcm_step(q, zmp, W0, DT)
    return q


def test_eq34_reaches_the_new_foot_in_a_brute_force_simulation():
    rng = np.random.default_rng(0)
    for _ in range(50):
        q0, m_pend = rng.normal() * 0.05, rng.normal() * 20.0
        k_remain, k_db = int(rng.integers(50, 400)), int(rng.integers(20, 150))
        d_l = step_offset_closed_form(q0, m_pend, MASS, W0, DT, k_remain, k_db)
        assert _brute_force_end(q0, m_pend, d_l, k_remain, k_db) == pytest.approx(d_l, abs=1e-12)


@pytest.mark.parametrize("dt_s", [None, 0.001])
def test_dcm_after_step_matches_a_tick_by_tick_simulation(dt_s):
    """Constant ZMP for the single support, then the double-support ramp: continuous time
    against a very fine staircase, the 1 ms staircase against itself tick by tick."""
    q0, p_ss, t_ss, a, b, t_db = 0.03, 0.01, 0.3, 0.02, 0.2, 0.1
    q = dcm_after_step(q0, p_ss, t_ss, a, b, t_db, W0, dt_s)
    q_sim = dcm_step(q0, p_ss, W0, t_ss)
    n, offset = (100_000, 0.5) if dt_s is None else (round(t_db / dt_s), 0.0)
    for i in range(n):
        q_sim = dcm_step(q_sim, a + (b - a) * (i + offset) / n, W0, t_db / n)
    assert q == pytest.approx(q_sim, abs=1e-9)


def test_nlp_with_the_duration_held_agrees_with_eq34():
    """200 random states: the NLP's landing change within 1 mm of Eq. 34's."""
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(200):
        k_remain, k_db = int(rng.integers(100, 400)), int(rng.integers(50, 150))
        q0, m_pend = rng.normal(size=2) * 0.04, rng.normal(size=2) * 10.0
        expected = step_offset_closed_form(q0, m_pend, MASS, W0, DT, k_remain, k_db)
        # Eq. 33: the tick's M_pend acts as a ZMP offset, folded into the initial DCM
        q_eff = q0 + (math.exp(-W0 * DT) - 1.0) * m_pend / (MASS * 9.81)
        t = k_remain * DT
        result = StepSearch(W0, k_db * DT).solve(q_eff, np.zeros(2), np.zeros(2), np.zeros(2),
                                                  np.zeros(2), np.zeros(2), t, t, t,
                                                  np.full(2, -1.0), np.full(2, 1.0))
        assert result.solved
        worst = max(worst, float(np.abs(result.dL - expected).max()))
    assert worst < 1e-6  # (1 mm required; the two are the same discrete model)


def test_nlp_with_the_duration_free_meets_the_boundary_within_its_limits():
    """200 random states, each made reachable by construction (from a landing and duration
    inside the limits): the NLP's residual is below 1 mm and its answer within the limits."""
    rng = np.random.default_rng(2)
    search = StepSearch(W0, 0.1)
    t_min, t_max = 0.2, 0.6
    dl_min, dl_max = np.array([-0.25, -0.1]), np.array([0.25, 0.1])
    worst = 0.0
    for _ in range(200):
        l_nom = np.array([0.0, -0.16])
        p_ss = rng.normal(size=2) * 0.01
        a = p_ss + np.array([0.04, 0.0])
        b_off = np.array([-0.04, 0.0])
        q_off = rng.normal(size=2) * 0.03
        d_l_true = rng.uniform(dl_min * 0.8, dl_max * 0.8)
        t_true = rng.uniform(t_min, t_max)
        landing = l_nom + d_l_true
        # the initial DCM for which (d_l_true, t_true) is exact: invert dcm_after_step
        e = math.exp(W0 * 0.1)
        ramp = double_support_ramp(W0, 0.1, 0.001)
        q_land = (landing + q_off + a * (e - 1) + (landing + b_off - a) * ramp) / e
        q0 = p_ss + (q_land - p_ss) * math.exp(-W0 * t_true)
        result = search.solve(q0, p_ss, a, l_nom, b_off, q_off, 0.4, t_min, t_max, dl_min, dl_max)
        assert result.solved
        assert np.all(result.dL >= dl_min - 1e-9) and np.all(result.dL <= dl_max + 1e-9)
        assert t_min - 1e-9 <= result.t_ss <= t_max + 1e-9
        worst = max(worst, result.residual_m)
    assert worst < 1e-3


def test_a_failed_solve_falls_back_to_the_closed_form():
    search = StepSearch(W0, 0.1)

    def broken(**_):
        raise RuntimeError("solver failed")

    search._solver = broken
    result = search.solve(np.array([0.05, 0.0]), np.zeros(2), np.zeros(2), np.zeros(2),
                          np.zeros(2), np.zeros(2), 0.3, 0.2, 0.5, np.full(2, -1.0),
                          np.full(2, 1.0))
    assert not result.solved and search.failures == 1
    held = search.landing_for_duration(np.array([0.05, 0.0]), np.zeros(2), np.zeros(2),
                                       np.zeros(2), np.zeros(2), np.zeros(2), 0.3)
    np.testing.assert_allclose(result.dL, held)
    assert result.residual_m < 1e-9


def test_the_reported_residual_is_the_boundary_error_of_the_answer():
    """residual_m against dcm_after_step evaluated on the returned landing and duration."""
    search = StepSearch(W0, 0.1)
    q0, p_ss, a = np.array([0.06, -0.02]), np.array([0.005, 0.0]), np.array([0.045, 0.0])
    l_nom, b_off, q_off = np.array([0.0, -0.16]), np.array([-0.04, 0.0]), np.array([0.01, 0.03])
    result = search.solve(q0, p_ss, a, l_nom, b_off, q_off, 0.4, 0.2, 0.6,
                          np.array([-0.05, -0.05]), np.array([0.05, 0.05]))  # too tight to meet
    landing = l_nom + result.dL
    q_end = dcm_after_step(q0, p_ss, result.t_ss, a, landing + b_off, 0.1, W0, 0.001)
    assert result.residual_m == pytest.approx(float(np.linalg.norm(q_end - landing - q_off)),
                                              abs=1e-12)
    assert result.residual_m > 1e-3  # the limits bind: the boundary is not met


# a search on a diverged state (walking in place, pushes the model did not catch, 0.9 s of
# divergence and more): sqpmethod with CasADi's qrqp corrupted the heap on it, every time
_DIVERGED = dict(
    q0=[7.246197219028861e+26, 4.159951515906062e+30], p_ss=[-8.888888888947122e-05, 0.035],
    a=[0.03999999999999915, 0.03500000000000014], l_nom=[0.29999999999999893, -0.12],
    b_offset=[-0.04, -0.0], q_offset=[-0.041438221735015546, 0.037274214815416595], t_nom=0.55,
    t_min=0.251, t_max=0.701, dl_min=[-0.599999999999999, -0.14000000000000035],
    dl_max=[1.0547118733938987e-15, -3.3306690738754696e-16])
_HEAP_CHECK = f"""
import numpy as np
from gait.step_search import StepSearch
search = StepSearch(3.5197454174614635, 0.1, 0.001)
for _ in range(3):
    result = search.solve(**{_DIVERGED!r})
    junk = [np.empty(50_000) for _ in range(20)]  # allocations and frees for glibc to check
print("dL", result.dL.tolist())
"""


def test_a_search_on_a_diverged_state_leaves_the_heap_intact():
    """Run in a subprocess under glibc's heap checks (``MALLOC_CHECK_=3``, freed memory
    overwritten), so that an abort fails this test only: the search returns, within its
    limits."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "MALLOC_CHECK_": "3", "MALLOC_PERTURB_": "165"}
    done = subprocess.run([sys.executable, "-c", _HEAP_CHECK], env=env, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    dl = np.array(eval(done.stdout.split("dL", 1)[1]))
    assert np.all(dl >= np.array(_DIVERGED["dl_min"]) - 1e-9)
    assert np.all(dl <= np.array(_DIVERGED["dl_max"]) + 1e-9)


def test_building_a_search_prints_nothing(capfd):
    """qpOASES prints a licence notice from C++ as a solver is built: not on our stdout
    (``wbc run --json`` writes its JSON there)."""
    StepSearch(W0, 0.1)
    assert capfd.readouterr().out == ""


def test_a_non_finite_state_is_not_handed_to_the_solver():
    search = StepSearch(W0, 0.1)

    def never(**_):
        raise AssertionError("the NLP was called with a NaN")

    search._solver = never
    result = search.solve(np.array([np.nan, 0.0]), np.zeros(2), np.zeros(2), np.zeros(2),
                          np.zeros(2), np.zeros(2), 0.3, 0.2, 0.5, np.full(2, -1.0),
                          np.full(2, 1.0))
    assert not result.solved and search.failures == 1
