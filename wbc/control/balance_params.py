# SPDX-License-Identifier: Apache-2.0
"""Settings of the balance controller by concern, typed and checked: a wrong key or value
raises :class:`ConfigError` naming it.

A scenario (or a robot's tuning, :attr:`models.RobotSpec.tuning`) gives them as one table
per concern, each read by the stages that concern holds:

======================  =====================================================================
``[estimator]``         :class:`EstimatorParams`: the base estimate and the gyro's sanity check
``[contact]``           :class:`ContactParams`: friction, force floor, the soles' bushes
``[stabilizer]``        :class:`StabilizerParams`: Eq. 1's gains, the moment split, the
                        flywheel's range and its return to upright, the Sec. V feedback
``[qp]``                :class:`QpTaskGains`: the QP tasks' PD gains and joint-limit bounds
``[supervisors]``       :class:`SupervisorParams`: touchdown, the torque fallback, the step-out
                        and the step at once
``[planner]``           :class:`PlannerParams`: where the gait's searches run
======================  =====================================================================

Kept apart from :mod:`wbc.control.controller` so that scenarios can be checked without
Pinocchio.
"""

from __future__ import annotations

import math
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

from wbc.errors import ConfigError

__all__ = ["CONCERNS", "GAIN_DESIGNS", "PLANNERS", "BalanceParams", "ContactParams",
           "EstimatorParams", "PlannerParams", "QpTaskGains", "StabilizerParams",
           "SupervisorParams", "legacy_key"]

GAIN_DESIGNS = ("critical", "variable", "fixed")
"""Eq. 1's gain designs (:attr:`StabilizerParams.gains`)."""
PLANNERS = ("process", "inline")
"""Where the gait's searches run (:attr:`PlannerParams.mode`)."""


