# SPDX-License-Identifier: Apache-2.0
"""Real-time running pattern generator (paper Sec. VI-VII, VIII-B): the walking generator's
counterpart for a gait with flight phases, tick by tick in the control loop.

The model is the pendulum of :mod:`gait.running_cycle` (one mass, the robot's): vertically it
follows a planned height profile, horizontally ``x'' = a(t) (x - p)`` with
``a = (g + z'') / z`` (0 in flight: ballistic), the ZMP ``p`` held over each tick, and a
virtual moment ``M_virtual`` (Sec. VI-B) from the controller accelerates it in support. The
gait is a chain of *segments*, each planned when it starts:

* ``launch``: from standing, a double support that hands the ZMP to the first support foot at
  the standing height, then a single support whose height rises by a quintic from rest to the
  running lift-off state (height ``z_td``, rising at ``g T_flight / 2``, force zero), then a
  flight;
* ``run``: one step of the cyclic running gait (:class:`gait.running_cycle.RunningCycle` at the
  step's speed): a half-sine vertical force over the support, a ballistic flight;
* ``land``: from a flight, a single support whose height falls by a quintic from the touchdown
  state to the standing height at rest, the other foot landing beside it at the support's end,
  then a double support that hands the ZMP to the middle of the feet;
* ``walk-on``: from a flight, a single support whose height falls by a quintic to the
  standing height at rest while the other foot lands a walking step ahead at its end: there
  the run hands over to the walking generator (:class:`WalkHandover`), when the command's
  speed is below its walk-run speed and the run has slowed to it. The other way, a walking
  step's start launches a run (:meth:`RunningPatternGenerator.start_from_walk`: the launch's
  double support from the walking ZMP, at the walking speed);
* ``stand``: the ZMP returns the pendulum's divergent component to the middle of the feet.

Each segment's support ZMP is shifted by its **boundary condition** (Eq. 17-18, the running
counterpart of the walking generator's Eq. 6): the state at the segment's end, affine in the
shifts, is brought onto the next step of the cyclic gait: its divergent component (one shift
per axis: ``run``, ``land``, ``walk-on``: the walking gait's, see :meth:`_walk_on_segment`),
or the whole state (the launch, whose double support's ZMP also
bulges by a second parameter). The shifts are clipped to the sole; while ``M_virtual`` acts the
rest of the segment is replanned from the pendulum as it is every ``replan_period_s``.

The swing feet land on their points at rest horizontally (a quintic from wherever the foot is)
and vertically at ``touchdown_speed_m_s`` down, after a profile through the swing's apex at
mid-swing (:func:`gait.trajectories.running_swing`). The model holds the feet's masses
(Eq. 11's ``M_feet``, ``feet_momentum``): their angular momentum rate about the CoM, which
the ground carries in support, moves the pivot the CoM turns about away from the ZMP
(:meth:`RunningPatternGenerator._plan_feet_momentum`; the cyclic gait's the same,
:attr:`gait.running_cycle.RunningCycle.pivot_offset`), and the reference hands it to the
controller, whose flywheel then takes only the rest (and, in flight, the legs' whole swing:
the flywheel of the paper's running model, Sec. VI-C, Fig. 8).

Straight running only (no turning or side-stepping): the steps go along the initial heading.
Frames: world, z up, ground at z = 0; feet poses are sole centres (x, y, yaw), 0 = left,
1 = right. Only numpy is imported (and :mod:`gait`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from gait.reference import GaitReference
from gait.interface import step_change_record
from gait.lipm import GRAVITY_M_S2, natural_frequency
from gait.params import GaitParams
from gait.pendulum import pendulum_step, pendulum_transitions
from gait.planner import InlinePlanner, Job, ProcessPlanner
from gait.reduced_models import (angular_momentum_rate_point_masses, feet_momentum_pivot,
                                 straight_com_path)
from gait.replan import VirtualMomentReplans
from gait.running_cycle import RunningCycle
from gait.step_plan import MoveCommand
from gait.trajectories import eval_quintic, quintic_between, running_swing
from gait.variable_gains import fixed_gains, gait_variable_gains

__all__ = ["FLYWHEEL_DRIVES", "RunCommand", "RunningParams", "RunningPatternGenerator",
           "WalkHandover"]

FLYWHEEL_DRIVES = ("off", "flight", "always")
"""When the running model's flywheel turns (:attr:`RunningParams.flywheel`)."""


@dataclass(frozen=True)
class RunCommand:
    """A command to run straight ahead.

    Attributes:
        speed_m_s: forward speed (m/s), >= 0.
        step_s: one step, support plus flight (s).
        flight_s: the flight of each step (s), > 0 and shorter than ``step_s``.
        walk_run_speed_m_s: the speed at which walking and running hand over (m/s): a run
            whose command falls below it slows to it and walks on from a walking step at it
            (:attr:`RunningPatternGenerator.handover`); the controller walks up to it from
            standing. 0 (the default): a run starts and ends standing.
        walk_double_support_s: the double support of those walking steps (s); they take
            ``step_s`` each.
    """

    speed_m_s: float = 0.0
    step_s: float = 0.36
    flight_s: float = 0.06
    walk_run_speed_m_s: float = 0.0
    walk_double_support_s: float = 0.1

    @property
    def support_s(self) -> float:
        return self.step_s - self.flight_s

    def validate(self, max_length_m: float) -> None:
        """Raise ``ValueError`` naming the value that makes the command infeasible."""
        if not self.speed_m_s >= 0:
            raise ValueError(f"speed_m_s must be >= 0, got {self.speed_m_s!r}")
        if not 0 < self.flight_s < self.step_s:
            raise ValueError(f"flight_s={self.flight_s!r} must be > 0 and shorter than "
                             f"step_s={self.step_s!r}")
        if not 0 <= self.walk_double_support_s < self.step_s:
            raise ValueError(f"walk_double_support_s={self.walk_double_support_s!r} must be >= 0 "
                             f"and shorter than step_s={self.step_s!r}")
        if not self.walk_run_speed_m_s >= 0:
            raise ValueError(f"walk_run_speed_m_s must be >= 0, got {self.walk_run_speed_m_s!r}")
        name, speed = max(("speed_m_s", self.speed_m_s),
                          ("walk_run_speed_m_s", self.walk_run_speed_m_s), key=lambda c: c[1])
        length = speed * self.step_s
        if length > max_length_m:
            raise ValueError(f"{name}={speed!r} needs steps of {length:.3f} m, beyond "
                             f"the step-length limit {max_length_m} m at step_s={self.step_s}")


@dataclass(frozen=True, kw_only=True)
class RunningParams(GaitParams):
    """Settings of the running generator: :class:`gait.params.GaitParams` (with walking's
    defaults: a scenario that walks and runs gives one value to both) and these.

    One default differs, measured: ``min_width_m`` 0.1 (walking's 0.12). Running at 1 m/s, a
    100 Nm sideways virtual moment for 100 ms needs the landing foot that close to the
    support foot: with 0.12 the model diverges (``tests/test_running_generator.py``'s side
    push), with 0.1 it comes back over its feet.

    Attributes:
        height_drop_m: the running touchdown height is this far below the standing one (m).
        launch_double_support_s: the launch's double support (s).
        touchdown_speed_m_s: the swing foot's downward speed when it reaches the ground at
            the planned touchdown (m/s; horizontally it lands at rest). A foot that lands at
            rest vertically too hovers the last millimetre for tens of milliseconds, and its
            tracking lag of about a millimetre then puts it down early, eating the flight.
        max_length_m: longest step (m).
        step_timing_changes: when the landing point's move is clipped by the step limits
            and leaves the divergent component off the cycle, lift off earlier (Sec. VI-A's
            step duration change, with the flight inside the step): the rest of the support
            is searched, shortened in ``timing_search_step_s`` steps down to
            ``min_support_s``, for the least residual.
        min_support_s: the shortest running support a timing change leaves (s).
        max_force_ratio: a timing change whose support needs a larger vertical force (over
            the weight) is not taken.
        timing_search_step_s: the support durations searched are this far apart (s).
        max_width_m: the landing foot's lateral distance from the support foot stays below
            this (m): no crossed legs (and above ``min_width_m``).
        feet_momentum: the model holds the feet's masses (``foot_mass_kg``, Eq. 11's
            ``M_feet``): their angular momentum rate about the CoM is planned, and carried
            by the ground in support (:meth:`RunningPatternGenerator._plan_feet_momentum`);
            off: the pendulum alone, the legs' swing left to the controller's flywheel.
        max_pivot_offset_m: the ground carries the feet's angular momentum rate up to a
            pivot this far from the ZMP (m, per axis; the rest is the flywheel's): near a
            running support's ends the vertical force goes to zero, and so does what it can
            carry. 0.2 m measured: with 0.1 m and the flywheel ``always`` the 120 N side push
            at 6 km/h fell (the flywheel turned 5 deg back).
        flywheel: the model's flywheel, the reference's desired upper-body tilt (Sec. VI-C,
            Fig. 8): it turns against the feet's angular momentum rate the ground does not
            carry: in flight all of it (in the air the momentum is conserved, so the upper
            body must take the legs' swing: "the flywheel accelerates around the flight
            phases", Fig. 15) and in support what the pivot's bound leaves, where the
            vertical force is small (``always``, the paper's first rule of Sec. VI-C); in
            flight only (``flight``); or not at all (``off``: the upper body planned
            upright). Measured in docs/results.md (running): ``always`` holds the upper body
            best at 4.5-6 km/h.
        flywheel_inertia_kgm2: the upper body's inertia about world x and y (kg m^2, a
            robot fact: :meth:`wbc.control.robot_model.RobotModel.upper_body_inertia`; an
            axis without it has no flywheel).
        flywheel_return_rad_s: the flywheel's return to upright, critically damped at this
            rate (rad/s).
    """

    min_width_m: float = 0.1
    height_drop_m: float = 0.02
    launch_double_support_s: float = 0.4
    touchdown_speed_m_s: float = 0.2
    max_length_m: float = 0.3
    step_timing_changes: bool = True
    min_support_s: float = 0.2
    max_force_ratio: float = 3.0
    timing_search_step_s: float = 0.01
    max_width_m: float = 0.35
    feet_momentum: bool = True
    max_pivot_offset_m: float = 0.2
    flywheel: str = "always"
    flywheel_inertia_kgm2: tuple[float, float] = (0.0, 0.0)
    flywheel_return_rad_s: float = 20.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.flywheel not in FLYWHEEL_DRIVES:
            raise ValueError(f"flywheel must be one of {list(FLYWHEEL_DRIVES)}, got "
                             f"{self.flywheel!r}")

    @property
    def touchdown_height_m(self) -> float:
        return self.com_height_m - self.height_drop_m


