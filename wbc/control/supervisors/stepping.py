# SPDX-License-Identifier: Apache-2.0
"""A push the feet cannot hold, handed to the gait: standing, the robot steps out of its
stand (:class:`StepOut`); walking, the step search answers the push on the tick it is seen
(:class:`StepAtOnce`) instead of after the virtual moment has moved the model's pendulum."""

from __future__ import annotations

import logging
import math
from collections.abc import Callable

import numpy as np

from gait.lipm import dcm
from gait.step_plan import MoveCommand
from wbc.control.balance_params import SupervisorParams
from wbc.control.dynamics import RobotDynamics
from wbc.control.gait_manager import GaitManager
from wbc.control.measurement import Measurement
from wbc.control.step_out import (
    dcm_beyond_polygon_m,
    feet_heading,
    one_step_gain_m,
    polygon_edges,
    swing_foot_for,
)

__all__ = ["RECHECK_S", "StepAtOnce", "StepOut"]

RECHECK_S = 0.01
"""Holding a push on the feet, how often the step-out asks again whether a step helps (s)."""

log = logging.getLogger(__name__)


class StepOut:
    """Standing, step when the measured divergent component is beyond the feet
    (:mod:`wbc.control.step_out`) by more than ``margin_m`` and a step reaches at least
    ``min_gain_m`` further along its direction than the feet do
    (:func:`wbc.control.step_out.one_step_gain_m`), or by more than ``no_gain_margin_m``
    whatever a step reaches (sideways the feet's polygon reaches further than a step does
    in its time, and stepping costs: on biped130 a 200 N push toward 90 deg fell stepping
    out and is held standing). ``min_gain_m`` is negative, -30 mm: the gain is the LIPM's
    with the centre of pressure held over the stepping sole, which toward 45 deg counts
    -23 mm where a step measured pays (225 N recovered stepping, 156 N standing), and
    toward 90 deg -46 mm. Then the walking generator starts in
    place from the robot's measured CoM state (the push handed to its pendulum, so that the
    step search sees it at once and moves the first landing, Sec. VI-A/B), its first double
    support cut to ``double_support_s``; the step after the one that catches the push puts the
    feet side by side again (or up to four steps, while the divergent component stays beyond
    the feet), and the robot stands. :attr:`records` has one entry per step-out.

    Args:
        enabled: step out at all (``supervisors.step_out``).
        omega0: the LIPM's natural frequency (1/s).
    """

    def __init__(self, enabled: bool, margin_m: float, double_support_s: float, omega0: float,
                 min_gain_m: float = -0.03, no_gain_margin_m: float = 0.0):
        self.enabled, self.margin_m = enabled, margin_m
        self.double_support_s, self.omega0 = double_support_s, omega0
        self.min_gain_m, self.no_gain_margin_m = min_gain_m, no_gain_margin_m
        self.reset()

    @classmethod
    def from_params(cls, params: SupervisorParams, omega0: float) -> StepOut:
        """From the supervisors' settings."""
        return cls(params.step_out, params.step_out_margin_m, params.step_out_double_support_s,
                   omega0, params.step_out_min_gain_m, params.step_out_no_gain_margin_m)

    def reset(self) -> None:
        self.records: list[dict] = []
        self._edges: np.ndarray | None = None  # the standing polygon, once per stand
        self._stepping = False  # stepping out now (its steps: records[-1]["steps"])
        self._holding = False  # a push no step would help: the feet hold on
        self._recheck_s = -math.inf  # holding, when to ask again whether a step helps

    def update(self, meas: Measurement, x_err: np.ndarray, xdot_err: np.ndarray,
               dyn: RobotDynamics, contact: np.ndarray, gaits: GaitManager,
               feet_standing: Callable[[], np.ndarray]) -> bool:
        """After the gait's tick; ``x_err``, ``xdot_err``: the measured CoM's offset from the
        reference (m, m/s); ``feet_standing``: the feet where they are held. Returns whether it started walking on this tick (the offset then
        went to the gait generator already)."""
        gait = gaits.walking
        if gait is None:
            return False
        phase = gait.phase
        if self._stepping:
            self._follow(gait, dyn)
            return False
        if not (self.enabled and phase.kind == "stand" and gait.command is None
                and contact.all()):
            self._edges = None
            return False
        if self._edges is None:  # the feet stand still: their polygon once per stand
            self._edges = polygon_edges(dyn.corner_points[:, :2])
        q = dcm(dyn.com[:2], dyn.com_vel[:2], self.omega0)
        beyond = dcm_beyond_polygon_m(q, self._edges)
        if beyond <= self.margin_m:
            self._holding = False
            return False
        if (self._holding and beyond <= self.no_gain_margin_m
                and meas.time_s < self._recheck_s):
            return False  # asked again every RECHECK_S (the question costs 0.16 ms)
        fz = np.array([meas.ft_left.force_n[2], meas.ft_right.force_n[2]])
        feet = feet_standing()
        stepping = swing_foot_for(q, feet, fz)
        if beyond <= self.no_gain_margin_m:
            gain = self._step_gain_m(q, dyn.corner_points[:, :2], stepping, feet, gait)
            if gain < self.min_gain_m:
                if not self._holding:
                    log.info("t=%.3f s: a step reaches %.0f mm further than the feet along "
                             "the push: the feet hold on", meas.time_s, 1000 * gain)
                self._holding, self._recheck_s = True, meas.time_s + RECHECK_S
                return False
        self._holding = False
        swing = ("left", "right")[stepping]
        gaits.start_walking(MoveCommand(), swing, com_error_m=x_err, com_vel_error_m_s=xdot_err,
                            first_double_support_s=self.double_support_s)
        self._stepping = True
        self._edges = None
        self.records.append({"time_s": meas.time_s, "foot": swing, "dcm_beyond_m": beyond,
                             "steps": [gait.phase.index]})
        log.info("stepping out at t=%.3f s: the divergent component %.0f mm beyond the feet, "
                 "%s foot", meas.time_s, 1000 * beyond, swing)
        return True

    def _step_gain_m(self, q: np.ndarray, corners_xy: np.ndarray, stepping: int,
                     feet: np.ndarray, gait) -> float:
        """How much further (m) a step of foot ``stepping`` reaches than the feet along the
        divergent component ``q``'s direction from the feet's middle, in the step's
        shortest time (the weight shift and the gait's shortest single support)."""
        middle = corners_xy.mean(axis=0)
        direction = math.atan2(q[1] - middle[1], q[0] - middle[0])
        heading = feet_heading(feet)
        limits = gait.p.limits
        decay = math.exp(-self.omega0 * (self.double_support_s + gait.p.min_single_support_s))
        return one_step_gain_m(direction, corners_xy, stepping, heading,
                               (limits.max_length_m, limits.max_lateral_m), decay)

    def _follow(self, gait, dyn: RobotDynamics) -> None:
        """A step has landed: stop (this step puts the feet side by side) once the divergent
        component is within the feet, else step on."""
        phase = gait.phase
        steps = self.records[-1]["steps"]  # the step-out's steps so far (gait indices)
        if phase.kind == "walk" and phase.index > steps[-1]:
            beyond = dcm_beyond_polygon_m(dcm(dyn.com[:2], dyn.com_vel[:2], self.omega0),
                                          polygon_edges(dyn.corner_points[:, :2]))
            steps.append(phase.index)
            if beyond <= self.margin_m or len(steps) > 4:
                gait.stop()
                self._stepping = False


