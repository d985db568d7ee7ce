# SPDX-License-Identifier: Apache-2.0
"""The phases of a gait and their sampling, for :mod:`gait.generator`.

A phase is a ``walk`` step (a double support from the previous foot's toe, or wherever the ZMP
was, to the support foot's heel, then a single support on it while the other foot swings), a
``terminal`` double support to the middle of the feet, or ``stand``. :func:`sample_phase`
evaluates one at the control ticks: desired ZMP, the three-mass model's pendulum ZMP
(:func:`gait.reduced_models.pendulum_zmp`), the feet's motion, contact, and how the boundary
shifts of the ZMP act on the pendulum.

Frames: world, z up, ground at z = 0; feet are indexed 0 = left, 1 = right.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gait.lipm import GRAVITY_M_S2
from gait.reduced_models import pendulum_zmp
from gait.trajectories import (
    eval_quintic,
    lift_bump,
    zmp_double_support,
    zmp_single_support,
)

__all__ = ["PHASES", "Phase", "SwingPlan", "ThreeMassModel", "sample_phase", "swing_motion"]

PHASES = ("stand", "double", "single", "terminal", "flight")
"""Names of the phase codes (what ``sample_phase`` returns under ``phase``)."""


@dataclass(frozen=True)
class ThreeMassModel:
    """The pendulum plus one mass per foot (refs [3][4]): masses (kg) and the height of a
    foot's mass above its sole (m)."""

    total_mass_kg: float
    foot_mass_kg: float
    foot_com_height_m: float

    @property
    def pendulum_mass_kg(self) -> float:
        return self.total_mass_kg - 2.0 * self.foot_mass_kg


@dataclass
class SwingPlan:
    """A swing foot's plan: quintics in (x, y, z, yaw) from ``t0_s`` (phase time) to
    touchdown at the phase's end, plus the lift bump of ``height_m`` on z; with
    ``horizontal_s`` (start, end; s after ``t0_s``), x, y and yaw follow ``coeffs_h``
    instead: at rest until the start, on the quintic to the landing by the end, then there."""

    t0_s: float
    duration_s: float
    coeffs: np.ndarray  # (6, 4)
    height_m: float
    horizontal_s: tuple[float, float] | None = None
    coeffs_h: np.ndarray | None = None  # (6, 4), its z column unused


@dataclass
class Phase:
    """One phase of the gait: ``walk`` (double then single support on ``support``),
    ``terminal`` (a double support to the middle of the feet) or ``stand``."""

    kind: str
    index: int
    start_tick: int
    ds_s: float
    ss_s: float
    zmp_q1: np.ndarray
    zmp_q2: np.ndarray
    zmp_heel: np.ndarray
    zmp_toe: np.ndarray
    feet: np.ndarray          # (2, 3) x, y, yaw at the phase start
    support: int              # single-support foot, -1 if none
    landing: np.ndarray       # (2, 3) where each foot stands or lands
    swing: SwingPlan | None = None
    ends_walk: bool = False   # the boundary condition was the terminal one: stop after it
    walks_on: bool = False    # a step change caught a push on it: the walk goes on after it
    n_ticks: int = 0          # control ticks of the phase

    @property
    def duration_s(self) -> float:
        return self.ds_s + self.ss_s