@dataclass(frozen=True)
class WalkHandover:
    """Where a run hands over to walking (:attr:`RunningPatternGenerator.handover`): at the
    start of a walking step's double support, the swing foot just landed.

    Attributes:
        time_s: the handover's tick (s).
        support: the foot that has just landed and supports the walking step (0 left, 1 right).
        feet: (2, 3) the sole centres (x, y, yaw), both on the ground.
        com_m, com_vel_m_s: (2,) the pendulum's (the CoM's) horizontal state (m, m/s), at the
            standing height with no vertical velocity.
        zmp_m: (2,) the desired ZMP at the handover (world, m): the walking step's double
            support starts from it.
        speed_m_s: the speed walked at (the command's ``walk_run_speed_m_s``).
        command_speed_m_s: the commanded speed to walk toward (0 when stopping).
        stopping: the run was stopped: walk to a stand.
        step_s, double_support_s: the walking steps' timing (the command's, s).
    """

    time_s: float
    support: int
    feet: np.ndarray
    com_m: np.ndarray
    com_vel_m_s: np.ndarray
    zmp_m: np.ndarray
    speed_m_s: float
    command_speed_m_s: float
    stopping: bool
    step_s: float
    double_support_s: float


@dataclass
class _Segment:
    """One planned segment, sampled per tick (``n`` ticks from ``start_tick``)."""

    kind: str
    index: int
    start_tick: int
    n: int
    support: int  # the foot that supports (-1: both, standing)
    z: np.ndarray  # (n, 3) height, vertical velocity, vertical acceleration
    stiffness: np.ndarray  # (n,) a = (g + z'') / z at each tick's midpoint (1/s^2)
    zmp: np.ndarray  # (n, 2) the unshifted desired ZMP (world)
    masks: np.ndarray  # (n, k) each boundary parameter's share of the ZMP per tick
    feet: np.ndarray  # (n + 1, 2, 3, 3) per foot: position, velocity, acceleration (world),
    # the last sample at the segment's end (the next segment's start)
    contact: np.ndarray  # (n, 2)
    phase: list[str]  # per tick
    landing: np.ndarray  # (2, 3) where each foot stands or lands next (x, y, yaw)
    target: np.ndarray  # (2 axes, 2) state at the end to match, world
    target_rows: np.ndarray  # (2,) the divergent component's row of (position, velocity)
    full_state: bool  # match the whole state while two parameters act, else the divergent
    limits: np.ndarray  # (k, 2) largest |parameter| per axis
    params: np.ndarray  # (k, 2) boundary parameters (x, y)
    A: np.ndarray | None = None
    b: np.ndarray | None = None
    products: tuple[np.ndarray, np.ndarray] | None = None  # see _products
    swing: int = -1  # the foot that lands at the segment's end (-1: none that can move)
    swing_apex_s: float = 0.0  # its apex, from the segment's start (s)
    speed: float = 0.0  # the segment's running speed (m/s)
    support_end: int = 0  # ticks of the shifted support ZMP (set by _begin from the masks)
    gains: tuple | None = None  # ((design, rate), (k_x, k_v)) per tick, when asked for
    # the feet's angular momentum rate about the CoM (n, 3; Nm, world) and the pivot's offset
    # from the ZMP it makes the CoM move about (n, 2; m): _plan_feet_momentum
    feet_momentum_rate: np.ndarray | None = None
    pivot_offset: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.feet_momentum_rate is None:
            self.feet_momentum_rate = np.zeros((self.n, 3))
        if self.pivot_offset is None:
            self.pivot_offset = np.zeros((self.n, 2))

    @property
    def end_tick(self) -> int:
        return self.start_tick + self.n


@dataclass
class _LandingSupport:
    """The single support after a flight (:meth:`RunningPatternGenerator.
    _support_after_flight`): its ``n`` ticks' height states ``z`` (n, 3) and ZMP (n, 2), the
    whole segment's feet samples and contact (the support's rows filled), the landing poses,
    the support foot's position and the swing's apex time (s before the support's end)."""

    n: int
    z: np.ndarray
    zmp: np.ndarray
    feet: np.ndarray
    contact: np.ndarray
    landing: np.ndarray
    f_support: np.ndarray
    apex_s: float


