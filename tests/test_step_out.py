# SPDX-License-Identifier: Apache-2.0
"""Stepping out of a stand (wbc.control.step_out): the divergent component's distance beyond
the feet against a brute-force polygon distance, the choice of the stepping foot, the short
first double support, and the closed loop: a push the stand cannot hold is caught by a step
and the robot stands again with its feet side by side; without the step it falls."""

import math

import numpy as np
import pytest

from gait.generator import PatternParams, WalkingPatternGenerator
from gait.step_plan import MoveCommand
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.control.step_out import (
    dcm_beyond_polygon_m,
    one_step_gain_m,
    polygon_edges,
    swing_foot_for,
)


def _segment_distance(p, a, b):
    t = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * (b - a))))


def _inside(p, hull_xy):
    """Brute force: p is inside a counter-clockwise convex polygon if it is left of each edge."""
    n = len(hull_xy)
    def cross(u, v):
        return u[0] * v[1] - u[1] * v[0]

    return all(cross(hull_xy[(i + 1) % n] - hull_xy[i], p - hull_xy[i]) >= 0 for i in range(n))


def _feet_corners(width=0.16, length=0.22, sole_width=0.12):
    corners = []
    for y in (width / 2, -width / 2):
        for dx in (-length / 2, length / 2):
            for dy in (-sole_width / 2, sole_width / 2):
                corners.append((dx, y + dy))
    return np.array(corners)


def test_distance_beyond_the_feet_matches_a_brute_force_polygon_distance():
    corners = _feet_corners()
    edges = polygon_edges(corners)
    # the hull of both soles, counter-clockwise, for the brute force
    hull = np.array([(-0.11, -0.14), (0.11, -0.14), (0.11, 0.14), (-0.11, 0.14)])
    rng = np.random.default_rng(0)
    for p in rng.uniform(-0.4, 0.4, size=(300, 2)):
        nearest = min(_segment_distance(p, hull[i], hull[(i + 1) % 4]) for i in range(4))
        d = dcm_beyond_polygon_m(p, edges)
        if _inside(p, hull):
            assert d == pytest.approx(-nearest, abs=1e-12)
        else:  # beyond the farthest edge line: positive, at most the Euclidean distance
            assert 0.0 < d <= nearest + 1e-12
            if abs(p[1]) <= 0.14 or abs(p[0]) <= 0.11:  # off one edge only: exact
                assert d == pytest.approx(nearest, abs=1e-12)


def test_the_foot_on_the_pushed_side_steps_and_between_the_feet_the_lighter_one():
    feet = np.array([[0.0, 0.08, 0.0], [0.0, -0.08, 0.0]])
    heavy_left = np.array([300.0, 190.0])
    assert swing_foot_for(np.array([0.0, 0.2]), feet, heavy_left) == 0    # pushed to its left
    assert swing_foot_for(np.array([0.05, -0.2]), feet, heavy_left) == 1  # to its right
    assert swing_foot_for(np.array([0.2, 0.01]), feet, heavy_left) == 1   # forward: the lighter
    assert swing_foot_for(np.array([-0.2, 0.01]), feet, heavy_left[::-1]) == 0
    # the same in a frame turned by 90 deg: the feet's left is then the world's -x
    turned = np.array([[-0.08, 0.0, math.pi / 2], [0.08, 0.0, math.pi / 2]])
    assert swing_foot_for(np.array([-0.2, 0.0]), turned, heavy_left) == 0


@pytest.mark.parametrize("heading_deg", [0.0, 30.0])
def test_a_step_gains_its_reach_forward_and_loses_half_the_stance_sideways(heading_deg):
    """Closed forms on rectangular soles (0.22 x 0.12 m, 0.16 m apart): along the feet, one
    step's region reaches the step's length times ``e^{-w t_1}`` beyond the toes; across,
    from the stepping sole's middle half a sole width plus its lateral reach, where the feet
    reach half their distance and half a sole width from their middle."""
    h = math.radians(heading_deg)
    rot = np.array([[math.cos(h), -math.sin(h)], [math.sin(h), math.cos(h)]])
    corners = _feet_corners() @ rot.T + np.array([0.4, -0.2])  # anywhere, turned
    decay, reach = 0.35, (0.3, 0.1)
    forward = one_step_gain_m(h, corners, 1, h, reach, decay)
    assert forward == pytest.approx(decay * 0.3)
    backward = one_step_gain_m(h + math.pi, corners, 0, h, reach, decay)
    assert backward == pytest.approx(decay * 0.3)
    left = one_step_gain_m(h + math.pi / 2, corners, 0, h, reach, decay)
    assert left == pytest.approx((0.06 + decay * 0.1) - (0.08 + 0.06))
    right = one_step_gain_m(h - math.pi / 2, corners, 1, h, reach, decay)
    assert right == pytest.approx(left)
    # with twice the lateral reach in a third of the time a step sideways does gain
    assert one_step_gain_m(h + math.pi / 2, corners, 0, h, (0.3, 0.2), 1.0) == pytest.approx(
        (0.06 + 0.2) - (0.08 + 0.06))


