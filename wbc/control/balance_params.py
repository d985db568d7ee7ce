# SPDX-License-Identifier: Apache-2.0
"""Settings of the balance controller (a scenario's ``controller_params`` table), typed and
checked: a wrong key or value raises :class:`ConfigError` naming it.

Kept apart from :mod:`wbc.control.controller` so that scenarios can be checked without Pinocchio.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from wbc.errors import ConfigError

__all__ = ["GAIN_DESIGNS", "BalanceParams"]

GAIN_DESIGNS = ("critical", "variable", "fixed")
PLANNERS = ("process", "inline")
"""Eq. 1's gain designs (:attr:`BalanceParams.gains`)."""


@dataclass(frozen=True)
class BalanceParams:
    """Settings of the balance controller (scenario table ``controller_params``).

    Attributes:
        mu: friction coefficient of the pyramids.
        f_min_n: smallest vertical force per sole corner (N).
        yaw_gamma_m: yaw moment bound per unit vertical force (m).
        stab_omega_rad_s: closed-loop frequency of the critical-damping design of Eq. 1.
        pend_omega_rad_s: closed-loop frequency of the model pendulum's own stabilization (Eq. 5).
        zmp_margin_m: margin from the sole edge the split prediction keeps (m).
        cmpl_limit_m: if > 0, the split treats the ground-reaction moment as limited to this
            equivalent ZMP offset from the desired ZMP (m), as in the paper's Fig. 14
            experiment: the rest is routed to model ZMP control. (The QP's own bound on
            M_cmpl is the support polygon, through ``f_z >= f_min`` per corner.)
        split_lowpass_s: time constant of the pendulum/flywheel frequency split (s).
        model_zmp: route what the feet cannot take to the pendulum and flywheel; off = ground
            reaction force control only.
        wheel_angle_max_rad, wheel_rate_max_rad_s, wheel_moment_max_nm: upper-body range.
        wheel_kp, wheel_kd: return of the upper body to upright (1/s^2, 1/s).
        wheel_pitch_kp, wheel_pitch_kd: the return's gains about the pitch axis alone (forward
            and backward lean; ``None``: ``wheel_kp``, ``wheel_kd``). A push from behind that
            needs steps is recovered by a stiff pitch return, a side push by a soft roll one.
        com_height_kp, com_height_kd: CoM height PD (1/s^2, 1/s).
        foot_kp, foot_kd: stance-foot pose PD (1/s^2, 1/s).
        posture_kp, posture_kd: joint posture PD (1/s^2, 1/s).
        cmpl_feedback_gain: ground-reaction moment feedback rate (1/s): 0 disables Sec. V.
        cmpl_feedback_max_nm: clamp of the feedback correction (Nm).
        bush: the robot has compliant sole bushes (of the stiffnesses below).
        bush_compensation: with a bush, offset the stance-foot targets by the deformation the
            desired wrench causes (Sec. V, last paragraph).
        bush_vertical_stiffness_n_m, bush_tilt_stiffness_nm_rad: the bush the controller assumes.
        joint_limit_horizon_s: horizon of the joint-limit acceleration bounds (s).
        joint_acc_max_rad_s2: largest joint acceleration those bounds allow (rad/s^2).
        wheel_bound_horizon_s: horizon of the flywheel's angle and rate range as moment
            bounds (s).
        fallback_hold_ticks: failed ticks that reuse the last good torques before damping.
        fallback_kp_nm_rad, fallback_kd_nms_rad: the damped posture hold after that.
        gyro_jump_max_rad_s, gyro_reject_max_ticks: a gyro reading that differs from the
            last one accepted by more than this on an axis (rad/s in one tick: 1000 rad/s^2 at
            1 kHz, four times the largest change seen running and landing) is a spike and the
            last one accepted is used, for at most this many ticks in a row (a real change
            that fast is then taken).
        touchdown_force_n, touchdown_height_m: a descending swing foot planned lower than
            this height whose sensor reads more than this vertical force has landed early.
        late_touchdown_max_s, late_touchdown_depth_m: a foot the plan puts down while its
            sensor reads no more than ``touchdown_force_n`` keeps swinging, down towards this
            depth below its planned landing (m), until it is loaded or for at most this
            long (s); 0 s: the plan's touchdown is taken as it is.
        tilt_time_constant_s: how slowly the estimated tilt follows the accelerometer (s).
        step_out: standing, step when the measured divergent component leaves the support
            polygon (:mod:`wbc.control.step_out`); off = the stand holds or falls.
        step_out_margin_m: how far beyond the polygon (m) the divergent component may go
            before the robot steps: what the flywheel can still hold.
        step_out_double_support_s: the weight shift to the stance foot before the swing foot
            lifts (s), the first step's double support.
        step_at_once: walking, hand a push to the gait generator's model at once when the
            divergent component measured is ``step_at_once_dcm_error_m`` (m) off the model's:
            the step search then moves the landing and the touchdown, and may cut the double
            support short, on that tick (:meth:`gait.generator.WalkingPatternGenerator.
            absorb_push`); off, or without model ZMP control or step changes, the push
            reaches the model only through M_virtual.
        step_at_once_max_rise_m, step_at_once_glitch_ticks: an error that grew by more than
            ``step_at_once_max_rise_m`` (m) in one tick is a glitch of the estimate until it
            has stayed beyond the threshold for ``step_at_once_glitch_ticks`` ticks: a push
            of 1000 N on biped130 moves the divergent component about 6 mm a tick, while the
            impact of a bouncing stance foot put a spike of 0.42 m/s sideways into the
            estimated velocity (a step-out at 320 N, the truth's 0.05 m/s), 0.11 m of
            divergent component decaying over three ticks, which handed over moved a
            landing 0.14 m. A push's error, which grows smoothly, is handed over at once.
        gains: Eq. 1's gain design while running: ``critical`` (Eq. 1's constant critical
            damping at ``stab_omega_rad_s``, blind to the vertical motion), ``variable``
            (Eq. 27, from the running gait's vertical acceleration, the divergent component
            decaying at ``stab_omega_rad_s``) or ``fixed`` (Eq. 28); walking and standing
            always use ``critical``.
        planner: where the gait's step searches run (:mod:`gait.planner`): ``process`` (a
            process of its own, beside the loop) or ``inline`` (in the loop's process).
        planner_latency_s: the time from a search's start to the step's change (s of
            simulated time, rounded to ticks; 0: at once, in the tick that started it).
    """

    mu: float = 0.7
    f_min_n: float = 3.0
    yaw_gamma_m: float = 0.02
    stab_omega_rad_s: float = 4.0
    pend_omega_rad_s: float = 1.5
    zmp_margin_m: float = 0.01
    cmpl_limit_m: float = 0.0
    split_lowpass_s: float = 0.3
    model_zmp: bool = True
    wheel_angle_max_rad: float = 0.35
    wheel_rate_max_rad_s: float = 2.0
    wheel_moment_max_nm: float = 60.0
    wheel_kp: float = 25.0
    wheel_kd: float = 10.0
    wheel_pitch_kp: float | None = None
    wheel_pitch_kd: float | None = None
    com_height_kp: float = 100.0
    com_height_kd: float = 20.0
    foot_kp: float = 400.0
    foot_kd: float = 40.0
    posture_kp: float = 50.0
    posture_kd: float = 14.0
    cmpl_feedback_gain: float = 20.0
    cmpl_feedback_max_nm: float = 20.0
    bush: bool = False
    bush_compensation: bool = True
    bush_vertical_stiffness_n_m: float = 2.0e5
    bush_tilt_stiffness_nm_rad: float = 3.0e3
    joint_limit_horizon_s: float = 0.05
    joint_acc_max_rad_s2: float = 500.0
    wheel_bound_horizon_s: float = 0.2
    fallback_hold_ticks: int = 20
    gyro_jump_max_rad_s: float = 1.0
    gyro_reject_max_ticks: int = 20
    fallback_kp_nm_rad: float = 300.0
    fallback_kd_nms_rad: float = 20.0
    touchdown_force_n: float = 20.0
    tilt_time_constant_s: float = 1.0
    touchdown_height_m: float = 0.01
    late_touchdown_max_s: float = 0.1
    late_touchdown_depth_m: float = 0.02
    step_out: bool = True
    step_out_margin_m: float = -0.03
    step_out_double_support_s: float = 0.05
    step_at_once: bool = True
    step_at_once_dcm_error_m: float = 0.06
    step_at_once_max_rise_m: float = 0.02
    step_at_once_glitch_ticks: int = 3
    gains: str = "critical"
    planner: str = "process"
    planner_latency_s: float = 0.002

    @classmethod
    def from_dict(cls, values: dict) -> BalanceParams:
        known = {f.name: f for f in fields(cls)}
        unknown = sorted(set(values) - set(known))
        if unknown:
            raise ConfigError(f"unknown controller parameters {unknown}; valid: {sorted(known)}")
        typed = {}
        for key, value in values.items():
            default = getattr(cls, key)
            if default is None:  # an optional number (TOML has no null: a value is given)
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise ConfigError(f"controller parameter {key!r} must be a number, got "
                                      f"{value!r}")
                typed[key] = float(value)
            elif isinstance(default, bool):
                if not isinstance(value, bool):
                    raise ConfigError(f"controller parameter {key!r} must be true or false, "
                                      f"got {value!r}")
                typed[key] = value
            elif isinstance(default, int) and (isinstance(value, bool) or value != int(value)):
                raise ConfigError(f"controller parameter {key!r} must be an integer, got {value!r}")
            else:
                typed[key] = type(default)(value)
        params = cls(**typed)
        params.validate()
        return params

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming a value that would break the loop."""
        if self.planner not in PLANNERS:
            raise ConfigError(f"controller parameter planner must be one of {list(PLANNERS)}, "
                              f"got {self.planner!r}")
        if self.gains not in GAIN_DESIGNS:
            raise ConfigError(f"controller parameter gains must be one of {list(GAIN_DESIGNS)}, "
                              f"got {self.gains!r}")
        positive = ("mu", "stab_omega_rad_s", "pend_omega_rad_s", "split_lowpass_s",
                    "wheel_angle_max_rad", "wheel_rate_max_rad_s", "wheel_moment_max_nm",
                    "bush_vertical_stiffness_n_m", "bush_tilt_stiffness_nm_rad",
                    "joint_limit_horizon_s", "joint_acc_max_rad_s2", "wheel_bound_horizon_s",
                    "touchdown_force_n", "tilt_time_constant_s", "step_at_once_dcm_error_m",
                    "step_at_once_max_rise_m")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ConfigError(f"controller parameter {name} must be > 0, got "
                                  f"{getattr(self, name)!r}")
        for name in ("f_min_n", "yaw_gamma_m", "zmp_margin_m", "cmpl_limit_m",
                     "cmpl_feedback_gain", "cmpl_feedback_max_nm", "fallback_hold_ticks",
                     "gyro_jump_max_rad_s", "gyro_reject_max_ticks",
                     "fallback_kp_nm_rad", "fallback_kd_nms_rad", "late_touchdown_max_s",
                     "late_touchdown_depth_m", "step_out_double_support_s",
                     "step_at_once_glitch_ticks", "planner_latency_s"):
            if getattr(self, name) < 0:
                raise ConfigError(f"controller parameter {name} must be >= 0, got "
                                  f"{getattr(self, name)!r}")