def swing_motion(plan: SwingPlan, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and acceleration (m, 4: x, y, z, yaw) of a swing plan at times
    ``t_s`` since its start: the quintics plus the lift bump on z."""
    pos, vel, acc = eval_quintic(plan.coeffs, t_s)
    if plan.horizontal_s is not None:
        start, end = plan.horizontal_s
        horizontal = eval_quintic(plan.coeffs_h, np.clip(t_s - start, 0.0, end - start))
        for out, h in zip((pos, vel, acc), horizontal):
            out[:, [0, 1, 3]] = h[:, [0, 1, 3]]
    bump = lift_bump(plan.height_m, plan.duration_s, t_s)
    for out, b in zip((pos, vel, acc), bump):
        out[:, 2] += b
    return pos, vel, acc


def sample_phase(phase: Phase, tau: np.ndarray, model: ThreeMassModel) -> dict[str, np.ndarray]:
    """Everything of ``phase`` at phase times ``tau`` (n,) (s), before the boundary shift:
    the desired ZMP and the pendulum's (Eq. 6's input), how much of each boundary-shift group
    each sample takes and its effect on the pendulum's ZMP, the feet's motion and their share of
    the model's CoM, the feet in contact and the phase code (:data:`PHASES`)."""
    n = tau.shape[0]
    feet_pos = np.zeros((n, 2, 3))
    feet_pos[:, :, :2] = phase.feet[:, :2]
    feet_vel, feet_acc = np.zeros((n, 2, 3)), np.zeros((n, 2, 3))
    yaw = np.empty((n, 2))
    yaw[:] = phase.feet[:, 2]
    yaw_rate, yaw_acc = np.zeros((n, 2)), np.zeros((n, 2))
    contact = np.ones((n, 2), bool)
    adjust = np.zeros((n, 2))  # how much of each boundary shift group each sample takes
    code = np.full(n, PHASES.index("double" if phase.kind == "walk" else phase.kind), np.int8)
    if phase.kind == "stand":
        zmp = np.empty((n, 2))
        zmp[:] = phase.zmp_q1
    else:
        s_ds = np.minimum(tau / phase.ds_s, 1.0)
        zmp = zmp_double_support(phase.zmp_q1, phase.zmp_q2, s_ds)
        # group 0, the single-support shift, fades in over the double support so that the
        # ZMP stays continuous; group 1 bulges the double support's path (zero at its ends)
        adjust[:, 0] = s_ds
        adjust[:, 1] = 4.0 * s_ds * (1.0 - s_ds)
    if phase.kind == "walk":
        ss = tau >= phase.ds_s - 1e-12
        s_ss = (tau[ss] - phase.ds_s) / phase.ss_s
        zmp[ss] = zmp_single_support(phase.zmp_heel, phase.zmp_toe, s_ss)
        sw, plan = 1 - phase.support, phase.swing
        contact[ss, sw] = False
        code[ss] = PHASES.index("single")
        moving = tau >= plan.t0_s - 1e-12
        pos, vel, acc = swing_motion(plan, tau[moving] - plan.t0_s)  # (m, 4): x y z yaw
        feet_pos[moving, sw], feet_vel[moving, sw], feet_acc[moving, sw] = (
            pos[:, :3], vel[:, :3], acc[:, :3])
        yaw[moving, sw], yaw_rate[moving, sw], yaw_acc[moving, sw] = pos[:, 3], vel[:, 3], acc[:, 3]
    mass_pos = feet_pos.copy()
    mass_pos[..., 2] += model.foot_com_height_m
    p_pend = pendulum_zmp(zmp, model.pendulum_mass_kg, model.foot_mass_kg, mass_pos, feet_acc)
    feet_share = model.foot_mass_kg / model.total_mass_kg  # the feet's part of the model's CoM
    com_feet = feet_share * (mass_pos[:, 0] + mass_pos[:, 1])
    # d p_pend / d shift of the desired ZMP: F_z / (m_p g) on the adjustable samples
    fz_ratio = 1.0 + model.foot_mass_kg * (feet_acc[:, 0, 2] + feet_acc[:, 1, 2] + 2 * GRAVITY_M_S2) / (
        model.pendulum_mass_kg * GRAVITY_M_S2)
    return {"zmp": zmp, "p_pend": p_pend, "sens": adjust * fz_ratio[:, None],
            "adjust": adjust, "com_feet": com_feet,
            "com_feet_vel": feet_share * (feet_vel[:, 0] + feet_vel[:, 1]),
            "com_feet_acc": feet_share * (feet_acc[:, 0] + feet_acc[:, 1]),
            "zmp_feet": com_feet[:, :2], "feet_pos": feet_pos, "feet_vel": feet_vel,
            "feet_acc": feet_acc, "yaw": yaw, "yaw_rate": yaw_rate, "yaw_acc": yaw_acc,
            "contact": contact, "phase": code}
