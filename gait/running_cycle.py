# SPDX-License-Identifier: Apache-2.0
"""The cyclic running gait and the boundary condition onto it (paper Sec. VI-VII, Fig. 8):
the horizontal motion of the pendulum over the vertical motion of :mod:`gait.running`.

One step is a support on one foot followed by a flight. Horizontally, per axis, the pendulum
obeys ``x'' = a(t) (x - p)`` with ``a = (g + z'') / z`` (the pendulum at its height z over the
ground, the ZMP p held over each tick): in support ``a > 0`` and the pendulum diverges from
the ZMP; in flight ``z'' = -g`` makes ``a = 0`` exactly, the motion is ballistic and the ZMP
has no effect. The desired ZMP runs heel to toe over the support foot and, in flight, on the
straight line to where the next support starts: continuous, and with no force in flight the
moment about it is zero.

Over one step the state ``s = (x - f, x')`` relative to the support foot f maps as
``s_N = Phi s_0 + c`` (Eq. 16-17: ``Phi`` the product of the ticks' transition matrices, ``c``
the ZMP's part). The **cyclic gait** is the fixed point of that map with the stride: forward,
``s_N = s_0`` relative to the next foot (``L`` ahead); sideways, with the feet alternating,
the mirror image ``s_N = -s_0``. ``Phi`` has one eigenvalue above 1 (the divergent direction,
Eq. 18), and the **boundary condition** shifts the current support's ZMP so that the divergent
component at the step's end is the cyclic gait's (the convergent one decays by the other
eigenvalue every step): the running counterpart of the walking generator's Eq. 6.

All in SI units, world axes x forward, y left; feet on the ground at z = 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from gait.lipm import GRAVITY_M_S2
from gait.reduced_models import feet_momentum_pivot, straight_com_path
from gait.running import RunningVerticalMotion
from gait.trajectories import eval_quintic, lift_bump, quintic_coefficients, running_swing
from gait.variable_gains import (
    CyclicBasis,
    GainSchedule,
    critical_damping_pend_gains,
    cycle_transition,
    cyclic_basis,
    fixed_gains,
    gait_variable_gains,
    transition_matrices,
)

__all__ = ["RunningCycle", "RunningStep"]


@dataclass(frozen=True)
class RunningStep:
    """One step of the pendulum on the running cycle's grid (tick ``k`` = time ``k dt``).

    Attributes:
        state_start, state_end: (2, 2) rows (x, y) of (position relative to the support
            foot, velocity) at the step's touchdown and at the next one (m, m/s); the end
            relative to this step's support foot too.
        zmp: (N, 2) the desired ZMP of each tick, relative to the support foot (m).
        zmp_shift: (2,) the boundary condition's shift of the support's ZMP (m).
        divergent_end: (2,) the divergent component at the step's end (m), Eq. 18's q.
    """

    state_start: np.ndarray
    state_end: np.ndarray
    zmp: np.ndarray
    zmp_shift: np.ndarray
    divergent_end: np.ndarray


@dataclass(frozen=True)
class RunningCycle:
    """The periodic running gait at one speed.

    Attributes:
        speed_m_s: forward speed (m/s); the step length is ``speed (support + flight)``.
        support_s, flight_s: durations of one support and one flight (s).
        width_m: lateral distance of the feet (m); the first support is the left foot.
        touchdown_height_m: the pendulum's height at each touchdown (m).
        mass_kg: the pendulum's mass (kg).
        heel_toe_m: the support's ZMP runs from this far behind the foot to this far ahead.
        zmp_shift_max_m: (x, y) largest boundary shift of the support's ZMP (m).
        dt_s: tick (s).
        foot_mass_kg: mass lumped at each foot, ``foot_com_height_m`` above its sole (kg, m):
            the feet's angular momentum rate moves the pivot the CoM turns about in support
            (:attr:`pivot_offset`); 0: the pendulum alone.
        swing_height_m, touchdown_speed_m_s: the swing foot's apex height and downward
            speed at touchdown (:func:`gait.trajectories.running_swing`), the feet's path.
        max_pivot_offset_m: the pivot's offset bound (m, per axis).
    """

    speed_m_s: float
    support_s: float
    flight_s: float
    width_m: float
    touchdown_height_m: float
    mass_kg: float
    heel_toe_m: float = 0.03
    zmp_shift_max_m: tuple[float, float] = (0.07, 0.035)
    dt_s: float = 0.001
    g: float = GRAVITY_M_S2
    foot_mass_kg: float = 0.0
    foot_com_height_m: float = 0.03
    swing_height_m: float = 0.05
    touchdown_speed_m_s: float = 0.2
    max_pivot_offset_m: float = 0.2

    def __post_init__(self):
        for name in ("support_s", "width_m", "touchdown_height_m", "mass_kg", "dt_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if self.flight_s < 0 or self.heel_toe_m < 0 or self.speed_m_s < 0:
            raise ValueError("flight_s, heel_toe_m and speed_m_s must be >= 0, got "
                             f"{self.flight_s!r}, {self.heel_toe_m!r}, {self.speed_m_s!r}")
        for name in ("support_s", "flight_s"):
            ticks = getattr(self, name) / self.dt_s
            if abs(ticks - round(ticks)) > 1e-6:
                raise ValueError(f"{name}={getattr(self, name)} is not a whole number of "
                                 f"dt_s={self.dt_s} ticks")

    # -- the grid ----------------------------------------------------------------------------

    @property
    def support_ticks(self) -> int:
        return round(self.support_s / self.dt_s)

    @property
    def step_ticks(self) -> int:
        return round((self.support_s + self.flight_s) / self.dt_s)

    @property
    def step_length_m(self) -> float:
        return self.speed_m_s * (self.support_s + self.flight_s)

    @cached_property
    def vertical(self) -> RunningVerticalMotion:
        return RunningVerticalMotion(self.mass_kg, self.support_s, self.flight_s,
                                     self.touchdown_height_m, self.g)

    @cached_property
    def heights(self) -> np.ndarray:
        """(N, 3) the height, vertical velocity and acceleration at each tick of the step (the
        vertical motion at ``k dt``; from the support's last tick on the flight's ``-g``)."""
        t = np.arange(self.step_ticks) * self.dt_s
        vertical = self.vertical
        z = np.stack([vertical.height_m(t), vertical.velocity_m_s(t),
                      vertical.acceleration_m_s2(t)], axis=1)
        z[self.support_ticks:, 2] = -self.g
        return z

    @cached_property
    def stiffness(self) -> np.ndarray:
        """``a(k) = (g + z'') / z`` at each tick's midpoint (1/s^2); 0 exactly in flight."""
        t = (np.arange(self.step_ticks) + 0.5) * self.dt_s
        force = self.vertical.force_n(t) / self.mass_kg  # g + z''
        return force / self.vertical.height_m(t)

    @cached_property
    def transitions(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact zero-order hold of ``x'' = a (x - p)`` per tick: ``A`` (N, 2, 2) and the
        ZMP's column ``b`` (N, 2), ``s_{k+1} = A_k s_k + b_k p_k``. ``A`` is Eq. 16's
        (:func:`gait.variable_gains.transition_matrices`, given the ``z''`` that makes its
        ``(g + z'') / h`` this cycle's ``a``); with the ZMP held, ``x - p`` moves by ``A``."""
        h = self.touchdown_height_m
        A, _ = transition_matrices(self.stiffness * h - self.g, h, self.mass_kg, self.dt_s,
                                   self.g)
        b = np.stack([1.0 - A[:, 0, 0], -A[:, 1, 0]], axis=1)
        return A, b

    @cached_property
    def basis(self) -> CyclicBasis:
        """Eq. 17-18 of one step (:func:`gait.variable_gains.cyclic_basis`)."""
        return cyclic_basis(self.transitions[0])

    # -- the desired ZMP -----------------------------------------------------------------------

    def zmp(self, shift_m=(0.0, 0.0)) -> np.ndarray:
        """(N, 2) desired ZMP of one step relative to its support foot (m): heel to toe (x)
        over the support, moved by ``shift_m``; in flight the straight line to where the next
        support starts (its heel, ``step_length`` ahead and ``width`` across)."""
        n_s, n = self.support_ticks, self.step_ticks
        shift = np.asarray(shift_m, float)
        s = (np.arange(n_s) + 0.5) / n_s
        out = np.empty((n, 2))
        out[:n_s, 0] = -self.heel_toe_m + 2.0 * self.heel_toe_m * s + shift[0]
        out[:n_s, 1] = shift[1]
        if n > n_s:
            start = np.array([self.heel_toe_m + shift[0], shift[1]])
            end = np.array([self.step_length_m - self.heel_toe_m, -self.width_m])
            u = (np.arange(n - n_s) + 0.5)[:, None] / (n - n_s)
            out[n_s:] = start + u * (end - start)
        return out

    def _zmp_response(self, zmp: np.ndarray, support_only: bool = False) -> np.ndarray:
        """(2 states, 2 axes): the state at the step's end that the ZMP samples cause from
        a zero start, ``c = sum_j Phi(N, j+1) b_j p_j`` (the sweep in plain floats, as
        :func:`gait.variable_gains.cycle_transition`: 6x faster than per-tick numpy)."""
        A, b = self.transitions
        n = self.support_ticks if support_only else A.shape[0]
        x0 = x1 = v0 = v1 = 0.0  # (position, velocity) of the x and y axes
        for ((a00, a01), (a10, a11)), (b0, b1), (p0, p1) in zip(
                A[:n].tolist(), b[:n].tolist(), np.asarray(zmp, float)[:n].tolist()):
            x0, v0 = a00 * x0 + a01 * v0 + b0 * p0, a10 * x0 + a11 * v0 + b1 * p0
            x1, v1 = a00 * x1 + a01 * v1 + b0 * p1, a10 * x1 + a11 * v1 + b1 * p1
        c = np.array([[x0, x1], [v0, v1]])
        if support_only:  # carried through the flight
            c = cycle_transition(A[n:]) @ c if n < A.shape[0] else c
        return c

    @cached_property
    def pivot_offset(self) -> np.ndarray:
        """(N, 2) the offset of the pivot the CoM moves about from the desired ZMP in each
        tick of the step (m; :func:`gait.reduced_models.feet_momentum_pivot`), zero in flight
        and without feet masses. The feet: the support foot at rest; the other one swinging
        from its lift-off a flight before this touchdown, a stride behind, to its landing at
        the step's end (:func:`gait.trajectories.running_swing`, its apex mid-swing). The
        CoM: the cyclic gait's of the pendulum alone, at its touchdown velocity, at the
        vertical motion's height; its acceleration the pendulum's over the desired ZMP."""
        n, n_s = self.step_ticks, self.support_ticks
        if self.foot_mass_kg <= 0.0:
            return np.zeros((n, 2))
        t = np.arange(n) * self.dt_s
        stride, duration = 2.0 * self.step_length_m, self.support_s + 2.0 * self.flight_s
        lift = np.zeros((3, 3))
        lift[0, :2] = (self.step_length_m - stride, -self.width_m)
        feet = np.zeros((n, 2, 3, 3))  # the support foot at rest at the origin
        feet[:, 1] = running_swing(lift, (self.step_length_m, -self.width_m), duration,
                                   t + self.flight_s, self.swing_height_m,
                                   self.touchdown_speed_m_s, 0.5 * duration)
        start = self._cyclic_start_for(self._zmp_response(self.zmp()))
        com, com_acc = straight_com_path(start[:, 0], start[:, 1], t, self.heights,
                                         self.stiffness, self.zmp())
        masses = feet[:, :, 0].copy()
        masses[..., 2] += self.foot_com_height_m
        return feet_momentum_pivot(self.mass_kg, self.foot_mass_kg, com, com_acc, masses,
                                   feet[:, :, 2], t < n_s * self.dt_s - 1e-12,
                                   self.max_pivot_offset_m)[1]

    @cached_property
    def _free_response(self) -> np.ndarray:
        """``c`` of the unshifted ZMP, about the feet's pivot (2 states, 2 axes)."""
        return self._zmp_response(self.zmp() + self.pivot_offset)

    @cached_property
    def _shift_response(self) -> np.ndarray:
        """(2,) the state at the step's end per metre of uniform shift of the support's ZMP."""
        return self._zmp_response(np.ones((self.step_ticks, 2)), support_only=True)[:, 0]

    # -- the cycle -----------------------------------------------------------------------------

    @cached_property
    def cyclic_start(self) -> np.ndarray:
        """(2 axes, 2) the cyclic gait's state at touchdown relative to the support foot.

        Forward, the state at the step's end relative to the next foot (``L`` ahead) is the
        start again: ``Phi s + c_x = s + (L, 0)``. Sideways (the left foot supporting, the
        next support the right foot ``width`` across) it is the start's mirror image:
        ``Phi s + c_y = -s - (width, 0)``."""
        return self._cyclic_start_for(self._free_response)

    def _cyclic_start_for(self, c: np.ndarray) -> np.ndarray:
        """:attr:`cyclic_start` of the ZMP response ``c`` (2 states, 2 axes)."""
        phi = self.basis.phi
        x = np.linalg.solve(phi - np.eye(2), np.array([self.step_length_m, 0.0]) - c[:, 0])
        # y relative to the next foot (at -width) is the mirror image: y_N + w = -y_0
        y = np.linalg.solve(phi + np.eye(2), np.array([-self.width_m, 0.0]) - c[:, 1])
        return np.array([x, y])

    def cyclic_end_relative_to_this_foot(self) -> np.ndarray:
        """(2 axes, 2) the cyclic gait's state at the step's end, relative to this step's
        support foot (the target of the boundary condition)."""
        s = self.cyclic_start
        return np.array([s[0] + (self.step_length_m, 0.0), -s[1] - (self.width_m, 0.0)])

    # -- one step, with the boundary condition --------------------------------------------

    def _end_state(self, state: np.ndarray, shift: np.ndarray) -> np.ndarray:
        """(2 axes, 2) the state at the step's end (this foot's frame) from ``state``."""
        return (self.basis.phi @ state.T + self._free_response
                + np.outer(self._shift_response, shift)).T

    def boundary_shift(self, state: np.ndarray, steps: int = 2) -> np.ndarray:
        """(2,) the shift of this support's ZMP (x, y; m, unclipped) that brings ``state``
        onto the cyclic gait: with ``steps = 1`` the divergent component at this step's end
        only (Eq. 18's boundary condition; the convergent error then decays by the cycle's
        convergent eigenvalue every step); with ``steps = 2`` the whole state at the end of
        the next step, this step's and the next one's shifts solved together (the next one
        is solved again at the next step, from where this one ends)."""
        state = np.asarray(state, float).reshape(2, 2)
        if steps == 1:
            q_target = self.cyclic_end_relative_to_this_foot() @ self.basis.gamma_inv[1]
            q_free = self._end_state(state, np.zeros(2)) @ self.basis.gamma_inv[1]
            return (q_target - q_free) / (self._shift_response @ self.basis.gamma_inv[1])
        if steps != 2:
            raise ValueError(f"steps must be 1 or 2, got {steps!r}")
        # the state two steps on is affine in the two steps' shifts: three evaluations per
        # axis give it, and a 2x2 solve the shifts
        out = np.zeros(2)
        for axis in range(2):
            base = self._two_steps_on(state, axis, 0.0, 0.0)
            jac = np.stack([self._two_steps_on(state, axis, 1.0, 0.0) - base,
                            self._two_steps_on(state, axis, 0.0, 1.0) - base], axis=1)
            out[axis] = np.linalg.solve(jac, self.cyclic_start[axis] - base)[0]
        return out

    def _two_steps_on(self, state: np.ndarray, axis: int, shift_now: float,
                      shift_next: float) -> np.ndarray:
        """The ``axis`` row of the state two touchdowns on (the cycle's frame), with this
        step's and the next step's ZMP shifted along ``axis``."""
        s = state
        for d in (shift_now, shift_next):
            shift = np.zeros(2)
            shift[axis] = d
            s = self.next_start_from_end(self._end_state(s, shift))
        return s[axis]

    def step(self, state: np.ndarray, boundary_steps: int = 2) -> RunningStep:
        """One step from ``state`` (2 axes, 2: relative to the support foot, the left one),
        with the support's ZMP shifted by :meth:`boundary_shift` (clipped to
        ``zmp_shift_max_m``; ``boundary_steps = 0``: no shift). Returns the step; its
        ``state_end`` (``Phi s + c``, the ticks' map in closed form) is relative to this
        step's foot."""
        state = np.asarray(state, float).reshape(2, 2)
        shift = np.zeros(2)
        if boundary_steps:
            limit = np.asarray(self.zmp_shift_max_m, float)
            shift = np.clip(self.boundary_shift(state, boundary_steps), -limit, limit)
        end = self._end_state(state, shift)
        return RunningStep(state_start=state, state_end=end, zmp=self.zmp(shift), zmp_shift=shift,
                           divergent_end=end @ self.basis.gamma_inv[1])

    def next_start_from_end(self, end: np.ndarray) -> np.ndarray:
        """The state at the next touchdown relative to the next support foot, mirrored
        sideways so that it reads as a left support again (the cycle's frame), from the
        step's end state relative to this step's foot."""
        return np.array([end[0] - (self.step_length_m, 0.0), -(end[1] + (self.width_m, 0.0))])

    def next_start(self, step: RunningStep) -> np.ndarray:
        """:meth:`next_start_from_end` of a step."""
        return self.next_start_from_end(step.state_end)

    # -- the feet --------------------------------------------------------------------------

    def footsteps(self, n_steps: int) -> np.ndarray:
        """(n_steps, 2) the support feet from the first (left, at the origin): ``L`` ahead and
        ``width`` across each step."""
        k = np.arange(n_steps)
        return np.stack([k * self.step_length_m, -self.width_m * (k % 2)], axis=1)

    def swing(self, lift_off_m: np.ndarray, landing_m: np.ndarray, height_m: float,
              t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A running swing foot from its lift-off to its touchdown (m, m/s; (n, 3)): it leaves
        at the end of its own support and lands one flight, one support and one flight later;
        horizontally a quintic at rest at both ends, vertically the lift bump ``height_m``."""
        duration = self.support_s + 2.0 * self.flight_s
        t = np.clip(np.asarray(t_s, float), 0.0, duration)
        p0 = np.r_[np.asarray(lift_off_m, float)[:2], 0.0]
        p1 = np.r_[np.asarray(landing_m, float)[:2], 0.0]
        coeffs = quintic_coefficients(p0, np.zeros(3), np.zeros(3), p1, duration)
        pos, vel, _ = eval_quintic(coeffs, t)
        bump, bump_vel, _ = lift_bump(height_m, duration, t)
        pos[:, 2] += bump
        vel[:, 2] += bump_vel
        return pos, vel

    def stabilizing_gains(self, design: str = "variable", rate_rad_s: float = 4.0
                          ) -> GainSchedule:
        """Eq. 1's gains for one step of the cycle, per tick (k_x in N, k_v in N s, Eq. 15's
        sign), from its vertical acceleration: ``variable`` (Eq. 27, the cycle as its own
        cyclic gait, the divergent component decaying at ``rate_rad_s``), ``fixed`` (Eq. 28
        with the critically damped PD at ``rate_rad_s``) or ``critical`` (Eq. 1's constant
        critical damping, blind to the vertical motion). The pendulum height of Eq. 15 is
        the touchdown height."""
        t = (np.arange(self.step_ticks) + 0.5) * self.dt_s
        zdd = self.vertical.acceleration_m_s2(t)
        h, m = self.touchdown_height_m, self.mass_kg
        if design == "variable":
            gains = gait_variable_gains(zdd, h, m, self.dt_s, rate_rad_s, g=self.g)
            return GainSchedule(k_x=gains.k_x, k_v=gains.k_v)
        if design == "fixed":
            return fixed_gains(zdd, m, h, rate_rad_s, self.g)
        if design == "critical":
            pd = critical_damping_pend_gains(m, h, rate_rad_s, self.g)
            return GainSchedule(k_x=np.full(zdd.size, pd.k_x), k_v=np.full(zdd.size, pd.k_v))
        raise ValueError(f"design must be 'variable', 'fixed' or 'critical', got {design!r}")

    def peak_force_bw(self) -> float:
        """The support's peak vertical force in body weights."""
        return self.vertical.peak_force_n / (self.mass_kg * self.g)

    @property
    def convergence_per_step(self) -> float:
        """The cycle's convergent eigenvalue: what is left of a convergent-direction error
        after one step (the divergent one is taken out by the boundary condition)."""
        return float(self.basis.eigenvalues[0])

