# SPDX-License-Identifier: Apache-2.0
"""The balance controller: one tick of the paper's Fig. 2 as a pipeline of small stages.

1. **Sensors** (:class:`~wbc.control.supervisors.SensorGuard`): faulty readings replaced.
2. **Estimate** (:class:`~wbc.control.estimator.KinematicInertialEstimator`): the floating
   base from the IMU and the legs.
3. **Gait reference** (:class:`~wbc.control.gait_manager.GaitManager`): the generator's ZMP,
   CoM, feet and contact plan.
4. **Model** (:class:`~wbc.control.dynamics.RobotDynamics`): the rigid-body quantities, one
   Pinocchio pass; **touchdown** (:class:`~wbc.control.supervisors.Touchdown`): which feet
   support.
5. **Stabilizer** (:class:`~wbc.control.moment_split.MomentSplit`): ``M_stab`` (Eq. 1), its
   split between ground reaction, pendulum and flywheel (Sec. III-VI), the sensors' feedback
   (Sec. V); **QP terms** (:class:`~wbc.control.task_targets.TaskTargets`): every task's
   target.
6. **Solve** the whole-body QP (:mod:`wbc.control.qp`), or fall back
   (:class:`~wbc.control.supervisors.TorqueFallback`).
7. **Advance**: the model pendulum standing (Eq. 3), or its moment handed to the gait as the
   virtual moment walking (Sec. VI-B); the gait's tick and its hand-over between walking and
   running; the **push supervisors** (:class:`~wbc.control.supervisors.StepOut`,
   :class:`~wbc.control.supervisors.StepAtOnce`).
8. **Command and report** (:class:`~wbc.control.report.TickReport`).

This module never imports MuJoCo: it takes a :class:`Measurement` and returns a
:class:`Command`.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pinocchio as pin

from gait.ground import GroundOverlay
from gait.lipm import GRAVITY_M_S2, critical_damping_gains, natural_frequency
from gait.planner import InlinePlanner, ProcessPlanner
from gait.running_generator import RunCommand
from gait.step_plan import MoveCommand
from gait.terrain import Terrain
from wbc.control.balance_params import BalanceParams
from wbc.control.dynamics import RobotDynamics
from wbc.control.estimator import KinematicInertialEstimator
from wbc.control.gait_manager import GaitManager
from wbc.control.kernels import load_kernels
from wbc.control.measurement import Command, Measurement
from wbc.control.moment_split import MomentSplit, TickSplit
from wbc.control.qp.formulation import QpSolution, QpWeights, WholeBodyQp
from wbc.control.qp.solvers import QpProblem, QpResult, make_solver
from wbc.control.report import TickReport, tick_report
from wbc.control.robot_model import RobotModel
from wbc.control.small_math import yaw_of
from wbc.control.stabilizer import ModelPendulum
from wbc.control.supervisors import (
    ForceSensorCheck,
    GyroCheck,
    SensorGuard,
    StepAtOnce,
    StepOut,
    TorqueFallback,
    Touchdown,
)
from wbc.control.task_targets import TaskTargets
from wbc.control.terms import TickState, default_terms
from wbc.errors import ConfigError

__all__ = ["BalanceController", "BalanceParams"]


class BalanceController:
    """Integrated balance control, standing, walking and running (see the module docstring).

    Args:
        robot: the controller's model.
        params: :class:`BalanceParams`.
        solver: QP solver name (``None``: ProxQP with a persistent workspace).
        control_period_s: tick period (s).
        weights: QP cost weights.
        gait_options: pattern-generator settings (a scenario's ``gait`` table).
        tasks: the scenario's ``[tasks.NAME]`` tables (:func:`wbc.control.terms.default_terms`).
        terrain: the ground the gait is told of (:class:`gait.terrain.Terrain`); ``None``
            with ``contact.flat_floor`` off: unknown ground, its footholds learnt from the
            touchdowns (:class:`gait.ground.GroundOverlay`).

    Attributes:
        report: the last tick's :class:`~wbc.control.report.TickReport`.
        qp: the whole-body QP, its tasks and constraints by name.
        last_problem: the last tick's QP (views of reused buffers: copy to keep).
        dynamics: the last tick's rigid-body quantities.
        gaits: the gait generators (:class:`GaitManager`); :attr:`gait` the current one.
    """

    def __init__(self, robot: RobotModel, params: BalanceParams, solver: str | None,
                 control_period_s: float, weights: QpWeights | None = None,
                 gait_options: dict | None = None, tasks: dict | None = None,
                 terrain: Terrain | None = None):
        self.robot, self.p, self.dt = robot, params, control_period_s
        load_kernels()  # compiled or loaded now, not on the first tick
        self.weights = weights or QpWeights()
        self.solver = make_solver(solver)
        self.estimator = KinematicInertialEstimator(
            robot, tilt_time_constant_s=params.estimator.tilt_time_constant_s,
            bush_stiffness_n_m=(params.contact.bush_vertical_stiffness_n_m if params.contact.bush
                                else None),
            gyro_check=GyroCheck.from_params(params.estimator),
            flat_floor=params.contact.flat_floor,
            touchdown_settle_s=params.estimator.touchdown_settle_s)
        limits = robot.spec.joint_limits()
        order = [robot.spec.actuated_joints.index(j) for j in robot.joint_names]
        self.torque_max = np.array(limits.torque_max_nm)[order]
        self.dynamics = RobotDynamics(robot, np.asarray(robot.model.damping)[6:])
        self.q_nominal = robot.nominal_configuration()
        self.mass = robot.mass_kg
        height = float(robot.com_world(self.q_nominal)[2])
        self.omega0 = natural_frequency(height)
        self.pendulum = ModelPendulum(self.mass, height, self.omega0, critical_damping_gains(
            self.mass, height, params.stabilizer.pend_omega_rad_s))
        self.split = MomentSplit(params.stabilizer, params.contact.mu, self.mass, height,
                                 self.pendulum, robot.upper_body_inertia(self.q_nominal),
                                 control_period_s)
        # the gait's step searches and the solves it can ask for ahead: in a process of their
        # own, their answers taken a fixed number of ticks later (gait.planner)
        latency = round(params.planner.latency_s / control_period_s)
        self.planner = (ProcessPlanner(latency) if params.planner.mode == "process"
                        else InlinePlanner(latency))
        self.gaits = GaitManager(self.mass, robot.swing_leg_mass(self.q_nominal),
                                 robot.swing_leg_momentum_mass(self.q_nominal),
                                 robot.upper_body_inertia(self.q_nominal),
                                 robot.spec.zmp_shift_max_m, control_period_s, gait_options or {},
                                 self.planner, self.pendulum, self._feet_standing)
        self.terms = default_terms(robot, params.qp, self.weights, tasks)
        self.qp = self._make_qp()
        self.targets = TaskTargets(params, self.weights, self.q_nominal,
                                   np.array(limits.position_min_rad)[order],
                                   np.array(limits.position_max_rad)[order],
                                   np.array(limits.velocity_max_rad_s)[order], len(robot.feet))
        self.sensors = SensorGuard(control_period_s)
        self.force_sensors = ForceSensorCheck(robot.mass_kg * GRAVITY_M_S2, control_period_s)
        supervisors = params.supervisors
        self.touchdown = Touchdown.from_params(supervisors, len(robot.feet),
                                               self.dynamics.corner_rows, control_period_s,
                                               params.contact.flat_floor,
                                               params.estimator.touchdown_settle_s)
        if terrain is not None and params.contact.flat_floor:
            raise ConfigError("terrain given to a controller that assumes a flat floor: set "
                              "contact.flat_floor = false")
        if terrain is not None:  # a step change keeps the sole on the ground it rests on
            self.gaits.landing_run = _landing_run(terrain, robot)
        # off the flat floor, the gait's reference put on the footholds (known or learnt)
        self.ground = (None if params.contact.flat_floor and terrain is None
                       else GroundOverlay.from_options(terrain, self.gaits.walking_options,
                                                       robot.sole_heel_toe_m()))
        self.fallback = TorqueFallback.from_params(supervisors, self.q_nominal[7:],
                                                   self.torque_max)
        self.step_out = StepOut.from_params(supervisors, self.omega0)
        self.step_at_once = StepAtOnce.from_params(supervisors, params.stabilizer.model_zmp,
                                                   self.omega0)
        self.last_problem: QpProblem | None = None
        self.report: TickReport | None = None

    def _make_qp(self) -> WholeBodyQp:
        contact, robot = self.p.contact, self.robot
        # leg joints the feet and the base decide: hardly any pull to the standing posture
        # (the hip yaws keep theirs: it holds the pelvis's yaw, which nothing else does)
        free_legs = {j for foot in robot.spec.feet for j in foot.leg_joints
                     if j != foot.hip_yaw_joint}
        legs = np.array([j in free_legs for j in robot.joint_names])
        qp = WholeBodyQp(robot.nv, self.dynamics.sole_corners, contact.mu, self.weights,
                         f_min_n=contact.f_min_n, gamma_m=contact.yaw_gamma_m, leg_joints=legs,
                         general_tasks=[(t.name, t.n_rows, t.weight) for t in self.terms])
        qp.constraints["torque"].update(self.torque_max)  # M_pend's bound: the split's
        return qp

    # -- commands (the gait manager's) -------------------------------------------------------

    def start_walking(self, command: MoveCommand, first_swing: str = "right", **kwargs) -> None:
        """Start walking from standing, or after a run from where it came to stand
        (:meth:`GaitManager.start_walking`)."""
        self.gaits.start_walking(command, first_swing, **kwargs)

    def start_running(self, command: RunCommand, first_support: str = "left") -> None:
        """Start running from standing (with ``command.walk_run_speed_m_s`` set: walking
        first, running on from the walking step that reaches that speed)."""
        self.gaits.start_running(command, first_support)

    def set_move_command(self, command: MoveCommand) -> None:
        """Change the walking command mid-walk."""
        self.gaits.set_move_command(command)

    def set_run_command(self, command: RunCommand) -> None:
        """Change the running command mid-run (from the next step on)."""
        self.gaits.set_run_command(command)

    def stop_walking(self) -> None:
        """Slow to walking (or running) in place, then stand with the feet side by side."""
        self.gaits.stop()

    # -- what the run's summary reads --------------------------------------------------------

    @property
    def gait(self):
        """The current gait generator (:class:`gait.interface.Gait`)."""
        return self.gaits.gait

    @property
    def step_changes(self) -> list[dict]:
        """The walking generators' step changes (Sec. VI-A/B), of every walk so far."""
        return self.gaits.records("step_changes")

    @property
    def landing_changes(self) -> list[dict]:
        """The running generators' moved landing points, of every run so far."""
        return self.gaits.records("landing_changes")

    @property
    def step_outs(self) -> list[dict]:
        return self.step_out.records

    @property
    def pushes_absorbed(self) -> list[dict]:
        """The walking pushes handed to the gait at once."""
        return self.step_at_once.records

    @property
    def qp_failures(self) -> int:
        return self.fallback.failures

    @property
    def sensor_faults(self) -> int:
        """Ticks with a reading replaced: non-finite, a six-axis sensor that read nothing
        under a foot in support, or a gyro that lied (each counted)."""
        return (self.sensors.faults + self.force_sensors.flagged
                + self.estimator.gyro_check.rejected)

    @property
    def foot_targets(self) -> list[pin.SE3]:
        """Where the supporting feet are held (sole poses, world)."""
        return self.touchdown.holds

    def _feet_standing(self) -> np.ndarray:
        """(2, 3) the feet where they are held, as (x, y, yaw)."""
        return np.array([[t.translation[0], t.translation[1], yaw_of(t.rotation)]
                         for t in self.touchdown.holds])

    # -- reset and tick --------------------------------------------------------------------

    def reset(self, measurement: Measurement) -> None:
        est = self.estimator.reset(measurement, self.q_nominal)
        data = self.robot.model.createData()
        pin.framesForwardKinematics(self.robot.model, data, est.q)
        self.com_ref = self.robot.com_world(est.q)
        self.zmp_des = self.com_ref[:2].copy()
        holds = [data.oMf[f.sole_center].copy() for f in self.robot.feet]
        contact = self.p.contact
        if contact.bush:  # the estimate has the loaded feet lower: targets are the unloaded pose
            for hold, ft in zip(holds, (measurement.ft_left, measurement.ft_right)):
                hold.translation = hold.translation + np.array(
                    [0.0, 0.0, max(ft.force_n[2], 0.0) / contact.bush_vertical_stiffness_n_m])
        self.pendulum.reset()
        for stage in (self.split, self.targets, self.fallback, self.step_out, self.step_at_once):
            stage.reset()
        self.sensors.reset(measurement)
        self.force_sensors.reset()
        self.touchdown.reset(holds)
        if self.ground is not None:
            self.ground.reset()
        self.dynamics.update(est.q, est.v)  # a term that holds a pose takes it here
        for term in self.terms:
            term.reset(TickState(est.q, est.v, self.dynamics))
        self.gaits.reset(self.com_ref[:2], measurement.time_s, float(self.com_ref[2]))

    def compute(self, measurement: Measurement) -> Command:
        """One tick: the joint torques (Nm) for ``measurement``; :attr:`report` describes it."""
        clock = [time.perf_counter()]
        meas = self.force_sensors.check(self.sensors.clean(measurement), self.touchdown.contact)
        est = self.estimator.update(meas)
        clock.append(time.perf_counter())
        ref = self.gait.reference()
        if self.ground is not None:
            ref = self.ground.apply(ref)
        clock.append(time.perf_counter())
        split = self._write_qp(est.q, est.v, meas, ref)
        clock.append(time.perf_counter())
        problem = self.last_problem = self.qp.problem()
        clock.append(time.perf_counter())
        result = self.solver.solve(problem)
        clock.append(time.perf_counter())
        tau, solution = self._torques(meas, result)
        active = (dict.fromkeys(self.qp.limit_names, False) if solution is None
                  else self.qp.active_limits())
        m_virtual = self._advance_pendulum(ref, solution)
        clock.append(time.perf_counter())
        gait_step = ref.step_index + self.gaits.step_offset  # before a handover moves it
        self.gait.step(m_virtual)
        self.gaits.hand_over()
        plan = split.plan
        if not self.step_out.update(meas, plan.x_err, plan.xdot_err, self.dynamics,
                                    self.touchdown.contact, self.gaits, self._feet_standing):
            self.step_at_once.update(meas, plan.x_err, plan.xdot_err, self.gaits)
        clock.append(time.perf_counter())
        self.report = tick_report(self, est, ref, split, result, solution, active, gait_step,
                                  clock)
        return Command(torque_nm=tau.copy())

    def _write_qp(self, q: np.ndarray, v: np.ndarray, meas: Measurement, ref) -> TickSplit:
        """The model, the contacts, the stabilizer and every task's target, written into the
        QP; returns the split for the report."""
        dyn, qp, touchdown, targets = self.dynamics, self.qp, self.touchdown, self.targets
        dyn.update(q, v)
        for k in touchdown.update(ref, meas, dyn.foot_pose):  # the running plan goes on from
            self.gait.foot_landed(k, touchdown.holds[k].translation[:2])  # where it landed
        if self.ground is not None:  # the gait's footholds from where the feet settle
            for k in touchdown.retaken:
                self.ground.foot_landed(k, touchdown.holds[k].translation)
        contact = touchdown.contact
        targets.write_feet(qp, dyn, ref, contact, touchdown.late_s, touchdown.holds)
        tilt, ub_rate, ub_acc_des = targets.write_upper_body(qp, dyn, ref)
        split = self.split.write(qp, dyn, self.gait, ref, meas, touchdown.corner_active,
                                 contact, tilt, ub_rate, ub_acc_des)
        self.zmp_des, self.com_ref = split.zmp_des, split.com_ref
        qp.set_state(dyn.mass_matrix, dyn.bias, dyn.foot_jacobian, contact, dyn.foot_rotation,
                     dyn.foot_position, self.zmp_des, self.split.cmpl_feedback)
        state = TickState(q, v, dyn, ref, self.com_ref)
        for term in self.terms:
            qp.tasks[term.name].update(*term.rows(state))
        targets.write_joints(qp, q, v)
        return split

    def _torques(self, meas: Measurement, result: QpResult
                 ) -> tuple[np.ndarray, QpSolution | None]:
        """The torques to send and the QP's solution (``None``: it failed, and the fallback's
        torques go out)."""
        solution = self.qp.expand(result.x) if result.ok else None
        if solution is not None and not math.isfinite(float(solution.tau.sum())):
            solution, result.status = None, "non-finite torques"
        if solution is None:
            return self.fallback.failed(meas, result.status), None
        tau = self.fallback.solved(meas, solution.tau)
        self.split.m_cmpl_cmd = solution.m_cmpl.copy()
        self.targets.set_desired_wrench(solution.wrench)
        return tau, solution

    def _advance_pendulum(self, ref, solution: QpSolution | None) -> np.ndarray | None:
        """Standing, advance the model pendulum by the QP's ``M_pend`` (Eq. 3); walking or
        running, return it as the gait's virtual moment (Sec. VI-B: its boundary condition and
        step changes bring the pendulum back)."""
        if solution is None or not self.p.stabilizer.model_zmp:
            return None
        if ref.phase == "stand":
            self.pendulum.step(solution.m_pend.copy(), self.dt)
            return None
        return solution.m_pend.copy()


def _landing_run(terrain: Terrain, robot: RobotModel):
    """How far a landing may move along its heading on ``terrain`` with ``robot``'s soles
    (:meth:`gait.terrain.Terrain.supported_run`, asked once a landing pose), less what a
    sideways move of up to ``lateral_m`` moves it along the world's x and y by when it is
    turned (the terrain's edges run along them)."""
    heel, toe = robot.sole_heel_toe_m()
    half_width = 0.5 * robot.sole_size_m()[1]
    runs: dict[tuple, tuple[float, float]] = {}

    def run(pose: np.ndarray, lateral_m: float) -> tuple[float, float]:
        key = tuple(round(float(v), 6) for v in pose)
        if key not in runs:
            runs[key] = terrain.supported_run(*key, heel, toe, half_width)
        yaw = key[2]
        skew = lateral_m * min(abs(math.sin(yaw)), abs(math.cos(yaw)))
        back, forward = runs[key]
        return max(back - skew, 0.0), max(forward - skew, 0.0)

    return run
