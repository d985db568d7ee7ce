# SPDX-License-Identifier: Apache-2.0
"""The settings walking and running share: one declaration, one meaning.

:class:`gait.generator.PatternParams` (walking) and
:class:`gait.running_generator.RunningParams` (running) extend :class:`GaitParams` with their
own, and keep its defaults: a scenario that walks and runs gives one value to both.
"""

from __future__ import annotations

from dataclasses import dataclass

from gait.trajectories import heel_toe_travel

__all__ = ["ROBOT_FACTS", "GaitParams"]

ROBOT_FACTS = frozenset({"total_mass_kg", "foot_mass_kg", "foot_com_height_m", "com_height_m",
                         "width_m", "flywheel_inertia_kgm2"})
"""Generator settings the controller takes from the robot's model: a scenario cannot set
them."""


@dataclass(frozen=True, kw_only=True)
class GaitParams:
    """Settings of a gait generator (scenario table ``gait``; robot facts from the model).

    Attributes:
        total_mass_kg: robot mass.
        com_height_m: whole-body CoM height when standing (m).
        width_m: lateral distance of the soles when standing and stepping (m).
        heel_toe_m: the single support's ZMP moves from this far behind the sole centre to
            this far ahead of it (m), at full step length
            (:func:`gait.trajectories.heel_toe_travel`).
        heel_toe_full_length_m: step length from which the heel-to-toe travel is full (m).
        swing_height_m: swing-foot lift (m).
        zmp_shift_max_m: largest adjustment of the single support's ZMP (sole frame x, y) the
            boundary condition may use (m): the sole less a margin.
        ds_shift_max_m: largest bulge of a double support's ZMP path (m), within the feet.
        terminal_double_support_s: the last double support, to the middle of the feet (s).
        max_speed_change_m_s: largest change of the speed from one step to the next (m/s;
            accelerating to 6 km/h running, 0.3 fell or missed the CoM criterion by 4 cm,
            0.15 stayed within 2.4 cm).
        replan_period_s: replan period while ``M_virtual`` acts (s); with the deadband and
            the hold, :class:`gait.replan.VirtualMomentReplans`.
        virtual_moment_deadband_nm: a virtual moment whose norm (x, y) is at most this (Nm)
            accelerates the pendulum but starts no periodic replans. 1 Nm is about 2 mm of
            equivalent ZMP for the 50 kg biped130, where calm walking in place asks for up
            to 0.33 Nm, the paper's 100 N push for 8 Nm. 0: every nonzero moment starts them.
        virtual_moment_hold_s: after a moment above the deadband, smaller ones keep the
            periodic replans going for this long (s). 0: only the moments above it replan.
        stand_dcm_rate_rad_s: standing, the model's divergent component returns to the rest
            point at this rate.
        step_changes: move the landing point (and, walking, the touchdown time) when the ZMP
            alone cannot meet the boundary condition (Sec. VI-A/B); off: ZMP modulation only.
        step_change_threshold_m: boundary residual above which the step changes (m).
        min_replan_swing_s: a change later than this before touchdown keeps the current
            landing point (s).
        min_width_m: the landing foot keeps at least this lateral distance (m).
        foot_mass_kg: mass lumped at each foot (the three-mass model of Eq. 7-11; 0: the
            model is its pendulum alone). A robot fact: walking's matches the leg's linear
            momentum (:meth:`wbc.control.robot_model.RobotModel.swing_leg_mass`), running's
            its angular momentum, at the sole (:meth:`~wbc.control.robot_model.RobotModel.
            swing_leg_momentum_mass`).
        foot_com_height_m: height of a foot's lumped mass above its sole (m).
    """

    total_mass_kg: float
    com_height_m: float
    width_m: float = 0.16
    heel_toe_m: float = 0.04
    heel_toe_full_length_m: float = 0.2
    swing_height_m: float = 0.05
    zmp_shift_max_m: tuple[float, float] = (0.07, 0.035)
    ds_shift_max_m: tuple[float, float] = (0.08, 0.10)
    terminal_double_support_s: float = 0.5
    max_speed_change_m_s: float = 0.15
    replan_period_s: float = 0.02
    virtual_moment_deadband_nm: float = 1.0
    virtual_moment_hold_s: float = 1.0
    stand_dcm_rate_rad_s: float = 3.0
    step_changes: bool = True
    step_change_threshold_m: float = 0.005
    min_replan_swing_s: float = 0.1
    min_width_m: float = 0.12
    foot_mass_kg: float = 0.0
    foot_com_height_m: float = 0.03

    def __post_init__(self) -> None:
        if not 0 <= 2 * self.foot_mass_kg < self.total_mass_kg:
            raise ValueError(f"foot_mass_kg={self.foot_mass_kg!r} must be >= 0 and leave mass "
                             f"for the pendulum of total_mass_kg={self.total_mass_kg!r}")

    def heel_toe(self, length_m: float) -> float:
        """:func:`gait.trajectories.heel_toe_travel` with these settings (m)."""
        return heel_toe_travel(length_m, self.heel_toe_m, self.heel_toe_full_length_m)

