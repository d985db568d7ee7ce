# SPDX-License-Identifier: Apache-2.0
"""Real-time walking pattern generator (paper Sec. II, Fig. 2(a)-(b), Sec. VI-B; refs [3][4]).

From a command to move it decides the footsteps, the desired ZMP and the feet trajectories of
the current step, and the upper-body (pendulum) trajectory of the three-mass model that
satisfies that ZMP without diverging: at every replan it adjusts the current step's
single-support ZMP (a small CasADi program, :class:`gait.cyclic.BoundaryConditionSolver`) so
that the divergent component at the end of the step equals that of the cyclic gait that
follows (Eq. 6).

The generator is a *model*: its pendulum is integrated exactly, tick by tick, under the ZMP it
plans, and it accepts each tick a virtual external moment ``M_virtual`` (Sec. VI-B) that
accelerates the pendulum; the next replan starts from the pendulum as it is, so what
``M_virtual`` did flows into the plan. Replans happen at each step change, when the command
changes, and every ``replan_period_s`` while ``M_virtual`` acts. A moment whose norm is at
most ``virtual_moment_deadband_nm`` moves the pendulum but starts no periodic replan (unless
a larger one acted less than ``virtual_moment_hold_s`` ago, as in a push's recovery): in calm
walking the controller's pendulum moment is a fraction of a newton-metre (a fraction of a
millimetre of ZMP), and replanning every ``replan_period_s`` for it would change nothing but
the cost; the replan at the step's end takes the pendulum as it is. The pendulum's state is never
reset and a replanned swing foot starts from its current position, velocity and acceleration,
so every trajectory stays continuous through a replan.

Three-mass model: the pendulum (mass ``M - 2 m_f`` at constant height) plus one mass ``m_f``
per foot, riding with the foot's trajectory. The pendulum's own ZMP is what remains of the
desired ZMP once the feet's moments are taken out (:func:`pendulum_zmp`).

Frames: world, z up, ground at z = 0; feet poses are sole centres (x, y, z) and yaw (rad).
Feet are indexed 0 = left, 1 = right. Only numpy and CasADi are imported.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from gait.cyclic import BoundaryConditionSolver, cyclic_dcm, dcm_end_of_samples
from gait.interface import step_change_record
from gait.reference import GaitReference
from gait.lipm import GRAVITY_M_S2, natural_frequency
from gait.params import GaitParams
from gait.pendulum import constant_height_transition, pendulum_step
from gait.phases import PHASES, Phase, SwingPlan, ThreeMassModel, sample_phase
from gait.reduced_models import angular_momentum_rate_point_masses, pendulum_zmp
from gait.replan import VirtualMomentReplans
from gait.step_plan import MoveCommand, StepLimits, plan_steps
from gait.planner import LATE, InlinePlanner, Job, ProcessPlanner
from gait.trajectories import quintic_coefficients

__all__ = ["GaitReference", "PatternParams", "WalkingPatternGenerator"]

SIDES = ("left", "right")


@dataclass(frozen=True, kw_only=True)
class PatternParams(GaitParams):
    """Settings of the walking pattern generator: :class:`gait.params.GaitParams` and these.

    Attributes:
        start_double_support_s: double support of the first step from rest (s).
        max_turn_change_rad_s: largest change of the turning rate per step.
        cycle_dt_s: sample period of the cyclic gait's prediction (s).
        two_step_search: when no single step within the limits meets the boundary, decide the
            current step and the next one together (:class:`gait.step_search.TwoStepSearch`):
            the next step then starts from that plan (landing and single support) instead of
            the command's. Off by default: it costs about 1.5 ms more on a push's tick and on
            each replan under the virtual moment (docs/results.md has what it buys).
        step_change_cuts_double_support: a step that changes at its start (the one before
            could not meet the boundary) starts with its single support: the swing foot
            lifts as soon as the other has landed. The first step from rest keeps its weight
            shift.
        min_single_support_s, max_single_support_s: range of a changed single support (s).
        last_step_change_m: a step change larger than this (m) of the step that ends a walk
            keeps the walk going one more step, which puts the feet side by side.
        swing_horizontal_window: the shares (start, end) of the single support over which
            a fresh swing's horizontal motion (and its turn) happens: from lift-off to the
            start the foot only rises, from the end to touchdown it only comes down onto its
            landing point ((0, 1): the whole swing). Off a flat floor
            (:class:`gait.ground.GroundOverlay`): up clear of a riser before the toe moves
            over it, down onto a foothold higher than planned where it was to land.
        step_clearance_m, unknown_ground_lift_m: off a flat floor, the swing foot's extra
            lift over a step's edge and over unknown ground (m; :class:`gait.ground.
            GroundOverlay`, which puts the gait on the ground); ``step_rise_share`` the
            share of a swing up a step by which the foot is as high as its landing.
        limits: kinematic step limits.
    """

    start_double_support_s: float = 0.3
    max_turn_change_rad_s: float = math.radians(20.0)
    cycle_dt_s: float = 0.005
    two_step_search: bool = False
    step_change_cuts_double_support: bool = True
    min_single_support_s: float = 0.25
    max_single_support_s: float = 0.7
    last_step_change_m: float = 0.05
    swing_horizontal_window: tuple[float, float] = (0.0, 1.0)
    step_clearance_m: float = 0.03
    unknown_ground_lift_m: float = 0.0
    step_rise_share: float = 0.5
    limits: StepLimits = field(default_factory=StepLimits)

    @property
    def pendulum_mass_kg(self) -> float:
        return self.total_mass_kg - 2.0 * self.foot_mass_kg

    @property
    def pendulum_height_m(self) -> float:
        """Pendulum height that puts the model's CoM at ``com_height_m`` when standing."""
        return (self.total_mass_kg * self.com_height_m
                - 2.0 * self.foot_mass_kg * self.foot_com_height_m) / self.pendulum_mass_kg

    def validate(self) -> None:
        for name in ("com_height_m", "width_m", "start_double_support_s",
                     "terminal_double_support_s", "replan_period_s", "cycle_dt_s",
                     "stand_dcm_rate_rad_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"gait parameter {name} must be > 0, got {getattr(self, name)!r}")
        for name in ("heel_toe_m", "swing_height_m", "max_speed_change_m_s",
                     "max_turn_change_rad_s", "min_replan_swing_s", "virtual_moment_deadband_nm",
                     "virtual_moment_hold_s", "last_step_change_m", "step_clearance_m",
                     "unknown_ground_lift_m"):
            if getattr(self, name) < 0:
                raise ValueError(f"gait parameter {name} must be >= 0, got {getattr(self, name)!r}")
        start, end = self.swing_horizontal_window
        if not (0.0 <= start and end <= 1.0 and end - start >= 0.5 - 1e-9):
            raise ValueError("gait parameter swing_horizontal_window must be (start, end) "
                             "within [0, 1], at least 0.5 apart, got "
                             f"{self.swing_horizontal_window!r}")
        if not 0.0 < self.step_rise_share <= 1.0:
            raise ValueError("gait parameter step_rise_share must be within (0, 1], got "
                             f"{self.step_rise_share!r}")
        if self.unknown_ground_lift_m > 0.0 and not 0.3 < end < 1.0:
            raise ValueError("gait parameter unknown_ground_lift_m > 0 needs the swing to come "
                             "down after its horizontal motion: swing_horizontal_window's end "
                             f"within (0.3, 1), got {end!r}")


def _heading(yaw: float) -> np.ndarray:
    return np.array([math.cos(yaw), math.sin(yaw)])


def _rotation(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


PREPARE_AHEAD_TICKS = 10
"""The next step is built and sampled this many ticks (plus the planner's latency) before the
current one ends (:meth:`WalkingPatternGenerator._prepare_next_step`)."""


class WalkingPatternGenerator:
    """See the module docstring.

    Args:
        params: :class:`PatternParams`.
        dt_s: control period (s): the pendulum is integrated and the trajectories sampled at it.
        feet: (2, 3) initial left and right sole centres as (x, y, yaw).
        com_xy_m: initial CoM (x, y); the model starts at rest there.
        time_s: the time of the first tick.
        solver: the boundary-condition program (one is built if not given).
        memoize_cyclic: reuse the cyclic gait of a command and feet geometry seen before.
        planner: where the step searches run and how many ticks their answers take
            (:mod:`gait.planner`; default: in this process, at once).

    Records (read them after a run; the generator only appends):
        replans: boundary-condition solves so far (one at each step's start, one per replan,
            a second one after a step change).
        replan_log: ``(reason, seconds)`` of each replan: ``"step"`` (the next step begins),
            ``"command"`` (a new command), ``"virtual"`` (periodic, while ``M_virtual`` acts).
        step_changes: one dict per change of a step's landing point or single-support
            duration by the step search (Sec. VI-A/B; its closed-form fallback is Eq. 34):
            ``time_s`` (the first tick planned with the change), ``step_index``, ``foot`` (the
            swing foot, "left"/"right"), ``landing_change_m`` (world x, y: this change alone),
            ``single_support_s`` (the step's single support from then on), ``solved`` (the
            search converged; otherwise the closed form was used) and ``residual_m`` (the
            divergent component's distance from the boundary condition that remains).
    """

    def __init__(self, params: PatternParams, dt_s: float, feet: np.ndarray,
                 com_xy_m: np.ndarray, time_s: float = 0.0,
                 solver: BoundaryConditionSolver | None = None, memoize_cyclic: bool = True,
                 planner: InlinePlanner | ProcessPlanner | None = None):
        params.validate()
        if not dt_s > 0:
            raise ValueError(f"dt_s must be > 0, got {dt_s!r}")
        self.p, self.dt = params, dt_s
        self.m_p, self.m_f, self.m = params.pendulum_mass_kg, params.foot_mass_kg, params.total_mass_kg
        self.model = ThreeMassModel(params.total_mass_kg, params.foot_mass_kg,
                                    params.foot_com_height_m)
        self.h_p = params.pendulum_height_m
        self._mass_list = (self.m_p, self.m_f, self.m_f)  # the pendulum, the two feet
        self.omega = natural_frequency(self.h_p)
        # a tick of the pendulum model at its constant height (gait.pendulum, Eq. 16)
        self._transition = constant_height_transition(self.omega, dt_s)
        self.solver = solver or BoundaryConditionSolver(n_groups=2, group_costs=(1.0, 10.0))
        self._shift_bounds = np.array([params.zmp_shift_max_m, params.ds_shift_max_m], float)
        self.t0 = time_s
        self.tick = 0
        feet = np.asarray(feet, float).reshape(2, 3)
        # the pendulum at rest where the model's CoM is the robot's
        feet_mass_xy = feet[:, :2].sum(axis=0)
        self.x = (self.m * np.asarray(com_xy_m, float)[:2] - self.m_f * feet_mass_xy) / self.m_p
        self.xdot = np.zeros(2)
        self._replans = VirtualMomentReplans(params.virtual_moment_deadband_nm,
                                             params.virtual_moment_hold_s,
                                             params.replan_period_s, dt_s)
        self.command: MoveCommand | None = None
        self._planned = MoveCommand()  # the ramped command the footsteps follow
        self._stopping = False
        self.shift = np.zeros((2, 2))  # boundary shifts (world) of the two groups
        self.dcm_target = self.x.copy()
        self.replan_log: list[tuple[str, float]] = []  # (reason, seconds) of each replan
        self._cyclic_cache: dict | None = {} if memoize_cyclic else None
        self.planner = planner or InlinePlanner()
        self._pending_change: dict | None = None  # a step search whose answer is due
        self._cyclic_prefetched: dict = {}  # cyclic gaits the planner computes ahead
        self.prepare_ahead = True  # the next step sampled before the step ends (see step)
        self._next_ahead: dict | None = None  # that step, its inputs and its samples' job
        self.steps_prepared_ahead = 0  # step ends that entered the step prepared ahead
        self._next_step_plan: dict | None = None  # the two-step search's plan of the next step
        # how far (back, forward; m) a changed landing may move along its heading and still
        # rest on the ground, given how far it may move sideways (m): known terrain,
        # gait.terrain.Terrain.supported_run; None: within the step limits only
        self.landing_run = None
        self.step_changes: list[dict] = []  # each change of a landing point or duration
        self.replans = 0
        self.boundary_failures = 0
        self._enter(self._stand_phase(0, 0, feet, np.asarray(com_xy_m, float)[:2]))

    # -- commands --------------------------------------------------------------------------

    def start(self, command: MoveCommand, first_swing: str = "right",
              com_shift_m: np.ndarray | None = None,
              com_vel_shift_m_s: np.ndarray | None = None,
              first_double_support_s: float | None = None) -> None:
        """Start walking at the next tick (from standing). ``com_shift_m``, ``com_vel_shift_m_s``
        (x, y): a displacement of the model's CoM made elsewhere (the controller's standing
        model pendulum, Eq. 3, or a push it measured), handed over to the generator's pendulum
        before the first step is planned (see :meth:`displace_pendulum`).
        ``first_double_support_s``: the first step's double support (s; default
        ``start_double_support_s``), short when a step must come at once."""
        command.validate(self.p.limits)
        if first_swing not in SIDES:
            raise ValueError(f"first_swing must be 'left' or 'right', got {first_swing!r}")
        if self.phase.kind != "stand":
            raise RuntimeError("start() while walking: use set_command()")
        if com_shift_m is not None or com_vel_shift_m_s is not None:
            self.displace_pendulum(np.zeros(2) if com_shift_m is None else com_shift_m,
                                   np.zeros(2) if com_vel_shift_m_s is None
                                   else com_vel_shift_m_s)
        self.command, self._stopping = command, False
        self._planned = replace(command, forward_speed_m_s=0.0, lateral_speed_m_s=0.0,
                                turn_rate_rad_s=0.0)
        self._planned = self._ramped(command)
        self._prepare_searches(command)  # built now, not on the tick of a push
        swing = SIDES.index(first_swing)
        if first_double_support_s is not None and not first_double_support_s >= 0:
            raise ValueError(f"first_double_support_s must be >= 0, got {first_double_support_s!r}")
        self._enter(self._walk_phase(self.phase.index + 1, self.tick, 1 - swing, self.phase.feet,
                                     start_zmp=self._current_zmp(), first=True,
                                     first_ds_s=first_double_support_s))

    def walk_on(self, command: MoveCommand, support: int, com_vel_m_s: np.ndarray,
                start_zmp_m: np.ndarray, speed_m_s: float) -> None:
        """Walk on from a moving state (a run's handover, :class:`gait.running_generator.
        WalkHandover`): the generator built on the feet, both down, with the CoM where it is;
        this gives the CoM's velocity ``com_vel_m_s`` (m/s, x and y) and starts a step on
        ``support`` (0 left, 1 right) whose double support begins at ``start_zmp_m``, at
        forward speed ``speed_m_s``, ramping toward ``command`` from the next step on."""
        command.validate(self.p.limits)
        if self.phase.kind != "stand" or self.tick:
            raise RuntimeError("walk_on() on a generator that has moved")
        self.xdot = np.asarray(com_vel_m_s, float)[:2] * (self.m / self.m_p)  # feet at rest
        self.command, self._stopping = command, False
        self._planned = replace(command, forward_speed_m_s=float(speed_m_s),
                                lateral_speed_m_s=0.0, turn_rate_rad_s=0.0)
        self._prepare_searches(command)
        self._enter(self._walk_phase(self.phase.index + 1, self.tick, support, self.phase.feet,
                                     start_zmp=start_zmp_m))

    def walk_on_target(self, feet: np.ndarray, landed: int, command: MoveCommand
                       ) -> tuple[np.ndarray, float]:
        """The condition a moving CoM must meet at a step's start, the feet at rest on
        ``feet`` (2, 3: x, y, yaw) and foot ``landed`` just down, for :meth:`walk_on` to go on
        in the cyclic gait of ``command``: ``c + c' / w = value`` (world, m), returned as
        ``(value, w)`` with ``w`` the pendulum's natural frequency (1/s). The cyclic gait's
        divergent component (Eq. 6) in the CoM's terms: the pendulum is the CoM less the feet
        masses."""
        feet = np.asarray(feet, float)
        q_pendulum = self._cyclic_target(feet, landed, command)
        return (self.m_p * q_pendulum + self.m_f * feet[:, :2].sum(axis=0)) / self.m, self.omega

    @property
    def planned_speed_m_s(self) -> float:
        """The forward speed the current steps are planned at (the command ramped per step)."""
        return self._planned.forward_speed_m_s

    def displace_pendulum(self, com_m: np.ndarray, com_vel_m_s: np.ndarray) -> None:
        """Move the model's pendulum so that the model's CoM moves by ``com_m`` (m, x and y)
        and its velocity by ``com_vel_m_s`` (m/s): a model displacement made elsewhere (the
        controller's standing model pendulum, Eq. 3) handed over to the generator, which plans
        from it at its next plan. Standing only (a walking plan would not see it until the
        next replan)."""
        if self.phase.kind != "stand":
            raise RuntimeError("displace_pendulum() while walking")
        self._shift_pendulum(com_m, com_vel_m_s)

    def _shift_pendulum(self, com_m: np.ndarray, com_vel_m_s: np.ndarray) -> None:
        """Move the pendulum by what moves the model's CoM by ``com_m`` and its velocity by
        ``com_vel_m_s`` (the pendulum carries ``m_p / m`` of the CoM)."""
        share = self.m_p / self.m
        self.x = self.x + np.asarray(com_m, float)[:2] / share
        self.xdot = self.xdot + np.asarray(com_vel_m_s, float)[:2] / share

    def absorb_push(self, com_m: np.ndarray, com_vel_m_s: np.ndarray) -> None:
        """A push the robot measured, handed to the model at once: its CoM moves by ``com_m``
        (m, x and y) and its velocity by ``com_vel_m_s`` (m/s), and, walking, the rest of the
        step is replanned from there now, the step search free to cut the current double
        support short (the swing foot lifts at once) as well as to move the landing and the
        touchdown (Sec. VI-A/B) -- instead of learning of the push only through the virtual
        moment, one replan period after another."""
        self._shift_pendulum(com_m, com_vel_m_s)
        if self.phase.kind == "walk":
            self._timed("push", self._replan_current, False, True)

    def set_command(self, command: MoveCommand) -> None:
        """Change the command now; the current swing foot is redirected if there is time."""
        command.validate(self.p.limits)
        if self.phase.kind != "walk":
            raise RuntimeError(f"set_command() in phase {self.phase.kind!r}: call start() first")
        self.command = command
        self._prepare_searches(command)
        self._next_step_plan = None  # planned for the old command
        self._planned = self._ramped(command, from_planned=self._planned)
        self._timed("command", self._replan_current, True)

    def stop(self) -> None:
        """Slow down to walking in place, then stand still with the feet side by side."""
        if self.command is not None and not self._stopping:
            self._stopping = True
            self._next_step_plan = None
            self.command = replace(self.command, forward_speed_m_s=0.0, lateral_speed_m_s=0.0,
                                   turn_rate_rad_s=0.0)
            if self.phase.kind == "walk":
                self._replan_current(new_target=False)

    # -- per tick --------------------------------------------------------------------------

    kind = "walk"  # gait.interface.Gait

    @property
    def time_s(self) -> float:
        return self.t0 + self.tick * self.dt

    @property
    def moving(self) -> bool:
        """Whether it walks (``False``: it stands)."""
        return self.phase.kind != "stand"

    def stabilizing_gains(self, design: str, rate_rad_s: float) -> None:
        """Walking asks for no gains of its own (:class:`gait.interface.Gait`)."""
        return None

    def vertical_force_ratio(self) -> None:
        """Walking plans the weight's vertical force (:class:`gait.interface.Gait`)."""
        return None

    def foot_landed(self, foot: int, position_m: np.ndarray) -> None:
        """A walking plan keeps its landing points (the controller holds the foot where it
        landed)."""

    def records(self, name: str) -> list[dict]:
        """``"step_changes"``: :attr:`step_changes`; a walk moves no running landing."""
        return self.step_changes if name == "step_changes" else []

    def _pendulum_zmp_now(self, i: int) -> np.ndarray:
        p = self._cache["p_pend"][i]
        return self._stand_zmp(p) if self.phase.kind == "stand" else p

    def reference(self) -> GaitReference:
        """The gait at the current tick (before ``M_virtual`` of this tick acts)."""
        i = self._row()
        c = self._cache
        p_pend = self._pendulum_zmp_now(i)
        share = self.m_p / self.m  # the pendulum's share of the model's CoM
        # plain floats: at this size numpy's per-call cost is most of the work
        (x0, x1), (v0, v1), (p0, p1) = self.x.tolist(), self.xdot.tolist(), p_pend.tolist()
        w2 = self.omega**2
        a0, a1 = w2 * (x0 - p0), w2 * (x1 - p1)  # the pendulum's acceleration (Eq. 3)
        com = c["com_feet"][i] + (share * x0, share * x1, share * self.h_p)
        com_vel = c["com_feet_vel"][i] + (share * v0, share * v1, 0.0)
        com_acc = c["com_feet_acc"][i] + (share * a0, share * a1, 0.0)
        if self.phase.kind == "stand":  # the whole model's ZMP under the pendulum's feedback
            zmp = share * p_pend + c["zmp_feet"][i]
        else:
            zmp = c["zmp"][i].copy()
        yaw, rate = c["yaw"][i], c["yaw_rate"][i]
        feet_pos, feet_acc = c["feet_pos"][i], c["feet_acc"][i]
        l_rate = self._momentum_rate((x0, x1, self.h_p), (a0, a1, 0.0), feet_pos.tolist(),
                                     feet_acc.tolist())
        y0, y1 = yaw.tolist()
        r0, r1 = rate.tolist()
        progress, progress_rate = np.full(2, np.nan), np.zeros(2)
        ph = self.phase
        walking = ph.kind == "walk" and ph.ss_s > 0.0
        if walking:
            t_ss = i * self.dt - ph.ds_s
            if t_ss >= -1e-12:
                progress[1 - ph.support] = min(t_ss / ph.ss_s, 1.0)
                progress_rate[1 - ph.support] = 1.0 / ph.ss_s
        return GaitReference(
            time_s=self.time_s, phase=PHASES[c["phase"][i]], step_index=self.phase.index,
            com_m=com, com_vel_m_s=com_vel, com_acc_m_s2=com_acc,
            pendulum_m=self.x.copy(), pendulum_vel_m_s=self.xdot.copy(),
            dcm_m=np.array((x0 + v0 / self.omega, x1 + v1 / self.omega)), zmp_m=zmp,
            feet_pos_m=feet_pos.copy(), feet_vel_m_s=c["feet_vel"][i].copy(),
            feet_acc_m_s2=feet_acc.copy(), feet_yaw_rad=yaw.copy(),
            feet_yaw_rate_rad_s=rate.copy(), feet_yaw_acc_rad_s2=c["yaw_acc"][i].copy(),
            contact=c["contact"][i].copy(), landing_m=self.phase.landing.copy(),
            body_yaw_rad=0.5 * (y0 + y1), body_yaw_rate_rad_s=0.5 * (r0 + r1),
            angular_momentum_rate_nm=l_rate, swing_progress=progress,
            swing_rate_per_s=progress_rate, support_foot=ph.support if walking else -1,
            phase_time_s=i * self.dt if walking else math.nan,
            double_support_s=ph.ds_s if walking else math.nan,
            single_support_s=ph.ss_s if walking else math.nan)

    def _momentum_rate(self, pend_pos, pend_acc, feet_pos, feet_acc) -> np.ndarray:
        """The three-mass model's angular momentum rate about its CoM (Nm, world):
        :func:`gait.reduced_models.angular_momentum_rate_point_masses` for the pendulum and
        the two foot masses (the feet's a ``foot_com_height_m`` above their soles)."""
        lift = self.p.foot_com_height_m
        positions = (pend_pos, (feet_pos[0][0], feet_pos[0][1], feet_pos[0][2] + lift),
                     (feet_pos[1][0], feet_pos[1][1], feet_pos[1][2] + lift))
        return angular_momentum_rate_point_masses(self._mass_list, positions,
                                                  (pend_acc, feet_acc[0], feet_acc[1]))

    def step(self, m_virtual_nm: np.ndarray | None = None) -> None:
        """Advance one tick; ``m_virtual_nm`` (x, y, ZMP convention of Eq. 3: it accelerates the
        pendulum along the axis) acts on the model's pendulum during it (Sec. VI-B); a NaN
        moment counts as zero. Only a moment whose norm exceeds ``virtual_moment_deadband_nm``
        starts the periodic replans: a smaller one moves the pendulum as any other, and the
        replan at the step's end plans from where it is."""
        p = self._pendulum_zmp_now(self._row())
        if self._replans.acting(m_virtual_nm, self.tick):
            # x'' = w^2 (x - p) + M / (m h) = w^2 (x - (p - M / (m g)))
            p = p - np.asarray(m_virtual_nm, float) / (self.m_p * GRAVITY_M_S2)
        self.x, self.xdot = pendulum_step(self.x, self.xdot, p, self._transition)
        self.tick += 1
        left = self.phase.n_ticks - (self.tick - self.phase.start_tick)
        if left <= 0:
            self._timed("step", self._next_phase)
        else:  # a replan due on the tick the next step is prepared happens on it too
            if self.phase.kind == "walk" and self._replans.due(self.tick):
                self._timed("virtual", self._replan_current, False)
            if left == self.planner.latency_ticks + PREPARE_AHEAD_TICKS and self.prepare_ahead:
                self._timed("ahead", self._prepare_next_step)
        pending = self._pending_change
        if pending is not None and self.tick >= pending["due"]:
            self._timed("search", self._take_step_change, True)

    def _timed(self, reason: str, replan, *args) -> None:
        start = time.perf_counter()
        replan(*args)
        self.replan_log.append((reason, time.perf_counter() - start))

    # -- phases ----------------------------------------------------------------------------

    def _row(self) -> int:
        return min(self.tick - self.phase.start_tick, self._cache["zmp"].shape[0] - 1)

    def _phase_ticks(self, phase: Phase) -> int:
        return 1 << 62 if phase.kind == "stand" else round(phase.duration_s / self.dt)

    def _current_zmp(self) -> np.ndarray:
        return self._cache["zmp"][self._row()].copy()

    def _ramped(self, target: MoveCommand, from_planned: MoveCommand | None = None) -> MoveCommand:
        """The command one step closer to ``target`` within the speed-change limits."""
        prev = from_planned or self._planned
        dv, dw = self.p.max_speed_change_m_s, self.p.max_turn_change_rad_s

        def toward(a: float, b: float, limit: float) -> float:
            return a + min(max(b - a, -limit), limit)

        ramped = (toward(prev.forward_speed_m_s, target.forward_speed_m_s, dv),
                  toward(prev.lateral_speed_m_s, target.lateral_speed_m_s, dv),
                  toward(prev.turn_rate_rad_s, target.turn_rate_rad_s, dw))
        if ramped == (target.forward_speed_m_s, target.lateral_speed_m_s, target.turn_rate_rad_s):
            return target
        return replace(target, forward_speed_m_s=ramped[0], lateral_speed_m_s=ramped[1],
                       turn_rate_rad_s=ramped[2])

    def _body_pose(self, foot: np.ndarray, side: int) -> tuple[float, float, float]:
        """The body pose (x, y, yaw) a foot at ``foot`` stands beside."""
        offset = 0.5 * self.p.width_m if side == 0 else -0.5 * self.p.width_m
        yaw = float(foot[2])
        return (float(foot[0] + offset * math.sin(yaw)), float(foot[1] - offset * math.cos(yaw)),
                yaw)

    def _footsteps(self, support_pose: np.ndarray, support: int, command: MoveCommand,
                   n: int) -> list[np.ndarray]:
        """The next ``n`` landing poses (x, y, yaw) after a support on ``support``."""
        bx, by, byaw = self._body_pose(support_pose, support)
        steps = plan_steps(command, n, start_x_m=bx, start_y_m=by, start_yaw_rad=byaw,
                           width_m=self.p.width_m, first_swing=SIDES[1 - support],
                           limits=self.p.limits)
        return [np.array([s.x_m, s.y_m, s.yaw_rad]) for s in steps]

    def _walk_phase(self, index: int, start_tick: int, support: int, feet: np.ndarray,
                    start_zmp: np.ndarray | None = None, first: bool = False,
                    landing: np.ndarray | None = None, command: MoveCommand | None = None,
                    first_ds_s: float | None = None, single_support_s: float | None = None
                    ) -> Phase:
        """A step: double support from the previous foot's toe (or ``start_zmp``) to the
        support foot's heel, then single support on ``support`` (``single_support_s``, or the
        command's) while the other foot swings to ``landing`` (planned from the command if not
        given)."""
        command = command or self._planned
        feet = np.array(feet, float)
        swing = 1 - support
        if landing is None:
            landing = self._footsteps(feet[support], support, command, 1)[0]
        if first:
            ds = self.p.start_double_support_s if first_ds_s is None else first_ds_s
        else:
            ds = command.double_support_s
        ds = round(ds / self.dt) * self.dt
        if single_support_s is None:
            single_support_s = command.step_s - command.double_support_s
        ss = round(single_support_s / self.dt) * self.dt
        sup = feet[support]
        d_sup = _heading(sup[2])
        ht_sup = self.p.heel_toe(float(d_sup @ (landing[:2] - feet[swing, :2])) / 2.0)
        if start_zmp is None:
            prev = feet[swing]
            ht_prev = self.p.heel_toe(float(_heading(prev[2]) @ (sup[:2] - prev[:2])))
            q1 = prev[:2] + ht_prev * _heading(prev[2])
        else:
            q1 = np.asarray(start_zmp, float)
        length_next = float(d_sup @ (landing[:2] - sup[:2]))
        # heel to toe on a step forward, toe to heel on one backward
        ht = self.p.heel_toe(max(length_next, ht_sup) if length_next >= 0
                            else min(length_next, ht_sup))
        land = np.array(feet)
        land[swing] = landing
        phase = Phase("walk", index, start_tick, ds, ss, q1, sup[:2] - ht * d_sup,
                       sup[:2] - ht * d_sup, sup[:2] + ht * d_sup, feet, support, land)
        phase.swing = self._swing_plan(phase, feet[swing], np.zeros(3), np.zeros(3), 0.0, 0.0,
                                       0.0, ds)
        return phase

    def _terminal_phase(self, index: int, start_tick: int, feet: np.ndarray, q1: np.ndarray) -> Phase:
        middle = feet[:, :2].mean(axis=0)
        ds = round(self.p.terminal_double_support_s / self.dt) * self.dt
        return Phase("terminal", index, start_tick, ds, 0.0, np.asarray(q1, float), middle,
                      middle, middle, np.array(feet, float), -1, np.array(feet, float))

    def _stand_phase(self, index: int, start_tick: int, feet: np.ndarray, zmp: np.ndarray) -> Phase:
        zmp = np.asarray(zmp, float)
        return Phase("stand", index, start_tick, self.dt, 0.0, zmp, zmp, zmp, zmp,
                      np.array(feet, float), -1, np.array(feet, float))

    def _swing_plan(self, phase: Phase, pose: np.ndarray, vel: np.ndarray, acc: np.ndarray,
                    z: float, vz: float, az: float, t0_s: float) -> SwingPlan:
        """A swing from (pose, vel, acc) at phase time ``t0_s`` to the landing at the phase end."""
        swing = 1 - phase.support
        target = phase.landing[swing].copy()
        target[2] = pose[2] + math.remainder(target[2] - pose[2], math.tau)  # shortest turn
        duration = phase.duration_s - t0_s
        coeffs = quintic_coefficients(np.array([pose[0], pose[1], z, pose[2]]),
                                      np.array([vel[0], vel[1], vz, vel[2]]),
                                      np.array([acc[0], acc[1], az, acc[2]]),
                                      np.array([target[0], target[1], 0.0, target[2]]), duration)
        fresh = duration >= 0.5 * phase.ss_s
        height = max(0.0, self.p.swing_height_m - z) if fresh else 0.0
        first, last = self.p.swing_horizontal_window
        if (first, last) == (0.0, 1.0):
            return SwingPlan(t0_s, duration, coeffs, height)
        # a fresh swing's horizontal motion starts late (a replanned one at once: it moves),
        # and ends early, but never in less than half the time left
        start_s = first * phase.ss_s if fresh else 0.0
        end_s = max(duration - (1.0 - last) * phase.ss_s, start_s + 0.5 * (duration - start_s))
        coeffs_h = quintic_coefficients(coeffs[0], np.array([vel[0], vel[1], vz, vel[2]]),
                                        np.array([acc[0], acc[1], az, acc[2]]),
                                        np.array([target[0], target[1], 0.0, target[2]]),
                                        end_s - start_s)
        return SwingPlan(t0_s, duration, coeffs, height, (start_s, end_s), coeffs_h)

    # -- sampling --------------------------------------------------------------------------

    def _enter(self, phase: Phase, cut_double_support: bool = False,
               samples: dict | None = None) -> None:
        """Make ``phase`` the current one and meet its boundary; ``cut_double_support``: a
        step change it needs may start its single support at once; ``samples``: the phase's,
        if sampled ahead (:meth:`_prepare_next_step`)."""
        phase.n_ticks = self._phase_ticks(phase)
        self.phase = phase
        n = 1 if phase.kind == "stand" else self._phase_ticks(phase)
        self._cache = (sample_phase(phase, np.arange(n) * self.dt, self.model) if samples is None
                       else samples)
        self._base_zmp = self._cache["zmp"].copy()
        self._base_pend = self._cache["p_pend"].copy()
        self.shift = np.zeros((2, 2))
        if phase.kind in ("walk", "terminal"):
            self._solve_boundary(0, cut_double_support=cut_double_support)
        self._prefetch_next_cyclic()

    def _next_phase(self) -> None:
        ph, tick = self.phase, self.tick
        feet = ph.landing.copy()
        if ph.kind == "walk":
            if ph.ends_walk:
                q1 = self._cache["zmp"][-1]
                self._enter(self._terminal_phase(ph.index + 1, tick, feet, q1))
                return
            ahead, self._next_ahead = self._next_ahead, None
            if ahead is not None and ahead["inputs"] == self._next_step_inputs():
                self._planned, self._next_step_plan = ahead["planned"], None
                self.steps_prepared_ahead += 1
                self._enter(ahead["step"], self.p.step_change_cuts_double_support,
                            samples=self.planner.take(ahead["ticket"], ahead["job"]))
                return
            if ahead is not None:  # the step changed since: its samples are not this one's
                self.planner.discard(ahead["ticket"])
            self._planned, step = self._next_step()
            self._next_step_plan = None
            self._enter(step, cut_double_support=self.p.step_change_cuts_double_support)
        elif ph.kind == "terminal":
            self.command, self._stopping = None, False
            self._enter(self._stand_phase(ph.index + 1, tick, feet, ph.zmp_q2))

    def _next_step(self) -> tuple[MoveCommand, Phase]:
        """The walking step after the current one, as the command and the two-step search's
        plan stand now: its planned command and the step (not entered)."""
        ph = self.phase
        landed, feet = 1 - ph.support, ph.landing.copy()
        planned = self._ramped(self.command)
        plan = self._next_step_plan
        if plan is not None and plan["step_index"] != ph.index + 1:
            plan = None
        # the two-step search's plan of this step if it has one, else the command's
        step = self._walk_phase(ph.index + 1, ph.start_tick + ph.n_ticks, landed, feet,
                                start_zmp=self._cache["zmp"][-1], command=planned,
                                landing=None if plan is None else plan["landing"],
                                single_support_s=None if plan is None
                                else plan["single_support_s"])
        if plan is not None:
            nominal = self._footsteps(feet[landed], landed, planned, 1)[0]
            # as for a step change (_change_step): a plan that moves the step catches a
            # push, and a walk told to stop goes on one more step after it
            step.walks_on = (float(np.linalg.norm(plan["landing"][:2] - nominal[:2]))
                             > self.p.last_step_change_m)
        return planned, step

    def _next_step_inputs(self) -> tuple:
        """Everything :meth:`_next_step` depends on, to tell whether a step prepared ahead
        is still the one the current step's end would make."""
        ph, plan = self.phase, self._next_step_plan
        return (ph.index, ph.start_tick + ph.n_ticks, ph.support, ph.landing.tobytes(),
                self._cache["zmp"][-1].tobytes(), self.command, self._planned,
                None if plan is None else (plan["step_index"], plan["landing"].tobytes(),
                                           plan["single_support_s"]))

    def _prepare_next_step(self) -> None:
        """Build the next step a few ticks before this one ends and have the planner sample
        it (:func:`gait.phases.sample_phase`, a third of a step end's work), so that the
        step's end only meets the new step's boundary. If anything the next step depends on
        changes meanwhile (a replan, a step change, a new command), the step's end builds it
        anew."""
        ph = self.phase
        if ph.kind != "walk" or ph.ends_walk or self.command is None:
            return
        if self._next_ahead is not None:
            self.planner.discard(self._next_ahead["ticket"])
        planned, step = self._next_step()
        step.n_ticks = self._phase_ticks(step)
        job = Job("sample_phase", (), dict(phase=step, n=step.n_ticks, dt=self.dt,
                                           model=self.model))
        self._next_ahead = dict(inputs=self._next_step_inputs(), planned=planned, step=step,
                                ticket=self.planner.submit(job), job=job)

    @staticmethod
    def _is_still(command: MoveCommand | None) -> bool:
        return command is None or (command.forward_speed_m_s == 0 and command.lateral_speed_m_s == 0
                                   and command.turn_rate_rad_s == 0)

    def _stand_zmp(self, p_rest: np.ndarray) -> np.ndarray:
        """Standing: the pendulum's ZMP that returns its divergent component to the rest
        point ``p_rest`` at ``stand_dcm_rate_rad_s`` (q' = w (q - p))."""
        q = self.x + self.xdot / self.omega
        return p_rest + (1.0 + self.p.stand_dcm_rate_rad_s / self.omega) * (q - p_rest)

    # -- replanning ------------------------------------------------------------------------

    def _replan_current(self, new_target: bool, urgent: bool = False) -> None:
        """Redo the rest of the current step from this tick: the landing point (if the command
        changed and there is time), the swing from where the foot is, the boundary shift;
        ``urgent``: a step change may cut the double support short."""
        ph, i0 = self.phase, self._row()
        tau0 = i0 * self.dt
        if new_target:
            remaining = ph.duration_s - tau0
            if remaining > self.p.min_replan_swing_s:
                swing = 1 - ph.support
                ph.landing[swing] = self._footsteps(ph.feet[ph.support], ph.support,
                                                    self._planned, 1)[0]
                self._redirect_swing(i0)
                self._resample_from(i0)
        self._solve_boundary(i0, cut_double_support=urgent)

    def _redirect_swing(self, i0: int) -> None:
        """Replan the swing of the current phase from the foot's motion at row ``i0`` to its
        (possibly moved) landing at the (possibly moved) phase end."""
        ph, c, tau0 = self.phase, self._cache, i0 * self.dt
        swing = 1 - ph.support
        if tau0 >= ph.ds_s:  # mid-swing: from the foot's current motion
            pose = np.r_[c["feet_pos"][i0, swing, :2], c["yaw"][i0, swing]]
            vel = np.r_[c["feet_vel"][i0, swing, :2], c["yaw_rate"][i0, swing]]
            acc = np.r_[c["feet_acc"][i0, swing, :2], c["yaw_acc"][i0, swing]]
            ph.swing = self._swing_plan(ph, pose, vel, acc, c["feet_pos"][i0, swing, 2],
                                        c["feet_vel"][i0, swing, 2], c["feet_acc"][i0, swing, 2],
                                        tau0)
        else:
            ph.swing = self._swing_plan(ph, ph.feet[swing], np.zeros(3), np.zeros(3), 0.0, 0.0,
                                        0.0, ph.ds_s)

    def _resample_from(self, i0: int) -> None:
        """Sample the current phase anew from row ``i0`` to its (possibly changed) end."""
        ph = self.phase
        ph.n_ticks = self._phase_ticks(ph)
        rows = sample_phase(ph, np.arange(i0, ph.n_ticks) * self.dt, self.model)
        for key, value in rows.items():
            self._cache[key] = np.concatenate([self._cache[key][:i0], value])
        self._base_zmp = np.concatenate([self._base_zmp[:i0], rows["zmp"]])
        self._base_pend = np.concatenate([self._base_pend[:i0], rows["p_pend"]])

    def _boundary_target(self) -> np.ndarray:
        """The divergent component the current step must end with: the cyclic gait's of the
        two steps after it (Eq. 6), or, when the walk stops, the terminal double support's."""
        ph, dt = self.phase, self.p.cycle_dt_s
        feet = ph.landing
        landed = 1 - ph.support
        if ph.kind == "terminal":
            return self._rest_point(feet)
        if self.tick == ph.start_tick:  # the decision to stop is taken at a step's start
            # a step whose landing a step change has already moved away from the feet side by
            # side (a stop asked for on the tick the step changed) walks on, as below
            ph.ends_walk = (self._stopping and self._is_still(self._planned)
                            and not ph.walks_on and not self._landing_moved(ph))
        if ph.ends_walk:
            term = self._terminal_phase(0, 0, feet, ph.zmp_toe + self.shift[0])
            tau = np.arange(round(term.duration_s / dt)) * dt
            samples = sample_phase(term, tau, self.model)["p_pend"]
            rest = self._rest_point(feet)
            a = math.exp(self.omega * samples.shape[0] * dt)
            c = dcm_end_of_samples(np.zeros(2), samples, self.omega, dt)
            return (rest - c) / a
        return self._cyclic_target(feet, landed, self._ramped(self.command))

    def _landing_moved(self, ph: Phase) -> bool:
        """Whether step ``ph`` lands more than ``last_step_change_m`` from where the planned
        command puts its swing foot."""
        nominal = self._footsteps(ph.feet[ph.support], ph.support, self._planned, 1)[0]
        moved = ph.landing[1 - ph.support, :2] - nominal[:2]
        return float(np.linalg.norm(moved)) > self.p.last_step_change_m

    def _cyclic_target(self, feet: np.ndarray, landed: int, command: MoveCommand) -> np.ndarray:
        """The cyclic gait's divergent component at the start of the next step (world).

        It depends only on the command and on where the feet are relative to each other, so it
        is computed in the frame of the foot that lands next and memoized: in a steady gait
        every step after the first few reuses it."""
        key, origin, rot, local_feet = self._cyclic_key(feet, landed, command)
        cache = self._cyclic_cache
        local = None if cache is None else cache.get(key)
        if local is None:
            ahead = self._cyclic_prefetched.pop(key, None)
            local = (self._cyclic_target_local(local_feet, landed, command) if ahead is None
                     else self.planner.take(*ahead))
            if cache is not None:
                if len(cache) > 256:
                    cache.clear()
                cache[key] = local
        return origin[:2] + rot @ local

    def _cyclic_key(self, feet: np.ndarray, landed: int, command: MoveCommand):
        """The memo key of :meth:`_cyclic_target` (the landed foot, the other foot relative to
        it, the command), the landed foot's position and heading, and the feet in its frame."""
        origin, rot = feet[landed], _rotation(float(feet[landed, 2]))
        other = feet[1 - landed]
        dx, dy = rot.T @ (other[:2] - origin[:2])
        rel = np.array([dx, dy, math.remainder(other[2] - origin[2], math.tau)])
        key = (landed, round(float(dx), 9), round(float(dy), 9), round(float(rel[2]), 9), command)
        local_feet = np.zeros((2, 3))
        local_feet[1 - landed] = rel
        return key, origin, rot, local_feet

    def _prefetch_next_cyclic(self) -> None:
        """Have the planner compute the cyclic gait the next step's boundary will ask for (as
        the command and this step's landing stand now), while this step runs: a new command
        costs its cyclic gait 0.4 ms, at every step of a speed ramp. If the next step turns
        out otherwise (a step change, a new command), its own is computed then."""
        ph = self.phase
        if ph.kind != "walk" or self._cyclic_cache is None or self.command is None:
            return
        planned_next = self._ramped(self.command)  # the next step's planned command
        support_next = 1 - ph.support  # the foot that lands now supports the next step
        landing_next = self._footsteps(ph.landing[support_next], support_next, planned_next,
                                       1)[0]
        feet = ph.landing.copy()
        feet[1 - support_next] = landing_next
        command = self._ramped(self.command, from_planned=planned_next)
        key, _, _, local_feet = self._cyclic_key(feet, 1 - support_next, command)
        if key in self._cyclic_cache or key in self._cyclic_prefetched:
            return
        for ticket, _ in self._cyclic_prefetched.values():  # asked ahead, not asked for
            self.planner.discard(ticket)
        self._cyclic_prefetched.clear()
        job = Job("cyclic_target", (self.p, self.dt),
                  dict(feet=local_feet, landed=1 - support_next, command=command))
        self._cyclic_prefetched[key] = (self.planner.submit(job), job)

    def _cyclic_target_local(self, feet: np.ndarray, landed: int, command: MoveCommand
                             ) -> np.ndarray:
        dt = self.p.cycle_dt_s
        steps = self._footsteps(feet[landed], landed, command, 2)
        first = self._walk_phase(0, 0, landed, feet, command=command, landing=steps[0])
        second = self._walk_phase(0, 0, 1 - landed, first.landing, command=command,
                                  landing=steps[1])
        cycle = np.vstack([sample_phase(ph, np.arange(round(ph.duration_s / dt)) * dt, self.model)["p_pend"]
                           for ph in (first, second)])
        return cyclic_dcm(cycle, steps[1][:2] - feet[landed, :2], self.omega, dt)

    def _rest_point(self, feet: np.ndarray) -> np.ndarray:
        """Where the pendulum rests when the model's ZMP is midway between the feet."""
        pos = np.zeros((1, 2, 3))
        pos[0, :, :2] = feet[:, :2]
        pos[0, :, 2] = self.p.foot_com_height_m
        return pendulum_zmp(feet[:, :2].mean(axis=0)[None], self.m_p, self.m_f, pos,
                            np.zeros((1, 2, 3)))[0]

    def _solve_boundary(self, i0: int, allow_step_change: bool = True,
                        cut_double_support: bool = False) -> None:
        """Shift the ZMP of the rest of the step so that its end meets the boundary condition
        (the CasADi program, in the support sole's frame): the single-support ZMP within the
        sole, and, if that is not enough, the double support's path within the feet."""
        ph = self.phase
        target = self._boundary_target()
        base, sens_w = self._base_pend[i0:], self._cache["sens"][i0:]
        q_now = self.x + self.xdot / self.omega
        q_end = dcm_end_of_samples(q_now, base, self.omega, self.dt)
        growth = math.exp(self.omega * base.shape[0] * self.dt)
        decay = np.exp(-self.omega * self.dt * np.arange(base.shape[0]))
        sens = growth * (math.exp(-self.omega * self.dt) - 1.0) * (decay @ sens_w)  # Eq. 6
        rot = _rotation(float(ph.feet[ph.support, 2] if ph.support >= 0 else ph.feet[:, 2].mean()))
        result = self.solver.solve(rot.T @ q_end, sens, rot.T @ target, self._shift_bounds)
        if not result.solved:
            self.boundary_failures += 1
        shift = result.zmp_shift @ rot.T  # rows: the groups' shifts, world frame
        self.shift, self.dcm_target = shift, target
        self._cache["zmp"][i0:] = self._base_zmp[i0:] + self._cache["adjust"][i0:] @ shift
        self._cache["p_pend"][i0:] = base + sens_w @ shift
        self._replans.replanned(self.tick)
        self.replans += 1
        residual = q_end + sens @ shift - target
        if (allow_step_change and self.p.step_changes and ph.kind == "walk"
                and float(np.linalg.norm(residual)) > self.p.step_change_threshold_m
                and ph.duration_s - i0 * self.dt > self.p.min_replan_swing_s
                and self._change_step(i0, rot, q_now, cut_double_support)):
            self._solve_boundary(i0, allow_step_change=False)

    def _change_step(self, i0: int, rot: np.ndarray, q_now: np.ndarray,
                     cut_double_support: bool = False) -> bool:
        """The ZMP cannot meet the boundary within the sole: move the landing point and the
        touchdown time (:class:`gait.step_search.StepSearch`, Sec. VI-A/B), redirect the swing
        and resample the rest of the step. With ``cut_double_support`` a double support in
        progress ends now and the swing foot lifts at once.

        The search is a job of the :attr:`planner`: with its latency 0 it is solved and the
        step changed at once (returns whether anything changed); otherwise its answer changes
        the step ``latency_ticks`` later (:meth:`_take_step_change`; returns ``False``), and
        no other search starts for the step meanwhile."""
        if self._pending_change is not None:
            return False
        ph, p = self.phase, self.p
        support, swing = ph.support, 1 - ph.support
        origin = ph.feet[support, :2]

        def local(v):
            return rot.T @ (np.asarray(v, float) - origin)

        tau0 = i0 * self.dt
        side = 1.0 if swing == 0 else -1.0  # the swing foot lands to this side (support y)
        # the double support ends at once only if the weight can leave the swing foot: a push
        # that drives the divergent component toward it (sideways) needs the support first
        cut = (cut_double_support and tau0 < ph.ds_s
               and side * float(local(q_now)[1]) < 0.5 * p.width_m)
        ds_s, ss_s = ph.ds_s, ph.ss_s
        if cut:  # the single support starts now: the search's time runs from here
            ds_s = max(tau0, self.dt)
            ss_s = ph.ss_s + ph.ds_s - ds_s
        remaining = ds_s + ss_s - tau0          # time to the touchdown
        elapsed_ss = max(0.0, tau0 - ds_s)
        rest_ds = ds_s - min(tau0, ds_s)  # the search's time runs to touchdown
        # the single support's ZMP as planned (the cache still has a cut double support's)
        ss_zmp = self._cache["zmp"][max(i0, round(ph.ds_s / self.dt)):].mean(axis=0)
        heading = _heading(float(ph.landing[swing, 2]))
        landing_nom = local(ph.landing[swing, :2])
        command = self.command or self._planned
        lo, hi = self._landing_box(side)
        if self.landing_run is not None:  # kept on the ground the landing's sole rests on
            lateral = float(max(landing_nom[1] - lo[1], hi[1] - landing_nom[1]))
            back, forward = self.landing_run(ph.landing[swing], lateral)
            cut_lo = max(lo[0], landing_nom[0] - back)
            cut_hi = min(hi[0], landing_nom[0] + forward)
            if cut_lo <= cut_hi:
                lo[0], hi[0] = cut_lo, cut_hi
        first_step = dict(
            q0=local(q_now), p_ss=local(ss_zmp), a=local(ph.zmp_toe + self.shift[0]),
            l_nom=landing_nom,
            b_offset=-self.p.heel_toe(float(landing_nom[0])) * (rot.T @ heading))  # its heel
        t_range = (max(p.min_replan_swing_s, p.min_single_support_s - elapsed_ss) + rest_ds,
                   max(p.min_replan_swing_s, p.max_single_support_s - elapsed_ss) + rest_ds)
        key = round(command.double_support_s / self.dt)
        setup = (self.omega, key * self.dt, self.dt)
        one_job = Job("step_search", setup, dict(
            **first_step, q_offset=local(self.dcm_target) - landing_nom, t_nom=remaining,
            t_min=t_range[0], t_max=t_range[1], dl_min=lo - landing_nom,
            dl_max=hi - landing_nom))
        one, two, two_job = self.planner.submit(one_job), None, None
        if p.two_step_search and not ph.ends_walk:  # its job does not need the first's answer
            two_job = self._two_step_job(first_step, origin, rot, command, remaining, t_range,
                                         (lo, hi), side)
            two = self.planner.submit(two_job)
        self._pending_change = {
            "tick": self.tick, "due": self.tick + self.planner.latency_ticks,
            "step_index": ph.index, "one": one, "two": two, "one_job": one_job,
            "two_job": two_job, "cut": cut, "rot": rot,
            "origin": origin.copy(), "landing_nom": landing_nom, "command": command,
            "first_step": first_step}
        if self.planner.latency_ticks == 0:
            return self._take_step_change(solve_boundary=False)
        return False

    def _take_step_change(self, solve_boundary: bool = True) -> bool:
        """Change the step with the answer of the pending search (:meth:`_change_step`), from
        this tick: its landing change as found, its touchdown at the time found (the search's
        time runs from its submission). ``solve_boundary``: meet the boundary again after a
        change. Returns whether the step changed; a search of a step that has ended changes
        nothing, nor one whose answer a paced planner has not received yet (it is taken on a
        later tick)."""
        pending = self._pending_change
        if pending["step_index"] != self.phase.index:
            for ticket in (pending["one"], pending["two"]):
                if ticket is not None:
                    self.planner.discard(ticket)
            self._pending_change = None
            return False
        answers = pending.setdefault("answers", {})
        for name in ("one", "two"):
            if pending[name] is not None and name not in answers:
                answer = self.planner.take(pending[name], pending[name + "_job"],
                                           solve_late=not self.planner.paced)
                if answer is LATE:
                    return False  # a loop paced by the wall clock: taken on a later tick
                answers[name] = answer
        result, two = answers["one"], answers.get("two")
        self._pending_change = None
        ph, p = self.phase, self.p
        swing = 1 - ph.support
        i0 = self._row()
        tau0 = i0 * self.dt
        cut = pending["cut"] and tau0 < ph.ds_s
        planned = (ph.ds_s, ph.ss_s)
        if cut:  # the single support starts now
            ds = max(tau0, self.dt)
            ph.ds_s, ph.ss_s = ds, ph.ss_s + ph.ds_s - ds
        remaining = ph.duration_s - tau0
        t_ss = result.t_ss - (self.tick - pending["tick"]) * self.dt  # from this tick
        self._next_step_plan = None
        next_landing = None
        if (two is not None and np.all(np.isfinite(result.dL))
                and result.residual_m > p.step_change_threshold_m and two.solved):
            result, t_ss = two, two.t_ss - (self.tick - pending["tick"]) * self.dt
            next_landing = self._two_step_landing(pending, two)
        if not np.all(np.isfinite(result.dL)) or (
                np.abs(result.dL).max() < 1e-3 and abs(t_ss - remaining) < self.dt):
            ph.ds_s, ph.ss_s = planned  # nothing to change after all
            return False
        origin, rot, landing_nom = pending["origin"], pending["rot"], pending["landing_nom"]
        ph.landing[swing, :2] = origin + rot @ (landing_nom + result.dL)
        if ph.ends_walk and float(np.linalg.norm(result.dL)) > p.last_step_change_m:
            # the step that was to put the feet side by side catches a push instead: the walk
            # goes on, and the next step (the walk still stopping) brings them together
            ph.ends_walk, ph.walks_on = False, True
        ph.ss_s = max(ph.ss_s + (t_ss - remaining), self.dt)
        ph.ss_s = round(ph.ss_s / self.dt) * self.dt
        self._redirect_swing(i0)
        self._resample_from(i0)
        self.step_changes.append(step_change_record(
            ph.index, self.time_s, SIDES[swing], rot @ result.dL, single_support_s=ph.ss_s,
            double_support_cut=bool(cut), solved=result.solved, residual_m=result.residual_m,
            steps_ahead=1 if next_landing is None else 2))
        if next_landing is not None:
            self._next_step_plan = {"step_index": ph.index + 1, "landing": next_landing,
                                    "single_support_s": result.t_next}
            self.step_changes[-1].update({"next_landing_m": next_landing[:2].tolist(),
                                          "next_single_support_s": result.t_next})
        if solve_boundary:
            self._solve_boundary(i0, allow_step_change=False)
        return True

    def _two_step_job(self, first_step: dict, origin: np.ndarray, rot: np.ndarray,
                      command: MoveCommand, t_nom: float, t_range: tuple[float, float],
                      first_range: tuple[np.ndarray, np.ndarray], side: float) -> Job:
        """The two-step search for a push the current step alone cannot catch, in the support
        foot's frame (``origin``, ``rot``): the step after the current one nominally the
        command's from the current landing, the boundary at its end the cyclic gait's after
        it. ``first_step``: the one-step search's arguments of the current step; ``side``: the
        side the swing foot lands on (+1 left of the support)."""
        ph, p = self.phase, self.p
        support, swing = ph.support, 1 - ph.support

        def local(v):
            return rot.T @ (np.asarray(v, float) - origin)

        landing = ph.landing[swing]
        landing_nom = first_step["l_nom"]
        planned = self._ramped(command)  # as the next step will be planned
        after = self._footsteps(landing, swing, planned, 1)[0]  # the support foot's next
        l_next_nom = local(after[:2]) - landing_nom
        feet = np.array([landing, after]) if swing == 0 else np.array([after, landing])
        q_next = local(self._cyclic_target(feet, support, planned))
        lo, hi = self._landing_box(-side)  # beside the current landing, on its other side
        self._next_after = after  # the next step's nominal landing, for _two_step_landing
        self._next_nominal = l_next_nom
        return Job("two_step_search", (self.omega, round(command.double_support_s / self.dt)
                                       * self.dt, self.dt), dict(
            **first_step, l_next_nom=l_next_nom,
            b_offset_next=(-self.p.heel_toe(float(l_next_nom[0]))
                           * (rot.T @ _heading(float(after[2])))),
            q_offset_next=q_next - (landing_nom + l_next_nom), t_nom=t_nom, t_range=t_range,
            t_next_nom=planned.step_s - planned.double_support_s,
            t_next_range=(p.min_single_support_s, p.max_single_support_s),
            dl_range=(first_range[0] - landing_nom, first_range[1] - landing_nom),
            dl_next_range=(lo - l_next_nom, hi - l_next_nom),
            p_next_max=np.asarray(p.zmp_shift_max_m, float)))

    def _two_step_landing(self, pending: dict, result) -> np.ndarray:
        """The next step's landing (x, y, yaw; world) of a two-step search's answer."""
        next_landing = self._next_after.copy()
        next_landing[:2] = pending["origin"] + pending["rot"] @ (
            pending["landing_nom"] + result.dL + self._next_nominal + result.dL_next)
        return next_landing

    def _landing_box(self, side: float) -> tuple[np.ndarray, np.ndarray]:
        """The step limits (low, high; m, x and y in the support foot's frame) of a landing
        on ``side`` of the support foot (+1 its left), the feet kept ``min_width_m`` apart."""
        p, limits = self.p, self.p.limits
        lo = np.array([-limits.max_length_m, side * p.width_m - limits.max_lateral_m])
        hi = np.array([limits.max_length_m, side * p.width_m + limits.max_lateral_m])
        if side > 0:
            lo[1] = max(lo[1], p.min_width_m)
        else:
            hi[1] = min(hi[1], -p.min_width_m)
        return lo, hi

    def _prepare_searches(self, command: MoveCommand) -> None:
        """Have the planner build the step searches of ``command``'s double support now."""
        setup = (self.omega, round(command.double_support_s / self.dt) * self.dt, self.dt)
        self.planner.prepare("step_search", setup)
        if self.p.two_step_search:
            self.planner.prepare("two_step_search", setup)
        if self._cyclic_cache is not None:  # its cyclic gaits, asked for ahead
            self.planner.prepare("cyclic_target", (self.p, self.dt))
