# SPDX-License-Identifier: Apache-2.0
"""The phase-aware one-step bound (wbc.app.phase_bound) against a simulated pendulum that
steps under the same rule: forward in time, the centre of pressure held at points of each
support's polygon, the step landing at points of the step limits' box, the push caught when
the divergent component at the touchdown lies in the landed sole. Also: the gait's
divergent component comes back after a cycle of the simulated walk, and the Minkowski sum
of two boxes is their box."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import Delaunay

from wbc.app.phase_bound import GaitPhase, PhaseAwareBound, gait_phase_at, minkowski
from wbc.app.scenario import apply_overrides, load_scenario


@pytest.fixture(scope="module")
def walking() -> PhaseAwareBound:
    return PhaseAwareBound.for_scenario(load_scenario("push-in-place"))


@pytest.fixture(scope="module")
def standing() -> PhaseAwareBound:
    return PhaseAwareBound.for_scenario(load_scenario("stand-push"))


def _grid(polygon: np.ndarray, n: int = 9) -> np.ndarray:
    """Points of a convex polygon: an n x n grid over its bounding box, kept inside it."""
    lo, hi = polygon.min(axis=0), polygon.max(axis=0)
    xs, ys = np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n))
    points = np.column_stack([xs.ravel(), ys.ravel()])
    return points[Delaunay(polygon).find_simplex(points) >= 0]


def _caught(q0, schedule, landings, sole, omega):
    """Whether some choice of centre of pressure per interval of ``schedule`` ((polygon
    points, duration s), ...) and of landing (points of the box) brings the divergent
    component from ``q0`` into the landed sole: the pendulum simulated forward."""
    q = q0[None, :]
    for points, duration in schedule:
        growth = math.exp(omega * duration)
        q = (points[None, :, :] + (q[:, None, :] - points[None, :, :]) * growth).reshape(-1, 2)
    inside = Delaunay(sole)
    for landing in landings:  # the divergent component at the touchdown in the landed sole
        if np.any(inside.find_simplex(q - landing) >= 0):
            return True
    return False


def _largest_caught(q0, direction_rad, schedule, landings, sole, omega):
    u = np.array([math.cos(direction_rad), math.sin(direction_rad)])
    caught = 0.0
    for d in np.arange(0.0, 0.6, 0.002):
        if not _caught(q0 + d * u, schedule, landings, sole, omega):
            break
        caught = d
    return caught


@pytest.mark.parametrize("direction_deg", [0.0, 45.0, 90.0, 180.0, 270.0])
@pytest.mark.parametrize(("support", "tau_s"), [(1, 0.0), (1, 0.05), (0, 0.2), (1, 0.4)])
def test_walking_one_step_bound_matches_a_simulated_stepping_pendulum(
        walking, direction_deg, support, tau_s):
    b, phase = walking, GaitPhase(support, tau_s)
    a = math.radians(direction_deg)
    side = 1.0 if support == 1 else -1.0
    swing = 1 - support
    stance = b.soles_xy[support]
    both = np.vstack([stance, b.soles_xy[swing] + [0.0, side * b.width_m]])
    # the rule: a push toward the swing foot keeps the double support; the touchdown any
    # time in the search's range after it
    if tau_s < b.double_support_s:
        cut = b.cuts_double_support and not side * math.sin(a) > 0.0
        held = 0.0 if cut else b.double_support_s - tau_s
        times = (b.min_single_support_s, b.max_single_support_s)
    else:
        held, elapsed = 0.0, tau_s - b.double_support_s
        times = tuple(max(b.min_replan_swing_s, t - elapsed)
                      for t in (b.min_single_support_s, b.max_single_support_s))
    got_held, got_times = b.walking_schedule(phase, a)
    assert got_held == pytest.approx(held) and got_times == pytest.approx(times)
    landings = _grid(b._landing_box(side, 0.0), 13)
    simulated = 0.0
    for t_b in np.linspace(*times, 8):
        schedule = ([(_grid(both), held)] if held > 0 else []) + [(_grid(stance), t_b)]
        simulated = max(simulated, _largest_caught(b.nominal_dcm(phase), a, schedule, landings,
                                                   b.soles_xy[swing], b.omega_rad_s))
    # the grids catch a little less than the region (a few mm); never more
    d0 = b.distance_m(direction_deg, 0, phase)
    assert b.distance_m(direction_deg, 1, phase) == pytest.approx(max(simulated, d0), abs=0.012)
    assert max(simulated, d0) <= b.distance_m(direction_deg, 1, phase) + 0.002


@pytest.mark.parametrize("direction_deg", [0.0, 45.0, 90.0, 135.0, 180.0, 300.0])
def test_standing_one_step_bound_matches_a_simulated_stepping_pendulum(standing, direction_deg):
    b = standing
    a = math.radians(direction_deg)
    half = 0.5 * b.width_m
    feet = np.vstack([b.soles_xy[0] + [0.0, half], b.soles_xy[1] + [0.0, -half]])
    lateral = math.sin(a)
    best = 0.0
    for stepping in ((0,) if lateral > 1e-9 else (1,) if lateral < -1e-9 else (0, 1)):
        side, stays = (1.0, 1) if stepping == 0 else (-1.0, 0)
        stance = b.soles_xy[stays] + [0.0, -side * half]
        schedule = [(_grid(feet), b.shift_s), (_grid(stance), b.min_single_support_s)]
        landings = _grid(b._landing_box(side, -side * half), 13)
        best = max(best, _largest_caught(b.standing_dcm_xy, a, schedule, landings,
                                         b.soles_xy[stepping], b.omega_rad_s))
    d0 = b.distance_m(direction_deg, 0)
    assert b.distance_m(direction_deg, 1) == pytest.approx(max(best, d0), abs=0.012)
    assert max(best, d0) <= b.distance_m(direction_deg, 1) + 0.002


def test_a_side_push_standing_gains_nothing_from_a_step(standing):
    # the foot on the pushed side must give its weight to the other and swing: the
    # divergent component runs further out meanwhile than the step reaches
    assert standing.force_n(90.0, 1) == pytest.approx(standing.force_n(90.0, 0))
    assert standing.force_n(0.0, 1) > 1.5 * standing.force_n(0.0, 0)  # from behind it does


@pytest.mark.parametrize(("support", "tau_s"), [(1, 0.0), (0, 0.07), (1, 0.3)])
def test_the_gaits_divergent_component_comes_back_after_a_cycle(walking, support, tau_s):
    b = walking
    side = 1.0 if support == 1 else -1.0
    q = b.nominal_dcm(GaitPhase(support, tau_s))[1]
    step = b.double_support_s + b.single_support_s
    dt, w = 0.001, b.omega_rad_s
    for t in np.arange(tau_s, tau_s + 2 * step - 1e-9, dt):  # forward, the ZMP of the walk
        k, tau = int(t // step), t % step
        here, before = (0.0, side * b.width_m) if k % 2 == 0 else (side * b.width_m, 0.0)
        p = before + (here - before) * min(tau / b.double_support_s, 1.0)
        q = p + (q - p) * math.exp(w * dt)
    assert q == pytest.approx(b.nominal_dcm(GaitPhase(support, tau_s))[1], abs=1e-4)


def test_the_minkowski_sum_of_two_boxes_is_their_box():
    a = np.array([[0, 0], [1, 0], [1, 2], [0, 2]], float)
    b = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
    s = minkowski((0.5, a), (2.0, b))
    assert s.min(axis=0) == pytest.approx([-2.0, -2.0]) and s.max(axis=0) == pytest.approx(
        [2.5, 3.0])
    assert len(s) == 4


def test_a_moving_gait_is_refused_naming_the_scenario():
    from wbc.errors import ConfigError

    with pytest.raises(ConfigError, match="walk-forward"):
        PhaseAwareBound.for_scenario(load_scenario("walk-forward"))


def test_the_gait_phase_is_read_from_the_plan_in_the_log():
    t = np.arange(0.0, 1.5, 0.001)
    step = np.floor(t / 0.5) + 1.0  # steps 1, 2, 3 of 0.5 s: 0.1 s double, 0.4 s single
    tau = np.mod(t, 0.5)
    right_swings = step % 2 == 1  # steps 1 and 3 stand on the left foot
    plan = np.ones((t.size, 2))
    plan[(tau >= 0.1) & right_swings, 1] = 0.0
    plan[(tau >= 0.1) & ~right_swings, 0] = 0.0
    log = {"time_s": t, "gait_step": step, "contact_plan": plan}
    phase = gait_phase_at(log, 0.55)  # step 2, in its double support
    assert phase.support == 1 and phase.time_in_step_s == pytest.approx(0.05)
    assert gait_phase_at(log, 1.3).support == 0
    log["gait_step"] = np.where(t < 0.7, 0.0, step)  # not walking yet at 0.55 s
    assert gait_phase_at(log, 0.55) is None


@pytest.fixture(scope="module")
def g1_walking() -> PhaseAwareBound:
    return PhaseAwareBound.for_scenario(apply_overrides(load_scenario("push-in-place"),
                                                        ["robot=g1"]))


@pytest.mark.parametrize("support", [0, 1])
@pytest.mark.parametrize("tau_s", [0.0, 0.05, 0.15, 0.25, 0.35, 0.45])
def test_the_g1s_bound_holds_its_own_nominal_step(g1_walking, support, tau_s):
    """The G1 stands 0.11 m wide, inside the 0.12 m a changed step keeps: the bound is still
    positive in every direction at every phase (its nominal step catches its own gait)."""
    for direction in range(0, 360, 30):
        assert g1_walking.force_n(direction, 1, GaitPhase(support, tau_s)) > 0.0