class _Section:
    """A concern's table: typed construction from a mapping and range checks."""

    table: ClassVar[str]
    positive: ClassVar[tuple[str, ...]] = ()
    non_negative: ClassVar[tuple[str, ...]] = ()

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]):
        hints = typing.get_type_hints(cls)
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ConfigError(f"unknown {cls.table} settings {unknown}; valid: {sorted(known)}")
        params = cls(**{k: _typed(f"{cls.table}.{k}", v, hints[k]) for k, v in values.items()})
        params.validate()
        return params

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming a value that would break the loop."""
        for name in self.positive:
            if not getattr(self, name) > 0:
                raise ConfigError(f"{self.table}.{name} must be > 0, got {getattr(self, name)!r}")
        for name in self.non_negative:
            if getattr(self, name) < 0:
                raise ConfigError(f"{self.table}.{name} must be >= 0, got "
                                  f"{getattr(self, name)!r}")


def _typed(key: str, value: Any, hint: Any) -> Any:
    """``value`` as the type ``hint`` says (bool, int, float, str, or ``float | None``)."""
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key} must be true or false, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key} must be a string, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{key} must be a number, got {value!r}")
    if hint is int:
        if value != int(value):
            raise ConfigError(f"{key} must be an integer, got {value!r}")
        return int(value)
    return float(value)  # float, or an optional float given (TOML has no null)


@dataclass(frozen=True, kw_only=True)
class EstimatorParams(_Section):
    """The floating-base estimate (:mod:`wbc.control.estimator`) and the gyro's check
    against the legs (:class:`wbc.control.supervisors.GyroCheck`).

    Attributes:
        tilt_time_constant_s: how slowly the estimated tilt follows the accelerometer (s).
        gyro_kinematics_onset_rad_s, gyro_kinematics_agree_rad_s,
            gyro_kinematics_agree_ticks,
            gyro_kinematics_load_ratio: the gyro checked against the stance legs
            (:class:`wbc.control.supervisors.GyroCheck`): with a foot down carrying more
            than this share of the weight, a reading (less its estimated bias) that jumped
            (below), or strays further than the onset from the rate the joint encoders give
            for such feet, is rejected, and the legs' rate used, until it is within the
            agreement again (rad/s). The onset is off by default: at the edge of the capture
            bound (push-in-place, 420 N) a loaded sole tips at up to 10 rad/s against the
            legs, and a 4 rad/s onset took that for a lie and the robot did not recover.
        gyro_jump_max_rad_s, gyro_reject_max_ticks: a gyro reading that differs from the
            last one accepted by more than this on an axis (rad/s in one tick: 1000 rad/s^2
            at 1 kHz, four times the largest change seen running and landing) is a spike:
            rejected until it agrees with the legs, or with no loaded foot down the last
            one accepted used, for at most this many ticks in a row (a real change that
            fast is then taken).
        touchdown_settle_s: a landing foot is followed, not held, this long after its
            touchdown while another foot holds the base (s), and off a flat floor the
            touchdown's hold follows it as long: longer where soles land on edges and
            corners and settle over tens of milliseconds (rough ground).
    """

    table: ClassVar[str] = "estimator"
    positive: ClassVar[tuple[str, ...]] = ("tilt_time_constant_s",)
    non_negative: ClassVar[tuple[str, ...]] = (
        "gyro_kinematics_onset_rad_s", "gyro_kinematics_agree_rad_s",
        "gyro_kinematics_load_ratio", "gyro_kinematics_agree_ticks", "gyro_jump_max_rad_s",
        "gyro_reject_max_ticks", "touchdown_settle_s")

    tilt_time_constant_s: float = 1.0
    gyro_kinematics_onset_rad_s: float = math.inf
    gyro_kinematics_agree_rad_s: float = 1.0
    gyro_kinematics_agree_ticks: int = 5
    gyro_kinematics_load_ratio: float = 0.4
    gyro_jump_max_rad_s: float = 1.0
    gyro_reject_max_ticks: int = 20
    touchdown_settle_s: float = 0.02


@dataclass(frozen=True, kw_only=True)
class ContactParams(_Section):
    """The soles' contact as the QP sees it (:mod:`wbc.control.qp.contact`).

    Attributes:
        mu: friction coefficient of the pyramids.
        f_min_n: smallest vertical force per sole corner (N).
        yaw_gamma_m: yaw moment bound per unit vertical force (m).
        bush: the robot has compliant sole bushes (of the stiffnesses below); set from the
            scenario's ``sim.bush``.
        bush_compensation: with a bush, offset the stance-foot targets by the deformation the
            desired wrench causes (Sec. V, last paragraph).
        bush_vertical_stiffness_n_m, bush_tilt_stiffness_nm_rad: the bush the controller
            assumes.
        flat_floor: the feet stand and land on a level floor at height 0: the estimator
            anchors each landed foot at height 0 and the touchdown holds it there, level (no
            drift of the base's height over the steps). Off (a scenario with terrain, known
            or not): a foot is held, and the gait's next footholds planned
            (:class:`gait.ground.GroundOverlay`), where it touched down.
    """

    table: ClassVar[str] = "contact"
    positive: ClassVar[tuple[str, ...]] = ("mu", "bush_vertical_stiffness_n_m",
                                           "bush_tilt_stiffness_nm_rad")
    non_negative: ClassVar[tuple[str, ...]] = ("f_min_n", "yaw_gamma_m")

    mu: float = 0.7
    f_min_n: float = 3.0
    yaw_gamma_m: float = 0.02
    bush: bool = False
    bush_compensation: bool = True
    bush_vertical_stiffness_n_m: float = 2.0e5
    bush_tilt_stiffness_nm_rad: float = 3.0e3
    flat_floor: bool = True


@dataclass(frozen=True, kw_only=True)
class StabilizerParams(_Section):
    """The posture stabilizer (Eq. 1) and the split of its moment between ground reaction,
    pendulum and flywheel (Sec. III-VI; :mod:`wbc.control.moment_split`).

    Attributes:
        stab_omega_rad_s: closed-loop frequency of the critical-damping design of Eq. 1.
        gains: Eq. 1's gain design while running: ``critical`` (Eq. 1's constant critical
            damping at ``stab_omega_rad_s``, blind to the vertical motion), ``variable``
            (Eq. 27, from the running gait's vertical acceleration, the divergent component
            decaying at ``stab_omega_rad_s``) or ``fixed`` (Eq. 28); walking and standing
            always use ``critical``.
        pend_omega_rad_s: closed-loop frequency of the model pendulum's own stabilization
            (Eq. 5).
        model_zmp: route what the feet cannot take to the pendulum and flywheel; off = ground
            reaction force control only.
        zmp_margin_m: margin from the sole edge the split prediction keeps (m).
        cmpl_limit_m: if > 0, the split treats the ground-reaction moment as limited to this
            equivalent ZMP offset from the desired ZMP (m), as in the paper's Fig. 14
            experiment: the rest is routed to model ZMP control. (The QP's own bound on
            M_cmpl is the support polygon, through ``f_z >= f_min`` per corner.)
        split_lowpass_s: time constant of the pendulum/flywheel frequency split (s).
        cmpl_feedback_gain: ground-reaction moment feedback rate (1/s): 0 disables Sec. V.
        cmpl_feedback_max_nm: clamp of the feedback correction (Nm).
        wheel_angle_max_rad, wheel_rate_max_rad_s, wheel_moment_max_nm: the upper body's
            range as the flywheel (rad, rad/s, Nm).
        wheel_bound_horizon_s: horizon of the flywheel's angle and rate range as moment
            bounds (s).
        wheel_kp, wheel_kd: return of the upper body to upright (1/s^2, 1/s).
        wheel_pitch_kp, wheel_pitch_kd: the return's gains about the pitch axis alone (forward
            and backward lean; ``None``: ``wheel_kp``, ``wheel_kd``): a push from behind that
            needs steps is recovered by a stiff pitch return, a side push by a soft roll one.
    """

    table: ClassVar[str] = "stabilizer"
    positive: ClassVar[tuple[str, ...]] = (
        "stab_omega_rad_s", "pend_omega_rad_s", "split_lowpass_s", "wheel_angle_max_rad",
        "wheel_rate_max_rad_s", "wheel_moment_max_nm", "wheel_bound_horizon_s")
    non_negative: ClassVar[tuple[str, ...]] = (
        "zmp_margin_m", "cmpl_limit_m", "cmpl_feedback_gain", "cmpl_feedback_max_nm")

    stab_omega_rad_s: float = 4.0
    gains: str = "critical"
    pend_omega_rad_s: float = 1.5
    model_zmp: bool = True
    zmp_margin_m: float = 0.01
    cmpl_limit_m: float = 0.0
    split_lowpass_s: float = 0.3
    cmpl_feedback_gain: float = 20.0
    cmpl_feedback_max_nm: float = 20.0
    wheel_angle_max_rad: float = 0.35
    wheel_rate_max_rad_s: float = 2.0
    wheel_moment_max_nm: float = 60.0
    wheel_bound_horizon_s: float = 0.2
    wheel_kp: float = 25.0
    wheel_kd: float = 10.0
    wheel_pitch_kp: float | None = None
    wheel_pitch_kd: float | None = None

    def validate(self) -> None:
        super().validate()
        if self.gains not in GAIN_DESIGNS:
            raise ConfigError(f"stabilizer.gains must be one of {list(GAIN_DESIGNS)}, got "
                              f"{self.gains!r}")


@dataclass(frozen=True, kw_only=True)
class QpTaskGains(_Section):
    """The whole-body QP's task gains and joint-limit bounds (:mod:`wbc.control.task_targets`,
    :mod:`wbc.control.terms`); the tasks' weights are :class:`~wbc.control.qp.formulation.
    QpWeights`.

    Attributes:
        com_height_kp, com_height_kd: CoM height PD (1/s^2, 1/s).
        foot_kp, foot_kd: foot pose PD (1/s^2, 1/s).
        posture_kp, posture_kd: joint posture PD (1/s^2, 1/s).
        joint_limit_horizon_s: horizon of the joint-limit acceleration bounds (s).
        joint_acc_max_rad_s2: largest joint acceleration those bounds allow (rad/s^2).
        momentum_weight: weight of the task that steers the whole body's angular momentum
            about the CoM (about world x and y) in support toward the gait model's: the
            rate ``L'_plan + momentum_rate_1_s (L_plan - L)`` (0: no such task), so that the
            robot lifts off with the momentum the plan has and the flight does not turn it.
        momentum_rate_1_s: that task's rate (1/s).
        upper_body_flight_weight: the upper body task's weight while the gait plans no foot
            on the ground (``None``: :attr:`~wbc.control.qp.formulation.QpWeights.
            upper_body`, as on the ground). In flight the swing feet's tracking and the
            upper body compete for the legs' momentum, which nothing outside changes.
    """

    table: ClassVar[str] = "qp"
    positive: ClassVar[tuple[str, ...]] = ("joint_limit_horizon_s", "joint_acc_max_rad_s2",
                                           "momentum_rate_1_s")
    non_negative: ClassVar[tuple[str, ...]] = ("momentum_weight",)

    com_height_kp: float = 100.0
    com_height_kd: float = 20.0
    foot_kp: float = 400.0
    foot_kd: float = 40.0
    posture_kp: float = 50.0
    posture_kd: float = 14.0
    joint_limit_horizon_s: float = 0.05
    joint_acc_max_rad_s2: float = 500.0
    upper_body_flight_weight: float | None = None
    momentum_weight: float = 0.0
    momentum_rate_1_s: float = 30.0

    def validate(self) -> None:
        super().validate()
        if self.upper_body_flight_weight is not None and not self.upper_body_flight_weight > 0:
            raise ConfigError(f"qp.upper_body_flight_weight must be > 0 (or unset), got "
                              f"{self.upper_body_flight_weight!r}")


@dataclass(frozen=True, kw_only=True)
class SupervisorParams(_Section):
    """The supervisors (:mod:`wbc.control.supervisors`): touchdown, the torque fallback, the
    step-out standing and the step at once walking.

    Attributes:
        touchdown_force_n, touchdown_height_m: a descending swing foot planned lower than
            this height whose sensor reads more than this vertical force has landed early.
        late_touchdown_max_s, late_touchdown_depth_m: a foot the plan puts down while its
            sensor reads no more than ``touchdown_force_n`` keeps swinging, down towards this
            depth below its planned landing (m), until it is loaded or for at most this
            long (s); 0 s: the plan's touchdown is taken as it is.
        fallback_hold_ticks: failed ticks that reuse the last good torques before damping.
        fallback_kp_nm_rad, fallback_kd_nms_rad: the damped posture hold after that.
        step_out: standing, step when the measured divergent component leaves the support
            polygon (:mod:`wbc.control.step_out`); off = the stand holds or falls.
        step_out_margin_m: how far beyond the polygon (m) the divergent component may go
            before the robot steps: what the flywheel can still hold.
        step_out_double_support_s: the weight shift to the stance foot before the swing foot
            lifts (s), the first step's double support.
        step_out_min_gain_m, step_out_no_gain_margin_m: a step is taken at
            ``step_out_margin_m`` only if it reaches at least this much further (m; negative:
            less far) along the divergent component's direction than the feet do
            (:func:`wbc.control.step_out.one_step_gain_m`, with the step's shortest time:
            the weight shift and the shortest single support); else (sideways) the feet and
            the flywheel hold on until the divergent component is this far beyond the
            polygon (m; 0: at its edge, where no moment of the feet can bring it back).
        step_at_once: walking, hand a push to the gait generator's model at once when the
            divergent component measured is ``step_at_once_dcm_error_m`` (m) off the model's:
            the step search then moves the landing and the touchdown, and may cut the double
            support short, on that tick (:meth:`gait.generator.WalkingPatternGenerator.
            absorb_push`); off, or without model ZMP control or step changes, the push
            reaches the model only through M_virtual.
        step_at_once_max_rise_m, step_at_once_glitch_ticks: an error that grew by more than
            ``step_at_once_max_rise_m`` (m) in one tick is a glitch of the estimate (the
            impact of a bouncing stance foot) until it has stayed beyond the threshold for
            ``step_at_once_glitch_ticks`` ticks; a push's error, which grows smoothly (about
            6 mm a tick for 1000 N on biped130), is handed over at once.
    """

    table: ClassVar[str] = "supervisors"
    positive: ClassVar[tuple[str, ...]] = ("touchdown_force_n", "step_at_once_dcm_error_m",
                                           "step_at_once_max_rise_m")
    non_negative: ClassVar[tuple[str, ...]] = (
        "late_touchdown_max_s", "late_touchdown_depth_m", "fallback_hold_ticks",
        "fallback_kp_nm_rad", "fallback_kd_nms_rad", "step_out_double_support_s",
        "step_at_once_glitch_ticks")

    touchdown_force_n: float = 20.0
    touchdown_height_m: float = 0.01
    late_touchdown_max_s: float = 0.1
    late_touchdown_depth_m: float = 0.02
    fallback_hold_ticks: int = 20
    fallback_kp_nm_rad: float = 300.0
    fallback_kd_nms_rad: float = 20.0
    step_out: bool = True
    step_out_margin_m: float = -0.03
    step_out_double_support_s: float = 0.05
    step_out_min_gain_m: float = -0.03
    step_out_no_gain_margin_m: float = 0.0
    step_at_once: bool = True
    step_at_once_dcm_error_m: float = 0.06
    step_at_once_max_rise_m: float = 0.02
    step_at_once_glitch_ticks: int = 3


@dataclass(frozen=True, kw_only=True)
class PlannerParams(_Section):
    """Where the gait's step searches run (:mod:`gait.planner`).

    Attributes:
        mode: ``process`` (a process of its own, beside the loop) or ``inline`` (in the
            loop's process).
        latency_s: the time from a search's start to the step's change (s of simulated time,
            rounded to ticks; 0: at once, in the tick that started it).
    """

    table: ClassVar[str] = "planner"
    non_negative: ClassVar[tuple[str, ...]] = ("latency_s",)

    mode: str = "process"
    latency_s: float = 0.002

    def validate(self) -> None:
        super().validate()
        if self.mode not in PLANNERS:
            raise ConfigError(f"planner.mode must be one of {list(PLANNERS)}, got {self.mode!r}")


CONCERNS: dict[str, type[_Section]] = {
    section.table: section for section in (EstimatorParams, ContactParams, StabilizerParams,
                                           QpTaskGains, SupervisorParams, PlannerParams)}
"""The balance controller's settings tables, by name."""


@dataclass(frozen=True)
class BalanceParams:
    """All settings of the balance controller, one section per concern (module docstring)."""

    estimator: EstimatorParams = field(default_factory=EstimatorParams)
    contact: ContactParams = field(default_factory=ContactParams)
    stabilizer: StabilizerParams = field(default_factory=StabilizerParams)
    qp: QpTaskGains = field(default_factory=QpTaskGains)
    supervisors: SupervisorParams = field(default_factory=SupervisorParams)
    planner: PlannerParams = field(default_factory=PlannerParams)

    @classmethod
    def from_tables(cls, tables: Mapping[str, Mapping[str, Any]]) -> BalanceParams:
        """The settings from ``{concern: {key: value}}`` (any concern left out: defaults)."""
        unknown = sorted(set(tables) - set(CONCERNS))
        if unknown:
            raise ConfigError(f"unknown balance-controller tables {unknown}; valid: "
                              f"{sorted(CONCERNS)}")
        return cls(**{name: section.from_dict(tables.get(name, {}))
                      for name, section in CONCERNS.items()})


_RENAMED = {"planner": "planner.mode", "planner_latency_s": "planner.latency_s"}


def legacy_key(name: str) -> str | None:
    """The ``concern.key`` of a setting a scenario used to give in its ``controller_params``
    table (``"cmpl_limit_m"`` -> ``"stabilizer.cmpl_limit_m"``), or ``None`` if there was no
    such setting."""
    if name in _RENAMED:
        return _RENAMED[name]
    for table, section in CONCERNS.items():
        if name in {f.name for f in fields(section)}:
            return f"{table}.{name}"
    return None
