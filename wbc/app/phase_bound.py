# SPDX-License-Identifier: Apache-2.0
"""The phase-aware one-step capture bound: how hard a push the robot can take with the step
it can physically make at the instant the push comes.

:class:`wbc.app.capture.DirectionalBound` counts a step as if the capture point rested over
the stepping foot and either foot could step at once. A real biped cannot: standing, the foot
on the pushed side must first give its weight to the other one (``supervisors.
step_out_double_support_s``) and then swing for at least the shortest single support while
the centre of pressure stays in the *other* sole; walking, only the current swing foot can
land next, at the earliest after what is left of the shortest single support (and, in a double
support the push does not let the gait cut, after what is left of it) and at the latest after
what is left of the longest, while the capture point moves on along the gait's own path. Per
interval of constant support the linear inverted pendulum's divergent component obeys
``q(t + T) = p + (q(t) - p) e^{w T}`` for a centre of pressure ``p`` held in that support's
polygon, and the push is caught when the divergent
component at the touchdown lies in the landed sole. Backwards, the divergent components
just after the push from which a step is caught form the region

``R = (1 - e_a) P_a + e_a (1 - e_b) P_b + e_a e_b (B + S)``

(walking, one per touchdown time on a grid of its range, the bound the furthest of them)

(Minkowski sums of convex polygons: ``P_a`` held for ``T_a``, then ``P_b`` for ``T_b``,
``e_a = e^{-w T_a}``, ``e_b = e^{-w T_b}``; ``B`` the landing box of the step limits about the
swinging foot's nominal landing, ``S`` its sole). A push of impulse ``J`` along ``u`` moves
the divergent component by ``d u``, ``d = J / (m w)``; the bound is where the ray from the
divergent component the push found (at rest: the feet's middle; walking: the gait's) leaves
``R`` (:func:`wbc.control.step_out.ray_distance`), or leaves the support polygon if that
is further (no step needed).

Walking is modelled in place (the gait's ZMP at the support foot's ankle in single support,
moving linearly from one ankle to the other over a double support), which is what
``push-in-place`` walks; a gait that moves is refused. Frames: the feet's (x forward, y left),
about the support foot's ankle walking and the ankles' middle standing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull

from gait.generator import PatternParams
from gait.lipm import GRAVITY_M_S2
from gait.step_plan import MoveCommand, StepLimits
from wbc.app.scenario import Scenario
from wbc.control.robot_model import RobotModel
from wbc.control.step_out import ray_distance
from wbc.errors import ConfigError

__all__ = ["TOUCHDOWN_TIMES", "GaitPhase", "PhaseAwareBound", "gait_phase_at", "minkowski"]

TOUCHDOWN_TIMES = 8
"""Walking, the touchdown times the 1-step region is taken at, over the step search's range
(the earliest is not always the best: a push away from the swing foot's side can need the
divergent component to swing out first)."""


def minkowski(*parts: tuple[float, np.ndarray]) -> np.ndarray:
    """The vertices of ``sum_i c_i P_i`` for convex polygons ``P_i`` given by their points
    (k_i, 2) and scales ``c_i >= 0``: the hull of all sums of scaled vertices."""
    points = np.zeros((1, 2))
    for scale, polygon in parts:
        if scale <= 0.0:
            continue
        vertices = np.asarray(polygon, float)
        vertices = vertices[ConvexHull(vertices).vertices] if len(vertices) > 2 else vertices
        points = (points[:, None, :] + scale * vertices[None, :, :]).reshape(-1, 2)
        points = points[ConvexHull(points).vertices] if len(points) > 2 else points
    return points


@dataclass(frozen=True)
class GaitPhase:
    """Where a walking robot is when a push comes.

    Attributes:
        support: the current step's support foot (0 left, 1 right): the foot that stays on
            the ground through the step's single support; the other one swings next.
        time_in_step_s: time since the step (its double support) began (s).
    """

    support: int
    time_in_step_s: float


def gait_phase_at(log: dict[str, np.ndarray], at_s: float) -> GaitPhase | None:
    """The gait's phase at ``at_s`` from a run's log (``time_s``, ``gait_step``,
    ``contact_plan``): the step under way then and its support foot (the one in the plan's
    contact while the other is not, later in that step); ``None`` before the walk began or
    if the step never reached a single support in the log."""
    t, step, plan = log["time_s"], log["gait_step"], log["contact_plan"]
    i = min(int(np.searchsorted(t, at_s)), t.size - 1)
    k = step[i]
    if not np.isfinite(k) or k < 1:
        return None
    in_step = np.flatnonzero(step == k)
    single = in_step[(in_step >= i) & (plan[in_step].sum(axis=1) == 1)]
    if not single.size:
        return None
    support = int(np.argmax(plan[single[0]]))
    return GaitPhase(support, float(t[i] - t[in_step[0]]))


@dataclass(frozen=True)
class PhaseAwareBound:
    """The phase-aware 0- and 1-step bounds of a scenario's robot (see the module docstring).

    Attributes:
        mass_kg, omega_rad_s: the pendulum (``w = sqrt(g / z_CoM)``).
        soles_xy: (2, k, 2) each sole's corners about its own ankle (left, right; the feet's
            frame).
        width_m: the ankles' lateral distance (m).
        limits: the step limits; min_width_m: the landing foot's smallest distance from the
            other one (m).
        shift_s: standing, the weight shift before the stepping foot lifts (s).
        double_support_s, single_support_s: walking, the nominal step's (s).
        min_single_support_s, max_single_support_s, min_replan_swing_s: the range of a
            changed step's single support, and the shortest swing left when a step changes
            mid-swing (s).
        cuts_double_support: whether a step change may end a double support at once.
        push_duration_s: the push's duration (s), for the force.
        standing_dcm_xy: standing, where the divergent component rests: the CoM's ground
            point about the ankles' middle (m; biped130's is 10.6 mm ahead of its ankles).
    """

    mass_kg: float
    omega_rad_s: float
    soles_xy: np.ndarray
    width_m: float
    limits: StepLimits
    min_width_m: float
    shift_s: float
    double_support_s: float
    single_support_s: float
    min_single_support_s: float
    max_single_support_s: float
    min_replan_swing_s: float
    cuts_double_support: bool
    push_duration_s: float
    standing_dcm_xy: np.ndarray

    @classmethod
    def for_scenario(cls, scenario: Scenario) -> PhaseAwareBound:
        """The bound of the scenario's robot in its nominal stance, with its gait's settings
        (walking in place, or standing without a gait table)."""
        schedule = scenario.gait_schedule
        if schedule is not None and (schedule.command.forward_speed_m_s
                                     or schedule.command.lateral_speed_m_s
                                     or schedule.command.turn_rate_rad_s):
            raise ConfigError(f"scenario {scenario.name!r}: the phase-aware bound is defined "
                              "standing and walking in place, not for a moving gait")
        robot = RobotModel(scenario.robot_spec())
        q0 = robot.nominal_configuration()
        corners = robot.corner_positions_world(q0)[:, :2]
        ankles = robot.sole_centers_world(q0)[:, :2]
        n = corners.shape[0] // 2
        soles = np.array([corners[:n] - ankles[0], corners[n:] - ankles[1]])
        gait = scenario.gait
        get = lambda key, default: float(gait.get(key, default))  # noqa: E731
        limits = StepLimits(**{k: float(v) for k, v in gait.items()
                               if k in StepLimits.__dataclass_fields__})
        command = schedule.command if schedule is not None else MoveCommand()
        omega = math.sqrt(GRAVITY_M_S2 / float(robot.com_world(q0)[2]))
        return cls(
            robot.mass_kg, omega, soles, float(ankles[0, 1] - ankles[1, 1]), limits,
            get("min_width_m", PatternParams.min_width_m),
            scenario.balance_params().supervisors.step_out_double_support_s,
            command.double_support_s, command.step_s - command.double_support_s,
            get("min_single_support_s", PatternParams.min_single_support_s),
            get("max_single_support_s", PatternParams.max_single_support_s),
            get("min_replan_swing_s", PatternParams.min_replan_swing_s),
            bool(gait.get("step_change_cuts_double_support",
                          PatternParams.step_change_cuts_double_support)),
            float(scenario.tree.get("push", {}).get("duration_s", 0.1)),
            robot.com_world(q0)[:2] - ankles.mean(axis=0))

    # -- the geometry, in the frame of the support foot's ankle (walking) -----------------

    def _sole(self, foot: int, ankle_y: float) -> np.ndarray:
        return self.soles_xy[foot] + np.array([0.0, ankle_y])

    def _landing_box(self, side: float, ankle_y: float) -> np.ndarray:
        """The box (4, 2) of landings of the foot on ``side`` (+1 left) of the other one's
        ankle at ``ankle_y``, within the step limits, kept ``min_width_m`` from it, and
        holding the nominal landing (the G1 stands 0.11 m wide, inside the 0.12 m a changed
        step keeps: its nominal step is still there to take)."""
        nominal = ankle_y + side * self.width_m
        lo, hi = nominal - self.limits.max_lateral_m, nominal + self.limits.max_lateral_m
        if side > 0:
            lo = min(max(lo, ankle_y + self.min_width_m), nominal)
        else:
            hi = max(min(hi, ankle_y - self.min_width_m), nominal)
        length = self.limits.max_length_m
        return np.array([[x, y] for x in (-length, length) for y in (lo, hi)])

    def nominal_dcm(self, phase: GaitPhase) -> np.ndarray:
        """The gait's divergent component (m) walking in place at ``phase``, about the
        support foot's ankle: ``q(t) = int_t^inf w e^{-w (s - t)} p(s) ds`` for the periodic
        ZMP ``p`` of the module docstring, summed backward over 20 steps at 1 ms."""
        side = 1.0 if phase.support == 1 else -1.0  # the swing foot's side
        dt, w = 0.001, self.omega_rad_s
        ds, step = self.double_support_s, self.double_support_s + self.single_support_s
        t = np.arange(phase.time_in_step_s, 20 * step, dt)
        k, tau = np.floor(t / step), np.mod(t, step)
        # step k stands on the support foot if k is even: y = 0, else on the other: y = side W
        here = np.where(k % 2 == 0, 0.0, side * self.width_m)
        before = np.where(k % 2 == 0, side * self.width_m, 0.0)
        y = np.where(tau < ds, before + (here - before) * np.minimum(tau / ds, 1.0), here)
        # backward, q_i = y_i + (q_{i+1} - y_i) d with d = e^{-w dt} (the exact step of a ZMP
        # held over dt), unrolled: q_0 = (1 - d) sum_i d^i y_i + d^n y_end
        decay = np.exp(-w * dt * np.arange(y.size))
        q = (1.0 - math.exp(-w * dt)) * float(decay @ y) + math.exp(-w * dt * y.size) * y[-1]
        return np.array([0.0, q])

    def walking_schedule(self, phase: GaitPhase, direction_rad: float
                         ) -> tuple[float, tuple[float, float]]:
        """Walking in place at ``phase``, for a push toward ``direction_rad``: how long the
        double support still holds (s; 0 once it is over, or when the gait cuts it: a push
        not toward the swing foot's side) and the range of the single support's time to the
        touchdown from then (s), as the step search has it."""
        side = 1.0 if phase.support == 1 else -1.0  # the swing foot's side
        tau, ds = phase.time_in_step_s, self.double_support_s
        if tau < ds:
            toward_swing = side * math.sin(direction_rad) > 0.0
            t_a = 0.0 if self.cuts_double_support and not toward_swing else ds - tau
            return t_a, (self.min_single_support_s, self.max_single_support_s)
        elapsed = tau - ds
        return 0.0, (max(self.min_replan_swing_s, self.min_single_support_s - elapsed),
                     max(self.min_replan_swing_s, self.max_single_support_s - elapsed))

    def _walking_regions(self, phase: GaitPhase, direction_rad: float) -> list[np.ndarray]:
        """Walking in place at ``phase``, the 1-step regions about the support foot's ankle,
        one per touchdown time on a grid of the range (``TOUCHDOWN_TIMES`` of them)."""
        side = 1.0 if phase.support == 1 else -1.0  # the swing foot's side
        swing = 1 - phase.support
        stance = self._sole(phase.support, 0.0)
        both = np.vstack([stance, self._sole(swing, side * self.width_m)])
        box_and_sole = minkowski((1.0, self._landing_box(side, 0.0)), (1.0, self.soles_xy[swing]))
        t_a, (t_lo, t_hi) = self.walking_schedule(phase, direction_rad)
        return [self._one_step_region(both, t_a, stance, t_b, box_and_sole)
                for t_b in np.linspace(t_lo, t_hi, TOUCHDOWN_TIMES)]

    def _standing_region(self, direction_rad: float) -> tuple[np.ndarray, list[np.ndarray]]:
        """Standing, the feet's polygon and the 1-step region of each foot that may step
        (the pushed side's; either for a push straight along the feet), about the ankles'
        middle."""
        half = 0.5 * self.width_m
        feet = np.vstack([self._sole(0, half), self._sole(1, -half)])
        lateral = math.sin(direction_rad)
        regions = []
        for stepping in ((0,) if lateral > 1e-9 else (1,) if lateral < -1e-9 else (0, 1)):
            side, stays = (1.0, 1) if stepping == 0 else (-1.0, 0)
            stance = self._sole(stays, -side * half)
            box = self._landing_box(side, -side * half)
            regions.append(self._one_step_region(
                feet, self.shift_s, stance, self.min_single_support_s,
                minkowski((1.0, box), (1.0, self.soles_xy[stepping]))))
        return feet, regions

    def _one_step_region(self, first: np.ndarray, first_s: float, then: np.ndarray,
                         then_s: float, landed: np.ndarray) -> np.ndarray:
        """The module docstring's ``R``: the centre of pressure in ``first`` for ``first_s``,
        then in ``then`` for ``then_s`` (s), the touchdown anywhere in ``landed`` (B + S)."""
        e_a = math.exp(-self.omega_rad_s * first_s)
        e_b = math.exp(-self.omega_rad_s * then_s)
        return minkowski((1.0 - e_a, first), (e_a * (1.0 - e_b), then), (e_a * e_b, landed))

    # -- the bounds ------------------------------------------------------------------------

    def distance_m(self, direction_deg: float, steps: int, phase: GaitPhase | None = None
                   ) -> float:
        """``d_0`` or ``d_1`` (m) for a push toward ``direction_deg`` (0 = forward, 90 = to
        the left), standing (``phase`` ``None``) or walking at ``phase``; ``d_1`` is at least
        ``d_0``. Walking, ``d_0`` is 0 where the gait's divergent component is beyond the
        support (late in a single support: it needs the step anyway)."""
        if steps not in (0, 1):
            raise ValueError(f"steps={steps}: the phase-aware 0- and 1-step bounds are defined")
        a = math.radians(direction_deg)
        if phase is None:
            feet, regions = self._standing_region(a)
            rest = self.standing_dcm_xy
            d0 = ray_distance(feet, rest, a)
            if steps == 0:
                return d0
            return max([d0] + [_ray_or_zero(r, rest, a) for r in regions])
        q = self.nominal_dcm(phase)
        side = 1.0 if phase.support == 1 else -1.0
        in_double = phase.time_in_step_s < self.double_support_s
        support = (np.vstack([self._sole(phase.support, 0.0),
                              self._sole(1 - phase.support, side * self.width_m)])
                   if in_double else self._sole(phase.support, 0.0))
        d0 = _ray_or_zero(support, q, a)
        if steps == 0:
            return d0
        return max([d0] + [_ray_or_zero(r, q, a) for r in self._walking_regions(phase, a)])

    def force_n(self, direction_deg: float, steps: int, phase: GaitPhase | None = None
                ) -> float:
        """The push force (N) over ``push_duration_s`` whose impulse moves the divergent
        component ``distance_m`` away."""
        return (self.mass_kg * self.omega_rad_s * self.distance_m(direction_deg, steps, phase)
                / self.push_duration_s)


def _ray_or_zero(points_xy: np.ndarray, origin_xy: np.ndarray, direction_rad: float) -> float:
    """:func:`ray_distance`, or 0 when the origin lies outside the hull (nothing is caught)."""
    try:
        return ray_distance(points_xy, origin_xy, direction_rad)
    except ValueError:
        return 0.0
