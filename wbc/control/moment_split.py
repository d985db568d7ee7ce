# SPDX-License-Identifier: Apache-2.0
"""The stabilizer stage of a tick: the stabilizing moment and its split (Sec. III-VI), the
ground reaction's sensor feedback (Sec. V), written into the QP's split tasks and limits.

:meth:`MomentSplit.write` computes ``M_stab`` (Eq. 1) on the pendulum's displacement error
from the gait's CoM (which moves with the model pendulum), the support polygon's bound on
``M_cmpl`` (Sec. IV), the references of the model pendulum and the flywheel (Eq. 2, 5, 12)
in compiled code (:func:`wbc.control.split.plan_split`), corrects the QP's ``M_cmpl`` target
by the moment the six-axis sensors measure (an integral of the error, clamped), and writes
the flywheel's rows (the robot's angular momentum rate beyond the gait model's own).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gait.reference import GaitReference
from gait.interface import Gait
from gait.lipm import GRAVITY_M_S2, PdGains, critical_damping_gains
from wbc.control.balance_params import StabilizerParams
from wbc.control.dynamics import RobotDynamics
from wbc.control.measurement import Measurement
from wbc.control.qp.formulation import WholeBodyQp
from wbc.control.small_math import clamp
from wbc.control.split import SplitPlan, plan_split
from wbc.control.stabilizer import WHEEL_FROM_LDOT, ModelPendulum

__all__ = ["MomentSplit", "TickSplit"]


@dataclass(frozen=True)
class TickSplit:
    """One tick's split: the :class:`~wbc.control.split.SplitPlan` (``M_stab``, the polygon's
    bounds, the references, ...), the moment the sensors measured about the desired ZMP
    ``m_act`` (Nm, ZMP convention) and the measured ZMP ``zmp_meas`` (m, world x, y), the
    upper body's tilt (rad, x and y), the gains Eq. 1 used, and the references it was taken
    from: the desired ZMP and the CoM (the gait's, moved with the model pendulum; m, world)."""

    plan: SplitPlan
    m_act: np.ndarray
    zmp_meas: np.ndarray
    tilt: np.ndarray
    gains: PdGains
    zmp_des: np.ndarray
    com_ref: np.ndarray


class MomentSplit:
    """The split's constant numbers, its low-pass and the Sec. V feedback's integral.

    Args:
        params: the stabilizer's settings (gains, margins, the feedback's rate and clamp).
        mu: the soles' friction coefficient (the model pendulum's force stays within it).
        mass_kg, height_m: the robot's mass and standing CoM height.
        pendulum: the controller's model pendulum (its gains: Eq. 5).
        wheel_inertia: (2,) the upper body's inertia about the waist, x and y (kg m^2).
        dt_s: the control period.
    """

    def __init__(self, params: StabilizerParams, mu: float, mass_kg: float, height_m: float,
                 pendulum: ModelPendulum, wheel_inertia: np.ndarray, dt_s: float):
        self.p, self.dt, self.pendulum = params, dt_s, pendulum
        self.stab_gains = critical_damping_gains(mass_kg, height_m, params.stab_omega_rad_s)
        weight = mass_kg * GRAVITY_M_S2
        # the model pendulum's horizontal force m x'' within friction: |M_pend| <= mu m g h
        self.pend_limit = np.full(2, mu * mass_kg * GRAVITY_M_S2 * height_m)
        wheel_axis_inertia = np.abs(WHEEL_FROM_LDOT[:, :2]) @ wheel_inertia
        self._gains = np.array([0.0, 0.0, pendulum.gains.k_x, pendulum.gains.k_v])
        self._bound = np.array([params.zmp_margin_m, params.cmpl_limit_m, weight,
                                float(params.model_zmp), dt_s / params.split_lowpass_s])
        self._wheel = np.array([*wheel_inertia, *wheel_axis_inertia, params.wheel_angle_max_rad,
                                params.wheel_rate_max_rad_s, params.wheel_bound_horizon_s,
                                params.wheel_moment_max_nm])
        self._plan = SplitPlan()
        self._qp_bound: np.ndarray | None = None  # the QP's M_pend bound as last written
        self.reset()

    def reset(self) -> None:
        self._lowpass = np.zeros(2)
        self.cmpl_feedback = np.zeros(2)  # Sec. V's correction of the M_cmpl target (Nm)
        self.m_cmpl_cmd = np.zeros(2)  # the last solved tick's M_cmpl (Nm)

    def write(self, qp: WholeBodyQp, dyn: RobotDynamics, gait: Gait, ref: GaitReference,
              meas: Measurement, corner_active: np.ndarray, contact: np.ndarray,
              tilt: np.ndarray, ub_rate: np.ndarray, ub_acc_des: np.ndarray) -> TickSplit:
        """This tick's split, written into ``qp``'s split tasks and limits; ``tilt``,
        ``ub_rate``, ``ub_acc_des``: the upper body's tilt, rate and the orientation task's
        acceleration (the flywheel's return to upright follows it)."""
        p, pendulum = self.p, self.pendulum
        zmp_des = ref.zmp_m
        com_ref = ref.com_m.copy()
        com_ref[:2] += pendulum.x
        com_vel_ref = ref.com_vel_m_s.copy()
        com_vel_ref[:2] += pendulum.xdot
        gains = self.stab_gains
        scheduled = gait.stabilizing_gains(p.gains, p.stab_omega_rad_s)
        if scheduled is not None:  # running: Eq. 27 / 28 from the gait's vertical motion
            gains = PdGains(*scheduled)
        pend_limit = self._pendulum_limit(qp, gait)
        self._gains[:2] = gains.k_x, gains.k_v
        plan = self._plan
        plan_split(dyn.com, dyn.com_vel, com_ref, com_vel_ref, pendulum.x, pendulum.xdot,
                   self._gains, dyn.corner_points, corner_active, zmp_des, self._bound, tilt,
                   ub_rate, ub_acc_des, self._wheel, pend_limit, self._lowpass, plan.values)
        snapshot = plan.snapshot()  # the report keeps this tick's
        if p.cmpl_limit_m > 0:
            qp.constraints["ground_moment_limit"].update(snapshot.cmpl_lower - 1e-6,
                                                         snapshot.cmpl_upper + 1e-6)
        m_act, zmp_meas = measured_moment(dyn, meas, zmp_des)
        if p.cmpl_feedback_gain > 0:  # Sec. V: the moment the sensors measure tracks M_cmpl
            err = self.m_cmpl_cmd - m_act
            self.cmpl_feedback = clamp(self.cmpl_feedback + p.cmpl_feedback_gain * self.dt * err,
                                       -p.cmpl_feedback_max_nm, p.cmpl_feedback_max_nm)
        self._write_flywheel(qp, dyn, ref, contact, plan)
        qp.tasks["split"].update(plan.split_target)
        qp.tasks["pendulum_ref"].update(plan.pend_ref)
        return TickSplit(snapshot, m_act, zmp_meas, tilt, gains, zmp_des, com_ref)

    def _pendulum_limit(self, qp: WholeBodyQp, gait: Gait) -> np.ndarray:
        """The model pendulum's horizontal force within friction of the planned vertical
        force: running, it shrinks with it and is zero in flight. The QP's bound on
        ``M_pend`` is this stage's alone (zero with ground reaction control only), written
        when it changes: back to the full bound when a run hands over to walking."""
        force_ratio = gait.vertical_force_ratio()
        limit = (self.pend_limit if force_ratio is None or not self.p.model_zmp
                 else self.pend_limit * max(force_ratio, 0.0))
        bound = limit if self.p.model_zmp else np.zeros(2)
        if self._qp_bound is None or not np.array_equal(bound, self._qp_bound):
            qp.constraints["pendulum"].update(-bound, bound)
            self._qp_bound = bound.copy()
        return limit

    @staticmethod
    def _write_flywheel(qp: WholeBodyQp, dyn: RobotDynamics, ref: GaitReference,
                        contact: np.ndarray, plan: SplitPlan) -> None:
        """The flywheel moment is the robot's angular momentum rate beyond the gait model's
        own (its feet's masses swinging about its CoM, which the desired ZMP already
        includes); its range and reference apply to the body without a swinging leg."""
        wheel_rows = WHEEL_FROM_LDOT @ dyn.centroidal_map[3:6]
        wheel_drift = WHEEL_FROM_LDOT @ (dyn.centroidal_drift[3:6] - ref.angular_momentum_rate_nm)
        qp.set_flywheel(wheel_rows, wheel_drift)
        swinging = [k for k, c in enumerate(contact.tolist()) if not c]
        if swinging:
            fly_map, fly_drift = dyn.flywheel_without_legs(swinging)
            fly_rows, fly_rows_drift = WHEEL_FROM_LDOT @ fly_map, WHEEL_FROM_LDOT @ fly_drift
        else:  # the whole body is the flywheel
            fly_rows, fly_rows_drift = wheel_rows, wheel_drift
        qp.constraints["flywheel_range"].update(fly_rows, fly_rows_drift, plan.wheel_lower,
                                                plan.wheel_upper)
        qp.tasks["flywheel_ref"].update(fly_rows, fly_rows_drift, plan.wheel_ref)


def measured_moment(dyn: RobotDynamics, meas: Measurement, zmp_des: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Ground-reaction moment about the desired ZMP (Nm, ZMP convention) and the measured
    ZMP (m, world x, y), from the two six-axis sensors (Sec. V). Plain floats: 3-vectors cost
    numpy more than the arithmetic."""
    zx, zy = float(zmp_des[0]), float(zmp_des[1])
    mx = my = fz_total = 0.0
    for pose, ft in zip(dyn.ft_sensor_pose, (meas.ft_left, meas.ft_right)):
        rot = pose.rotation
        fx, fy, fz = (rot @ ft.force_n).tolist()
        tx, ty, _ = (rot @ ft.torque_nm).tolist()
        px, py, pz = pose.translation.tolist()
        rx, ry = px - zx, py - zy  # the sensor relative to the desired ZMP (z = 0)
        mx += tx + ry * fz - pz * fy
        my += ty + pz * fx - rx * fz
        fz_total += fz
    m_act = np.array([-my, mx])
    zmp = zmp_des + (m_act / fz_total if fz_total > 1.0 else 0.0)
    return m_act, zmp
