# SPDX-License-Identifier: Apache-2.0
"""Gait settings scheduled by walking speed: the step duration, and the knee bend of the
stance that lets the legs reach the step.

Faster walking takes longer steps, then quicker ones: the step grows with the speed up to a
fraction of the step-length limit at the nominal duration, and past that speed the step gets
shorter in time (down to a shortest duration) at that length (:func:`step_duration_for_speed`).
A longer step needs a lower stance: with the feet half a step ahead of and behind the hip in
the double support, a leg whose stance is too straight reaches its knee's stop, and the robot
loses the knee's range to control its height (:func:`stance_knee_for_step`).
"""

from __future__ import annotations

import math

__all__ = ["leg_reach", "stance_knee_for_step", "step_duration_for_speed"]


def step_duration_for_speed(speed_m_s: float, max_length_m: float, nominal_step_s: float = 0.5,
                            min_step_s: float = 0.36, length_fraction: float = 0.9) -> float:
    """The step duration (s) for a forward speed (m/s): ``nominal_step_s`` while its step is
    at most ``length_fraction * max_length_m`` long, then the duration that keeps the step
    at that length, not below ``min_step_s`` (where the length grows again, up to the
    limit, and beyond it the command is refused by :meth:`MoveCommand.validate`)."""
    if not 0 < min_step_s <= nominal_step_s:
        raise ValueError(f"need 0 < min_step_s={min_step_s} <= nominal_step_s={nominal_step_s}")
    if not 0 < length_fraction <= 1 or not max_length_m > 0:
        raise ValueError(f"need 0 < length_fraction={length_fraction} <= 1 and "
                         f"max_length_m={max_length_m} > 0")
    speed = abs(speed_m_s)
    if speed * nominal_step_s <= length_fraction * max_length_m:
        return nominal_step_s
    return max(min_step_s, length_fraction * max_length_m / speed)


def leg_reach(thigh_m: float, shank_m: float, knee_rad: float) -> float:
    """Hip-to-ankle distance (m) of a leg with its knee bent by ``knee_rad`` (law of
    cosines; 0 is straight)."""
    return math.sqrt(thigh_m**2 + shank_m**2 + 2.0 * thigh_m * shank_m * math.cos(knee_rad))


def stance_knee_for_step(step_length_m: float, thigh_m: float, shank_m: float,
                         min_knee_rad: float, nominal_knee_rad: float) -> float:
    """The stance knee bend (rad) for steps of ``step_length_m``: the nominal one, or more if
    a leg reaching half a step forward or back from below the hip, at the stance's hip
    height, would straighten its knee below ``min_knee_rad``.

    A geometric bound on a flat-footed double support (hip midway between the ankles); the
    measured straightest knee of a walk is lower (the CoM and the pelvis move within the
    step), which ``min_knee_rad`` is chosen for.
    """
    if not 0 <= min_knee_rad < math.pi:
        raise ValueError(f"min_knee_rad={min_knee_rad} must be in [0, pi)")
    reach = leg_reach(thigh_m, shank_m, min_knee_rad)
    half = 0.5 * abs(step_length_m)
    if half >= reach:
        raise ValueError(f"a step of {step_length_m:.3f} m is beyond the legs' reach "
                         f"({2 * reach:.3f} m with the knees at {math.degrees(min_knee_rad):.1f} deg)")
    hip_height = math.sqrt(reach**2 - half**2)  # hip above the ankle in the stance
    cos_knee = (hip_height**2 - thigh_m**2 - shank_m**2) / (2.0 * thigh_m * shank_m)
    return max(nominal_knee_rad, math.acos(max(-1.0, min(1.0, cos_knee))))
