# SPDX-License-Identifier: Apache-2.0
"""The balance controller: estimator, stabilizer and the per-tick whole-body QP (paper Fig. 2).

One tick: estimate the floating base from the IMU and the legs; compute the stabilizing
moment M_stab from the pendulum's displacement error (Eq. 1, critical-damping gains of the
LIPM); predict how much of it the support polygon allows and route the rest (M_model_zmp,
Eq. 2) to the model's pendulum and to the flywheel (Sec. VI-C); correct the ground-reaction
target from the six-axis sensors (Sec. V); solve the QP; send its torques; advance the model
pendulum with the moment the QP gave it (Eq. 3-5).

This module never imports MuJoCo: it takes a :class:`Measurement` and returns a :class:`Command`.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import fields

import numpy as np
import pinocchio as pin

from gait.generator import GaitReference, PatternParams, WalkingPatternGenerator
from gait.lipm import critical_damping_gains, natural_frequency
from gait.phases import PHASES
from gait.step_plan import MoveCommand, StepLimits
from wbc.control.balance_params import BalanceParams
from wbc.control.estimator import KinematicInertialEstimator, tilt_of
from wbc.control.measurement import Command, ForceTorque, Measurement
from wbc.control.qp import blocks
from wbc.control.qp.formulation import (
    QpWeights,
    TickQuantities,
    WholeBodyQp,
    recover_torques,
)
from wbc.control.qp.solvers import QpProblem, make_solver
from wbc.control.robot_model import RobotModel
from wbc.control.stabilizer import (
    ModelPendulum,
    moment_split_references,
    stabilizing_moment,
)
from wbc.errors import ConfigError

__all__ = ["BalanceController", "BalanceParams"]

log = logging.getLogger(__name__)
GRAVITY_M_S2 = 9.81


_GAIT_KEYS = {f.name for f in fields(PatternParams)} - {
    "total_mass_kg", "foot_mass_kg", "com_height_m", "width_m", "limits"}
_LIMIT_KEYS = {f.name for f in fields(StepLimits)}


def _pattern_options(options: dict) -> dict:
    """Pattern-generator settings from a scenario's ``gait`` table (robot facts excluded:
    the controller takes those from its model); raises :class:`ConfigError` naming an
    unknown key."""
    unknown = sorted(set(options) - _GAIT_KEYS - _LIMIT_KEYS)
    if unknown:
        raise ConfigError(f"unknown gait generator settings {unknown}; valid: "
                          f"{sorted(_GAIT_KEYS | _LIMIT_KEYS)}")
    def typed(value):
        if isinstance(value, bool):
            return value
        return tuple(float(x) for x in value) if isinstance(value, (list, tuple)) else float(value)

    out = {k: typed(v) for k, v in options.items() if k in _GAIT_KEYS}
    limits = {k: float(v) for k, v in options.items() if k in _LIMIT_KEYS}
    if limits:
        out["limits"] = StepLimits(**limits)
    return out


_ZERO6 = np.zeros(6)


def _yaw_rotation(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _flat_pose(pose: pin.SE3) -> pin.SE3:
    """The pose on flat ground under ``pose``: same x, y and yaw, z = 0, no tilt."""
    yaw = math.atan2(pose.rotation[1, 0], pose.rotation[0, 0])
    return pin.SE3(_yaw_rotation(yaw), np.array([pose.translation[0], pose.translation[1], 0.0]))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """3-D cross product (numpy's is slow on single vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


class BalanceController:
    """Integrated balance control for standing (see the module docstring).

    Args:
        robot: the controller's model.
        params: :class:`BalanceParams`.
        solver: QP solver name (``None``: ProxQP with a persistent workspace).
        control_period_s: tick period (s).
        weights: QP cost weights.
    """

    def __init__(self, robot: RobotModel, params: BalanceParams, solver: str | None,
                 control_period_s: float, weights: QpWeights | None = None,
                 gait_options: dict | None = None):
        self.robot, self.p = robot, params
        self.gait_options = _pattern_options(gait_options or {})
        self.dt = control_period_s
        self.weights = weights or QpWeights()
        self.solver = make_solver(solver)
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
        self.damping = np.asarray(model.damping)[6:].copy()
        self.q_nominal = robot.nominal_configuration()
        self.mass = robot.mass_kg
        self.com_nominal = robot.com_world(self.q_nominal)
        self.height = float(self.com_nominal[2])
        self.omega0 = natural_frequency(self.height)
        self.stab_gains = critical_damping_gains(self.mass, self.height, params.stab_omega_rad_s)
        self.pendulum = ModelPendulum(self.mass, self.height, self.omega0,
                                      critical_damping_gains(self.mass, self.height,
                                                             params.pend_omega_rad_s))
        self.wheel_inertia = self._upper_body_inertia()
        # copies of the model with a leg (or both) massless, for the flywheel without them
        legs = [self._leg_joints(model, f.ankle) for f in robot.feet]
        self._massless_leg = [self._without_mass(model, joints) for joints in legs]
        self._massless_legs = self._without_mass(model, legs[0] + legs[1])
        # the model pendulum's horizontal force m x'' within friction: |M_pend| <= mu m g h
        self._pend_limit = np.full(2, params.mu * self.mass * GRAVITY_M_S2 * self.height)
        # buffers and index sets reused every tick
        self._zero_v = np.zeros(model.nv)
        self._lower = np.tril_indices(model.nv, -1)
        n_corners = sum(len(f.corners) for f in robot.feet)
        self._points = np.zeros((n_corners, 3))
        self._jc = np.zeros((3 * n_corners, model.nv))
        self._foot_j = np.zeros((6 * len(robot.feet), model.nv))
        self._slices = [slice(4 * k, 4 * k + 4) for k in range(len(robot.feet))]
        self._frames_used = sorted({robot.upper_body_frame, *(
            fid for f in robot.feet for fid in (f.sole_center, f.ft_sensor, *f.corners))})
        # leg joints the feet and the base decide: hardly any pull to the standing posture
        # (the hip yaws keep theirs: it holds the pelvis's yaw, which nothing else does)
        legs = np.array([any(part in j for part in ("hip_roll", "hip_pitch", "knee", "ankle"))
                         for j in robot.joint_names])
        self.qp = WholeBodyQp(robot.nv, n_corners, len(robot.feet), params.mu, self.weights,
                              leg_joints=legs)
        self.last_problem: QpProblem | None = None  # views of reused buffers: copy to keep
        self.last_quantities: TickQuantities | None = None
        self._reset_state()

    @classmethod
    def from_params(cls, robot: RobotModel, params: dict, solver: str | None,
                    control_period_s: float, gait_options: dict | None = None
                    ) -> BalanceController:
        return cls(robot, BalanceParams.from_dict(params), solver, control_period_s,
                   gait_options=gait_options)

    # -- walking commands ------------------------------------------------------------------

    def start_walking(self, command: MoveCommand, first_swing: str = "right") -> None:
        """Start walking from standing (the gait generator plans from the next tick)."""
        self.gait.start(command, first_swing)

    def set_move_command(self, command: MoveCommand) -> None:
        """Change the walking command mid-walk."""
        self.gait.set_command(command)

    def stop_walking(self) -> None:
        """Slow to walking in place, then stand with the feet side by side."""
        self.gait.stop()

    def _foot_mass_kg(self) -> float:
        """Mass below the ankle pitch joint of one leg (the three-mass model's foot)."""
        model = self.robot.model
        pin.computeSubtreeMasses(model, self.data)
        ankle_roll = model.frames[self.robot.feet[0].ankle].parentJoint
        return float(self.data.mass[model.parents[ankle_roll]])

    @staticmethod
    def _leg_joints(model: pin.Model, ankle_frame: int) -> list[int]:
        """The joints from the hip (the child of the floating base) down to the foot."""
        joints = [model.frames[ankle_frame].parentJoint]
        while model.parents[joints[-1]] > 1:
            joints.append(model.parents[joints[-1]])
        return joints

    @staticmethod
    def _without_mass(model: pin.Model, joints: list[int]) -> tuple[pin.Model, pin.Data]:
        reduced = pin.Model(model)
        for joint in joints:
            reduced.inertias[joint] = pin.Inertia.Zero()
        return reduced, reduced.createData()

    def _upper_body_inertia(self) -> np.ndarray:
        """Inertia (kg m^2) of the upper body (waist subtree) about the waist, x and y."""
        model, data = self.robot.model, self.data
        pin.crba(model, data, self.q_nominal, pin.Convention.WORLD)
        joint = model.getJointId(self.robot.joint_names[0])
        ycrb = data.oYcrb[joint]
        com = ycrb.lever
        origin = data.oMi[joint].translation
        inertia = ycrb.inertia + ycrb.mass * (
            np.dot(com - origin, com - origin) * np.eye(3) - np.outer(com - origin, com - origin))
        return np.array([inertia[0, 0], inertia[1, 1]])

    def _reset_state(self) -> None:
        self.pendulum.reset()
        self._lowpass = np.zeros(2)
        self._cmpl_feedback = np.zeros(2)
        self._m_cmpl_cmd = np.zeros(2)
        self._tau = np.zeros(self.robot.n_joints)
        self._good_tau = None
        self._failed_streak = 0
        self.qp_failures = 0
        self.sensor_faults = 0
        self._row: dict = {}
        self._last_meas: Measurement | None = None
        self._foot_force_des = np.zeros((2, 3))
        self._foot_moment_des = np.zeros((2, 2))

    # -- tick ------------------------------------------------------------------------------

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
        self.upper_body_yaw = 0.0
        feet = np.array([[t.translation[0], t.translation[1],
                          math.atan2(t.rotation[1, 0], t.rotation[0, 0])] for t in self.foot_targets])
        params = PatternParams(total_mass_kg=self.mass, foot_mass_kg=self._foot_mass_kg(),
                               com_height_m=float(self.com_ref[2]),
                               width_m=float(np.linalg.norm(feet[0, :2] - feet[1, :2])),
                               **self.gait_options)
        self.gait = WalkingPatternGenerator(params, self.dt, feet, self.com_ref[:2],
                                            time_s=measurement.time_s)
        self._contact_plan = np.ones(len(self.robot.feet), bool)
        self._early_touchdown = np.zeros(len(self.robot.feet), bool)
        self._corner_active = np.ones(self._points.shape[0], bool)
        self._ref: GaitReference = self.gait.reference()

    def _sanitize(self, m: Measurement) -> Measurement:
        """A copy of ``m`` with each non-finite reading replaced by the previous one (zero
        before there is one); the fault is logged and counted."""
        arrays = (m.joint_pos_rad, m.joint_vel_rad_s, m.gyro_rad_s, m.accel_m_s2,
                  m.ft_left.force_n, m.ft_left.torque_nm, m.ft_right.force_n, m.ft_right.torque_nm)
        if all(np.all(np.isfinite(a)) for a in arrays):
            self._last_meas = m
            return m
        self.sensor_faults += 1
        log.warning("non-finite sensor reading at t=%.3f s: using the previous one", m.time_s)
        prev = self._last_meas
        olds = (() if prev is None else
                (prev.joint_pos_rad, prev.joint_vel_rad_s, prev.gyro_rad_s, prev.accel_m_s2,
                 prev.ft_left.force_n, prev.ft_left.torque_nm, prev.ft_right.force_n,
                 prev.ft_right.torque_nm))
        fixed = [np.where(np.isfinite(new), new, old if prev is not None else 0.0)
                 for new, old in zip(arrays, olds or [0.0] * len(arrays))]
        clean = Measurement(m.time_s, *fixed[:4], ForceTorque(fixed[4], fixed[5]),
                            ForceTorque(fixed[6], fixed[7]))
        self._last_meas = clean
        return clean

    def compute(self, measurement: Measurement) -> Command:
        t_start = time.perf_counter()
        meas = self._sanitize(measurement)
        est = self.estimator.update(meas)
        q, v = est.q, est.v
        t_est = time.perf_counter()
        quantities, extras = self._tick_quantities(q, v, meas)
        t_model = time.perf_counter()
        problem, layout = self.qp.build(quantities), self.qp.layout
        self.last_problem, self.last_quantities = problem, quantities
        t_build = time.perf_counter()
        result = self.solver.solve(problem)
        t_solve = time.perf_counter()

        failed = not result.ok
        if not failed:
            tau = recover_torques(quantities, layout, result.x)
            failed = not np.all(np.isfinite(tau))
            if failed:
                result.status = "non-finite torques"
        if failed:
            self.qp_failures += 1
            self._failed_streak += 1
            if self._failed_streak == 1:
                log.warning("QP failed at t=%.3f s (%s): sending the fallback torques",
                            meas.time_s, result.status)
            tau = self._fallback(meas)
            m_cmpl = m_pend = m_wheel = np.full(2, np.nan)
            active = {}
        else:
            if self._failed_streak:
                log.warning("QP solved again at t=%.3f s after %d failed ticks", meas.time_s,
                            self._failed_streak)
            self._failed_streak = 0
            tau = np.clip(tau, -self.torque_max, self.torque_max)
            self._good_tau = tau.copy()
            x = result.x
            m_cmpl, m_pend, m_wheel = x[layout.m_cmpl], x[layout.m_pend], x[layout.m_wheel]
            m_virtual = None
            if self.p.model_zmp and self._ref.phase == "stand":
                self.pendulum.step(m_pend, self.dt)
            elif self.p.model_zmp:
                # walking: the pendulum part enters the gait generator as the virtual external
                # moment (Sec. VI-B); its boundary condition and step changes bring it back
                m_virtual = m_pend
            self._m_cmpl_cmd = m_cmpl.copy()
            forces = x[layout.f].reshape(-1, 3)
            self._store_foot_wrench_des(forces, quantities)
            active = self._active_limits(problem, layout, x, quantities)
        self.gait.step(m_virtual if not failed else None)
        self._tau = tau
        m_stab = extras["m_stab"]
        self._row = {
            "m_stab": m_stab, "m_cmpl": m_cmpl, "m_pend": m_pend, "m_wheel": m_wheel,
            "m_model_zmp": m_stab - m_cmpl,  # Eq. 2
            "m_model_zmp_predicted": extras["m_model_zmp_predicted"],
            "m_pend_stab": extras["m_pend_stab"],
            "m_act": extras["m_act"], "cmpl_feedback": self._cmpl_feedback.copy(),
            "cmpl_lower": extras["cmpl_lower"], "cmpl_upper": extras["cmpl_upper"],
            "x_err": extras["x_err"], "xdot_err": extras["xdot_err"],
            "x_pend": self.pendulum.x.copy(), "xdot_pend": self.pendulum.xdot.copy(),
            "zmp_des": self.zmp_des.copy(), "zmp_meas": extras["zmp_meas"],
            "upper_body_tilt_rad": extras["tilt"], "est_q": q.copy(), "est_v": v.copy(),
            "qp_failed": float(failed),
            "qp_iterations": float(result.info.get("iter", np.nan)) if result.ok else np.nan,
            "time_estimate_s": t_est - t_start, "time_model_s": t_model - t_est,
            "time_build_s": t_build - t_model, "time_solve_s": t_solve - t_build,
            "sensor_faults": float(self.sensor_faults),
            "com_ref": self.com_ref.copy(), "gait_com": self._ref.com_m,
            "gait_dcm": self._ref.dcm_m, "gait_dcm_target": self.gait.dcm_target.copy(),
            "gait_phase": float(PHASES.index(self._ref.phase)),
            "gait_step": float(self._ref.step_index), "contact_plan": self._ref.contact,
            "landing_plan": self._ref.landing_m, "feet_ref": self._ref.feet_pos_m,
        }
        for name in ("polygon", "friction", "torque", "joint", "pend", "wheel"):
            self._row[f"active_{name}"] = float(active.get(name, False))
        return Command(torque_nm=tau.copy())

    def log_row(self) -> dict:
        return self._row

    # -- pieces ----------------------------------------------------------------------------

    def _fallback(self, meas: Measurement) -> np.ndarray:
        """Last good torques for a few ticks, then a damped hold of the nominal posture."""
        if self._good_tau is not None and self._failed_streak <= self.p.fallback_hold_ticks:
            return self._good_tau.copy()
        q_err = self.q_nominal[7:] - meas.joint_pos_rad
        tau = 300.0 * q_err - 20.0 * meas.joint_vel_rad_s
        return np.clip(np.nan_to_num(tau), -self.torque_max, self.torque_max)

    def _store_foot_wrench_des(self, forces: np.ndarray, t: TickQuantities) -> None:
        for k, sl in enumerate(t.foot_corner_slices):
            f = forces[sl]
            pts = t.contact_points[sl] - t.foot_centers[k]
            self._foot_force_des[k] = f.sum(axis=0)
            # moments about the sole centre: x (roll) and y (pitch)
            # x and y of sum(r x f) about the sole centre
            self._foot_moment_des[k] = (pts[:, 1] @ f[:, 2] - pts[:, 2] @ f[:, 1],
                                        pts[:, 2] @ f[:, 0] - pts[:, 0] @ f[:, 2])

    def _measured_moment(self, meas: Measurement) -> tuple[np.ndarray, np.ndarray]:
        """Ground-reaction moment about the desired ZMP (ZMP convention) and the measured
        ZMP, from the two six-axis sensors (Sec. V)."""
        data = self.data
        z = np.array([self.zmp_des[0], self.zmp_des[1], 0.0])
        moment, force = np.zeros(3), np.zeros(3)
        for foot, ft in zip(self.robot.feet, (meas.ft_left, meas.ft_right)):
            pose = data.oMf[foot.ft_sensor]
            f = pose.rotation @ ft.force_n
            moment += pose.rotation @ ft.torque_nm + _cross(pose.translation - z, f)
            force += f
        m_act = np.array([-moment[1], moment[0]])
        zmp = self.zmp_des + (m_act / force[2] if force[2] > 1.0 else np.zeros(2))
        return m_act, zmp

    def _tick_quantities(self, q: np.ndarray, v: np.ndarray, meas: Measurement):
        robot, model, data, p = self.robot, self.robot.model, self.data, self.p
        zero = self._zero_v
        mass_matrix = pin.crba(model, data, q)
        mass_matrix[self._lower] = mass_matrix.T[self._lower]  # crba fills the upper triangle
        bias = pin.nonLinearEffects(model, data, q, v).copy()
        bias[6:] += self.damping * v[6:]
        ag = pin.ccrba(model, data, q, v).copy()
        com = data.com[0].copy()
        com_vel = data.hg.linear / self.mass
        pin.computeCentroidalMomentumTimeVariation(model, data, q, v, zero)
        ag_drift = np.concatenate((data.dhg.linear, data.dhg.angular))
        # the flywheel is the whole body but a swinging leg (its motion is the gait's)
        swinging = [k for k, contact in enumerate(self._contact_plan) if not contact]
        fly_map, fly_drift = self._flywheel_without_legs(q, v, ag[3:6], ag_drift[3:6], com,
                                                         com_vel, swinging)
        # kinematics last: frame accelerations with qdd = 0 are the Jdot v drifts
        pin.forwardKinematics(model, data, q, v, zero)
        pin.computeJointJacobians(model, data)
        for frame in self._frames_used:
            pin.updateFramePlacement(model, data, frame)

        rf = pin.LOCAL_WORLD_ALIGNED
        n_feet = len(robot.feet)
        ref = self._ref = self.gait.reference()
        fz_measured = (meas.ft_left.force_n[2], meas.ft_right.force_n[2])
        points = self._points
        jc = self._jc
        foot_j = self._foot_j
        foot_drift = np.empty(6 * n_feet)
        foot_acc = np.empty(6 * n_feet)
        centers = np.empty((n_feet, 3))
        for k, foot in enumerate(robot.feet):
            for i, c in enumerate(foot.corners):
                row = 4 * k + i
                points[row] = data.oMf[c].translation
                jc[3 * row : 3 * row + 3] = pin.getFrameJacobian(model, data, c, rf)[:3]
            pose = data.oMf[foot.sole_center]
            centers[k] = pose.translation
            foot_j[6 * k : 6 * k + 6] = pin.getFrameJacobian(model, data, foot.sole_center, rf)
            foot_drift[6 * k : 6 * k + 6] = pin.getFrameClassicalAcceleration(
                model, data, foot.sole_center, rf).vector
            vel = pin.getFrameVelocity(model, data, foot.sole_center, rf).vector
            if ref.contact[k]:
                self._early_touchdown[k] = False
            elif not self._early_touchdown[k]:
                self._early_touchdown[k] = self._landed_early(k, ref, fz_measured[k])
            contact = ref.contact[k] or self._early_touchdown[k]
            if contact and not self._contact_plan[k]:  # touchdown: hold where it landed
                self.foot_targets[k] = _flat_pose(pose)
            self._contact_plan[k] = contact
            self._corner_active[4 * k : 4 * k + 4] = contact
            if contact:
                target, vel_ref, acc_ref = self._foot_target(k), _ZERO6, _ZERO6
            else:  # swing: the gait's trajectory, with its velocity and acceleration
                target = pin.SE3(_yaw_rotation(ref.feet_yaw_rad[k]), ref.feet_pos_m[k])
                vel_ref = np.r_[ref.feet_vel_m_s[k], 0.0, 0.0, ref.feet_yaw_rate_rad_s[k]]
                acc_ref = np.r_[ref.feet_acc_m_s2[k], 0.0, 0.0, ref.feet_yaw_acc_rad_s2[k]]
            foot_acc[6 * k : 6 * k + 3] = -p.foot_kp * (pose.translation - target.translation)
            foot_acc[6 * k + 3 : 6 * k + 6] = -p.foot_kp * pin.log3(pose.rotation @ target.rotation.T)
            foot_acc[6 * k : 6 * k + 6] += acc_ref + p.foot_kd * (vel_ref - vel)
        slices = self._slices

        # upper body orientation and the flywheel's return to upright
        ub = data.oMf[robot.upper_body_frame]
        tilt = tilt_of(ub.rotation)
        self.upper_body_yaw = ref.body_yaw_rad
        yaw_err = math.remainder(
            math.atan2(ub.rotation[1, 0], ub.rotation[0, 0]) - self.upper_body_yaw, math.tau)
        ub_vel = pin.getFrameVelocity(model, data, robot.upper_body_frame, rf).angular
        ub_acc = pin.getFrameClassicalAcceleration(model, data, robot.upper_body_frame, rf).angular
        ub_jac = pin.getFrameJacobian(model, data, robot.upper_body_frame, rf)[3:]
        ub_acc_des = np.empty(3)
        ub_acc_des[:2] = -p.wheel_kp * tilt - p.wheel_kd * ub_vel[:2]
        ub_acc_des[2] = -p.wheel_kp * yaw_err - p.wheel_kd * (ub_vel[2] - ref.body_yaw_rate_rad_s)
        ldot_return = self.wheel_inertia * ub_acc_des[:2]  # (x, y) world
        m_wheel_return = np.array([ldot_return[1], -ldot_return[0]])

        # Eq. 1 on the pendulum's displacement error from the gait's CoM, which moves with the
        # model pendulum
        self.zmp_des = ref.zmp_m
        self.com_ref = ref.com_m.copy()
        self.com_ref[:2] += self.pendulum.x
        x_err = com[:2] - self.com_ref[:2]
        xdot_err = com_vel[:2] - (ref.com_vel_m_s[:2] + self.pendulum.xdot)
        m_stab = stabilizing_moment(self.stab_gains, x_err, xdot_err)

        # the support polygon's bound on M_cmpl (Sec. IV): vertical force x distance to the edge
        fz_total = self.mass * GRAVITY_M_S2
        support = points[self._corner_active, :2]
        lo_xy = support.min(axis=0) + p.zmp_margin_m - self.zmp_des
        hi_xy = support.max(axis=0) - p.zmp_margin_m - self.zmp_des
        if p.cmpl_limit_m > 0:
            lo_xy = np.maximum(lo_xy, -p.cmpl_limit_m)
            hi_xy = np.minimum(hi_xy, p.cmpl_limit_m)
        cmpl_lower, cmpl_upper = fz_total * lo_xy, fz_total * hi_xy

        pend_limit = self._pend_limit
        m_pend_stab = self.pendulum.stabilizing_moment()
        # the flywheel's angle is the upper body's pitch for x and minus its roll for y
        wheel_lo, wheel_hi = blocks.wheel_moment_bounds(
            np.array([tilt[1], -tilt[0]]), np.array([ub_vel[1], -ub_vel[0]]),
            p.wheel_angle_max_rad, p.wheel_rate_max_rad_s, self.wheel_inertia[::-1],
            0.2, p.wheel_moment_max_nm)
        wheel_lo = np.minimum(wheel_lo, m_wheel_return)
        wheel_hi = np.maximum(wheel_hi, m_wheel_return)
        split_target = m_stab
        if p.model_zmp:
            refs = moment_split_references(m_stab, cmpl_lower, cmpl_upper, m_pend_stab,
                                           m_wheel_return, self._lowpass,
                                           self.dt / p.split_lowpass_s, pend_limit)
            self._lowpass = refs.m_model_zmp_lowpass
            pend_ref, wheel_ref = refs.m_pend_ref, refs.m_wheel_ref
            predicted = refs.m_model_zmp_predicted
        else:
            # ground reaction force control only: what the polygon cannot take is dropped, the
            # pendulum stays put and the upper body only returns to upright
            pend_ref, pend_limit = np.zeros(2), np.zeros(2)
            wheel_ref = m_wheel_return
            predicted = m_stab - np.clip(m_stab, cmpl_lower, cmpl_upper)
            split_target = m_stab - predicted  # the ground also cancels the return moment

        # Sec. V: the moment actually produced, measured by the six-axis sensors, tracks M_cmpl
        m_act, zmp_meas = self._measured_moment(meas)
        if p.cmpl_feedback_gain > 0:
            err = self._m_cmpl_cmd - m_act
            self._cmpl_feedback = np.clip(self._cmpl_feedback + p.cmpl_feedback_gain * self.dt * err,
                                          -p.cmpl_feedback_max_nm, p.cmpl_feedback_max_nm)

        com_z_acc = (ref.com_acc_m_s2[2] + p.com_height_kp * (self.com_ref[2] - com[2])
                     + p.com_height_kd * (ref.com_vel_m_s[2] - com_vel[2]))
        joint_lo, joint_hi = blocks.acceleration_bounds_from_joint_limits(
            q[7:], v[6:], self.q_min, self.q_max, self.dq_max, 500.0, p.joint_limit_horizon_s)
        posture = p.posture_kp * (self.q_nominal[7:] - q[7:]) - p.posture_kd * v[6:]

        quantities = TickQuantities(
            mass_matrix=mass_matrix, bias=bias, contact_points=points, contact_jacobian=jc,
            foot_jacobian=foot_j, foot_drift=foot_drift,
            foot_acc_des=foot_acc, foot_corner_slices=slices,
            foot_centers=centers, contact_active=self._corner_active.copy(), centroidal_map=ag, centroidal_drift=ag_drift,
            upper_body_jacobian=ub_jac, upper_body_drift=ub_acc, upper_body_acc_des=ub_acc_des,
            posture_acc_des=posture, joint_acc_lower=joint_lo, joint_acc_upper=joint_hi,
            torque_max=self.torque_max, zmp_des=self.zmp_des, m_stab=split_target,
            m_pend_ref=pend_ref, m_wheel_ref=wheel_ref, m_pend_limit=pend_limit,
            m_wheel_lower=wheel_lo, m_wheel_upper=wheel_hi,
            flywheel_map=fly_map, flywheel_drift=fly_drift, cmpl_feedback=self._cmpl_feedback,
            com_height_force_des=self.mass * com_z_acc,
            yaw_momentum_rate_des=-2.0 * (ag[5] @ v), mu=p.mu, f_min_n=p.f_min_n,
            yaw_gamma_m=p.yaw_gamma_m,
            m_cmpl_lower=cmpl_lower - 1e-6 if p.cmpl_limit_m > 0 else None,
            m_cmpl_upper=cmpl_upper + 1e-6 if p.cmpl_limit_m > 0 else None,
        )
        extras = {"m_stab": m_stab, "m_model_zmp_predicted": predicted, "m_pend_stab": m_pend_stab,
                  "m_act": m_act, "zmp_meas": zmp_meas, "cmpl_lower": cmpl_lower,
                  "cmpl_upper": cmpl_upper, "x_err": x_err, "xdot_err": xdot_err, "tilt": tilt}
        return quantities, extras

    def _landed_early(self, k: int, ref: GaitReference, fz_n: float) -> bool:
        """A swing foot that the six-axis sensor finds loaded while the gait lowers it to the
        ground is treated as landed (the touchdown came before the planned one)."""
        landing = ref.feet_vel_m_s[k, 2] < 0.0 and ref.feet_pos_m[k, 2] < self.p.touchdown_height_m
        return landing and fz_n > self.p.touchdown_force_n

    def _flywheel_without_legs(self, q, v, ang_map, ang_drift, com, com_vel, legs):
        """The centroidal angular momentum map (3, nv) and its drift (3,) (world, about the
        CoM) less the part of the legs ``legs`` (indices into ``robot.feet``).

        Exact: Pinocchio's centroidal map of a copy of the model in which that leg is
        massless gives the rest's momentum about the rest's CoM ``c'``; about the CoM ``c``
        it is ``L' + (c' - c) x p'``, whose rate is linear in qdd.
        """
        if not legs:
            return ang_map.copy(), ang_drift.copy()
        model, data = self._massless_leg[legs[0]] if len(legs) == 1 else self._massless_legs
        a_rest = pin.ccrba(model, data, q, v)
        c_rest, p_rest = data.com[0], data.hg.linear
        pin.computeCentroidalMomentumTimeVariation(model, data, q, v, self._zero_v)
        r = c_rest - com
        skew = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
        mass_rest = data.mass[0]
        fly_map = a_rest[3:6] + skew @ a_rest[0:3]
        fly_drift = (data.dhg.angular + _cross(p_rest / mass_rest - com_vel, p_rest)
                     + _cross(r, data.dhg.linear))
        return fly_map, fly_drift

    def _foot_target(self, k: int) -> pin.SE3:
        """Stance-foot target; with bush compensation lowered and tilted by the deformation
        the desired wrench causes (Sec. V, last paragraph)."""
        target = self.foot_targets[k]
        if not (self.p.bush and self.p.bush_compensation) or not self._contact_plan[k]:
            return target
        sink = self._foot_force_des[k, 2] / self.p.bush_vertical_stiffness_n_m
        tilt = self._foot_moment_des[k] / self.p.bush_tilt_stiffness_nm_rad
        # the sole stays flat; the foot above the bush is moved by the bush's deformation,
        # so the rigid model's sole frame is commanded that much lower and tilted the other way
        rot = pin.exp3(np.array([-tilt[0], -tilt[1], 0.0])) @ target.rotation
        return pin.SE3(rot, target.translation - np.array([0.0, 0.0, sink]))

    def _active_limits(self, problem: QpProblem, layout, x: np.ndarray,
                       t: TickQuantities) -> dict[str, bool]:
        tol = 1e-4
        f = x[layout.f]
        cx = problem.C @ x
        n_fric = 4 * t.contact_points.shape[0]
        n_yaw = 2 * len(t.foot_corner_slices)
        nj = layout.nv - 6
        torque_rows = slice(n_fric + n_yaw, n_fric + n_yaw + nj)
        wheel_rows = slice(n_fric + n_yaw + nj, n_fric + n_yaw + nj + 2)
        joint = x[6:layout.nv]
        return {
            "polygon": bool(np.any(f[2::3][t.contact_active] <= t.f_min_n + tol)),
            "friction": bool(np.any(cx[:n_fric] >= problem.u[:n_fric] - tol)),
            "torque": bool(np.any(cx[torque_rows] >= problem.u[torque_rows] - tol)
                           or np.any(cx[torque_rows] <= problem.l[torque_rows] + tol)),
            "joint": bool(np.any(joint <= t.joint_acc_lower + tol)
                          or np.any(joint >= t.joint_acc_upper - tol)),
            "pend": bool(np.any(np.abs(x[layout.m_pend]) >= t.m_pend_limit - tol)),
            "wheel": bool(np.any(cx[wheel_rows] <= problem.l[wheel_rows] + tol)
                          or np.any(cx[wheel_rows] >= problem.u[wheel_rows] - tol)),
        }