def test_the_first_double_support_can_be_cut_short():
    params = PatternParams(total_mass_kg=50.0, foot_mass_kg=2.0, com_height_m=0.74)
    feet = np.array([[0.0, 0.08, 0.0], [0.0, -0.08, 0.0]])
    normal = WalkingPatternGenerator(params, 0.001, feet, np.zeros(2))
    normal.start(MoveCommand(), "right")
    short = WalkingPatternGenerator(params, 0.001, feet, np.zeros(2))
    short.start(MoveCommand(), "right", first_double_support_s=0.05)
    assert normal.phase.ds_s == pytest.approx(params.start_double_support_s)
    assert short.phase.ds_s == pytest.approx(0.05)
    with pytest.raises(ValueError, match="first_double_support_s"):
        WalkingPatternGenerator(params, 0.001, feet, np.zeros(2)).start(
            MoveCommand(), "right", first_double_support_s=-0.1)


def _run(*overrides):
    return run_scenario(apply_overrides(load_scenario("stand-step-out"), list(overrides)))


def test_a_push_beyond_the_stand_is_caught_by_a_step_and_the_feet_end_side_by_side():
    result = _run("duration_s=3.5")  # 4 steps, standing from 3.2 s
    s, log = result.summary, result.log
    assert not s["fell"]
    assert len(s["step_outs"]) == 1
    out = s["step_outs"][0]
    assert 1.0 < out["time_s"] < 1.1  # during the push, not after it
    # the step-out hands the push to the gait; the step at once does not hand it over again
    assert all(p["time_s"] != out["time_s"] for p in s.get("pushes_absorbed", []))
    first, *rest = s["steps"]
    assert first["length_m"] > 0.2  # a long step forward, the step search's
    assert rest and abs(rest[-1]["length_m"]) < 0.03  # then the other foot beside it
    assert max(step["landing_error_m"] for step in s["steps"]) < 0.02
    feet = log["sole_center_world"][-1]
    assert abs(feet[0, 0] - feet[1, 0]) < 0.03
    assert abs(abs(feet[0, 1] - feet[1, 1]) - 0.16) < 0.02
    assert log["gait_phase"][-1] == 0  # standing again
    assert s["qp_failures"] == 0


def test_without_the_step_the_same_push_makes_the_robot_fall():
    """Without stepping out the robot stands through the push and falls; it took no step
    (none stepped out, the gait never left its stand: a sole that bounces off the ground as
    the robot goes down, 64 ms in the air, is no step)."""
    result = _run("duration_s=3.0", "supervisors.step_out=false")
    assert result.summary["fell"]
    assert not result.summary.get("step_outs")
    assert np.max(result.log["gait_step"]) == 0


def test_stand_push_at_80_percent_of_the_standing_one_step_bound_recovers_by_stepping():
    """``wbc run stand-push --set push.force_n=280`` (the issue's command; 70 % of the
    standing one-step bound of 399 N, 80 % of the bound at 0.35 s steps): steps, no fall, and
    the upper body back below 0.2 deg within the scenario's 2 s."""
    result = run_scenario(apply_overrides(load_scenario("stand-push"), ["push.force_n=280"]))
    s = result.summary
    assert result.passed, s["criteria"]
    assert not s["fell"] and len(s["step_outs"]) >= 1 and len(s["steps"]) >= 2


@pytest.mark.parametrize("direction_deg", [90.0, 270.0])
def test_a_side_push_no_step_helps_is_held_standing(direction_deg):
    """A 200 N push from the side (79 % of the standing 0-step bound): a step would reach
    less far than the feet do (:func:`one_step_gain_m`, -46 mm), so the feet and the
    flywheel hold it; stepping out at the usual margin it fell."""
    overrides = ["push.force_n=200", f"push.direction_deg={direction_deg}", "duration_s=3.0"]
    held = run_scenario(apply_overrides(load_scenario("stand-push"), overrides))
    assert held.passed, held.summary["criteria"]
    assert "step_outs" not in held.summary
    stepping = run_scenario(apply_overrides(load_scenario("stand-push"), [
        *overrides, "supervisors.step_out_no_gain_margin_m=-0.03"]))  # the old rule
    assert stepping.summary["fell"]