class StepAtOnce:
    """Walking, a push that moved the measured divergent component more than ``dcm_error_m``
    off the model's goes into the model at once
    (:meth:`gait.generator.WalkingPatternGenerator.absorb_push`). An error that rose by more
    than ``max_rise_m`` in one tick is taken for a glitch of the estimate until it has lasted
    ``glitch_ticks`` ticks. :attr:`records` has one entry per push handed over.

    Args:
        enabled: hand pushes over at all (it needs model ZMP control: the ablation's variants
            without it learn of a push as before).
    """

    def __init__(self, enabled: bool, dcm_error_m: float, max_rise_m: float, glitch_ticks: int,
                 omega0: float):
        self.enabled, self.dcm_error_m = enabled, dcm_error_m
        self.max_rise_m, self.glitch_ticks, self.omega0 = max_rise_m, glitch_ticks, omega0
        self.reset()

    @classmethod
    def from_params(cls, params: SupervisorParams, model_zmp: bool, omega0: float
                    ) -> StepAtOnce:
        """From the supervisors' settings; on only with model ZMP control (``model_zmp``)."""
        return cls(params.step_at_once and model_zmp, params.step_at_once_dcm_error_m,
                   params.step_at_once_max_rise_m, params.step_at_once_glitch_ticks, omega0)

    def reset(self) -> None:
        self.records: list[dict] = []
        # the error on the last walking tick (NaN: none, no rise to judge)
        self._last_error_m = math.nan
        self._glitch = 0  # ticks it still waits after a jump of the error

    def update(self, meas: Measurement, x_err: np.ndarray, xdot_err: np.ndarray,
               gaits: GaitManager) -> None:
        """After the gait's tick (and the step-out's); ``x_err``, ``xdot_err`` as for
        :meth:`StepOut.update`."""
        gait = gaits.walking
        if not (self.enabled and gait is not None and gait.p.step_changes
                and gait.phase.kind == "walk"):
            self._last_error_m, self._glitch = math.nan, 0
            return
        error = dcm(x_err, xdot_err, self.omega0)
        size, last = math.hypot(error[0], error[1]), self._last_error_m
        self._last_error_m = size
        if size - last > self.max_rise_m:
            self._glitch = self.glitch_ticks
        elif self._glitch:
            self._glitch -= 1
        if size <= self.dcm_error_m or self._glitch:
            return
        self._last_error_m = 0.0  # handed over: the model is where the robot is
        gait.absorb_push(x_err, xdot_err)
        self.records.append({"time_s": meas.time_s, "dcm_error_m": error.tolist()})
        log.info("push handed to the gait at t=%.3f s: divergent component %.0f mm off",
                 meas.time_s, 1000 * size)
