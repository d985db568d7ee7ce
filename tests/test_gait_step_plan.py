# SPDX-License-Identifier: Apache-2.0
"""Footstep plans from move commands, and bad commands named."""

import itertools
import math

import pytest

from gait.step_plan import MoveCommand, StepLimits, plan_steps


def test_walking_in_place_alternates_on_the_spot():
    steps = plan_steps(MoveCommand(step_s=0.5, double_support_s=0.1), 6, width_m=0.16)
    assert [s.side for s in steps] == ["right", "left"] * 3
    for s in steps:
        assert s.x_m == pytest.approx(0.0)
        assert s.y_m == pytest.approx(0.08 if s.side == "left" else -0.08)
    assert [s.touchdown_s for s in steps[:2]] == pytest.approx([0.4, 0.9])


def test_forward_walking_step_length_is_speed_times_duration():
    speed = 1.55 / 3.6  # 1.55 km/h, the paper's walking speed
    steps = plan_steps(MoveCommand(forward_speed_m_s=speed, step_s=0.5), 8)
    lengths = [b.x_m - a.x_m for a, b in itertools.pairwise(steps)]
    assert lengths == pytest.approx([speed * 0.5] * 7)


def test_turning_rotates_each_step_and_keeps_the_width():
    rate = math.radians(20.0)
    steps = plan_steps(MoveCommand(turn_rate_rad_s=rate, step_s=0.5), 6, width_m=0.16)
    yaws = [s.yaw_rad for s in steps]
    assert [b - a for a, b in itertools.pairwise(yaws)] == pytest.approx([rate * 0.5] * 5)
    for a, b in itertools.pairwise(steps):  # consecutive feet stay a width apart (in place)
        assert math.hypot(b.x_m - a.x_m, b.y_m - a.y_m) == pytest.approx(0.16, abs=0.01)


@pytest.mark.parametrize("command, name", [
    (MoveCommand(step_s=0.5, double_support_s=0.5), "double_support_s=0.5"),
    (MoveCommand(step_s=0.5, double_support_s=-0.1), "double_support_s=-0.1"),
    (MoveCommand(forward_speed_m_s=1.0, step_s=0.5), "forward_speed_m_s=1.0"),
    (MoveCommand(lateral_speed_m_s=0.5, step_s=0.5), "lateral_speed_m_s=0.5"),
    (MoveCommand(turn_rate_rad_s=2.0, step_s=0.5), "turn_rate_rad_s=2.0"),
    (MoveCommand(step_s=0.0), "step_s"),
])
def test_bad_commands_name_the_value(command, name):
    with pytest.raises(ValueError, match=name):
        plan_steps(command, 4, limits=StepLimits())


def test_bad_first_swing():
    with pytest.raises(ValueError, match="'middle'"):
        plan_steps(MoveCommand(), 2, first_swing="middle")
