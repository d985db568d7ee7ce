# SPDX-License-Identifier: Apache-2.0
"""Which gait generator runs: walking or running, the hand-over between them driven by the
speed command, and the commands a user gives (start, change, stop).

The controller sees one :class:`gait.interface.Gait` (its reference, its tick, its gain
schedule); this module alone knows there are two kinds, builds them on the robot's numbers
(mass, the three-mass model's foot, the standing CoM height, the soles' ZMP bound) and keeps
the records of every generator a run went through (their step changes, numbered on).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import fields

import numpy as np

from gait.generator import PatternParams, WalkingPatternGenerator
from gait.interface import Gait
from gait.params import ROBOT_FACTS
from gait.running_generator import RunCommand, RunningParams, RunningPatternGenerator
from gait.step_plan import MoveCommand, StepLimits
from wbc.control.stabilizer import ModelPendulum
from wbc.errors import ConfigError

__all__ = ["GaitManager", "feet_width", "pattern_options", "running_options"]

log = logging.getLogger(__name__)

_GAIT_KEYS = {f.name for f in fields(PatternParams)} - ROBOT_FACTS - {"limits"}
_LIMIT_KEYS = {f.name for f in fields(StepLimits)}
_RUN_KEYS = {f.name for f in fields(RunningParams)} - ROBOT_FACTS - {"max_length_m"}


def _typed(value):
    """A scenario value as a generator setting: a bool or a string as it is, a list as a
    tuple of floats, anything else as a float."""
    if isinstance(value, (bool, str)):
        return value
    return tuple(float(x) for x in value) if isinstance(value, (list, tuple)) else float(value)


def pattern_options(options: dict) -> dict:
    """Walking pattern-generator settings from a scenario's ``gait`` table (robot facts
    excluded: the controller takes those from its model); raises :class:`ConfigError` naming
    an unknown key (the running generator's keys are known: :func:`running_options`)."""
    unknown = sorted(set(options) - _GAIT_KEYS - _LIMIT_KEYS - _RUN_KEYS)
    if unknown:
        raise ConfigError(f"unknown gait generator settings {unknown}; valid: "
                          f"{sorted(_GAIT_KEYS | _LIMIT_KEYS | _RUN_KEYS)}")
    out = {k: _typed(v) for k, v in options.items() if k in _GAIT_KEYS}
    limits = {k: float(v) for k, v in options.items() if k in _LIMIT_KEYS}
    if limits:
        out["limits"] = StepLimits(**limits)
    return out


def running_options(options: dict) -> dict:
    """Running pattern-generator settings from a scenario's ``gait`` table."""
    return {k: _typed(v) for k, v in options.items() if k in _RUN_KEYS}


def feet_width(feet: np.ndarray) -> float:
    """The lateral distance (m) of two soles (2, 3: x, y, yaw), across their mean heading."""
    yaw = float(np.mean(feet[:, 2]))
    return abs(float((feet[0, :2] - feet[1, :2]) @ (-math.sin(yaw), math.cos(yaw))))


class GaitManager:
    """The current gait generator and the commands that start, change and stop it.

    Args:
        mass_kg: the robot's mass.
        swing_leg: the walking three-mass model's foot (mass kg, CoM height above the sole
            m: :meth:`~wbc.control.robot_model.RobotModel.swing_leg_mass`).
        running_leg_mass_kg: the running model's, at the sole (kg: :meth:`~wbc.control.
            robot_model.RobotModel.swing_leg_momentum_mass`; the leg's angular momentum).
        flywheel_inertia_kgm2: the upper body's inertia about world x and y (kg m^2), the
            running model's flywheel.
        zmp_shift_max_m: the soles' ZMP shift bound (x, y; m), unless the options set one.
        dt_s: the control period.
        gait_options: a scenario's ``gait`` table (:func:`pattern_options`).
        planner: the planner the generators hand their solves to (:mod:`gait.planner`).
        pendulum: the controller's standing model pendulum (its displacement is handed to a
            generator that starts).
        feet_standing: the feet where the controller holds them, (2, 3) x, y, yaw.
    """

    def __init__(self, mass_kg: float, swing_leg: tuple[float, float],
                 running_leg_mass_kg: float, flywheel_inertia_kgm2: tuple[float, float],
                 zmp_shift_max_m: tuple[float, float], dt_s: float,
                 gait_options: dict, planner, pendulum: ModelPendulum,
                 feet_standing: Callable[[], np.ndarray]):
        self.walking_options = pattern_options(gait_options)
        self.running_options = running_options(gait_options)
        self.mass, self.dt, self.planner = mass_kg, dt_s, planner
        self._swing_leg, self._zmp_shift_max = swing_leg, tuple(zmp_shift_max_m)
        self._running_leg_mass = running_leg_mass_kg
        self._flywheel_inertia = tuple(float(i) for i in flywheel_inertia_kgm2)
        self._pendulum, self._feet_standing = pendulum, feet_standing
        self.gait: Gait | None = None
        # where a walking step's changed landing may go (known terrain; None: the step
        # limits only): :attr:`gait.generator.WalkingPatternGenerator.landing_run`
        self.landing_run = None
        self.standing_height_m = math.nan

    def reset(self, com_xy: np.ndarray, time_s: float, standing_height_m: float) -> None:
        """Standing, a walking generator on the feet as held, its pendulum at ``com_xy``."""
        self.standing_height_m = standing_height_m
        self.gait = self._walking_generator(com_xy, time_s)
        self._previous: list[tuple[Gait, int]] = []
        self._step_offset = 0  # the steps of the generators before the current one
        self._run_command: RunCommand | None = None  # walking toward this run

    @property
    def walking(self) -> WalkingPatternGenerator | None:
        """The walking generator, if the gait is walking (or standing from a walk)."""
        return self.gait if self.gait.kind == "walk" else None

    @property
    def step_offset(self) -> int:
        """The steps of the generators before the current one (a step's number over a run
        is its generator's index plus this)."""
        return self._step_offset

    # -- commands --------------------------------------------------------------------------

    def start_walking(self, command: MoveCommand, first_swing: str = "right", *,
                      com_error_m: np.ndarray | None = None,
                      com_vel_error_m_s: np.ndarray | None = None,
                      first_double_support_s: float | None = None) -> None:
        """Start walking from standing (the gait generator plans from the next tick); after
        a run, from where the run came to stand. The standing model pendulum's displacement
        (Eq. 3) is handed to the gait generator's pendulum: walking, the pendulum part of the
        split goes to the generator as M_virtual and the controller's own model pendulum no
        longer moves, so a displacement left in it would offset the CoM reference for the
        whole walk. ``com_error_m``, ``com_vel_error_m_s``: the measured CoM's offset from the
        reference (m, m/s; a push), handed over too, so that the gait plans from the robot as
        it is; ``first_double_support_s``: the first step's weight shift (s, default the
        gait's)."""
        if self.gait.kind == "run":
            if self.gait.running:
                raise RuntimeError("start_walking() while running: stop_walking() first, "
                                   "and walk once the run has come to stand")
            ref = self.gait.reference()
            self._replace(self._walking_generator(ref.com_m[:2], ref.time_s,
                                                  ref.com_vel_m_s[:2]))
        pendulum = self._pendulum
        shift, vel_shift = pendulum.x, pendulum.xdot
        if com_error_m is not None:
            shift = shift + com_error_m
        if com_vel_error_m_s is not None:
            vel_shift = vel_shift + com_vel_error_m_s
        self.gait.start(command, first_swing, com_shift_m=shift, com_vel_shift_m_s=vel_shift,
                        first_double_support_s=first_double_support_s)
        pendulum.reset()

    def start_running(self, command: RunCommand, first_support: str = "left") -> None:
        """Start running from standing: the running generator takes over from the walking
        one, from the feet where they stand and the pendulum where it is (the standing model
        pendulum's displacement included, as :meth:`start_walking` does). With
        ``command.walk_run_speed_m_s`` set the robot walks first, speeding up to that speed,
        and runs on from the next walking step's start (:meth:`hand_over`); a command below it
        walks and does not run."""
        if self.gait.moving:
            raise RuntimeError("start_running() needs the robot standing")
        if command.walk_run_speed_m_s > 0.0:
            command.validate(self.step_limits.max_length_m)
            self.start_walking(self._walk_toward(command),
                               "right" if first_support == "left" else "left")
            self._run_command = command
            return
        feet = self._feet_standing()
        before = self.gait.reference()  # its model's CoM (the walking one's is not its pendulum)
        pendulum = self._pendulum
        self._replace(RunningPatternGenerator(
            self._running_params(feet), self.dt, feet, before.com_m[:2] + pendulum.x,
            before.com_vel_m_s[:2] + pendulum.xdot, time_s=before.time_s,
            walk_target=self._walk_on_target, planner=self.planner))
        pendulum.reset()
        self.gait.start(command, first_support)

    def set_move_command(self, command: MoveCommand) -> None:
        """Change the walking command mid-walk."""
        if self.gait.kind == "run":
            raise RuntimeError("set_move_command() while running: use set_run_command()")
        self.gait.set_command(command)

    def set_run_command(self, command: RunCommand) -> None:
        """Change the running command mid-run (from the next step on); walking toward a run,
        the walk's speed follows it."""
        if self.gait.kind == "run":
            self.gait.set_command(command)
        elif self._run_command is not None:
            command.validate(self.step_limits.max_length_m)
            self._run_command = command
            self.gait.set_command(self._walk_toward(command))
        else:
            raise RuntimeError("set_run_command() while not running: use start_running()")

    def stop(self) -> None:
        """Slow to walking (or running) in place, then stand; a run with a walk-run speed
        slows to it and walks to the stand."""
        self._run_command = None
        self.gait.stop()

    def _walk_toward(self, command: RunCommand) -> MoveCommand:
        """The walking command of a run that starts and ends walking: the run's step time
        (its support plus flight) at the run's speed, at most its walk-run speed."""
        return MoveCommand(forward_speed_m_s=min(command.speed_m_s, command.walk_run_speed_m_s),
                           step_s=command.step_s,
                           double_support_s=command.walk_double_support_s)

    # -- the hand-over between walking and running -------------------------------------------

    def hand_over(self) -> None:
        """After the generator's tick: a walk toward a run whose planned speed has reached the
        walk-run speed runs on from the start of its new step (its double support: both feet
        down, the swing foot just landed); a run that has walked on
        (:attr:`RunningPatternGenerator.handover`) walks on at that speed, toward the run
        command's or to a stand."""
        if self.gait.kind == "run":
            self._walk_on_from_run()
        else:
            self._run_on_from_walk()

    def _walk_on_from_run(self) -> None:
        handover = self.gait.handover
        if handover is None:
            return
        walking = self._walking_generator(handover.com_m, handover.time_s, feet=handover.feet)
        command = MoveCommand(forward_speed_m_s=handover.command_speed_m_s,
                              step_s=handover.step_s, double_support_s=handover.double_support_s)
        walking.walk_on(command, handover.support, handover.com_vel_m_s, handover.zmp_m,
                        handover.speed_m_s)
        if handover.stopping:
            walking.stop()
        self._replace(walking)
        log.info("walking on from a run at t=%.3f s (%.2f m/s)", handover.time_s,
                 handover.speed_m_s)

    def _run_on_from_walk(self) -> None:
        run, gait = self._run_command, self.gait
        phase = gait.phase
        if (run is None or phase.kind != "walk" or gait.tick != phase.start_tick
                or run.speed_m_s < run.walk_run_speed_m_s
                or gait.planned_speed_m_s < run.walk_run_speed_m_s - 1e-9):
            return
        ref = gait.reference()
        feet = np.array(phase.feet, float)
        running = RunningPatternGenerator(self._running_params(feet), self.dt, feet,
                                          ref.com_m[:2], ref.com_vel_m_s[:2], time_s=ref.time_s,
                                          walk_target=self._walk_on_target, planner=self.planner)
        running.start_from_walk(run, phase.support, ref.zmp_m, gait.planned_speed_m_s,
                                phase.ds_s)
        self._replace(running)
        log.info("running on from walking at t=%.3f s (%.2f m/s)", ref.time_s,
                 gait.planned_speed_m_s)

    def _replace(self, gait: Gait) -> None:
        """Hand the gait to ``gait``; the one before keeps its records for the summary, and
        the step count goes on (the new generator's first step, its index 1, continues the
        old one's current index)."""
        self._previous.append((self.gait, self._step_offset))
        self._step_offset += self.gait.reference().step_index - 1
        self.gait, self._run_command = gait, None

    # -- records ---------------------------------------------------------------------------

    def records(self, name: str) -> list[dict]:
        """The records ``name`` (``"step_changes"``, ``"landing_changes"``) of every gait so
        far, their ``step_index`` counted on from the gaits before."""
        return [{**r, "step_index": r["step_index"] + offset}
                for gait, offset in (*self._previous, (self.gait, self._step_offset))
                for r in gait.records(name)]

    # -- the generators, on the robot's numbers -----------------------------------------------

    @property
    def step_limits(self) -> StepLimits:
        return self.walking_options.get("limits", StepLimits())

    def _sole_default(self, options: dict) -> dict:
        """Generator settings with the robot's ZMP shift bound unless the scenario sets one."""
        return {"zmp_shift_max_m": self._zmp_shift_max, **options}

    def _running_params(self, feet: np.ndarray) -> RunningParams:
        """The running generator's settings on ``feet`` (2, 3: x, y, yaw)."""
        return RunningParams(total_mass_kg=self.mass, foot_mass_kg=self._running_leg_mass,
                             foot_com_height_m=0.0, flywheel_inertia_kgm2=self._flywheel_inertia,
                             com_height_m=self.standing_height_m,
                             width_m=feet_width(feet), max_length_m=self.step_limits.max_length_m,
                             **self._sole_default(self.running_options))

    def _walking_generator(self, com_xy: np.ndarray, time_s: float,
                           com_vel_xy: np.ndarray | None = None,
                           feet: np.ndarray | None = None) -> WalkingPatternGenerator:
        """A walking pattern generator standing on ``feet`` (2, 3: x, y, yaw; default: the
        feet as they are held), its pendulum at ``com_xy`` (moving at ``com_vel_xy``, default
        at rest)."""
        feet = self._feet_standing() if feet is None else np.asarray(feet, float)
        foot_mass, foot_height = self._swing_leg
        params = PatternParams(total_mass_kg=self.mass, foot_mass_kg=foot_mass,
                               foot_com_height_m=foot_height, com_height_m=self.standing_height_m,
                               width_m=feet_width(feet), **self._sole_default(self.walking_options))
        gait = WalkingPatternGenerator(params, self.dt, feet, np.asarray(com_xy, float)[:2],
                                       time_s=time_s, planner=self.planner)
        if com_vel_xy is not None and np.any(com_vel_xy):
            gait.displace_pendulum(np.zeros(2), np.asarray(com_vel_xy, float)[:2])
        gait.landing_run = self.landing_run
        return gait

    def _walk_on_target(self, feet: np.ndarray, landed: int, command: MoveCommand
                        ) -> tuple[np.ndarray, float]:
        """The walking gait's start condition a run's walk-on step aims at (the walking
        generator's, on ``feet``)."""
        return self._walking_generator(np.zeros(2), 0.0, feet=feet).walk_on_target(
            feet, landed, command)
