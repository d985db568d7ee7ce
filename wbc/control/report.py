# SPDX-License-Identifier: Apache-2.0
"""What one tick of the balance controller reports beside its command.

The controller fills a :class:`TickReport` per tick; the application (not the controller)
turns it into a row of the run's log (:func:`report_row`). Moments in the ZMP convention
(Nm, x and y), positions in the world (m), times in seconds.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import numpy as np

from gait.phases import PHASES
from wbc.control.qp.contact import centre_of_pressure

if TYPE_CHECKING:
    from gait.reference import GaitReference
    from wbc.control.controller import BalanceController
    from wbc.control.moment_split import TickSplit
    from wbc.control.qp.formulation import QpSolution
    from wbc.control.qp.solvers import QpResult

__all__ = ["TIMING_PARTS", "TickReport", "report_row", "tick_report"]

TIMING_PARTS = ("estimate", "gait", "model", "build", "solve", "recover")
"""The parts of a tick, in order (``TickReport.time_<part>_s``): estimation, the gait
generator (reference and step), the model's quantities and the tasks' and constraints' rows,
the QP's assembly, the solve, and the torque recovery with the split's bookkeeping."""


@dataclass(slots=True)
class TickReport:
    """One tick of :class:`~wbc.control.controller.BalanceController`.

    The split (Sec. IV-VI): ``m_stab`` (Eq. 1), ``m_cmpl``, ``m_pend``, ``m_wheel`` (the QP's,
    NaN on a failed tick: the robot's angular momentum rate beyond the gait model's),
    ``m_wheel_ref`` (the moment the split puts into the flywheel: model ZMP control's share
    and the return to upright, Eq. 11-12), ``m_model_zmp = m_stab - m_cmpl`` (Eq. 2), the polygon's
    prediction of it ``m_model_zmp_predicted``, the pendulum's own stabilization
    ``m_pend_stab`` (Eq. 5), the measured ground moment about the desired ZMP ``m_act`` and
    the Sec. V correction ``cmpl_feedback``, the split's planned bounds on ``m_cmpl``
    ``cmpl_lower/upper`` (the weight times the desired ZMP's distance to the support box's
    edge, less the margin). ``support_box``: the box of the supporting sole corners (rows: the
    lower and the upper corner, world x and y, m; NaN in flight) and ``cop_cmd`` the centre
    of pressure of the QP's contact forces (world x and y, m; NaN in flight or on a failed
    tick), which their unilaterality keeps within the support polygon.
    ``x_err``/``xdot_err``: the pendulum's displacement error (m, m/s); ``x_pend``/``xdot_pend``
    the controller's standing model pendulum (Eq. 3; zero while walking, when the gait
    generator's pendulum takes the model ZMP's part: ``gait_com``, ``gait_dcm``). ``active``: which limits of the QP were active, by name.
    ``stab_k_x``, ``stab_k_v``: Eq. 1's gains this tick (N, N s; :attr:`StabilizerParams.gains`).
    ``upper_body_tilt_rad``: the upper body's estimated tilt (rad, about world x and y,
    :func:`wbc.control.estimator.tilt_of`), ``upper_body_tilt_des_rad`` the gait's desired
    one (the running model's flywheel; zero: upright).
    """

    m_stab: np.ndarray
    m_cmpl: np.ndarray
    m_pend: np.ndarray
    m_wheel: np.ndarray
    m_wheel_ref: np.ndarray
    m_model_zmp: np.ndarray
    m_model_zmp_predicted: np.ndarray
    m_pend_stab: np.ndarray
    m_act: np.ndarray
    cmpl_feedback: np.ndarray
    cmpl_lower: np.ndarray
    cmpl_upper: np.ndarray
    support_box: np.ndarray
    cop_cmd: np.ndarray
    x_err: np.ndarray
    xdot_err: np.ndarray
    x_pend: np.ndarray
    xdot_pend: np.ndarray
    zmp_des: np.ndarray
    zmp_meas: np.ndarray
    upper_body_tilt_rad: np.ndarray
    upper_body_tilt_des_rad: np.ndarray
    est_q: np.ndarray
    est_v: np.ndarray
    qp_failed: bool
    qp_iterations: float
    sensor_faults: int
    gyro_disagreement_rad_s: float
    com_ref: np.ndarray
    gait_com: np.ndarray
    gait_dcm: np.ndarray
    gait_dcm_target: np.ndarray
    gait_phase: int
    gait_step: int
    contact_plan: np.ndarray
    landing_plan: np.ndarray
    feet_ref: np.ndarray
    active: dict[str, bool]
    stab_k_x: float = math.nan
    stab_k_v: float = math.nan
    time_estimate_s: float = 0.0
    time_gait_s: float = 0.0
    time_model_s: float = 0.0
    time_build_s: float = 0.0
    time_solve_s: float = 0.0
    time_recover_s: float = 0.0
    time_tick_s: float = 0.0


_FIELDS = tuple(f.name for f in fields(TickReport) if f.name != "active")


def report_row(report: TickReport | None) -> dict:
    """A report as a flat log row: every field, and ``active_<name>`` per limit."""
    if report is None:
        return {}
    row = {name: getattr(report, name) for name in _FIELDS}
    for name, on in report.active.items():
        row[f"active_{name}"] = on
    return row


_PHASE_INDEX = {name: i for i, name in enumerate(PHASES)}


def tick_report(ctrl: BalanceController, est, ref: GaitReference, split: TickSplit,
                result: QpResult, solution: QpSolution | None, active: dict[str, bool],
                gait_step: int, clock: list[float]) -> TickReport:
    """The report of the tick ``ctrl`` has just computed: its split ``split``, the solver's
    ``result`` and ``solution`` (``None``: failed), the limits ``active``, the gait's step
    index before a handover moved it, and ``clock``, the tick's ``perf_counter`` at the
    start and after each part (:data:`TIMING_PARTS`; the gait's step is the seventh)."""
    plan, nan2 = split.plan, np.full(2, np.nan)
    failed = solution is None
    m_cmpl = nan2 if failed else solution.m_cmpl.copy()
    t = clock
    return TickReport(
        m_stab=plan.m_stab, m_cmpl=m_cmpl, m_pend=nan2 if failed else solution.m_pend.copy(),
        m_wheel=nan2 if failed else solution.m_wheel.copy(), m_wheel_ref=plan.wheel_ref,
        m_model_zmp=plan.m_stab - m_cmpl, m_model_zmp_predicted=plan.predicted,
        m_pend_stab=plan.m_pend_stab, m_act=split.m_act,
        cmpl_feedback=ctrl.split.cmpl_feedback, cmpl_lower=plan.cmpl_lower,
        cmpl_upper=plan.cmpl_upper, support_box=plan.support_box,
        cop_cmd=(nan2 if failed
                 else centre_of_pressure(ctrl.dynamics.foot_position, solution.wrench)),
        x_err=plan.x_err, xdot_err=plan.xdot_err, x_pend=ctrl.pendulum.x.copy(),
        xdot_pend=ctrl.pendulum.xdot.copy(), zmp_des=ctrl.zmp_des, zmp_meas=split.zmp_meas,
        upper_body_tilt_rad=split.tilt, upper_body_tilt_des_rad=ref.upper_body_tilt_rad,
        est_q=est.q, est_v=est.v, qp_failed=failed,
        qp_iterations=result.info.get("iter", math.nan) if result.ok else math.nan,
        sensor_faults=ctrl.sensor_faults,
        gyro_disagreement_rad_s=ctrl.estimator.gyro_check.disagreement_rad_s, com_ref=ctrl.com_ref, gait_com=ref.com_m,
        gait_dcm=ref.dcm_m, gait_dcm_target=ctrl.gait.dcm_target.copy(),
        gait_phase=_PHASE_INDEX[ref.phase], gait_step=gait_step,
        stab_k_x=split.gains.k_x, stab_k_v=split.gains.k_v, contact_plan=ref.contact,
        landing_plan=ref.landing_m, feet_ref=ref.feet_pos_m,
        active=active,
        time_estimate_s=t[1] - t[0], time_gait_s=(t[2] - t[1]) + (t[7] - t[6]),
        time_model_s=t[3] - t[2], time_build_s=t[4] - t[3], time_solve_s=t[5] - t[4],
        time_recover_s=t[6] - t[5], time_tick_s=time.perf_counter() - t[0])