class RunningPatternGenerator:
    """See the module docstring.

    Args:
        params: :class:`RunningParams`.
        dt_s: control period (s).
        feet: (2, 3) the standing feet's sole centres as (x, y, yaw).
        com_m, com_vel_m_s: (2,) the pendulum's horizontal position and velocity now.
        time_s: the time of the first tick (s).
        walk_target: ``(feet, landed, command) -> (value, w)``, the walking gait's condition
            ``c + c' / w = value`` on the CoM at a walking step's start (feet (2, 3) at rest,
            foot ``landed`` just down, ``command`` a :class:`gait.step_plan.MoveCommand`):
            the walking generator's :meth:`~gait.generator.WalkingPatternGenerator.
            walk_on_target`, which the walk-on segment aims at. Default: the linear
            pendulum's closed form (see :meth:`_walk_on_segment`).
        planner: where the cyclic gaits of speeds ahead are built (:mod:`gait.planner`;
            default: in this process, when asked for).
    """

    def __init__(self, params: RunningParams, dt_s: float, feet: np.ndarray,
                 com_m: np.ndarray, com_vel_m_s: np.ndarray | None = None, time_s: float = 0.0,
                 walk_target=None, planner: InlinePlanner | ProcessPlanner | None = None):
        self.p, self.dt = params, dt_s
        self.m = params.total_mass_kg
        self._feet_in_model = params.feet_momentum and params.foot_mass_kg > 0.0
        self._flywheel_on = (params.flywheel != "off" and self._feet_in_model
                             and max(params.flywheel_inertia_kgm2) > 0.0)
        # the model's flywheel, the upper body's desired tilt (about world x, y): angle (rad),
        # rate (rad/s), acceleration (rad/s^2)
        self.wheel = np.zeros((3, 2))
        self.h0 = params.com_height_m
        self.omega0 = natural_frequency(self.h0)
        self.feet0 = np.asarray(feet, float).copy()
        self.yaw0 = float(np.mean(self.feet0[:, 2]))
        self.heading = np.array([math.cos(self.yaw0), math.sin(self.yaw0)])
        self.left_dir = np.array([-self.heading[1], self.heading[0]])
        self.x = np.asarray(com_m, float)[:2].copy()
        self.xdot = (np.zeros(2) if com_vel_m_s is None else np.asarray(com_vel_m_s, float)[:2].copy())
        self.t0, self.tick = time_s, 0
        self.replan_log: list[tuple[str, float]] = []
        self.landing_changes: list[dict] = []  # one record per moved landing point
        self.handover: WalkHandover | None = None  # set when the run has walked on
        self._walk_target = walk_target
        self._command: RunCommand | None = None
        self._speed = 0.0
        self._stopping = False
        self._replans = VirtualMomentReplans(params.virtual_moment_deadband_nm,
                                             params.virtual_moment_hold_s,
                                             params.replan_period_s, dt_s)
        # the feet's position, velocity and acceleration where the next segment starts
        self._feet_now = np.zeros((2, 3, 3))
        self._feet_now[:, 0, :2] = self.feet0[:, :2]
        self._cycles: dict[tuple[float, float, float], RunningCycle] = {}
        self.planner = planner or InlinePlanner()
        self._prefetched: dict = {}  # cycles being built ahead: (ticket, job) by key
        self._transitions: dict[bytes, tuple] = {}
        self._seg = self._stand_segment(0, 0)

    # -- commands --------------------------------------------------------------------------

    def start(self, command: RunCommand, first_support: str = "left") -> None:
        """Start running from standing (the launch is planned from the next tick)."""
        command.validate(self.p.max_length_m)
        if self._seg.kind != "stand":
            raise RuntimeError("start() while running: use set_command()")
        self._command, self._stopping = command, False
        self._speed = 0.0
        support = 0 if first_support == "left" else 1
        self._begin(self._launch_segment(self._seg.index + 1, self.tick, support))

    def start_from_walk(self, command: RunCommand, support: int, zmp_m: np.ndarray,
                        speed_m_s: float, double_support_s: float) -> None:
        """Run on from a walking step's start (the generator built on its feet, both down, and
        its CoM state): a launch whose double support of ``double_support_s`` hands the ZMP
        from ``zmp_m`` (the walking ZMP now) to the ``support`` foot, at ``speed_m_s``."""
        command.validate(self.p.max_length_m)
        if self._seg.kind != "stand" or self.tick:
            raise RuntimeError("start_from_walk() on a generator that has moved")
        self._command, self._stopping = command, False
        self._begin(self._launch_segment(self._seg.index + 1, self.tick, support,
                                         start_zmp=zmp_m, double_support_s=double_support_s,
                                         speed_m_s=speed_m_s))

    def set_command(self, command: RunCommand) -> None:
        """A new speed (and step timing) from the next step on."""
        command.validate(self.p.max_length_m)
        self._command = command

    def stop(self) -> None:
        """Slow down to running in place, then land and stand with the feet side by side."""
        self._stopping = True

    # -- per tick --------------------------------------------------------------------------

    @property
    def time_s(self) -> float:
        return self.t0 + self.tick * self.dt

    kind = "run"  # gait.interface.Gait

    @property
    def running(self) -> bool:
        return self._seg.kind != "stand"

    @property
    def moving(self) -> bool:
        """Whether it runs (``False``: it stands)."""
        return self.running

    def records(self, name: str) -> list[dict]:
        """``"landing_changes"``: :attr:`landing_changes`; a run changes no walking step."""
        return self.landing_changes if name == "landing_changes" else []

    @property
    def dcm_target(self) -> np.ndarray:
        """The divergent point the current segment's boundary condition aims at (world, m)."""
        return self._seg.target @ self._seg.target_rows

    def _row(self) -> int:
        return min(self.tick - self._seg.start_tick, self._seg.n - 1)

    def _zmp_now(self, i: int) -> np.ndarray:
        seg = self._seg
        if seg.kind == "stand":
            rest = seg.zmp[0]
            q = self.x + self.xdot / self.omega0
            return rest + (1.0 + self.p.stand_dcm_rate_rad_s / self.omega0) * (q - rest)
        return seg.zmp[i] + seg.masks[i] @ seg.params

    def reference(self) -> GaitReference:
        """The gait at the current tick (before this tick's ``M_virtual`` acts)."""
        seg, i = self._seg, self._row()
        p = self._zmp_now(i)
        z, zd, zdd = seg.z[i]
        a = (GRAVITY_M_S2 + zdd) / z
        pivot = p + seg.pivot_offset[i]
        feet = seg.feet[i]
        yaw = self.feet0[:, 2].copy()
        return GaitReference(
            time_s=self.time_s, phase=seg.phase[i], step_index=seg.index,
            com_m=np.array([self.x[0], self.x[1], z]),
            com_vel_m_s=np.array([self.xdot[0], self.xdot[1], zd]),
            com_acc_m_s2=np.array([*(a * (self.x - pivot)), zdd]),
            pendulum_m=self.x.copy(), pendulum_vel_m_s=self.xdot.copy(),
            dcm_m=self.x + self.xdot / self.omega0, zmp_m=p,
            feet_pos_m=feet[:, 0].copy(), feet_vel_m_s=feet[:, 1].copy(),
            feet_acc_m_s2=feet[:, 2].copy(), feet_yaw_rad=yaw, feet_yaw_rate_rad_s=np.zeros(2),
            feet_yaw_acc_rad_s2=np.zeros(2), contact=seg.contact[i].copy(),
            landing_m=seg.landing.copy(), body_yaw_rad=self.yaw0, body_yaw_rate_rad_s=0.0,
            angular_momentum_rate_nm=seg.feet_momentum_rate[i].copy(),
            angular_momentum_nms=self._momentum_now(seg, i, zd),
            upper_body_tilt_rad=self.wheel[0].copy(),
            upper_body_tilt_rate_rad_s=self.wheel[1].copy(),
            upper_body_tilt_acc_rad_s2=self.wheel[2].copy())

    def stabilizing_gains(self, design: str, rate_rad_s: float) -> tuple[float, float] | None:
        """Eq. 1's gains at this tick (k_x in N, k_v in N s, the controller's sign: ``M_stab =
        k_x x_err + k_v x'_err`` pushes the CoM back) for ``design`` ``variable`` (Eq. 27)
        or ``fixed`` (Eq. 28), from the current segment's vertical acceleration with the
        divergent component (or the critically damped error) decaying at ``rate_rad_s``;
        ``None`` for ``critical`` or while standing (the controller's constant gains).
        Recomputed whenever a segment is planned (:meth:`_segment_gains`)."""
        if design == "critical" or self._seg.kind == "stand":
            return None
        key = (design, rate_rad_s)
        if self._seg.gains is None or self._seg.gains[0] != key:
            self._seg.gains = (key, self._segment_gains(self._seg, design, rate_rad_s))
        k_x, k_v = self._seg.gains[1]
        i = self._row()
        return float(k_x[i]), float(k_v[i])

    def _segment_gains(self, seg: _Segment, design: str, rate_rad_s: float
                       ) -> tuple[np.ndarray, np.ndarray]:
        """Eq. 27 or Eq. 28 over the segment's ticks (the cyclic gait of Eq. 27: the
        segment's next step's cycle; the pendulum height: the running touchdown height), in
        the controller's sign (Eq. 15's gains are negative)."""
        h = self.p.touchdown_height_m
        if design == "variable":
            cycle = self._cycle(self._speed)
            gains = gait_variable_gains(seg.z[:, 2], h, self.m, self.dt, rate_rad_s,
                                        zdd_cyclic_m_s2=cycle.vertical.acceleration_m_s2(
                                            (np.arange(cycle.step_ticks) + 0.5) * self.dt))
        elif design == "fixed":
            gains = fixed_gains(seg.z[:, 2], self.m, h, rate_rad_s)
        else:
            raise ValueError(f"design must be 'critical', 'variable' or 'fixed', got {design!r}")
        return -np.asarray(gains.k_x), -np.asarray(gains.k_v)

    def foot_landed(self, foot: int, position_m: np.ndarray) -> None:
        """Foot ``foot`` touched down at ``position_m`` (world x, y; m), early, late or off its
        point: the plan goes on from there. Its position is taken for the segments planned
        from now on and, if it supports the current segment, that segment's support ZMP and
        foot move with it and its boundary condition is solved again from this tick (the
        landing points ahead keep their places)."""
        position = np.asarray(position_m, float)[:2]
        seg, i = self._seg, self._row()
        if seg.kind == "stand":
            return
        delta = position - seg.feet[min(i, seg.n), foot, 0, :2]
        if not np.any(np.abs(delta) > 1e-4):
            return
        if seg.support == foot and i < seg.support_end:  # the support came down late
            seg.feet[:, foot, 0, :2] += delta  # the next segment replans its swing from here
            seg.zmp[:seg.support_end] += delta
            self._plan_feet_momentum(seg, i)
            self._timed("landed", self._solve_boundary, seg, i)
        else:  # down before its planned touchdown (early, in the flight): it stays there
            seg.feet[i:, foot, 0, :2] = position
            seg.feet[i:, foot, 0, 2] = 0.0
            seg.feet[i:, foot, 1:] = 0.0
            self._plan_feet_momentum(seg, i)

    def vertical_force_ratio(self) -> float:
        """The planned vertical ground reaction over the weight at this tick (0 in flight)."""
        return float((GRAVITY_M_S2 + self._seg.z[self._row(), 2]) / GRAVITY_M_S2)

    def step(self, m_virtual_nm: np.ndarray | None = None) -> None:
        """Advance one tick; ``m_virtual_nm`` (x, y, ZMP convention of Eq. 3) accelerates the
        pendulum while the ground carries it (a NaN moment counts as zero; in flight nothing
        can: the ground's force is zero)."""
        seg, i = self._seg, self._row()
        p = self._zmp_now(i)
        force = GRAVITY_M_S2 + seg.z[i, 2]  # per unit mass
        if force > 0.5 and self._replans.acting(m_virtual_nm, self.tick):
            # x'' = a (x - p) + M / (m z) = a (x - (p - M / (m (g + z''))))
            p = p - np.asarray(m_virtual_nm, float) / (self.m * force)
        if self._flywheel_on:
            driven = self.p.flywheel == "always" or not seg.contact[i].any()
            if driven:  # the rate the ground does not carry, the CoM about the pivot
                a, pivot = seg.stiffness[i], p + seg.pivot_offset[i]
                acc = (a * (self.x[0] - pivot[0]), a * (self.x[1] - pivot[1]), seg.z[i, 2])
                self._turn_flywheel(self._three_masses(seg, i, acc, 2)[:2]
                                    - seg.feet_momentum_rate[i, :2])
            else:
                self._turn_flywheel(np.zeros(2))
        self.x, self.xdot = pendulum_step(self.x, self.xdot, p + seg.pivot_offset[i], seg.A[i])
        self.tick += 1
        if seg.kind != "stand" and self.tick >= seg.end_tick:
            self._timed("step", self._next_segment)
        elif (seg.kind != "stand" and self._replans.due(self.tick)
              and self.tick - seg.start_tick < seg.support_end):
            self._timed("virtual", self._solve_boundary, seg, self.tick - seg.start_tick)
            self._replans.acted = False

    def _timed(self, reason: str, replan, *args) -> None:
        start = time.perf_counter()
        replan(*args)
        self.replan_log.append((reason, time.perf_counter() - start))

    # -- segments ----------------------------------------------------------------------------

    def _next_segment(self) -> None:
        seg = self._seg
        self._feet_now = seg.feet[seg.n].copy()  # the segment's end: where the next starts
        if seg.kind == "land":
            self._seg = self._stand_segment(seg.index + 1, self.tick)
            self._command = None
            return
        if seg.kind == "walk-on":
            self.handover = WalkHandover(
                time_s=self.time_s, support=seg.swing,
                feet=np.array([self._pose(f) for f in self._feet_now[:, 0]]),
                com_m=self.x.copy(), com_vel_m_s=self.xdot.copy(),
                zmp_m=seg.zmp[-1] + seg.masks[-1] @ seg.params, speed_m_s=seg.speed,
                command_speed_m_s=0.0 if self._stopping else self._command.speed_m_s,
                stopping=self._stopping, step_s=self._command.step_s,
                double_support_s=self._command.walk_double_support_s)
            # the walking generator takes over from here; left alone, the generator stands
            self._seg = self._stand_segment(seg.index + 1, self.tick)
            self._command = None
            return
        support = 1 - seg.support
        self._speed, walks_on = self._next_speed(self._speed)
        if walks_on and seg.kind == "run":
            self._begin(self._walk_on_segment(seg.index + 1, self.tick, support))
        elif self._stopping and self._speed == 0.0 and seg.kind == "run" and seg.speed == 0.0:
            self._begin(self._land_segment(seg.index + 1, self.tick, support))
        else:
            self._begin(self._run_segment(seg.index + 1, self.tick, support, self._speed))

    def _next_speed(self, speed: float) -> tuple[float, bool]:
        """The speed of the step after one at ``speed`` (toward the command, within
        ``max_speed_change_m_s``), and whether that step walks on: the command (0 when
        stopping) is below its walk-run speed and the run has slowed to it."""
        cmd, limit = self._command, self.p.max_speed_change_m_s
        target = 0.0 if self._stopping else cmd.speed_m_s
        walk = cmd.walk_run_speed_m_s
        to_walk = walk > 0.0 and target < walk - 1e-9
        if to_walk:
            target = walk
        speed_next = min(max(target, speed - limit), speed + limit)
        return speed_next, to_walk and speed_next <= walk + 1e-9

    def _begin(self, seg: _Segment) -> None:
        key = seg.stiffness.tobytes()  # run steps of one timing share their transitions
        if key not in self._transitions:
            A, b = pendulum_transitions(seg.stiffness, self.dt)
            self._transitions = {key: (A, b, self._products(A, b))}  # the latest timing only
        seg.A, seg.b, seg.products = self._transitions[key]
        active = np.flatnonzero(np.any(seg.masks != 0.0, axis=1))  # the shifted support
        seg.support_end = int(active[-1]) + 1 if active.size else 0
        self._seg = seg
        self._plan_feet_momentum(seg, 0)
        self._solve_boundary(seg, 0)
        self._replans.acted = False

    def _cycle(self, speed: float) -> RunningCycle:
        """The cyclic gait at ``speed`` with the command's timing (built once per speed and
        timing: its transition matrices and eigenbasis cost milliseconds), by the planner if
        it was asked for ahead (:meth:`_prefetch_cycle`)."""
        cmd = self._command
        key = (speed, cmd.support_s, cmd.flight_s)
        if key not in self._cycles:
            ahead = self._prefetched.pop(key, None)
            self._cycles[key] = (self._new_cycle(speed) if ahead is None
                                 else self.planner.take(*ahead))
        return self._cycles[key]

    def _prefetch_cycle(self, speed: float) -> None:
        """Have the planner build the cyclic gait at ``speed`` now, for a step that will need
        it (a step or two from now): off the tick that starts that step."""
        cmd = self._command
        key = (speed, cmd.support_s, cmd.flight_s)
        if key in self._cycles or key in self._prefetched:
            return
        job = Job("running_cycle", tuple(sorted(self._cycle_arguments(speed, speed
                                                                      * cmd.step_s).items())))
        self._prefetched[key] = (self.planner.submit(job), job)

    def _new_cycle(self, speed: float) -> RunningCycle:
        cmd = self._command
        length = speed * cmd.step_s
        cycle = self._build_cycle(speed, length)
        # the transitions and their eigenbasis depend on the vertical motion alone: a cycle
        # of the same timing at another speed already has them (cached properties)
        for other in self._cycles.values():
            if (other.support_s, other.flight_s) == (cmd.support_s, cmd.flight_s):
                for name in ("heights", "stiffness", "transitions", "basis", "vertical"):
                    if name in other.__dict__:
                        cycle.__dict__[name] = other.__dict__[name]
                break
        return cycle

    def _build_cycle(self, speed: float, length: float) -> RunningCycle:
        return RunningCycle(**self._cycle_arguments(speed, length))

    def _cycle_arguments(self, speed: float, length: float) -> dict:
        cmd = self._command
        return dict(speed_m_s=speed, support_s=cmd.support_s, flight_s=cmd.flight_s,
                    width_m=self.p.width_m, touchdown_height_m=self.p.touchdown_height_m,
                    mass_kg=self.m, heel_toe_m=self.p.heel_toe(length),
                    zmp_shift_max_m=self.p.zmp_shift_max_m, dt_s=self.dt,
                    foot_mass_kg=self.p.foot_mass_kg if self._feet_in_model else 0.0,
                    foot_com_height_m=self.p.foot_com_height_m,
                    swing_height_m=self.p.swing_height_m,
                    touchdown_speed_m_s=self.p.touchdown_speed_m_s,
                    max_pivot_offset_m=self.p.max_pivot_offset_m)

    @staticmethod
    def _run_heights(cycle: RunningCycle) -> np.ndarray:
        """(n, 3) height, vertical velocity and acceleration of a running step's ticks (the
        cycle's :attr:`~gait.running_cycle.RunningCycle.heights`, shared by the cycles of
        one timing)."""
        return cycle.heights.copy()

    def _foot_point(self, base_xy: np.ndarray, side: int, ahead_m: float) -> np.ndarray:
        """The sole centre ``ahead_m`` along the heading from ``base_xy`` (a point on the
        centre line), on the side of foot ``side``, as (x, y, yaw)."""
        sign = 1.0 if side == 0 else -1.0
        xy = base_xy + ahead_m * self.heading + sign * 0.5 * self.p.width_m * self.left_dir
        return np.array([xy[0], xy[1], self.feet0[side, 2]])

    def _centre(self, foot_xy: np.ndarray, side: int) -> np.ndarray:
        """The centre line's point beside the foot ``side`` at ``foot_xy``."""
        sign = 1.0 if side == 0 else -1.0
        return foot_xy - sign * 0.5 * self.p.width_m * self.left_dir

    def _cyclic_target(self, cycle: RunningCycle, next_foot: np.ndarray, next_side: int
                       ) -> tuple[np.ndarray, np.ndarray]:
        """The cyclic gait's state at the next touchdown (world, (2 axes, 2)) and its
        divergent row, for a support on ``next_side`` at ``next_foot``."""
        s = cycle.cyclic_start  # relative to a left support, sole frame = heading frame
        sign = 1.0 if next_side == 0 else -1.0
        local = np.array([s[0], sign * s[1]])  # (axis, [pos, vel]) in the heading frame
        rot = np.stack([self.heading, self.left_dir], axis=1)  # heading frame -> world
        world = rot @ local
        world[:, 0] += next_foot[:2]
        return world, cycle.basis.gamma_inv[1]

    # the segment builders: each samples its heights, ZMP, feet and contacts per tick

    def _stand_segment(self, index: int, start_tick: int) -> _Segment:
        rest = 0.5 * (self._feet_now[0, 0, :2] + self._feet_now[1, 0, :2]) \
            if index else 0.5 * (self.feet0[0, :2] + self.feet0[1, :2])
        feet = np.zeros((2, 2, 3, 3))
        feet[:, :, 0] = self._feet_now[:, 0]
        feet[:, :, 0, 2] = 0.0
        landing = np.c_[feet[0, :, 0, :2], self.feet0[:, 2]]
        stiffness = np.array([GRAVITY_M_S2 / self.h0])
        seg = _Segment(
            kind="stand", index=index, start_tick=start_tick, n=1, support=-1,
            z=np.array([[self.h0, 0.0, 0.0]]), stiffness=stiffness,
            zmp=rest[None, :].copy(), masks=np.zeros((1, 0)), feet=feet,
            contact=np.ones((1, 2), bool), phase=["stand"], landing=landing,
            target=np.c_[rest, np.zeros(2)], target_rows=np.array([1.0, 1.0 / self.omega0]),
            full_state=False, limits=np.zeros((0, 2)), params=np.zeros((0, 2)))
        seg.A, seg.b = pendulum_transitions(stiffness, self.dt)
        return seg

    def _launch_segment(self, index: int, start_tick: int, support: int,
                        start_zmp: np.ndarray | None = None, double_support_s: float | None = None,
                        speed_m_s: float | None = None) -> _Segment:
        """From standing (or a walking step's start: ``start_zmp``, ``double_support_s`` and
        ``speed_m_s`` given) to the first running flight."""
        p, cmd, dt = self.p, self._command, self.dt
        n_ds = round((p.launch_double_support_s if double_support_s is None
                      else double_support_s) / dt)
        n_ss = round(cmd.support_s / dt)
        n_f = round(cmd.flight_s / dt)
        n = n_ds + n_ss + n_f
        swing = 1 - support
        v_lift = 0.5 * GRAVITY_M_S2 * cmd.flight_s
        z_td = p.touchdown_height_m
        z = np.empty((n, 3))
        z[:n_ds] = (self.h0, 0.0, 0.0)
        z[n_ds:n_ds + n_ss] = self._quintic_height((self.h0, 0.0, 0.0),
                                                   (z_td, v_lift, -GRAVITY_M_S2), n_ss)
        z[n_ds + n_ss:] = self._ballistic(z_td, v_lift, n_f)
        rest = (0.5 * (self._feet_now[0, 0, :2] + self._feet_now[1, 0, :2])
                if start_zmp is None else np.asarray(start_zmp, float)[:2])
        f_support = self._feet_now[support, 0, :2].copy()
        u = (np.arange(n_ds) + 0.5) / n_ds
        zmp = np.empty((n, 2))
        zmp[:n_ds] = rest + u[:, None] * (f_support - rest)
        zmp[n_ds:n_ds + n_ss] = f_support
        masks = np.zeros((n, 2))
        masks[:n_ds, 0] = np.sin(math.pi * u)  # the double support's bulge
        masks[:n_ds, 1] = u  # the support's shift, reached at the end of the double support
        masks[n_ds:n_ds + n_ss, 1] = 1.0
        # the swing foot lands one step ahead (its first step: half a stride of the cycle's)
        first_speed = (min(cmd.speed_m_s, p.max_speed_change_m_s) if speed_m_s is None
                       else speed_m_s)
        centre = self._centre(f_support, support)
        land_swing = self._foot_point(centre, swing, first_speed * cmd.step_s)
        land_support = self._foot_point(centre, support, 2.0 * first_speed * cmd.step_s)
        zmp[n_ds + n_ss:] = self._flight_zmp(f_support, land_swing[:2], n_f)
        feet = self._feet_samples(n)
        feet[:, support, 0] = self._feet_now[support, 0]
        feet[:, swing, 0] = self._feet_now[swing, 0]
        self._swing(feet, swing, n_ds, n, self._rest_state(swing), land_swing, n - n_ds)
        self._swing(feet, support, n_ds + n_ss, n, self._rest_state(support), land_support,
                    n_f + n_ss + n_f)
        contact = np.zeros((n, 2), bool)
        contact[:n_ds] = True
        contact[n_ds:n_ds + n_ss, support] = True
        phase = ["double"] * n_ds + ["single"] * n_ss + ["flight"] * n_f
        cycle = self._cycle(first_speed)
        target, rows = self._cyclic_target(cycle, land_swing, swing)
        landing = np.array([self._pose(self._feet_now[0, 0]), self._pose(self._feet_now[1, 0])])
        landing[swing] = land_swing
        limits = np.array([p.ds_shift_max_m, p.zmp_shift_max_m])
        self._speed = first_speed
        return _Segment("launch", index, start_tick, n, support, z, self._stiffness(z), zmp,
                        masks, feet, contact, phase, landing, target, rows, True, limits,
                        np.zeros((2, 2)))

    def _run_segment(self, index: int, start_tick: int, support: int, speed: float) -> _Segment:
        p, cmd, dt = self.p, self._command, self.dt
        cycle = self._cycle(speed)
        n_ss, n = cycle.support_ticks, cycle.step_ticks
        n_f = n - n_ss
        swing = 1 - support
        z = self._run_heights(cycle)
        f_support = self._feet_now[support, 0, :2].copy()
        centre = self._centre(f_support, support)
        length = speed * cmd.step_s
        next_speed, walks_on = self._next_speed(speed)
        land_swing = self._foot_point(centre, swing, length)
        land_support = self._foot_point(centre, support, length + next_speed * cmd.step_s)
        heel_toe = self.p.heel_toe(length)
        s = (np.arange(n_ss) + 0.5) / n_ss
        zmp = np.empty((n, 2))
        zmp[:n_ss] = f_support + ((-heel_toe + 2.0 * heel_toe * s)[:, None] * self.heading)
        zmp[n_ss:] = self._flight_zmp(f_support + heel_toe * self.heading,
                                      land_swing[:2] - self.p.heel_toe(next_speed * cmd.step_s)
                                      * self.heading, n_f)
        masks = np.zeros((n, 1))
        masks[:n_ss, 0] = 1.0
        feet = self._feet_samples(n)
        feet[:, support, 0] = self._feet_now[support, 0]
        self._swing(feet, swing, 0, n, self._feet_now[swing], land_swing, n,
                    apex_s=0.5 * (cmd.flight_s + n * dt) - cmd.flight_s)
        stopping_next = self._stopping and next_speed == 0.0 and speed == 0.0
        if walks_on:  # the next support walks on: this foot lands a walking step ahead at its end
            land_support = self._foot_point(self._centre(land_swing[:2], swing), support,
                                            next_speed * cmd.step_s)
            self._swing(feet, support, n_ss, n, self._rest_state(support), land_support,
                        n_f + n_ss)
        elif not stopping_next:
            self._swing(feet, support, n_ss, n, self._rest_state(support), land_support,
                        n_f + n)
        else:  # the next support lands: this foot then comes down beside it, no flight after
            land_support = self._foot_point(self._centre(land_swing[:2], swing), support, 0.0)
            self._swing(feet, support, n_ss, n, self._rest_state(support), land_support,
                        n_f + n_ss)
        contact = np.zeros((n, 2), bool)
        contact[:n_ss, support] = True
        phase = ["single"] * n_ss + ["flight"] * n_f
        next_cycle = self._cycle(next_speed)
        self._prefetch_cycle(self._next_speed(next_speed)[0])  # the step after the next's
        target, rows = self._cyclic_target(next_cycle, land_swing, swing)
        landing = np.array([self._pose(self._feet_now[0, 0]), self._pose(self._feet_now[1, 0])])
        landing[swing] = land_swing
        self._speed = speed
        return _Segment("run", index, start_tick, n, support, z, self._stiffness(z), zmp, masks,
                        feet, contact, phase, landing, target, rows, False,
                        np.array([p.zmp_shift_max_m]), np.zeros((1, 2)), swing=swing,
                        swing_apex_s=0.5 * (cmd.flight_s + n * dt) - cmd.flight_s,
                        speed=speed)

    def _support_after_flight(self, support: int, length_m: float, heel_toe_m: float,
                              n_total: int) -> _LandingSupport:
        """The single support a flight lands into, the first ``support_s`` of a segment of
        ``n_total`` ticks: the height from the touchdown state (``touchdown_height_m``,
        falling at the flight's end speed) down to standing at rest by a quintic, the ZMP
        from ``heel_toe_m`` behind the support sole's centre to as far ahead, and the other
        foot swung to ``length_m`` ahead of it, where it lands at the support's end. Landing
        in place (:meth:`_land_segment`) and walking on (:meth:`_walk_on_segment`) both
        begin with it."""
        p, cmd, dt = self.p, self._command, self.dt
        n = round(cmd.support_s / dt)
        swing = 1 - support
        z = self._quintic_height((p.touchdown_height_m, -0.5 * GRAVITY_M_S2 * cmd.flight_s,
                                  -GRAVITY_M_S2), (self.h0, 0.0, 0.0), n)
        f_support = self._feet_now[support, 0, :2].copy()
        land_swing = self._foot_point(self._centre(f_support, support), swing, length_m)
        s = (np.arange(n) + 0.5) / n
        zmp = f_support + ((-heel_toe_m + 2.0 * heel_toe_m * s)[:, None] * self.heading)
        feet = self._feet_samples(n_total)
        feet[:, support, 0] = self._feet_now[support, 0]
        apex_s = 0.5 * (cmd.flight_s + n * dt) - cmd.flight_s
        self._swing(feet, swing, 0, n, self._feet_now[swing], land_swing, n, apex_s=apex_s)
        contact = np.zeros((n_total, 2), bool)
        contact[:n, support] = True
        landing = np.array([self._pose(self._feet_now[0, 0]), self._pose(self._feet_now[1, 0])])
        landing[swing] = land_swing
        return _LandingSupport(n, z, zmp, feet, contact, landing, f_support, apex_s)

    def _land_segment(self, index: int, start_tick: int, support: int) -> _Segment:
        """From a flight to standing: the landing support (:meth:`_support_after_flight`) with
        the other foot put down beside the support foot, then a double support whose ZMP moves
        to the middle of the feet, where the standing pendulum's divergent component is aimed."""
        p, dt = self.p, self.dt
        n_ss = round(self._command.support_s / dt)
        n_ds = round(p.terminal_double_support_s / dt)
        n = n_ss + n_ds
        swing = 1 - support
        ls = self._support_after_flight(support, 0.0, 0.0, n)
        land_swing = ls.landing[swing]
        middle = 0.5 * (ls.f_support + land_swing[:2])
        u = (np.arange(n_ds) + 0.5) / n_ds
        z = np.empty((n, 3))
        z[:n_ss] = ls.z
        z[n_ss:] = (self.h0, 0.0, 0.0)
        zmp = np.empty((n, 2))
        zmp[:n_ss] = ls.zmp
        zmp[n_ss:] = ls.f_support + u[:, None] * (middle - ls.f_support)
        masks = np.zeros((n, 1))
        masks[:n_ss, 0] = 1.0
        masks[n_ss:, 0] = 1.0 - u
        feet = ls.feet
        feet[n_ss:, swing, 0] = (land_swing[0], land_swing[1], 0.0)
        contact = ls.contact
        contact[n_ss:] = True
        phase = ["single"] * n_ss + ["terminal"] * n_ds
        rows = np.array([1.0, 1.0 / self.omega0])  # the standing pendulum's divergent component
        target = np.c_[middle, np.zeros(2)]
        return _Segment("land", index, start_tick, n, support, z, self._stiffness(z), zmp, masks,
                        feet, contact, phase, ls.landing, target, rows, False,
                        np.array([p.zmp_shift_max_m]), np.zeros((1, 2)))

    def _walk_on_segment(self, index: int, start_tick: int, support: int) -> _Segment:
        """From a flight into walking: the landing support (:meth:`_support_after_flight`)
        while the other foot lands a walking step (``speed * step_s``) ahead at its end, where
        a walking step's double support begins (:attr:`handover`). Its boundary condition aims
        the divergent component at a walking gait's: given ``walk_target``, the walking
        generator's own start condition (its cyclic gait's divergent component, Eq. 6);
        otherwise that of the linear pendulum walking at this speed with the ZMP on the feet,
        ``L / (e^(w T) - 1)`` ahead of the landing foot and ``w_f / (1 + e^(w T))`` inside it
        (step length ``L``, time ``T``, width ``w_f``), which leaves the walking generator 1-4
        cm of shift to take."""
        p, cmd = self.p, self._command
        swing = 1 - support
        speed = self._speed
        length = speed * cmd.step_s
        n = round(cmd.support_s / self.dt)
        ls = self._support_after_flight(support, length, self.p.heel_toe(length), n)
        land_swing, landing = ls.landing[swing], ls.landing
        if self._walk_target is not None:
            walk = MoveCommand(forward_speed_m_s=speed, step_s=cmd.step_s,
                               double_support_s=cmd.walk_double_support_s)
            dcm, omega = self._walk_target(landing, swing, walk)
        else:
            growth, omega = math.exp(self.omega0 * cmd.step_s), self.omega0
            inward = -1.0 if swing == 0 else 1.0  # toward the support foot's side
            dcm = (land_swing[:2] + length / (growth - 1.0) * self.heading
                   + inward * p.width_m / (1.0 + growth) * self.left_dir)
        return _Segment("walk-on", index, start_tick, n, support, ls.z, self._stiffness(ls.z),
                        ls.zmp, np.ones((n, 1)), ls.feet, ls.contact, ["single"] * n, landing,
                        np.c_[dcm, np.zeros(2)], np.array([1.0, 1.0 / omega]), False,
                        np.array([p.zmp_shift_max_m]), np.zeros((1, 2)), swing=swing,
                        swing_apex_s=ls.apex_s, speed=speed)

    # -- the boundary condition ------------------------------------------------------------

    def _solve_boundary(self, seg: _Segment, i0: int, retime: bool = True) -> None:
        """The segment's boundary parameters for its ticks from ``i0`` on, with the pendulum
        as it is now (:meth:`_boundary`). What the clipped shift leaves of the divergent
        component moves the landing point (within the step limits) and, if that is clipped
        too, shortens the support (:meth:`_retime`, with ``retime``)."""
        if i0 > 0:
            self._replans.last_replan_tick = self.tick
        if seg.params.shape[0] == 0:
            return
        seg.params, residual = self._boundary(seg, i0)
        if residual is None:
            return
        threshold = self.p.step_change_threshold_m
        if (np.max(np.abs(residual)) > threshold
                and (seg.n - i0) * self.dt >= self.p.min_replan_swing_s - 1e-9):
            moved = self._landing_move(seg, residual)
            left = float(np.max(np.abs(residual - moved)))
            if (retime and self.p.step_timing_changes and seg.kind == "run" and left > threshold
                    and self._retime(seg, i0, left)):
                self._solve_boundary(seg, i0, retime=False)  # on the new timing
                return
            self._move_landing(seg, i0, moved)

    def _boundary(self, seg: _Segment, i0: int) -> tuple[np.ndarray, np.ndarray | None]:
        """The boundary parameters (clipped) and, for a segment whose landing can move, the
        divergent residual they leave (world x, y; m; else ``None``). The end state is affine
        in the parameters (one sweep per parameter); with two acting they are solved for the
        whole state (``full_state``), with one for the divergent component."""
        k = seg.params.shape[0]
        base = self._sweep(seg, i0, seg.zmp[i0:] + seg.pivot_offset[i0:], self.x, self.xdot)
        acting = [j for j in range(k) if np.any(seg.masks[i0:, j] != 0.0)]
        cols = {j: self._sweep(seg, i0, np.outer(seg.masks[i0:, j], np.ones(2)), np.zeros(2),
                               np.zeros(2)) for j in acting}
        out = np.zeros((k, 2))
        for axis in range(2):
            r = seg.target[axis] - base[axis]
            if seg.full_state and len(acting) == 2:
                g = np.stack([cols[j][axis] for j in acting], axis=1)  # (2 states, 2)
                out[acting, axis] = np.linalg.solve(g, r)
            elif acting:  # the divergent component, by the last acting parameter
                j = acting[-1]
                denominator = seg.target_rows @ cols[j][axis]
                if abs(denominator) > 1e-12:
                    out[j, axis] = (seg.target_rows @ r) / denominator
        params = np.clip(out, -seg.limits, seg.limits)
        if seg.swing < 0 or not self.p.step_changes or seg.full_state or not acting:
            return params, None
        end = base + sum(cols[j] * params[j][:, None] for j in acting)
        return params, (end - seg.target) @ seg.target_rows  # (2,) divergent, per axis

    def _retime(self, seg: _Segment, i0: int, residual_m: float) -> bool:
        """Sec. VI-A's step duration change with the flight inside the step: search the
        current support's end, earlier in ``timing_search_step_s`` steps down to
        ``min_support_s`` (and 20 ms from now) while its vertical force stays within
        ``max_force_ratio`` of the weight, for the least divergent residual left after
        the clipped ZMP shift and the clipped landing move; take it (the rest of the support
        rises by a quintic to the same lift-off state, the flight and the landing point stay)
        if it leaves at least ``step_change_threshold_m`` less than ``residual_m``. Returns
        whether the timing changed."""
        p, dt = self.p, self.dt
        step = max(round(p.timing_search_step_s / dt), 1)
        shortest = max(round(p.min_support_s / dt), i0 + round(0.02 / dt))
        best, best_left = None, residual_m - p.step_change_threshold_m
        for n_ss in range(seg.support_end - step, shortest - 1, -step):
            trial = self._retimed(seg, i0, n_ss, feet=False)
            if np.max(trial.z[i0:n_ss, 2]) > (p.max_force_ratio - 1.0) * GRAVITY_M_S2:
                break  # shorter ones need more still
            _, residual = self._boundary(trial, i0)
            left = float(np.max(np.abs(residual - self._landing_move(trial, residual))))
            if left < best_left:
                best, best_left = n_ss, left
        if best is None:
            return False
        retimed = self._retimed(seg, i0, best, feet=True)
        for name in ("n", "z", "stiffness", "zmp", "masks", "feet", "contact", "phase", "A", "b",
                     "products", "support_end", "swing_apex_s", "feet_momentum_rate",
                     "pivot_offset"):
            setattr(seg, name, getattr(retimed, name))
        seg.gains = None
        self.landing_changes.append(step_change_record(
            seg.index, self.time_s, ("left", "right")[seg.swing], (0.0, 0.0),
            support_s=best * dt))
        return True

    def _retimed(self, seg: _Segment, i0: int, n_ss: int, feet: bool) -> _Segment:
        """A copy of run segment ``seg`` whose support ends at tick ``n_ss`` (earlier than
        planned): its height from tick ``i0`` on rises by a quintic to the planned lift-off
        state, its support ZMP's remaining heel-to-toe travel is compressed into the shorter
        support, the flight (its ZMP line, the support foot's swing) moves earlier unchanged,
        and, with ``feet``, the swing foot's trajectory is replanned from tick ``i0`` to land
        at the new end."""
        end, n_f = seg.support_end, seg.n - seg.support_end
        n = n_ss + n_f
        z = np.empty((n, 3))
        z[:i0] = seg.z[:i0]
        lift = (seg.z[end, 0], seg.z[end, 1], -GRAVITY_M_S2)
        z[i0:n_ss] = self._quintic_height(seg.z[i0], lift, n_ss - i0)
        z[n_ss:] = seg.z[end:]
        zmp = np.empty((n, 2))
        zmp[:i0] = seg.zmp[:i0]
        u = (np.arange(n_ss - i0) / max(n_ss - i0 - 1, 1))[:, None]
        zmp[i0:n_ss] = seg.zmp[i0] + u * (seg.zmp[end - 1] - seg.zmp[i0])
        zmp[n_ss:] = seg.zmp[end:]
        masks = np.zeros((n, seg.masks.shape[1]))
        masks[:n_ss] = seg.masks[0]
        stiffness = self._stiffness(z)
        A, b = np.empty((n, 2, 2)), np.empty((n, 2))
        A[:i0], b[:i0] = seg.A[:i0], seg.b[:i0]
        A[i0:], b[i0:] = pendulum_transitions(stiffness[i0:], self.dt)
        # the boundary is solved from tick i0 on: the products of the ticks before are unused
        suffix, w = np.zeros((n + 1, 2, 2)), np.zeros((n, 2))
        suffix[i0:], w[i0:] = self._products(A[i0:], b[i0:])
        trial = replace(seg, n=n, z=z, stiffness=stiffness, zmp=zmp, masks=masks, A=A, b=b,
                        products=(suffix, w), support_end=n_ss, gains=None,
                        landing=seg.landing.copy(), target=seg.target.copy(),
                        feet_momentum_rate=None, pivot_offset=None)
        if feet:
            f = self._feet_samples(n)
            f[:i0 + 1] = seg.feet[:i0 + 1]
            f[:, seg.support] = seg.feet[0, seg.support]
            f[n_ss:, seg.support] = seg.feet[end:, seg.support]  # its swing, earlier
            apex = min(seg.swing_apex_s - i0 * self.dt, 0.5 * (n - i0) * self.dt)
            self._swing(f, seg.swing, i0, n, seg.feet[i0, seg.swing], seg.landing[seg.swing],
                        n - i0, apex_s=apex if apex > self.dt else 0.0)
            contact = np.zeros((n, 2), bool)
            contact[:n_ss, seg.support] = True
            trial.feet, trial.contact = f, contact
            trial.phase = ["single"] * n_ss + ["flight"] * n_f
            trial.swing_apex_s = i0 * self.dt + max(apex, 0.0)
        else:  # the feet's samples as planned, the support's end earlier
            trial.feet = np.concatenate([seg.feet[:n_ss], seg.feet[end:]])
            trial.contact = np.concatenate([seg.contact[:n_ss], seg.contact[end:]])
        self._plan_feet_momentum(trial, i0)
        return trial

    def _landing_move(self, seg: _Segment, shift_m: np.ndarray) -> np.ndarray:
        """How far (world x, y; m) the swing foot's landing point can move toward
        ``old + shift_m`` within the step limits (no crossed legs)."""
        p, swing = self.p, seg.swing
        support_xy = seg.feet[0, seg.support, 0, :2]
        old = seg.landing[swing, :2]
        rel = old + shift_m - support_xy
        ahead, side = rel @ self.heading, rel @ self.left_dir
        sign = 1.0 if swing == 0 else -1.0  # the swing foot's side of the support foot
        ahead = float(np.clip(ahead, -p.max_length_m, p.max_length_m))
        side = sign * float(np.clip(sign * side, p.min_width_m, p.max_width_m))
        return support_xy + ahead * self.heading + side * self.left_dir - old

    def _move_landing(self, seg: _Segment, i0: int, moved: np.ndarray) -> None:
        """Move the swing foot's landing point by ``moved`` (world x, y; m; within the step
        limits: :meth:`_landing_move`), what the clipped ZMP shift left of the divergent
        component: the cyclic gait's next touchdown state moves with the foot, so the
        divergent condition holds again (its row's position entry is 1), and the swing is
        replanned from where the foot is at tick ``i0``."""
        swing = seg.swing
        if not np.any(np.abs(moved) > 1e-6):
            return
        new = seg.landing[swing, :2] + moved
        seg.landing[swing, :2] = new
        seg.target[:, 0] += moved
        state = seg.feet[i0, swing].copy()
        apex = seg.swing_apex_s - i0 * self.dt
        self._swing(seg.feet, swing, i0, seg.n, state, seg.landing[swing], seg.n - i0,
                    apex_s=apex if apex > self.dt else 0.0)
        self._plan_feet_momentum(seg, i0)
        flight = slice(max(seg.support_end, i0), seg.n)
        if flight.stop > flight.start:  # the flight's ZMP line ends where the foot lands
            start = seg.zmp[flight.start]
            seg.zmp[flight] = self._flight_zmp(start, seg.zmp[-1] + moved, flight.stop - flight.start)
        self.landing_changes.append(step_change_record(
            seg.index, self.time_s, ("left", "right")[swing], moved,
            support_s=seg.support_end * self.dt))

    def _three_masses(self, seg: _Segment, i: int, com_derivative, order: int) -> np.ndarray:
        """``sum m_i (r_i - c) x r_i^(order)`` of the model's three masses about their CoM at
        tick ``i`` of ``seg`` (world; :func:`gait.reduced_models.
        angular_momentum_rate_point_masses`): order 1 their angular momentum (N m s), 2 its
        rate (Nm), from the pendulum as it is (``com_derivative``: the CoM's velocity or
        acceleration) and the feet as planned. Plain floats: it runs every tick."""
        m_f, m_p = self.p.foot_mass_kg, self.m - 2.0 * self.p.foot_mass_kg
        lift = self.p.foot_com_height_m
        com = (float(self.x[0]), float(self.x[1]), float(seg.z[i, 0]))
        feet = [(f[0], f[1], f[2] + lift) for f in seg.feet[i, :, 0].tolist()]
        feet_d = [tuple(f) for f in seg.feet[i, :, order].tolist()]
        pend = tuple((self.m * com[k] - m_f * (feet[0][k] + feet[1][k])) / m_p
                     for k in range(3))
        pend_d = tuple((self.m * com_derivative[k] - m_f * (feet_d[0][k] + feet_d[1][k])) / m_p
                       for k in range(3))
        return angular_momentum_rate_point_masses((m_p, m_f, m_f), (pend, *feet),
                                                  (pend_d, *feet_d))

    def _momentum_now(self, seg: _Segment, i: int, zd: float) -> np.ndarray:
        """The model's angular momentum about its CoM at tick ``i`` (N m s, world): the three
        masses' and the flywheel's."""
        if not self._feet_in_model:
            return np.zeros(3)
        out = self._three_masses(seg, i, (float(self.xdot[0]), float(self.xdot[1]), zd), 1)
        out[:2] += np.asarray(self.p.flywheel_inertia_kgm2) * self.wheel[1]
        return out

    def _turn_flywheel(self, moment_nm: np.ndarray) -> None:
        """One tick of the model's flywheel (Sec. VI-C, Fig. 8): the upper body turns against
        the feet's angular momentum rate the ground does not carry, ``moment_nm`` (Nm, world
        x and y), so that the model's momentum about its CoM changes by what the ground
        carries alone, and returns to upright critically damped at
        ``flywheel_return_rad_s``; semi-implicit Euler."""
        inertia = self.p.flywheel_inertia_kgm2
        w = self.p.flywheel_return_rad_s
        angle, rate, acc = self.wheel
        for k in range(2):  # an axis without inertia has no flywheel
            acc[k] = -moment_nm[k] / inertia[k] if inertia[k] > 0.0 else 0.0
        acc -= w * w * angle + 2.0 * w * rate
        rate += self.dt * acc
        angle += self.dt * rate

    def _plan_feet_momentum(self, seg: _Segment, i0: int) -> None:
        """Eq. 11's ``M_feet`` over the segment's ticks from ``i0`` on: the angular momentum
        rate ``L'`` (Nm, world) of the three-mass model about its CoM (the feet's masses,
        ``foot_com_height_m`` above their soles, and the pendulum's, the rest, placed so that
        their CoM is the model's), ``sum m_i (r_i - c) x r_i''``, and the offset of the pivot
        the CoM then moves about from the ZMP ``p``: with the ground carrying ``L'``,
        ``m z x'' = m (g + z'') (x - p) - L'_y`` and ``m z y'' = m (g + z'') (y - p_y) + L'_x``,
        so ``x'' = a (x - (p + d))`` with ``d = (L'_y, -L'_x) / (m (g + z''))``.

        The CoM's path in ``L'`` is taken at its present velocity from tick ``i0`` and its
        horizontal acceleration as the pendulum's over the unshifted ZMP (the feet's masses
        dominate ``L'``); in flight nothing carries ``L'`` (the flywheel, the upper body,
        takes the legs' swing) and both are zero."""
        if not self._feet_in_model or i0 >= seg.n:
            return
        n = seg.n
        com, com_acc = straight_com_path(self.x, self.xdot, np.arange(n - i0) * self.dt,
                                         seg.z[i0:], seg.stiffness[i0:], seg.zmp[i0:])
        feet = seg.feet[i0:n, :, 0].copy()
        feet[..., 2] += self.p.foot_com_height_m
        seg.feet_momentum_rate[i0:], seg.pivot_offset[i0:] = feet_momentum_pivot(
            self.m, self.p.foot_mass_kg, com, com_acc, feet, seg.feet[i0:n, :, 2],
            seg.contact[i0:n].any(axis=1), self.p.max_pivot_offset_m)

    def _sweep(self, seg: _Segment, i0: int, zmp: np.ndarray, x0: np.ndarray,
               v0: np.ndarray) -> np.ndarray:
        """(2 axes, 2) the state at the segment's end from ``(x0, v0)`` at tick ``i0`` under
        the ZMP samples ``zmp`` (ticks ``i0..n-1``): ``Phi(n, i0) s + sum_k w_k p_k`` with the
        segment's transition products (:meth:`_products`)."""
        suffix, w = seg.products
        start = suffix[i0] @ np.stack([x0, v0])  # (2 states, 2 axes)
        return (start + w[i0:].T @ zmp).T

    @staticmethod
    def _products(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``Phi(n, k) = A(n-1) ... A(k)`` for every k (``Phi(n, n) = I``; (n + 1, 2, 2)) and
        each tick's ZMP column carried to the end, ``w_k = Phi(n, k+1) b_k`` ((n, 2))."""
        p00, p01, p10, p11 = 1.0, 0.0, 0.0, 1.0
        products = [(p00, p01, p10, p11)]  # Phi(n, n), Phi(n, n-1), ..., Phi(n, 0)
        for (a00, a01), (a10, a11) in reversed(A.tolist()):
            p00, p01, p10, p11 = (p00 * a00 + p01 * a10, p00 * a01 + p01 * a11,
                                  p10 * a00 + p11 * a10, p10 * a01 + p11 * a11)
            products.append((p00, p01, p10, p11))
        suffix = np.array(products[::-1]).reshape(-1, 2, 2)
        w = np.einsum("kij,kj->ki", suffix[1:], b)
        return suffix, w

    # -- samples -------------------------------------------------------------------------

    def _stiffness(self, z: np.ndarray) -> np.ndarray:
        """``a = (g + z'') / z`` at each tick's midpoint (1/s^2): the tick's own samples and
        the next one averaged; 0 in flight."""
        a = (GRAVITY_M_S2 + z[:, 2]) / z[:, 0]
        mid = a.copy()
        mid[:-1] = 0.5 * (a[:-1] + a[1:])
        mid[np.abs(GRAVITY_M_S2 + z[:, 2]) < 1e-9] = 0.0
        return mid

    def _quintic_height(self, start, end, n: int) -> np.ndarray:
        coeffs = quintic_between([start[0]], [start[1]], [start[2]], [end[0]], [end[1]],
                                 [end[2]], n * self.dt)
        pos, vel, acc = eval_quintic(coeffs, np.arange(n) * self.dt)
        return np.stack([pos[:, 0], vel[:, 0], acc[:, 0]], axis=1)

    def _ballistic(self, z0: float, v0: float, n: int) -> np.ndarray:
        t = np.arange(n) * self.dt
        return np.stack([z0 + v0 * t - 0.5 * GRAVITY_M_S2 * t**2, v0 - GRAVITY_M_S2 * t,
                         np.full(n, -GRAVITY_M_S2)], axis=1)

    @staticmethod
    def _flight_zmp(start: np.ndarray, end: np.ndarray, n: int) -> np.ndarray:
        """The desired ZMP in flight: the straight line from where the support's ends to
        where the next one starts (no force: the moment about it is zero)."""
        u = (np.arange(n) + 0.5)[:, None] / max(n, 1)
        return start + u * (np.asarray(end, float) - start)

    def _feet_samples(self, n: int) -> np.ndarray:
        return np.zeros((n + 1, 2, 3, 3))

    def _rest_state(self, foot: int) -> np.ndarray:
        state = np.zeros((3, 3))
        state[0] = self._feet_now[foot, 0]
        state[0, 2] = 0.0
        return state

    def _pose(self, pos: np.ndarray) -> np.ndarray:
        return np.array([pos[0], pos[1], self.yaw0])

    def _swing(self, feet: np.ndarray, foot: int, i_from: int, i_to: int, state: np.ndarray,
               landing: np.ndarray, n_total: int, apex_s: float | None = None) -> None:
        """Sample into ``feet[i_from:i_to + 1, foot]`` a swing from ``state`` (position,
        velocity, acceleration at tick ``i_from``) to ``landing`` at rest ``n_total`` ticks
        later: a quintic horizontally; vertically a quintic up to the apex at ``apex_s``
        (default: mid-swing) and one down to the ground (none up once past the apex)."""
        duration = n_total * self.dt
        t = np.arange(i_to + 1 - i_from) * self.dt
        apex = 0.5 * duration if apex_s is None else apex_s
        feet[i_from:i_to + 1, foot] = running_swing(
            state, landing, duration, t, self.p.swing_height_m, self.p.touchdown_speed_m_s,
            apex if apex > self.dt else 0.0)
