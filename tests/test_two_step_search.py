# SPDX-License-Identifier: Apache-2.0
"""The two-step search (gait.step_search.TwoStepSearch): its boundary model against a
brute-force simulation of the linear inverted pendulum under the ZMP it plans, a push one step
cannot catch caught in two, its answer against a brute-force grid over the same choices and
against a second solver (Ipopt on the same NLP), its exact inner least squares against a QP
solver; and in the walking generator, the next step planned with the current one."""

import math

import casadi as ca
import numpy as np
import pytest
import qpsolvers

from gait.generator import PatternParams, WalkingPatternGenerator
from gait.step_plan import MoveCommand
from gait.step_search import StepSearch, TwoStepSearch, box_least_squares, dcm_after_step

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


def _ipopt_two_step(search):
    """The same NLP written for Ipopt (CasADi), the durations and positions together: a local
    solver started from the nominal step."""
    x, p = ca.SX.sym("x", 8), ca.SX.sym("p", 18)
    q0, p_ss, a, l_nom, b_off, l_next, b_off_next, q_off_next = (p[2 * k:2 * k + 2]
                                                                  for k in range(8))
    first = l_nom + x[0:2]
    second = first + l_next + x[3:5]
    q1 = dcm_after_step(q0, p_ss, x[2], a, first + b_off, T_DB, OMEGA, ramp=search._ramp)
    zmp = first + x[6:8]
    q2 = dcm_after_step(q1, zmp, x[5], zmp, second + b_off_next, T_DB, OMEGA, ramp=search._ramp)
    seen_now = (q2 - (second + q_off_next)) * ca.exp(-OMEGA * (x[2] + x[5] + 2.0 * T_DB))
    cost = (ca.dot(x[0:2], x[0:2]) + ca.dot(x[3:5], x[3:5]) + (x[2] - p[16]) ** 2
            + (x[5] - p[17]) ** 2 + ca.dot(x[6:8], x[6:8]) + 1e6 * ca.dot(seen_now, seen_now))
    solver = ca.nlpsol("ipopt_two_step", "ipopt", {"x": x, "p": p, "f": cost},
                       {"ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-12},
                        "print_time": False})
    return solver, ca.Function("cost", [x, p], [cost])


def test_no_worse_than_ipopt_on_pushes_from_every_direction():
    """120 pushes (8 directions, 0.1-0.8 m/s): the lattice's answer costs at most 0.1 % more
    than Ipopt's (durations on a 1 ms lattice against continuous ones), within the limits."""
    search = TwoStepSearch(OMEGA, T_DB, DT)
    ipopt, cost = _ipopt_two_step(search)
    lo_dl, hi_dl = np.array([-0.3, -0.1]), np.array([0.3, 0.1])
    lbx = np.r_[lo_dl, 0.25, lo_dl, 0.25, -LIMITS["p"]]
    ubx = np.r_[hi_dl, 0.7, hi_dl, 0.7, LIMITS["p"]]
    ratios = []
    for speed in np.linspace(0.1, 0.8, 15):
        for angle in np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False):
            prob = _problem(0.0)
            prob["q0"] = prob["q0"] + speed / OMEGA * np.array([math.cos(angle), math.sin(angle)])
            r = _solve(search, prob)
            params = np.concatenate([prob[k] for k in ("q0", "p_ss", "a", "l_nom", "b_offset",
                                                       "l_next_nom", "b_offset_next",
                                                       "q_offset_next")] + [[0.4, 0.4]])
            mine = np.r_[r.dL, r.t_ss, r.dL_next, r.t_next, r.p_next]
            assert np.all(mine >= lbx - 1e-12) and np.all(mine <= ubx + 1e-12)
            theirs = ipopt(x0=np.clip(np.r_[0, 0, 0.4, 0, 0, 0.4, 0, 0], lbx, ubx), p=params,
                           lbx=lbx, ubx=ubx)
            ratios.append(float(cost(mine, params)) / float(cost(theirs["x"], params)))
    assert max(ratios) < 1.001


