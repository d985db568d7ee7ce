# SPDX-License-Identifier: Apache-2.0
"""The capture bounds of a scenario's robot: how hard a push its feet and steps can take.

:func:`scenario_capture_bound` is the N-step bound of the linear inverted pendulum
(:func:`wbc.app.ablation.capture_bound`) for a push from behind, as the ablation prints it.
:class:`DirectionalBound` generalizes it to a push from any direction: a push moves the
capture point along its direction, and it is caught while the capture point stays inside the
region the centre of pressure can reach, now (the support polygon) or after the steps (the
polygon grown by the step limits): the bound is where the push's ray leaves that region
(:func:`wbc.control.step_out.ray_distance`, shared with the controller's step-out).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gait.generator import PatternParams
from gait.lipm import GRAVITY_M_S2
from gait.step_plan import MoveCommand, StepLimits
from wbc.app.ablation import CaptureBound, capture_bound
from wbc.app.scenario import Scenario
from wbc.control.robot_model import RobotModel
from wbc.control.step_out import ray_distance, step_region_distance_m

__all__ = ["DirectionalBound", "scenario_capture_bound"]


def _step_setting(scenario: Scenario) -> tuple[StepLimits, float, float]:
    """The scenario's step limits and the shortest times (s) of the first step after a push
    and of each later one.

    A step is its single support, plus its double support unless a step change may cut that
    (``gait.step_change_cuts_double_support``, on by default: the step at once ends a double
    support in progress, and a step that changes at its start has none). Standing, the first
    step has the step-out's weight shift (``supervisors.step_out_double_support_s``)
    before its single support."""
    gait = scenario.gait
    limits = StepLimits(**{k: float(v) for k, v in gait.items()
                           if k in StepLimits.__dataclass_fields__})
    single = float(gait.get("min_single_support_s", PatternParams.min_single_support_s))
    cut = bool(gait.get("step_change_cuts_double_support",
                        PatternParams.step_change_cuts_double_support))
    step = single + (0.0 if cut else float(gait.get("double_support_s",
                                                    MoveCommand.double_support_s)))
    if gait:
        return limits, step, step
    shift = scenario.balance_params().supervisors.step_out_double_support_s
    return limits, shift + single, step


def scenario_capture_bound(scenario: Scenario) -> tuple[CaptureBound, float, tuple[float, float]]:
    """The N-step capture bound of the scenario's robot for a push from behind (r_max how far
    the sole reaches ahead of where the capture point rests, :class:`DirectionalBound`'s
    ``sole_xy``), with the step length ``l_max`` (m) and the shortest first and later steps
    (s) it used."""
    robot = RobotModel(scenario.robot_spec())
    limits, t_first, t_next = _step_setting(scenario)
    r_max = float(DirectionalBound.for_scenario(scenario).sole_xy[:, 0].max())
    bound = capture_bound(robot.mass_kg, float(robot.com_world(robot.nominal_configuration())[2]),
                          r_max, limits.max_length_m, t_first,
                          float(scenario.tree["push"]["duration_s"]), t_next_s=t_next)
    return bound, limits.max_length_m, (t_first, t_next)


@dataclass(frozen=True)
class DirectionalBound:
    """The 0-, 1- and 2-step capture bounds of a robot at rest for a push in any direction
    (LIPM, Koolen et al., IJRR 2012, Eq. 26; the direction is where the push goes, 0 deg =
    forward, +90 deg = to the robot's left).

    A push of impulse ``J`` along ``u`` puts the capture point at ``d u``, ``d = J / (m w)``,
    from the CoM's ground point. Without a step it is caught while ``d u`` lies in the
    support polygon ``P`` (both soles standing; one sole ``S`` walking, the single support
    being the weaker stance, about its foot's frame under the ankle): ``d_0(u)`` is where the ray leaves ``P``.
    With one step from the sole, the centre of pressure at ``p`` in ``S`` until the
    shortest touchdown ``t_1`` and the landing ``L`` anywhere in the step limits' box ``B``
    (the step length along, the lateral step beyond the nominal width across): the capture
    point at touchdown, ``p + (d u - p) e^{w t_1}``, must lie in the landed sole ``L + S``;
    so ``d u`` in ``(1 - e_1) S + e_1 (B + S) = S + e_1 B`` (Minkowski sums, ``S`` convex,
    ``e_1 = e^{-w t_1}``). ``d_1(u)`` is where the ray leaves ``S + e_1 B`` (at least
    ``d_0``), ``d_2(u)`` where it leaves ``S + e_1 (1 + e_2) B``, ``e_2 = e^{-w t_2}`` for
    a later step (:func:`_step_setting`). Along the axes these are the ablation's bounds
    (``r_max + l_max e_1 ...``); on a diagonal the box's corner does not lie on the ray, and
    the step's reach is its side over ``|cos|`` or ``|sin|``. The push's impulse ``m w d``
    over its duration gives the force.

    Attributes:
        mass_kg, omega_rad_s: the pendulum (``w = sqrt(g / z_CoM)``).
        stance_xy: corners (k, 2) of the polygon behind ``d_0``, about the CoM's ground point.
        sole_xy: one sole's corners (4, 2) about the point the capture point rests over:
            walking, the foot's frame under the ankle (where the gait puts the ZMP and the
            divergent component of a step); standing, the CoM's ground point along the
            foot and the sole's middle across it. The sole of biped130 reaches 0.13 m ahead
            of its ankle and 0.09 m behind it: the bounds differ from behind and from the
            front.
        step_reach_m: (l_x, l_y); step_decay: ``e^{-w t_1}``; next_step_decay:
            ``e^{-w t_2}``; push_duration_s.
    """

    mass_kg: float
    omega_rad_s: float
    stance_xy: np.ndarray
    sole_xy: np.ndarray
    step_reach_m: tuple[float, float]
    step_decay: float
    next_step_decay: float
    push_duration_s: float

    @classmethod
    def for_scenario(cls, scenario: Scenario, push_duration_s: float | None = None
                     ) -> DirectionalBound:
        """The bound of the scenario's robot in its nominal stance, with its step limits
        (standing if it has no gait table, else walking)."""
        robot = RobotModel(scenario.robot_spec())
        q0 = robot.nominal_configuration()
        com = robot.com_world(q0)
        corners = robot.corner_positions_world(q0)[:, :2]
        n = corners.shape[0] // 2
        if scenario.gait:  # about the foot frame the gait plans, under the ankle
            rest = robot.sole_centers_world(q0)[0, :2]
        else:  # about the CoM's ground point along, the sole's middle across
            rest = np.array([com[0], corners[:n, 1].mean()])
        sole = corners[:n] - rest
        stance = corners - com[:2] if not scenario.gait else sole
        limits, t_first, t_next = _step_setting(scenario)
        omega = math.sqrt(GRAVITY_M_S2 / float(com[2]))
        duration = (float(scenario.tree.get("push", {}).get("duration_s", 0.1))
                    if push_duration_s is None else push_duration_s)
        return cls(robot.mass_kg, omega, stance, sole,
                   (limits.max_length_m, limits.max_lateral_m), math.exp(-omega * t_first),
                   math.exp(-omega * t_next), duration)

    def distance_m(self, direction_deg: float, steps: int) -> float:
        """``d_0``, ``d_1`` or ``d_2`` (m) for a push toward ``direction_deg``."""
        a = math.radians(direction_deg)
        d0 = ray_distance(self.stance_xy, np.zeros(2), a)
        if steps == 0:
            return d0
        if steps not in (1, 2):
            raise ValueError(f"steps={steps}: the 0-, 1- and 2-step bounds are defined")
        decay = self.step_decay * sum(self.next_step_decay ** i for i in range(steps))
        return max(d0, step_region_distance_m(self.sole_xy, self.step_reach_m, decay, a))

    def force_n(self, direction_deg: float, steps: int) -> float:
        """The push force (N) over ``push_duration_s`` whose impulse moves the capture point
        of the robot at rest ``distance_m`` away."""
        return (self.mass_kg * self.omega_rad_s * self.distance_m(direction_deg, steps)
                / self.push_duration_s)
