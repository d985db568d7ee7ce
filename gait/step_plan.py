# SPDX-License-Identifier: Apache-2.0
"""Footstep plans from a command to move (paper Sec. II, Fig. 2(a)).

A command gives forward and lateral speed, turning rate, step duration and double-support
duration; the plan is the sequence of footsteps (position, yaw, timing) that realizes it
within the robot's kinematic limits. A step is one support phase: a double support of
``double_support_s`` followed by a single support on the stance foot while the other swings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Footstep", "MoveCommand", "StepLimits", "plan_steps"]


@dataclass(frozen=True)
class StepLimits:
    """Kinematic limits of one step.

    Attributes:
        max_length_m: largest forward or backward displacement of the landing foot
            relative to the stance foot (m).
        max_lateral_m: largest lateral displacement beyond the nominal width (m).
        max_turn_rad: largest yaw change per step (rad).
    """

    max_length_m: float = 0.30
    max_lateral_m: float = 0.10
    max_turn_rad: float = math.radians(20.0)


@dataclass(frozen=True)
class MoveCommand:
    """A command to move, in the robot's heading frame.

    Attributes:
        forward_speed_m_s, lateral_speed_m_s: body speed (m/s).
        turn_rate_rad_s: yaw rate (rad/s).
        step_s: duration of one step (double plus single support) (s).
        double_support_s: duration of the double support (s), shorter than the step.
    """

    forward_speed_m_s: float = 0.0
    lateral_speed_m_s: float = 0.0
    turn_rate_rad_s: float = 0.0
    step_s: float = 0.5
    double_support_s: float = 0.1

    def validate(self, limits: StepLimits) -> None:
        """Raise ``ValueError`` naming the value that makes the command infeasible."""
        if not self.step_s > 0:
            raise ValueError(f"step_s must be > 0, got {self.step_s!r}")
        if not 0 <= self.double_support_s < self.step_s:
            raise ValueError(f"double_support_s={self.double_support_s!r} must be >= 0 and "
                             f"shorter than step_s={self.step_s!r}")
        length = abs(self.forward_speed_m_s) * self.step_s
        if length > limits.max_length_m:
            raise ValueError(
                f"forward_speed_m_s={self.forward_speed_m_s!r} needs steps of {length:.3f} m, "
                f"beyond the step-length limit {limits.max_length_m} m at step_s={self.step_s}")
        lateral = abs(self.lateral_speed_m_s) * self.step_s
        if lateral > limits.max_lateral_m:
            raise ValueError(
                f"lateral_speed_m_s={self.lateral_speed_m_s!r} needs {lateral:.3f} m per step, "
                f"beyond the lateral limit {limits.max_lateral_m} m")
        turn = abs(self.turn_rate_rad_s) * self.step_s
        if turn > limits.max_turn_rad:
            raise ValueError(
                f"turn_rate_rad_s={self.turn_rate_rad_s!r} needs {math.degrees(turn):.1f} deg per "
                f"step, beyond the limit {math.degrees(limits.max_turn_rad):.1f} deg")


@dataclass(frozen=True)
class Footstep:
    """One footstep: the sole centre's world position (m) and yaw (rad) where ``side`` lands,
    the time its support phase starts (s, the touchdown) and how long that phase lasts."""

    side: str
    x_m: float
    y_m: float
    yaw_rad: float
    touchdown_s: float
    duration_s: float


def plan_steps(command: MoveCommand, n_steps: int, *, start_x_m: float = 0.0,
               start_y_m: float = 0.0, start_yaw_rad: float = 0.0, width_m: float = 0.16,
               first_swing: str = "right", limits: StepLimits | None = None) -> list[Footstep]:
    """Footsteps of ``n_steps`` steps from a stance centred at the start pose.

    The body moves at the commanded velocity (heading frame) for one step duration per step;
    each landing foot is placed at the body's pose at the end of its step, offset by half the
    width to its side. With zero speed this is walking in place.

    Raises:
        ValueError: the command is infeasible for ``limits`` or ``first_swing`` is not a side.
    """
    limits = limits or StepLimits()
    command.validate(limits)
    if first_swing not in ("left", "right"):
        raise ValueError(f"first_swing must be 'left' or 'right', got {first_swing!r}")
    x, y, yaw = start_x_m, start_y_m, start_yaw_rad
    side = first_swing
    steps = []
    for k in range(n_steps):
        # body advance over one step, at the mid-step heading
        mid = yaw + 0.5 * command.turn_rate_rad_s * command.step_s
        dx, dy = command.forward_speed_m_s * command.step_s, command.lateral_speed_m_s * command.step_s
        x += dx * math.cos(mid) - dy * math.sin(mid)
        y += dx * math.sin(mid) + dy * math.cos(mid)
        yaw += command.turn_rate_rad_s * command.step_s
        offset = 0.5 * width_m if side == "left" else -0.5 * width_m
        steps.append(Footstep(
            side=side, x_m=x - offset * math.sin(yaw), y_m=y + offset * math.cos(yaw),
            yaw_rad=yaw, touchdown_s=(k + 1) * command.step_s - command.double_support_s,
            duration_s=command.step_s))
        side = "left" if side == "right" else "right"
    return steps