def test_the_inner_least_squares_is_a_qp_solvers_answer():
    """Random rows of ``min sum w z^2 + W (c + g.z)^2`` in a box, some bounds active, against
    ProxQP through qpsolvers (the residual as a variable with an equality)."""
    rng = np.random.default_rng(3)
    n = 200
    c, g = rng.normal(size=n) * 0.05, rng.normal(size=(n, 3))
    w, big = np.array([1.0, 2.0, 0.5]), 1e3
    lo, hi = -rng.uniform(0.0, 0.1, (n, 3)), rng.uniform(0.0, 0.1, (n, 3))
    lo[::7, 0] = hi[::7, 0] = 0.02  # a variable fixed
    z, cost = box_least_squares(c, g, w, lo, hi, big)
    active = 0
    for i in range(n):
        P = np.diag(np.r_[2 * w, 2 * big])
        A, b = np.r_[g[i], -1.0][None], np.array([-c[i]])
        ref = qpsolvers.solve_qp(P, np.zeros(4), A=A, b=b, lb=np.r_[lo[i], -1e9],
                                 ub=np.r_[hi[i], 1e9], solver="proxqp", eps_abs=1e-12)
        np.testing.assert_allclose(z[i], ref[:3], atol=1e-7)
        assert cost[i] == pytest.approx(0.5 * ref @ P @ ref, rel=1e-7, abs=1e-12)
        active += int(np.any(np.isclose(z[i], lo[i]) | np.isclose(z[i], hi[i])))
    assert 20 < active < n  # both kinds of row were there


def _walking_in_place(**params):
    gen = WalkingPatternGenerator(PatternParams(total_mass_kg=49.9, foot_mass_kg=1.6,
                                                com_height_m=0.743, **params),
                                  DT, np.array([[0.0, 0.08, 0.0], [0.0, -0.08, 0.0]]), np.zeros(2))
    gen.start(MoveCommand(step_s=0.5, double_support_s=0.1))
    while not (gen.phase.index >= 4 and gen.tick - gen.phase.start_tick == 2):
        gen.step()
    return gen


@pytest.mark.parametrize("speed_m_s, steps_ahead", [(0.9, 2), (0.25, 1)])
def test_the_generator_plans_the_next_step_only_for_a_push_one_step_cannot_catch(
        speed_m_s, steps_ahead):
    """Walking in place, pushed from behind at a double support: a push of 0.9 m/s (0.24 m of
    divergent component) is more than one 0.3 m step catches, and the next step starts from
    the two-step plan (its landing and single support, then the one-step search's change
    from there); one of 0.25 m/s one step catches, and the next step is the command's."""
    gen = _walking_in_place(two_step_search=True)
    index = gen.phase.index
    gen.absorb_push(np.zeros(2), np.array([speed_m_s, 0.0]))
    change = gen.step_changes[-1]
    assert change["step_index"] == index and change["steps_ahead"] == steps_ahead
    support = gen.phase.support
    first_landing = gen.phase.landing[1 - support, :2].copy()
    while gen.phase.index == index:
        gen.step()
    later = [c for c in gen.step_changes if c["step_index"] == index + 1]
    planned = gen.phase.landing[support, :2] - sum(
        (np.array(c["landing_change_m"]) for c in later), np.zeros(2))
    if steps_ahead == 2:
        np.testing.assert_allclose(planned, change["next_landing_m"], atol=1e-9)
        assert planned[0] - first_landing[0] > 0.2  # the next step forward too
    else:
        assert "next_landing_m" not in change
        np.testing.assert_allclose(planned[0], first_landing[0], atol=1e-9)  # in place


def test_without_the_two_step_search_every_change_is_one_step():
    """The default: the 0.9 m/s push of the test above, every change one step."""
    gen = _walking_in_place()
    gen.absorb_push(np.zeros(2), np.array([0.9, 0.0]))
    assert gen.step_changes and all(c["steps_ahead"] == 1 for c in gen.step_changes)


def test_the_push_benchmark_counts_only_the_pushes_the_model_caught():
    """``gait.bench.benchmark_push_replans``: one flag per push, the replan samples and the
    two-step flags only from the caught ones."""
    from gait.bench import benchmark_push_replans

    out = benchmark_push_replans(n_pushes=3, seed=1)
    assert out["caught"].shape == (3,) and set(out["caught"]) <= {0.0, 1.0}
    assert out["two_step"].size == out["caught"].sum()
    assert out["caught"].any()  # (all three, for this seed)
    assert out["replan_push"].size == out["caught"].sum()  # one replan on each push's tick
    assert np.all(np.isfinite(out["replan_push"])) and np.all(out["replan_push"] > 0)
