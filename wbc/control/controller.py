# SPDX-License-Identifier: Apache-2.0
"""The balance controller: estimator, stabilizer and the per-tick whole-body QP (paper Fig. 2).

One tick: estimate the floating base from the IMU and the legs; take the gait generator's
reference; compute the rigid-body quantities in one Pinocchio pass; compute the stabilizing
moment M_stab from the pendulum's displacement error (Eq. 1, critical-damping gains of the
LIPM); predict how much of it the support polygon allows and route the rest (M_model_zmp,
Eq. 2) to the model's pendulum and to the flywheel (Sec. VI-C); correct the ground-reaction
target from the six-axis sensors (Sec. V); write the QP's tasks and constraints; solve; send
the recovered torques; advance the model pendulum (standing) or hand its moment to the gait
generator as the virtual moment (walking, Sec. VI-B).

This module never imports MuJoCo: it takes a :class:`Measurement` and returns a
:class:`Command`, and keeps a :class:`~wbc.control.report.TickReport` of the tick.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import fields

import numpy as np
import pinocchio as pin

from gait.generator import GaitReference, PatternParams, WalkingPatternGenerator
from gait.lipm import GRAVITY_M_S2, PdGains, critical_damping_gains, dcm, natural_frequency
from gait.phases import PHASES
from gait.planner import InlinePlanner, ProcessPlanner
from gait.running_generator import RunCommand, RunningParams, RunningPatternGenerator
from gait.step_plan import MoveCommand, StepLimits
from wbc.control.balance_params import BalanceParams
from wbc.control.dynamics import RobotDynamics
from wbc.control.estimator import KinematicInertialEstimator, tilt_of
from wbc.control.estimator_kernels import check_readings
from wbc.control.kernels import load_kernels
from wbc.control.measurement import Command, ForceTorque, Measurement
from wbc.control.qp import blocks
from wbc.control.qp.formulation import QpWeights, WholeBodyQp
from wbc.control.qp.solvers import QpProblem, make_solver
from wbc.control.report import TickReport
from wbc.control.robot_model import RobotModel
from wbc.control.split import SplitPlan, plan_split
from wbc.control.small_math import clamp, yaw_of, yaw_rotation
from wbc.control.step_out import dcm_beyond_polygon_m, polygon_edges, swing_foot_for
from wbc.control.stabilizer import WHEEL_FROM_LDOT, ModelPendulum
from wbc.errors import ConfigError

__all__ = ["BalanceController", "BalanceParams"]

log = logging.getLogger(__name__)

_GAIT_KEYS = {f.name for f in fields(PatternParams)} - {
    "total_mass_kg", "foot_mass_kg", "com_height_m", "width_m", "limits"}
_LIMIT_KEYS = {f.name for f in fields(StepLimits)}
_RUN_KEYS = {f.name for f in fields(RunningParams)} - {
    "total_mass_kg", "com_height_m", "width_m", "max_length_m"}
_PHASE_INDEX = {name: i for i, name in enumerate(PHASES)}


def _typed(value):
    """A scenario value as a generator setting: a bool as it is, a list as a tuple of floats,
    anything else as a float."""
    if isinstance(value, bool):
        return value
    return tuple(float(x) for x in value) if isinstance(value, (list, tuple)) else float(value)


def _pattern_options(options: dict) -> dict:
    """Walking pattern-generator settings from a scenario's ``gait`` table (robot facts
    excluded: the controller takes those from its model); raises :class:`ConfigError` naming
    an unknown key (the running generator's keys are known: :func:`_running_options`)."""
    unknown = sorted(set(options) - _GAIT_KEYS - _LIMIT_KEYS - _RUN_KEYS)
    if unknown:
        raise ConfigError(f"unknown gait generator settings {unknown}; valid: "
                          f"{sorted(_GAIT_KEYS | _LIMIT_KEYS | _RUN_KEYS)}")
    out = {k: _typed(v) for k, v in options.items() if k in _GAIT_KEYS}
    limits = {k: float(v) for k, v in options.items() if k in _LIMIT_KEYS}
    if limits:
        out["limits"] = StepLimits(**limits)
    return out


def _running_options(options: dict) -> dict:
    """Running pattern-generator settings from a scenario's ``gait`` table."""
    return {k: _typed(v) for k, v in options.items() if k in _RUN_KEYS}


def _feet_width(feet: np.ndarray) -> float:
    """The lateral distance (m) of two soles (2, 3: x, y, yaw), across their mean heading."""
    yaw = float(np.mean(feet[:, 2]))
    return abs(float((feet[0, :2] - feet[1, :2]) @ (-math.sin(yaw), math.cos(yaw))))


def _centre_of_pressure(sole_position: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """The centre of pressure (world x, y, m) on the ground of the feet's wrenches (nf, 6:
    force, moment at the sole centres ``sole_position``, world axes); NaN without a vertical
    force."""
    fz = wrench[:, 2]
    total = float(fz.sum())
    if total < 1e-6:
        return np.full(2, np.nan)
    # the moment about the ground point (x, y, 0) vanishes: tau + (p - c) x f = 0 in x and y
    p = sole_position
    mx = float(np.sum(wrench[:, 3] + p[:, 1] * fz - p[:, 2] * wrench[:, 1]))
    my = float(np.sum(wrench[:, 4] + p[:, 2] * wrench[:, 0] - p[:, 0] * fz))
    return np.array([-my / total, mx / total])


def _flat_pose(pose: pin.SE3) -> pin.SE3:
    """The pose on flat ground under ``pose``: same x, y and yaw, z = 0, no tilt."""
    return pin.SE3(yaw_rotation(yaw_of(pose.rotation)),
                   np.array([pose.translation[0], pose.translation[1], 0.0]))


class BalanceController:
    """Integrated balance control, standing and walking (see the module docstring).

    Args:
        robot: the controller's model.
        params: :class:`BalanceParams`.
        solver: QP solver name (``None``: ProxQP with a persistent workspace).
        control_period_s: tick period (s).
        weights: QP cost weights.
        gait_options: pattern-generator settings (a scenario's ``gait`` table).

    Attributes:
        report: the last tick's :class:`~wbc.control.report.TickReport`.
        qp: the whole-body QP, its tasks and constraints by name.
        last_problem: the last tick's QP (views of reused buffers: copy to keep).
        dynamics: the last tick's rigid-body quantities.
    """

    def __init__(self, robot: RobotModel, params: BalanceParams, solver: str | None,
                 control_period_s: float, weights: QpWeights | None = None,
                 gait_options: dict | None = None):
        self.robot, self.p = robot, params
        load_kernels()  # compiled or loaded now, not on the first tick
        self.gait_options = _pattern_options(gait_options or {})
        self.running_options = _running_options(gait_options or {})
        self.dt = control_period_s
        self.weights = weights or QpWeights()
        self.solver = make_solver(solver)
        # the gait's step searches and the solves it can ask for ahead: in a process of their
        # own, their answers taken a fixed number of ticks later (gait.planner)
        latency = round(params.planner_latency_s / control_period_s)
        self.planner = (ProcessPlanner(latency) if params.planner == "process"
                        else InlinePlanner(latency))
        self.estimator = KinematicInertialEstimator(
            robot, tilt_time_constant_s=params.tilt_time_constant_s,
            bush_stiffness_n_m=params.bush_vertical_stiffness_n_m if params.bush else None)
        model = robot.model
        self.data = model.createData()
        limits = robot.spec.joint_limits()
        order = [robot.spec.actuated_joints.index(j) for j in robot.joint_names]
        self.q_min = np.array(limits.position_min_rad)[order]
        self.q_max = np.array(limits.position_max_rad)[order]
        self.dq_max = np.array(limits.velocity_max_rad_s)[order]
        self.torque_max = np.array(limits.torque_max_nm)[order]
        self.dynamics = RobotDynamics(robot, np.asarray(model.damping)[6:])
        self.q_nominal = robot.nominal_configuration()
        self.mass = robot.mass_kg
        self.com_nominal = robot.com_world(self.q_nominal)
        self._swing_leg = robot.swing_leg_mass(self.q_nominal)  # the three-mass model's foot
        self.height = float(self.com_nominal[2])
        self.omega0 = natural_frequency(self.height)
        self.stab_gains = critical_damping_gains(self.mass, self.height, params.stab_omega_rad_s)
        self._gains_now = self.stab_gains
        self.pendulum = ModelPendulum(self.mass, self.height, self.omega0,
                                      critical_damping_gains(self.mass, self.height,
                                                             params.pend_omega_rad_s))
        self.wheel_inertia = self._upper_body_inertia()
        # the flywheel's axes (ZMP convention) from the world's x and y
        self._wheel_from_xy = WHEEL_FROM_LDOT[:, :2]
        self._wheel_axis_inertia = np.abs(self._wheel_from_xy) @ self.wheel_inertia
        # the model pendulum's horizontal force m x'' within friction: |M_pend| <= mu m g h
        self._pend_limit = np.full(2, params.mu * self.mass * GRAVITY_M_S2 * self.height)
        self._weight_n = self.mass * GRAVITY_M_S2
        # the split kernel's constant numbers (wbc.control.split.plan_split)
        self._split = SplitPlan()
        pend_gains = self.pendulum.gains
        self._split_gains = np.array([0.0, 0.0, pend_gains.k_x, pend_gains.k_v])
        self._split_bound = np.array([params.zmp_margin_m, params.cmpl_limit_m, self._weight_n,
                                      float(params.model_zmp),
                                      control_period_s / params.split_lowpass_s])
        self._wheel_params = np.array([*self.wheel_inertia, *self._wheel_axis_inertia,
                                       params.wheel_angle_max_rad, params.wheel_rate_max_rad_s,
                                       params.wheel_bound_horizon_s, params.wheel_moment_max_nm])
        self._corner_rows = self.dynamics.corner_rows
        # leg joints the feet and the base decide: hardly any pull to the standing posture
        # (the hip yaws keep theirs: it holds the pelvis's yaw, which nothing else does)
        free_legs = {j for foot in robot.spec.feet for j in foot.leg_joints
                     if j != foot.hip_yaw_joint}
        legs = np.array([j in free_legs for j in robot.joint_names])
        self.qp = WholeBodyQp(robot.nv, self.dynamics.sole_corners, params.mu, self.weights,
                              f_min_n=params.f_min_n, gamma_m=params.yaw_gamma_m,
                              leg_joints=legs)
        self.qp.constraints["torque"].update(self.torque_max)
        # the model pendulum's part within friction; none with ground reaction control only
        pend_bound = self._pend_limit if params.model_zmp else np.zeros(2)
        self.qp.constraints["pendulum"].update(-pend_bound, pend_bound)
        self._foot_acc = np.zeros(6 * len(robot.feet))
        self._target_pos = np.zeros((len(robot.feet), 3))
        self.last_problem: QpProblem | None = None
        self.report: TickReport | None = None
        self._reset_state()

    @classmethod
    def from_params(cls, robot: RobotModel, params: dict, solver: str | None,
                    control_period_s: float, gait_options: dict | None = None
                    ) -> BalanceController:
        return cls(robot, BalanceParams.from_dict(params), solver, control_period_s,
                   gait_options=gait_options)

    # -- walking commands ------------------------------------------------------------------

    def start_walking(self, command: MoveCommand, first_swing: str = "right", *,
                      com_error_m: np.ndarray | None = None,
                      com_vel_error_m_s: np.ndarray | None = None,
                      first_double_support_s: float | None = None) -> None:
        """Start walking from standing (the gait generator plans from the next tick); after
        a run, from where the run came to stand.

        The standing model pendulum's displacement (Eq. 3) is handed to the gait generator's
        pendulum: walking, the pendulum part of the split goes to the generator as M_virtual
        and the controller's own model pendulum no longer moves, so a displacement left in it
        would offset the CoM reference for the whole walk. ``com_error_m``,
        ``com_vel_error_m_s``: the measured CoM's offset from the reference (m, m/s; a push),
        handed over too, so that the gait plans from the robot as it is;
        ``first_double_support_s``: the first step's weight shift (s, default the gait's)."""
        if isinstance(self.gait, RunningPatternGenerator):
            if self.gait.running:
                raise RuntimeError("start_walking() while running: stop_walking() first, "
                                   "and walk once the run has come to stand")
            ref = self.gait.reference()
            self._replace_gait(self._walking_generator(ref.com_m[:2], ref.time_s,
                                                       ref.com_vel_m_s[:2]))
        shift, vel_shift = self.pendulum.x, self.pendulum.xdot
        if com_error_m is not None:
            shift = shift + com_error_m
        if com_vel_error_m_s is not None:
            vel_shift = vel_shift + com_vel_error_m_s
        self.gait.start(command, first_swing, com_shift_m=shift, com_vel_shift_m_s=vel_shift,
                        first_double_support_s=first_double_support_s)
        self.pendulum.reset()

    def start_running(self, command: RunCommand, first_support: str = "left") -> None:
        """Start running from standing: the running generator takes over from the walking
        one, from the feet where they stand and the pendulum where it is (the standing
        model pendulum's displacement included, as :meth:`start_walking` does).

        With ``command.walk_run_speed_m_s`` set the robot walks first, at 0.36 s steps or
        the command's, speeding up to that speed, and runs on from the next walking step's
        start (:meth:`_hand_over_gait`); a command below it walks and does not run. The
        first support foot is then the first swing's other one, as when walking."""
        standing = (not self.gait.running if isinstance(self.gait, RunningPatternGenerator)
                    else self.gait.phase.kind == "stand")
        if not standing:
            raise RuntimeError("start_running() needs the robot standing")
        if command.walk_run_speed_m_s > 0.0:
            command.validate(self._step_limits().max_length_m)
            self.start_walking(self._walk_toward(command),
                               "right" if first_support == "left" else "left")
            self._run_command = command
            return
        feet = self._feet_standing()
        params = self._running_params(feet)
        before = self.gait.reference()  # its model's CoM (the walking one's is not its pendulum)
        self._replace_gait(RunningPatternGenerator(
            params, self.dt, feet, before.com_m[:2] + self.pendulum.x,
            before.com_vel_m_s[:2] + self.pendulum.xdot, time_s=before.time_s,
            walk_target=self._walk_on_target, planner=self.planner))
        self.pendulum.reset()
        self.gait.start(command, first_support)

    def set_move_command(self, command: MoveCommand) -> None:
        """Change the walking command mid-walk."""
        if isinstance(self.gait, RunningPatternGenerator):
            raise RuntimeError("set_move_command() while running: use set_run_command()")
        self.gait.set_command(command)

    def set_run_command(self, command: RunCommand) -> None:
        """Change the running command mid-run (from the next step on); walking toward a run
        (:meth:`start_running` with a walk-run speed), the walk's speed follows it."""
        if isinstance(self.gait, RunningPatternGenerator):
            self.gait.set_command(command)
        elif self._run_command is not None:
            command.validate(self._step_limits().max_length_m)
            self._run_command = command
            self.gait.set_command(self._walk_toward(command))
        else:
            raise RuntimeError("set_run_command() while not running: use start_running()")

    def _walk_toward(self, command: RunCommand) -> MoveCommand:
        """The walking command of a run that starts and ends walking: the run's step time
        (its support plus flight) at the run's speed, at most its walk-run speed."""
        return MoveCommand(forward_speed_m_s=min(command.speed_m_s, command.walk_run_speed_m_s),
                           step_s=command.step_s,
                           double_support_s=command.walk_double_support_s)

    def _hand_over_gait(self) -> None:
        """Between walking and running, driven by the speed command (after the generator's
        tick): a walk toward a run whose planned speed has reached the walk-run speed runs on
        from the start of its new step (its double support: both feet down, the swing foot
        just landed); a run that has walked on (:attr:`RunningPatternGenerator.handover`)
        walks on at that speed, toward the run command's or to a stand."""
        gait = self.gait
        if isinstance(gait, RunningPatternGenerator):
            handover = gait.handover
            if handover is None:
                return
            walking = self._walking_generator(handover.com_m, handover.time_s,
                                              feet=handover.feet)
            command = MoveCommand(forward_speed_m_s=handover.command_speed_m_s,
                                  step_s=handover.step_s,
                                  double_support_s=handover.double_support_s)
            walking.walk_on(command, handover.support, handover.com_vel_m_s, handover.zmp_m,
                            handover.speed_m_s)
            if handover.stopping:
                walking.stop()
            self._replace_gait(walking)
            log.info("walking on from a run at t=%.3f s (%.2f m/s)", handover.time_s,
                     handover.speed_m_s)
            return
        run = self._run_command
        phase = gait.phase
        if (run is None or phase.kind != "walk" or gait.tick != phase.start_tick
                or run.speed_m_s < run.walk_run_speed_m_s
                or gait.planned_speed_m_s < run.walk_run_speed_m_s - 1e-9):
            return
        ref = gait.reference()
        feet = np.array(phase.feet, float)
        params = self._running_params(feet)
        running = RunningPatternGenerator(params, self.dt, feet, ref.com_m[:2],
                                          ref.com_vel_m_s[:2], time_s=ref.time_s,
                                          walk_target=self._walk_on_target, planner=self.planner)
        running.start_from_walk(run, phase.support, ref.zmp_m, gait.planned_speed_m_s,
                                phase.ds_s)
        self._replace_gait(running)
        log.info("running on from walking at t=%.3f s (%.2f m/s)", ref.time_s,
                 gait.planned_speed_m_s)

    def _replace_gait(self, gait) -> None:
        """Hand the gait to ``gait``; the one before keeps its records for the summary, and
        the step count goes on (the new generator's first step, its index 1, continues the
        old one's current index)."""
        self._previous_gaits.append((self.gait, self._step_offset))
        self._step_offset += self.gait.reference().step_index - 1
        self.gait, self._run_command = gait, None

    def _gait_records(self, name: str) -> list[dict]:
        """The records ``name`` of every gait so far, their ``step_index`` counted as the
        report's ``gait_step`` (on from the gaits before)."""
        return [{**r, "step_index": r["step_index"] + offset}
                for gait, offset in (*self._previous_gaits, (self.gait, self._step_offset))
                for r in getattr(gait, name, ())]

    @property
    def step_changes(self) -> list[dict]:
        """The walking generators' step changes (Sec. VI-A/B), of every walk so far."""
        return self._gait_records("step_changes")

    @property
    def landing_changes(self) -> list[dict]:
        """The running generators' moved landing points, of every run so far."""
        return self._gait_records("landing_changes")

    def _walk_on_target(self, feet: np.ndarray, landed: int, command: MoveCommand
                        ) -> tuple[np.ndarray, float]:
        """The walking gait's start condition a run's walk-on step aims at (the walking
        generator's, on ``feet``)."""
        return self._walking_generator(np.zeros(2), 0.0, feet=feet).walk_on_target(
            feet, landed, command)

    def _sole_default(self, options: dict) -> dict:
        """Generator settings with the robot's ZMP shift bound unless the scenario sets one."""
        return {"zmp_shift_max_m": tuple(self.robot.spec.zmp_shift_max_m), **options}

    def _running_params(self, feet: np.ndarray) -> RunningParams:
        """The running generator's settings on ``feet`` (2, 3: x, y, yaw)."""
        return RunningParams(total_mass_kg=self.mass, com_height_m=self._standing_height,
                             width_m=_feet_width(feet),
                             max_length_m=self._step_limits().max_length_m,
                             **self._sole_default(self.running_options))

    def _feet_standing(self) -> np.ndarray:
        """(2, 3) the feet where they are held, as (x, y, yaw)."""
        return np.array([[t.translation[0], t.translation[1], yaw_of(t.rotation)]
                         for t in self.foot_targets])

    def _step_limits(self) -> StepLimits:
        return self.gait_options.get("limits", StepLimits())

    def _walking_generator(self, com_xy: np.ndarray, time_s: float,
                           com_vel_xy: np.ndarray | None = None,
                           feet: np.ndarray | None = None) -> WalkingPatternGenerator:
        """A walking pattern generator standing on ``feet`` (2, 3: x, y, yaw; default: the
        feet as they are held), its pendulum at ``com_xy`` (moving at ``com_vel_xy``, default
        at rest)."""
        feet = self._feet_standing() if feet is None else np.asarray(feet, float)
        foot_mass, foot_height = self._swing_leg
        params = PatternParams(total_mass_kg=self.mass, foot_mass_kg=foot_mass,
                               foot_com_height_m=foot_height, com_height_m=self._standing_height,
                               width_m=_feet_width(feet), **self._sole_default(self.gait_options))
        gait = WalkingPatternGenerator(params, self.dt, feet, np.asarray(com_xy, float)[:2],
                                       time_s=time_s, planner=self.planner)
        if com_vel_xy is not None and np.any(com_vel_xy):
            gait.displace_pendulum(np.zeros(2), np.asarray(com_vel_xy, float)[:2])
        return gait

    def stop_walking(self) -> None:
        """Slow to walking (or running) in place, then stand with the feet side by side; a
        run with a walk-run speed slows to it and walks to the stand."""
        self._run_command = None
        self.gait.stop()

    # -- set-up ----------------------------------------------------------------------------

    def _upper_body_inertia(self) -> np.ndarray:
        """Inertia (kg m^2) of the upper body (waist subtree) about the waist, x and y."""
        model, data = self.robot.model, self.data
        pin.crba(model, data, self.q_nominal, pin.Convention.WORLD)
        joint = self.robot.waist_joint
        ycrb = data.oYcrb[joint]
        arm = ycrb.lever - data.oMi[joint].translation
        inertia = ycrb.inertia + ycrb.mass * (arm @ arm * np.eye(3) - np.outer(arm, arm))
        return np.array([inertia[0, 0], inertia[1, 1]])

    def _reset_state(self) -> None:
        self.pendulum.reset()
        self._lowpass = np.zeros(2)
        self._cmpl_feedback = np.zeros(2)
        self._m_cmpl_cmd = np.zeros(2)
        self._good_tau = None
        self._failed_streak = 0
        self.qp_failures = 0
        self.sensor_faults = 0
        self._last_meas: Measurement | None = None
        self._gyro_rejected = 0  # gyro readings rejected in a row as spikes
        self._foot_force_des = np.zeros((2, 3))
        self._foot_moment_des = np.zeros((2, 2))
        self._run_command: RunCommand | None = None  # walking toward this run
        self._stand_edges: np.ndarray | None = None  # the standing polygon, for the step-out
        self._stepping_out = False  # stepping out of a stand now (its steps: step_outs[-1])
        self._feet_weighted_for: np.ndarray | None = None  # the contacts the feet task weighs
        # the upper body's pitch return (wheel_pitch_*, else the common wheel_kp / wheel_kd)
        self._wheel_pitch_gains = (
            self.p.wheel_kp if self.p.wheel_pitch_kp is None else self.p.wheel_pitch_kp,
            self.p.wheel_kd if self.p.wheel_pitch_kd is None else self.p.wheel_pitch_kd)
        self.step_outs: list[dict] = []
        self.pushes_absorbed: list[dict] = []  # walking pushes handed to the gait at once
        # the step at once's error on the last walking tick (NaN: none, no rise to judge)
        self._last_dcm_error_m = math.nan
        self._glitch_ticks = 0  # ticks the step at once still waits after a jump of it

    def reset(self, measurement: Measurement) -> None:
        self._reset_state()
        self._last_meas = measurement
        est = self.estimator.reset(measurement, self.q_nominal)
        pin.framesForwardKinematics(self.robot.model, self.data, est.q)
        self.com_ref = self.robot.com_world(est.q)
        self.zmp_des = self.com_ref[:2].copy()
        self.foot_targets = [self.data.oMf[f.sole_center].copy() for f in self.robot.feet]
        if self.p.bush:  # the estimate has the loaded feet lower: targets are the unloaded pose
            for target, ft in zip(self.foot_targets, (measurement.ft_left, measurement.ft_right)):
                target.translation = target.translation + np.array(
                    [0.0, 0.0, max(ft.force_n[2], 0.0) / self.p.bush_vertical_stiffness_n_m])
        self._standing_height = float(self.com_ref[2])
        self.gait = self._walking_generator(self.com_ref[:2], measurement.time_s)
        self._previous_gaits: list = []
        self._step_offset = 0  # the steps of the generators before the current one
        self._contact_plan = np.ones(len(self.robot.feet), bool)
        self._early_touchdown = np.zeros(len(self.robot.feet), bool)
        self._late_s = np.full(len(self.robot.feet), np.nan)  # how long late, NaN: not late
        self._corner_active = np.ones(self._corner_rows[-1].stop, bool)

    # -- tick ------------------------------------------------------------------------------

    def _sanitize(self, m: Measurement) -> Measurement:
        """``m``, or a copy of it with each non-finite reading replaced by the previous one
        (zero before there is one) and a non-finite time by the previous one plus the control
        period, and a gyro spike by the last good rate (:class:`BalanceParams`
        ``gyro_jump_max_rad_s``); the fault is logged and counted."""
        arrays = (m.joint_pos_rad, m.joint_vel_rad_s, m.gyro_rad_s, m.accel_m_s2,
                  m.ft_left.force_n, m.ft_left.torque_nm, m.ft_right.force_n, m.ft_right.torque_nm)
        prev = self._last_meas
        # one check for all of them (a sum is finite only if every term is)
        finite, jump = check_readings(*arrays, m.gyro_rad_s if prev is None else prev.gyro_rad_s,
                                      prev is not None)
        if finite and math.isfinite(m.time_s):
            m = self._without_gyro_spike(m, jump)
            self._last_meas = m
            return m
        self.sensor_faults += 1
        log.warning("non-finite sensor reading at t=%s s: using the previous one", m.time_s)
        olds = (() if prev is None else
                (prev.joint_pos_rad, prev.joint_vel_rad_s, prev.gyro_rad_s, prev.accel_m_s2,
                 prev.ft_left.force_n, prev.ft_left.torque_nm, prev.ft_right.force_n,
                 prev.ft_right.torque_nm))
        fixed = [np.where(np.isfinite(new), new, old if prev is not None else 0.0)
                 for new, old in zip(arrays, olds or [0.0] * len(arrays))]
        time_s = m.time_s if math.isfinite(m.time_s) else (
            prev.time_s + self.dt if prev is not None else 0.0)
        clean = Measurement(time_s, *fixed[:4], ForceTorque(fixed[4], fixed[5]),
                            ForceTorque(fixed[6], fixed[7]))
        self._last_meas = clean
        return clean

    def _without_gyro_spike(self, m: Measurement, jump: float) -> Measurement:
        """``m``, or with the last good gyro rate where its rate jumped by ``jump`` (rad/s)
        beyond ``gyro_jump_max_rad_s`` in one tick."""
        prev = self._last_meas
        if prev is None:
            return m
        if (jump <= self.p.gyro_jump_max_rad_s
                or self._gyro_rejected >= self.p.gyro_reject_max_ticks):
            self._gyro_rejected = 0
            return m
        self._gyro_rejected += 1
        self.sensor_faults += 1
        if self._gyro_rejected == 1:
            log.warning("gyro spike at t=%.3f s (%.2f rad/s in one tick): using the last "
                        "good rate", m.time_s, jump)
        return Measurement(m.time_s, m.joint_pos_rad, m.joint_vel_rad_s, prev.gyro_rad_s,
                           m.accel_m_s2, m.ft_left, m.ft_right)

    def compute(self, measurement: Measurement) -> Command:
        """One tick: the joint torques (Nm) for ``measurement``; :attr:`report` describes it."""
        t0 = time.perf_counter()
        meas = self._sanitize(measurement)
        est = self.estimator.update(meas)
        q, v = est.q, est.v
        t1 = time.perf_counter()
        ref = self.gait.reference()
        t2 = time.perf_counter()
        self.dynamics.update(q, v)
        split = self._write_qp(q, v, meas, ref)
        t3 = time.perf_counter()
        problem = self.last_problem = self.qp.problem()
        t4 = time.perf_counter()
        result = self.solver.solve(problem)
        t5 = time.perf_counter()
        dyn = self.dynamics
        failed = not result.ok
        if not failed:
            solution = self.qp.expand(result.x)
            tau = solution.tau
            if not math.isfinite(float(tau.sum())):
                failed, result.status = True, "non-finite torques"
        m_virtual = None
        if failed:
            self.qp_failures += 1
            self._failed_streak += 1
            if self._failed_streak == 1:
                log.warning("QP failed at t=%.3f s (%s): sending the fallback torques",
                            meas.time_s, result.status)
            tau = self._fallback(meas)
            m_cmpl, m_pend, m_wheel = np.full(2, np.nan), np.full(2, np.nan), np.full(2, np.nan)
            cop_cmd = np.full(2, np.nan)
            active = dict.fromkeys(self.qp.limit_names, False)
        else:
            if self._failed_streak:
                log.warning("QP solved again at t=%.3f s after %d failed ticks", meas.time_s,
                            self._failed_streak)
            self._failed_streak = 0
            tau = clamp(tau, -self.torque_max, self.torque_max)
            self._good_tau = tau
            m_cmpl, m_pend = solution.m_cmpl.copy(), solution.m_pend.copy()
            m_wheel = solution.m_wheel.copy()
            cop_cmd = _centre_of_pressure(dyn.foot_position, solution.wrench)
            if self.p.model_zmp and ref.phase == "stand":
                self.pendulum.step(m_pend, self.dt)
            elif self.p.model_zmp:
                # walking: the pendulum part enters the gait generator as the virtual external
                # moment (Sec. VI-B); its boundary condition and step changes bring it back
                m_virtual = m_pend
            self._m_cmpl_cmd = m_cmpl
            if self.p.bush and self.p.bush_compensation:  # only the bush compensation needs it
                self._foot_force_des[:] = solution.wrench[:, :3]
                self._foot_moment_des[:] = solution.wrench[:, 3:5]
            active = self.qp.active_limits()
        t6 = time.perf_counter()
        gait_step = ref.step_index + self._step_offset  # before a handover moves the offset
        self.gait.step(m_virtual)
        self._hand_over_gait()
        if not self._step_out(meas, split):  # a step-out hands the push over itself
            self._step_at_once(meas, split)
        t7 = time.perf_counter()
        m_stab = split["m_stab"]
        self.report = TickReport(
            m_stab=m_stab, m_cmpl=m_cmpl, m_pend=m_pend, m_wheel=m_wheel,
            m_model_zmp=m_stab - m_cmpl, m_model_zmp_predicted=split["predicted"],
            m_pend_stab=split["m_pend_stab"], m_act=split["m_act"],
            cmpl_feedback=self._cmpl_feedback, cmpl_lower=split["cmpl_lower"],
            cmpl_upper=split["cmpl_upper"], support_box=split["support_box"], cop_cmd=cop_cmd,
            x_err=split["x_err"], xdot_err=split["xdot_err"],
            x_pend=self.pendulum.x.copy(), xdot_pend=self.pendulum.xdot.copy(), zmp_des=self.zmp_des,
            zmp_meas=split["zmp_meas"], upper_body_tilt_rad=split["tilt"], est_q=q, est_v=v,
            qp_failed=failed, qp_iterations=result.info.get("iter", math.nan) if result.ok
            else math.nan, sensor_faults=self.sensor_faults, com_ref=self.com_ref,
            gait_com=ref.com_m, gait_dcm=ref.dcm_m, gait_dcm_target=self.gait.dcm_target.copy(),
            gait_phase=_PHASE_INDEX[ref.phase], gait_step=gait_step,
            stab_k_x=self._gains_now.k_x, stab_k_v=self._gains_now.k_v,
            contact_plan=ref.contact, landing_plan=ref.landing_m, feet_ref=ref.feet_pos_m,
            active=active, time_estimate_s=t1 - t0, time_gait_s=(t2 - t1) + (t7 - t6),
            time_model_s=t3 - t2, time_build_s=t4 - t3, time_solve_s=t5 - t4,
            time_recover_s=t6 - t5, time_tick_s=time.perf_counter() - t0)
        return Command(torque_nm=tau.copy())

    # -- stepping out of a stand -----------------------------------------------------------

    def _step_out(self, meas: Measurement, split: dict[str, np.ndarray]) -> bool:
        """Standing, step when the measured divergent component is beyond the feet
        (:mod:`wbc.control.step_out`): the walking generator starts in place from the robot's
        measured CoM state (the push handed to its pendulum, so that the step search sees it
        at once and moves the first landing, Sec. VI-A/B), its first double support cut to
        ``step_out_double_support_s``; the step after the one that catches the push puts the
        feet side by side again, and the robot stands. Returns whether it started walking on
        this tick (the measured CoM's offset then went to the gait generator already)."""
        gait = self.gait
        if not isinstance(gait, WalkingPatternGenerator):
            return False
        phase, dyn = gait.phase, self.dynamics
        if self._stepping_out:
            steps = self.step_outs[-1]["steps"]  # the step-out's steps so far (gait indices)
            if phase.kind == "walk" and phase.index > steps[-1]:
                # a step has landed: stop (this step puts the feet side by side) once the
                # divergent component is within the feet, else step on
                beyond = dcm_beyond_polygon_m(dcm(dyn.com[:2], dyn.com_vel[:2], self.omega0),
                                              polygon_edges(dyn.corner_points[:, :2]))
                steps.append(phase.index)
                if beyond <= self.p.step_out_margin_m or len(steps) > 4:
                    gait.stop()
                    self._stepping_out = False
            return False
        if not (self.p.step_out and phase.kind == "stand" and gait.command is None
                and self._contact_plan.all()):
            self._stand_edges = None
            return False
        if self._stand_edges is None:  # the feet stand still: their polygon once per stand
            self._stand_edges = polygon_edges(dyn.corner_points[:, :2])
        q = dcm(dyn.com[:2], dyn.com_vel[:2], self.omega0)
        beyond = dcm_beyond_polygon_m(q, self._stand_edges)
        if beyond <= self.p.step_out_margin_m:
            return False
        fz = np.array([meas.ft_left.force_n[2], meas.ft_right.force_n[2]])
        swing = ("left", "right")[swing_foot_for(q, self._feet_standing(), fz)]
        self.start_walking(MoveCommand(), swing, com_error_m=split["x_err"],
                           com_vel_error_m_s=split["xdot_err"],
                           first_double_support_s=self.p.step_out_double_support_s)
        self._stepping_out = True
        self._stand_edges = None
        self.step_outs.append({"time_s": meas.time_s, "foot": swing, "dcm_beyond_m": beyond,
                               "steps": [gait.phase.index]})
        log.info("stepping out at t=%.3f s: the divergent component %.0f mm beyond the feet, "
                 "%s foot", meas.time_s, 1000 * beyond, swing)
        return True

    def _step_at_once(self, meas: Measurement, split: dict[str, np.ndarray]) -> None:
        """Walking, a push that moved the measured divergent component more than
        ``step_at_once_dcm_error_m`` off the model's goes into the model at once
        (:meth:`WalkingPatternGenerator.absorb_push`): the step search answers it on this
        tick instead of after the virtual moment has moved the model's pendulum. An error
        that rose by more than ``step_at_once_max_rise_m`` in one tick is taken for a glitch
        of the estimate until it has lasted ``step_at_once_glitch_ticks`` ticks."""
        gait = self.gait
        # a step change's (and so model ZMP control's): the ablation's variants without them
        # learn of a push as before
        if not (self.p.step_at_once and self.p.model_zmp
                and isinstance(gait, WalkingPatternGenerator) and gait.p.step_changes
                and gait.phase.kind == "walk"):
            self._last_dcm_error_m, self._glitch_ticks = math.nan, 0
            return
        p = self.p
        error = dcm(split["x_err"], split["xdot_err"], self.omega0)
        size, last = math.hypot(error[0], error[1]), self._last_dcm_error_m
        self._last_dcm_error_m = size
        if size - last > p.step_at_once_max_rise_m:
            self._glitch_ticks = p.step_at_once_glitch_ticks
        elif self._glitch_ticks:
            self._glitch_ticks -= 1
        if size <= p.step_at_once_dcm_error_m or self._glitch_ticks:
            return
        self._last_dcm_error_m = 0.0  # handed over: the model is where the robot is
        gait.absorb_push(split["x_err"], split["xdot_err"])
        self.pushes_absorbed.append({"time_s": meas.time_s, "dcm_error_m": error.tolist()})
        log.info("push handed to the gait at t=%.3f s: divergent component %.0f mm off",
                 meas.time_s, 1000 * size)

    # -- pieces ----------------------------------------------------------------------------

    def _fallback(self, meas: Measurement) -> np.ndarray:
        """Last good torques for a few ticks, then a damped hold of the nominal posture."""
        p = self.p
        if self._good_tau is not None and self._failed_streak <= p.fallback_hold_ticks:
            return self._good_tau.copy()
        q_err = self.q_nominal[7:] - meas.joint_pos_rad
        tau = p.fallback_kp_nm_rad * q_err - p.fallback_kd_nms_rad * meas.joint_vel_rad_s
        return clamp(np.nan_to_num(tau), -self.torque_max, self.torque_max)

    def _measured_moment(self, meas: Measurement) -> tuple[np.ndarray, np.ndarray]:
        """Ground-reaction moment about the desired ZMP (ZMP convention) and the measured
        ZMP, from the two six-axis sensors (Sec. V). Plain floats: 3-vectors cost numpy more
        than the arithmetic."""
        zx, zy = float(self.zmp_des[0]), float(self.zmp_des[1])
        mx = my = fz_total = 0.0
        for pose, ft in zip(self.dynamics.ft_sensor_pose, (meas.ft_left, meas.ft_right)):
            rot = pose.rotation
            fx, fy, fz = (rot @ ft.force_n).tolist()
            tx, ty, _ = (rot @ ft.torque_nm).tolist()
            px, py, pz = pose.translation.tolist()
            rx, ry = px - zx, py - zy  # the sensor relative to the desired ZMP (z = 0)
            mx += tx + ry * fz - pz * fy
            my += ty + pz * fx - rx * fz
            fz_total += fz
        m_act = np.array([-my, mx])
        zmp = self.zmp_des + (m_act / fz_total if fz_total > 1.0 else 0.0)
        return m_act, zmp

    def _write_qp(self, q: np.ndarray, v: np.ndarray, meas: Measurement, ref: GaitReference
                  ) -> dict[str, np.ndarray]:
        """The tick's references, written into the QP's tasks and constraints; returns the
        split's quantities for the report."""
        p, dyn, qp = self.p, self.dynamics, self.qp
        contact = self._update_contacts(ref, meas)
        self._write_feet(ref, contact)
        tilt, ub_rate, ub_acc_des = self._write_upper_body(ref)
        split = self._write_split(ref, tilt, ub_rate, ub_acc_des, meas)
        tasks = qp.tasks
        qp.set_state(dyn.mass_matrix, dyn.bias, dyn.foot_jacobian, contact, dyn.foot_rotation,
                     dyn.foot_position, self.zmp_des, self._cmpl_feedback)
        ag, drift = dyn.centroidal_map, dyn.centroidal_drift
        com_z_acc = (ref.com_acc_m_s2[2] + p.com_height_kp * (self.com_ref[2] - dyn.com[2])
                     + p.com_height_kd * (ref.com_vel_m_s[2] - dyn.com_vel[2]))
        tasks["com_height"].update(ag[2:3], drift[2:3], self.mass * com_z_acc)
        tasks["yaw_momentum"].update(ag[5:6], drift[5:6], -2.0 * (ag[5] @ v))
        lower, upper = blocks.acceleration_bounds_from_joint_limits(
            q[7:], v[6:], self.q_min, self.q_max, self.dq_max, p.joint_acc_max_rad_s2,
            p.joint_limit_horizon_s)
        qp.constraints["joint"].update(lower, upper)
        tasks["posture"].update(p.posture_kp * (self.q_nominal[7:] - q[7:]) - p.posture_kd * v[6:])
        return split

    def _update_contacts(self, ref: GaitReference, meas: Measurement) -> np.ndarray:
        """Which feet support: the plan, or the touchdown the six-axis sensors show when it
        comes early or late; a foot that touches down is held where it landed."""
        p = self.p
        fz = (meas.ft_left.force_n[2], meas.ft_right.force_n[2])
        for k, rows in enumerate(self._corner_rows):
            if ref.contact[k]:
                self._early_touchdown[k] = False
            elif not self._early_touchdown[k]:
                self._early_touchdown[k] = self._landed_early(k, ref, fz[k])
            contact = ref.contact[k] or self._early_touchdown[k]
            if contact and not self._contact_plan[k]:
                # the plan puts the foot down: late if its sensor does not feel the ground
                # yet, and then it keeps swinging down until it does, for a while at most
                unloaded = fz[k] <= p.touchdown_force_n
                if math.isnan(self._late_s[k]):
                    self._late_s[k] = 0.0 if unloaded and p.late_touchdown_max_s > 0 else np.nan
                else:
                    self._late_s[k] += self.dt
                    if not unloaded or self._late_s[k] >= p.late_touchdown_max_s:
                        self._late_s[k] = np.nan
                contact = math.isnan(self._late_s[k])
            elif not contact:
                self._late_s[k] = np.nan
            if contact and not self._contact_plan[k]:  # touchdown: hold where it landed
                self.foot_targets[k] = _flat_pose(self.dynamics.foot_pose[k])
                landed = getattr(self.gait, "foot_landed", None)
                if landed is not None:  # the running plan goes on from where it landed
                    landed(k, self.foot_targets[k].translation[:2])
            self._contact_plan[k] = contact
            self._corner_active[rows] = contact
        return self._contact_plan

    def _write_feet(self, ref: GaitReference, contact: np.ndarray) -> None:
        """The feet task: a PD on each sole's pose, stance feet to their targets, a swing foot
        along the gait's trajectory with its velocity and acceleration as feed-forward (its
        rows weighed ``QpWeights.swing``, a supporting foot's ``contact``); while the gait
        stands on rigid ground, the feet's velocity damped only.

        Standing, a pull to the targets asks every tick for an acceleration the ground never
        lets happen (a foot is off its touchdown pose by a fraction of a millimetre as the
        contact settles, or after it slid), which the QP pays for elsewhere: the upper body
        stood 0.26 deg tilted after a step-out with it, 0.008 deg without. Walking keeps it:
        without it the largest push recovered in place from behind fell from 312 to 278 N
        (measured before a swinging foot weighed less)."""
        p, dyn = self.p, self.dynamics
        acc = self._foot_acc.reshape(-1, 6)  # a view: (foot, [linear; angular])
        np.multiply(dyn.foot_velocity.reshape(-1, 6), -p.foot_kd, out=acc)
        target_pos = self._target_pos
        hold_pose = (p.bush and p.bush_compensation) or ref.phase != "stand"
        for k in range(acc.shape[0]):
            if contact[k] and not hold_pose:
                target_pos[k] = dyn.foot_position[k]
                continue
            if contact[k]:
                target = self._foot_target(k)
                target_pos[k], target_rot = target.translation, target.rotation
            elif not math.isnan(self._late_s[k]):  # late: on down below the planned landing
                target_pos[k] = ref.feet_pos_m[k] - (0.0, 0.0, p.late_touchdown_depth_m)
                target_rot = yaw_rotation(ref.feet_yaw_rad[k])
            else:  # swing: the gait's trajectory, its velocity and acceleration feed-forward
                target_pos[k], target_rot = ref.feet_pos_m[k], yaw_rotation(ref.feet_yaw_rad[k])
                acc[k, :3] += ref.feet_acc_m_s2[k] + p.foot_kd * ref.feet_vel_m_s[k]
                acc[k, 5] += ref.feet_yaw_acc_rad_s2[k] + p.foot_kd * ref.feet_yaw_rate_rad_s[k]
            acc[k, 3:] -= p.foot_kp * pin.log3(dyn.foot_pose[k].rotation @ target_rot.T)
        acc[:, :3] -= p.foot_kp * (dyn.foot_position - target_pos)
        feet = self.qp.tasks["feet"]
        feet.update(dyn.foot_jacobian, dyn.foot_drift, self._foot_acc)
        if not np.array_equal(contact, self._feet_weighted_for):  # only when a foot lands or lifts
            feet.set_weight(np.repeat(np.where(contact, self.weights.contact,
                                               self.weights.swing), 6))
            self._feet_weighted_for = np.array(contact, bool)

    def _write_upper_body(self, ref: GaitReference
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The upper body's orientation task (upright, the gait's yaw); returns its tilt
        (rad, :func:`tilt_of`), angular velocity (rad/s, world) and the task's angular
        acceleration (rad/s^2, world), which the flywheel's return to upright follows."""
        p, dyn = self.p, self.dynamics
        rot, rate = dyn.upper_body_rotation, dyn.upper_body_rate
        tilt = tilt_of(rot)
        yaw_err = math.remainder(yaw_of(rot) - ref.body_yaw_rad, math.tau)
        kp_pitch, kd_pitch = self._wheel_pitch_gains
        acc = np.array([-p.wheel_kp * tilt[0] - p.wheel_kd * rate[0],
                        -kp_pitch * tilt[1] - kd_pitch * rate[1],
                        -p.wheel_kp * yaw_err - p.wheel_kd * (rate[2] - ref.body_yaw_rate_rad_s)])
        self.qp.tasks["upper_body"].update(dyn.upper_body_jacobian, dyn.upper_body_drift, acc)
        return tilt, rate, acc

    def _write_split(self, ref: GaitReference, tilt: np.ndarray, ub_rate: np.ndarray,
                     ub_acc_des: np.ndarray, meas: Measurement) -> dict[str, np.ndarray]:
        """Eq. 1, the polygon's bound (Sec. IV), the split references (Sec. VI-C) and the
        ground-reaction feedback (Sec. V), written into the split's tasks and constraints."""
        p, dyn, qp = self.p, self.dynamics, self.qp
        # Eq. 1 on the pendulum's displacement error from the gait's CoM, which moves with
        # the model pendulum
        self.zmp_des = ref.zmp_m
        self.com_ref = ref.com_m.copy()
        self.com_ref[:2] += self.pendulum.x
        com_vel_ref = ref.com_vel_m_s.copy()
        com_vel_ref[:2] += self.pendulum.xdot
        gains = self.stab_gains
        schedule = getattr(self.gait, "stabilizing_gains", None)
        if schedule is not None:  # running: Eq. 27 / 28 from the gait's vertical motion
            scheduled = schedule(p.gains, p.stab_omega_rad_s)
            if scheduled is not None:
                gains = PdGains(*scheduled)
        self._gains_now = gains
        # the model pendulum's horizontal force stays within friction of the planned vertical
        # force: running, it shrinks with it and is zero in flight
        force_ratio = getattr(self.gait, "vertical_force_ratio", None)
        pend_limit = self._pend_limit
        if force_ratio is not None and p.model_zmp:
            pend_limit = self._pend_limit * max(force_ratio(), 0.0)
            qp.constraints["pendulum"].update(-pend_limit, pend_limit)
        self._split_gains[:2] = gains.k_x, gains.k_v
        plan = self._split
        plan_split(dyn.com, dyn.com_vel, self.com_ref, com_vel_ref, self.pendulum.x,
                   self.pendulum.xdot, self._split_gains, dyn.corner_points,
                   self._corner_active, self.zmp_des, self._split_bound, tilt, ub_rate,
                   ub_acc_des, self._wheel_params, pend_limit, self._lowpass, plan.values)
        split = plan.snapshot()  # the report keeps this tick's
        if p.cmpl_limit_m > 0:
            qp.constraints["ground_moment_limit"].update(split["cmpl_lower"] - 1e-6,
                                                         split["cmpl_upper"] + 1e-6)
        # Sec. V: the moment actually produced, measured by the six-axis sensors, tracks M_cmpl
        m_act, zmp_meas = self._measured_moment(meas)
        if p.cmpl_feedback_gain > 0:
            err = self._m_cmpl_cmd - m_act
            self._cmpl_feedback = clamp(self._cmpl_feedback + p.cmpl_feedback_gain * self.dt * err,
                                          -p.cmpl_feedback_max_nm, p.cmpl_feedback_max_nm)

        # the flywheel moment is the robot's angular momentum rate beyond the gait model's own
        # (its feet's masses swinging about its CoM, which the desired ZMP already includes)
        wheel_rows = WHEEL_FROM_LDOT @ dyn.centroidal_map[3:6]
        wheel_drift = WHEEL_FROM_LDOT @ (dyn.centroidal_drift[3:6] - ref.angular_momentum_rate_nm)
        qp.set_flywheel(wheel_rows, wheel_drift)
        swinging = [k for k, c in enumerate(self._contact_plan.tolist()) if not c]
        if swinging:
            fly_map, fly_drift = dyn.flywheel_without_legs(swinging)
            fly_rows, fly_rows_drift = WHEEL_FROM_LDOT @ fly_map, WHEEL_FROM_LDOT @ fly_drift
        else:  # the whole body is the flywheel
            fly_rows, fly_rows_drift = wheel_rows, wheel_drift
        qp.constraints["flywheel_range"].update(fly_rows, fly_rows_drift, plan.wheel_lower,
                                                plan.wheel_upper)
        qp.tasks["flywheel_ref"].update(fly_rows, fly_rows_drift, plan.wheel_ref)
        qp.tasks["split"].update(plan.split_target)
        qp.tasks["pendulum_ref"].update(plan.pend_ref)
        split.update(m_act=m_act, zmp_meas=zmp_meas, tilt=tilt)
        return split

    def _landed_early(self, k: int, ref: GaitReference, fz_n: float) -> bool:
        """A swing foot that the six-axis sensor finds loaded while the gait lowers it to the
        ground is treated as landed (the touchdown came before the planned one)."""
        landing = ref.feet_vel_m_s[k, 2] < 0.0 and ref.feet_pos_m[k, 2] < self.p.touchdown_height_m
        return landing and fz_n > self.p.touchdown_force_n

    def _foot_target(self, k: int) -> pin.SE3:
        """Stance-foot target; with bush compensation lowered and tilted by the deformation
        the desired wrench causes (Sec. V, last paragraph)."""
        target = self.foot_targets[k]
        if not (self.p.bush and self.p.bush_compensation):
            return target
        sink = self._foot_force_des[k, 2] / self.p.bush_vertical_stiffness_n_m
        tilt = self._foot_moment_des[k] / self.p.bush_tilt_stiffness_nm_rad
        # the sole stays flat; the foot above the bush is moved by the bush's deformation,
        # so the rigid model's sole frame is commanded that much lower and tilted the other way
        rot = pin.exp3(np.array([-tilt[0], -tilt[1], 0.0])) @ target.rotation
        return pin.SE3(rot, target.translation - np.array([0.0, 0.0, sink]))
