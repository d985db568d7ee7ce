# SPDX-License-Identifier: Apache-2.0
"""Step position and duration search (paper Sec. VI-A/B, Fig. 7 and the appendix, Eq. 29-34).

When the ZMP cannot stay in the sole and still satisfy the boundary condition, the landing
point of the swinging foot (by ``dL``) and the remaining single-support time change instead.
The model is the paper's Fig. 7, per horizontal axis, in the support foot's frame: the ZMP
stays at ``p_ss`` for the remaining single support ``t_ss``; then, in the next double support
of ``t_db``, it moves linearly from ``a`` to the new landing point ``L_nom + dL`` (plus
``b_offset``, its heel); at the end of that double support the divergent component must be
the landing point plus ``q_offset`` (0: stand on it, as in the paper; the cyclic gait's offset
when walking on).

* :func:`step_offset_closed_form` is the paper's Eq. 34 (discrete time, the duration held).
* :class:`StepSearch` is a small CasADi NLP over ``dL`` and ``t_ss`` within the step limits,
  in continuous time, with the same boundary as a soft equality; it reduces to Eq. 34 when the
  duration is held. A failed solve falls back to the closed form at the nominal duration.
* :class:`TwoStepSearch` looks two steps ahead: the current step and the next one (its
  landing, single support and ZMP) together meet the boundary at the next step's end, for a
  push one step cannot catch; exact in the positions, a refined lattice in the durations
  (about 1.4 ms a solve).
"""

from __future__ import annotations

import contextlib
import io
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from gait.lipm import GRAVITY_M_S2

__all__ = ["StepSearch", "StepSearchResult", "TwoStepResult", "TwoStepSearch",
           "box_least_squares", "dcm_after_step", "double_support_ramp",
           "step_offset_closed_form"]


def step_offset_closed_form(q0, m_pend_nm, mass_kg: float, omega0: float, dt_s: float,
                            k_remain: int, k_db: int):
    """Eq. 34: the step position change ``dL`` (m) with which the divergent component reaches
    ``dL`` at the end of the next double support, the duration held.

    Discrete time as in Eq. 6: the ZMP is held over each ``dt_s``; it is at the support foot
    (0) for ``k_remain`` ticks, shifted by ``M_pend / (m g)`` in the first one (Eq. 33), then
    rises linearly to ``dL`` over the ``k_db`` ticks of the double support (Fig. 7). (Eq. 33
    writes the moment with the sign of a ZMP shift, opposite to Eq. 3's, where a positive
    ``M_pend`` accelerates the pendulum forward; here it is taken as written.)

    Args:
        q0: current divergent component ``x + xdot / w0`` relative to the support foot (m).
        m_pend_nm: the pendulum moment of the current tick (Nm), ZMP convention of Eq. 3.
    """
    a = math.exp(-omega0 * dt_s) - 1.0
    i = np.arange(k_db)
    triangle = float(np.sum(np.exp(-omega0 * i * dt_s) * (1.0 - i / k_db)))
    numerator = np.asarray(q0, float) + a * np.asarray(m_pend_nm, float) / (mass_kg * GRAVITY_M_S2)
    return numerator / ((1.0 + a * triangle) * math.exp(-omega0 * k_remain * dt_s))


def double_support_ramp(omega0: float, t_db: float, dt_s: float | None = None) -> float:
    """How much of the double support's ZMP travel ``b - a`` reaches the divergent component
    at its end, ``q_end = e^{w T} q - a (e^{w T} - 1) - (b - a) R``: in continuous time
    ``R = (e^{w T} - 1 - w T) / (w T)``; with the ZMP held over each ``dt_s`` (Eq. 6, the ramp
    a staircase ``a + (b - a) i / k``) the matching discrete sum."""
    if dt_s is None:
        e = math.exp(omega0 * t_db)
        return (e - 1.0 - omega0 * t_db) / (omega0 * t_db)
    k = round(t_db / dt_s)
    i = np.arange(k)
    return float((math.exp(omega0 * dt_s) - 1.0)
                 * np.sum(np.exp(omega0 * dt_s * (k - 1 - i)) * i / k))


def dcm_after_step(q0, p_ss, t_ss, a, b, t_db, omega0, dt_s: float | None = None,
                   ramp: float | None = None):
    """Divergent component at the end of the next double support: the ZMP at ``p_ss`` for
    ``t_ss`` (any real duration: a constant ZMP is exact), then from ``a`` to ``b`` over
    ``t_db`` (see :func:`double_support_ramp`; ``ramp``: its value, if already known). Works
    on numpy and CasADi values."""
    exp = ca.exp if isinstance(t_ss, (ca.SX, ca.MX)) else np.exp
    q_land = p_ss + (q0 - p_ss) * exp(omega0 * t_ss)
    e = math.exp(omega0 * t_db)
    if ramp is None:
        ramp = double_support_ramp(omega0, t_db, dt_s)
    return e * q_land - a * (e - 1.0) - (b - a) * ramp


@dataclass
class StepSearchResult:
    """The landing change ``dL`` (m, support frame x and y), the remaining single-support time
    ``t_ss`` (s), the boundary residual left (m), and whether the NLP solved it."""

    dL: np.ndarray
    t_ss: float
    residual_m: float
    solved: bool


class StepSearch:
    """The step position and duration search as a CasADi NLP (``sqpmethod`` + qpOASES).

    ``min w_L |dL|^2 + w_t (t_ss - t_nom)^2 + W |residual|^2`` over ``dL`` (2) and ``t_ss``
    with ``dL_min <= dL <= dL_max`` and ``t_min <= t_ss <= t_max``, the residual being the
    boundary condition of :func:`dcm_after_step` with ``b = L_nom + dL + b_offset`` against
    ``L_nom + dL + q_offset``.

    Args:
        omega0: the pendulum's natural frequency (rad/s).
        t_db: the next double support (s).
        dt_s: the generator's tick: the double support's ZMP is a staircase of it, as the
            generator plays it (``None``: continuous).
        weight_step, weight_time: w_L (1/m^2) and w_t (1/s^2).
        weight_boundary: W (1/m^2).

    The QP solver inside the SQP is qpOASES, not CasADi's own ``qrqp``: with ``qrqp`` this
    program corrupted the heap (glibc aborts, "munmap_chunk(): invalid pointer") on some
    inputs: deterministically on a diverged state (``tests/test_gait_step_search.py``), and
    in 4 of 8 closed-loop runs of a push it did not catch (push-in-place toward 270 deg,
    150 N, the two-step search on); with qpOASES in 0 of 8, for the same answers (to 1e-12
    on 72 recorded searches) in 1.2-1.6x qrqp's time (medians, same process: 148 against
    125 us on those searches, 1.6x on ``wbc bench-gait``'s random states). Non-finite
    inputs are not handed to it.
    """

    def __init__(self, omega0: float, t_db: float, dt_s: float | None = 0.001,
                 weight_step: float = 1.0, weight_time: float = 1.0,
                 weight_boundary: float = 1e6):
        self.omega0, self.t_db, self.dt_s = omega0, t_db, dt_s
        x = ca.SX.sym("x", 3)  # dL (2), t_ss
        # parameters: q0, p_ss, a, L_nom, b_offset, q_offset (2 each), t_nom
        p = ca.SX.sym("p", 13)
        q0, p_ss, a, l_nom, b_off, q_off = (p[2 * k : 2 * k + 2] for k in range(6))
        t_nom = p[12]
        landing = l_nom + x[0:2]
        q_end = dcm_after_step(q0, p_ss, x[2], a, landing + b_off, t_db, omega0, dt_s)
        residual = q_end - (landing + q_off)
        cost = (weight_step * ca.dot(x[0:2], x[0:2]) + weight_time * (x[2] - t_nom) ** 2
                + weight_boundary * ca.dot(residual, residual))
        opts = {"qpsol": "qpoases", "print_header": False, "print_iteration": False,
                "print_status": False, "print_time": False, "max_iter": 30,
                "qpsol_options": {"printLevel": "none", "error_on_fail": False},
                "error_on_fail": True}
        # qpOASES prints its licence notice as it is built, through CasADi's printing,
        # which goes to Python's sys.stdout
        with contextlib.redirect_stdout(io.StringIO()):
            self._solver = ca.nlpsol("step_search", "sqpmethod",
                                     {"x": x, "p": p, "f": cost}, opts)
        # for the boundary residual of an answer, in numpy (a CasADi call costs tens of us)
        self._ramp = double_support_ramp(omega0, t_db, dt_s)
        self.failures = 0

    def solve(self, q0, p_ss, a, l_nom, b_offset, q_offset, t_nom: float, t_min: float,
              t_max: float, dl_min, dl_max) -> StepSearchResult:
        """All positions (m) in the support foot's frame, x and y."""
        q0, p_ss, a, l_nom, b_offset, q_offset = (np.asarray(v, float).reshape(2) for v in
                                                  (q0, p_ss, a, l_nom, b_offset, q_offset))
        params = np.concatenate((q0, p_ss, a, l_nom, b_offset, q_offset, (t_nom,)))
        lbx = np.append(np.asarray(dl_min, float), t_min)
        ubx = np.append(np.asarray(dl_max, float), t_max)
        x0 = np.array([0.0, 0.0, min(max(t_nom, t_min), t_max)])
        solved = False
        if np.all(np.isfinite(params)) and not (np.isnan(lbx).any() or np.isnan(ubx).any()):
            try:
                x = self._solver(x0=x0, p=params, lbx=lbx, ubx=ubx)["x"].full().ravel()
                solved = bool(np.all(np.isfinite(x)))
            except RuntimeError:
                pass
        if not solved:  # the closed form at the nominal duration, within the limits
            self.failures += 1
            x = np.r_[self.landing_for_duration(q0, p_ss, a, l_nom, b_offset, q_offset, x0[2]), x0[2]]
            x[:2] = np.clip(x[:2], lbx[:2], ubx[:2])
        landing = l_nom + x[:2]
        q_end = dcm_after_step(q0, p_ss, float(x[2]), a, landing + b_offset, self.t_db,
                               self.omega0, ramp=self._ramp)
        residual = q_end - (landing + q_offset)
        return StepSearchResult(x[:2], float(x[2]), float(np.linalg.norm(residual)), solved)

    def landing_for_duration(self, q0, p_ss, a, l_nom, b_offset, q_offset, t_ss: float
                             ) -> np.ndarray:
        """The ``dL`` that meets the boundary exactly for a held ``t_ss`` (no limits): the
        boundary is linear in the landing point."""
        w, e, ramp = self.omega0, math.exp(self.omega0 * self.t_db), self._ramp
        q0, p_ss, a, l_nom, b_offset, q_offset = (np.asarray(v, float)
                                                  for v in (q0, p_ss, a, l_nom, b_offset, q_offset))
        q_land = p_ss + (q0 - p_ss) * math.exp(w * t_ss)
        # e q_land - a (e - 1) - (L + b_off - a) ramp = L + q_off, solved for L
        landing = (e * q_land - a * (e - 1.0) + a * ramp - b_offset * ramp - q_offset) / (1.0 + ramp)
        return landing - l_nom


@dataclass
class TwoStepResult:
    """The two-step search's answer: the current step's landing change ``dL`` (m) and
    remaining time to touchdown ``t_ss`` (s) as in :class:`StepSearchResult`; the next step's
    landing change ``dL_next`` (m, from its nominal place beside the first landing), its
    single support ``t_next`` (s) and its ZMP ``p_next`` (m, from the first landing point);
    the boundary residual left at the end of the next step (m) and whether it solved (the
    inputs finite and the limits consistent)."""

    dL: np.ndarray
    t_ss: float
    dL_next: np.ndarray
    t_next: float
    p_next: np.ndarray
    residual_m: float
    solved: bool


class TwoStepSearch:
    """The step search two steps ahead (the N-step form of Sec. VI-A, N = 2): when no single
    step within the limits meets the boundary condition, the current step and the next one
    together may (a capture in two steps).

    Per horizontal axis, in the support foot's frame (as :class:`StepSearch`): the ZMP stays
    at ``p_ss`` for ``t_ss``, moves from ``a`` to ``L1 + b_offset`` over the double support
    ``t_db``; then, standing on the first landing ``L1``, it stays at ``L1 + p_next`` for
    ``t_next`` and moves to the second landing's heel ``L2 + b_offset_next`` over ``t_db``; at
    the end the divergent component must be ``L2 + q_offset_next``. ``L1 = L_nom + dL``,
    ``L2 = L1 + L_next_nom + dL_next``.

    ``min w_L (|dL|^2 + |dL_next|^2) + w_t ((t_ss - t_nom)^2 + (t_next - t_next_nom)^2)
    + w_p |p_next|^2 + W |e^{-w T} residual|^2`` within box limits on each, ``T`` the time to
    the next step's end: the residual as it would be seen now, which keeps the problem scaled
    whatever the durations.

    How it is solved, in bounded time for the control loop: for given durations the residual
    is affine in the positions (``dL``, ``dL_next``, ``p_next``) and the cost, per axis, a
    box-constrained least squares solved exactly (:func:`box_least_squares`); the durations
    are searched on a lattice refined level by level (``duration_steps_s``, the last the
    generator's tick), every lattice point evaluated at once. Nonconvex in the durations (they
    enter through exponentials), the problem has local minima a local NLP solver can stop in;
    the lattice does not, down to the coarsest spacing.

    Args:
        omega0: the pendulum's natural frequency (rad/s).
        t_db: each double support (s).
        dt_s: the generator's tick (the double support's ZMP a staircase of it; ``None``:
            continuous).
        weight_step, weight_time, weight_zmp, weight_boundary: w_L (1/m^2), w_t (1/s^2),
            w_p (1/m^2) and W (1/m^2).
        duration_steps_s: the lattice spacing of each level (s); each level after the first
            spans one spacing of the level before around its best point.
    """

    def __init__(self, omega0: float, t_db: float, dt_s: float | None = 0.001,
                 weight_step: float = 1.0, weight_time: float = 1.0, weight_zmp: float = 1.0,
                 weight_boundary: float = 1e6,
                 duration_steps_s: tuple[float, ...] = (0.03, 0.005, 0.001)):
        if not duration_steps_s or min(duration_steps_s) <= 0:
            raise ValueError("duration_steps_s must be positive spacings, got "
                             f"{duration_steps_s!r}")
        self.omega0, self.t_db, self.dt_s = omega0, t_db, dt_s
        self._ramp = double_support_ramp(omega0, t_db, dt_s)
        self._weights = np.array([weight_step, weight_step, weight_zmp], float)
        self.weight_time, self.weight_boundary = weight_time, weight_boundary
        self.duration_steps_s = tuple(duration_steps_s)
        self.failures = 0

    def solve(self, q0, p_ss, a, l_nom, b_offset, l_next_nom, b_offset_next, q_offset_next,
              t_nom: float, t_range: tuple[float, float], t_next_nom: float,
              t_next_range: tuple[float, float], dl_range, dl_next_range, p_next_max
              ) -> TwoStepResult:
        """All positions (m) in the current support foot's frame, x and y; ``*_range`` are
        ``(low, high)`` pairs (of 2-vectors for the landing changes); ``p_next_max`` (m, x and
        y) bounds the next support's ZMP about its sole centre."""
        prob = [np.asarray(v, float).reshape(2) for v in
                (q0, p_ss, a, l_nom, b_offset, l_next_nom, b_offset_next, q_offset_next)]
        p_max = np.asarray(p_next_max, float).reshape(2)
        lo = np.stack([dl_range[0], dl_next_range[0], -p_max], axis=1).astype(float)  # (axis, var)
        hi = np.stack([dl_range[1], dl_next_range[1], p_max], axis=1).astype(float)
        if not (all(np.all(np.isfinite(v)) for v in prob) and np.all(lo <= hi)
                and t_range[0] <= t_range[1] and t_next_range[0] <= t_next_range[1]):
            self.failures += 1
            nan = np.full(2, np.nan)
            return TwoStepResult(nan, math.nan, nan, math.nan, nan, math.inf, False)
        lows = np.array([t_range[0], t_next_range[0]])
        highs = np.array([t_range[1], t_next_range[1]])
        best = None
        for level, step in enumerate(self.duration_steps_s):
            if level == 0:
                axes = [np.linspace(l, h, max(2, int(math.ceil((h - l) / step)) + 1))
                        for l, h in zip(lows, highs)]
            else:
                span = self.duration_steps_s[level - 1]
                axes = [np.unique(np.clip(c + np.arange(-span, span + 0.5 * step, step), l, h))
                        for c, l, h in zip(best, lows, highs)]
            t1, t2 = (g.ravel() for g in np.meshgrid(*axes, indexing="ij"))
            cost, z = self._evaluate(t1, t2, prob, lo, hi, t_nom, t_next_nom)
            k = int(np.argmin(cost))
            best = (t1[k], t2[k])
        z = z[k]  # (axis, var)
        t_ss, t_next = float(best[0]), float(best[1])
        dL, dL_next, p_next = z[:, 0].copy(), z[:, 1].copy(), z[:, 2].copy()
        residual = self._residual(prob, dL, t_ss, dL_next, t_next, p_next)
        return TwoStepResult(dL, t_ss, dL_next, t_next, p_next, float(np.linalg.norm(residual)),
                             True)

    def _evaluate(self, t1, t2, prob, lo, hi, t_nom, t_next_nom):
        """The cost of each duration pair (N,) with the positions at their exact optimum;
        returns the cost (N,) and the positions (N, axis, var)."""
        q0, p_ss, a, l_nom, b_off, l_next, b_off_next, q_off_next = prob
        w, rho, e = self.omega0, self._ramp, math.exp(self.omega0 * self.t_db)
        tau1, tau2 = np.exp(w * t1)[:, None], np.exp(w * t2)[:, None]
        # the residual c + g . (dL, dL_next, p_next), per axis (see dcm_after_step): the first
        # step's end, q1 = A1 - rho dL; the second's, q2 = e tau2 q1 + (L1 + p_next)(1 + rho -
        # e tau2) - (L2 + b_next) rho; the residual q2 - L2 - q_offset_next
        a1 = e * (p_ss + (q0 - p_ss) * tau1) - a * (e - 1.0) - (l_nom + b_off - a) * rho
        c = e * tau2 * (a1 - l_nom) - l_next * (1.0 + rho) - b_off_next * rho - q_off_next
        g = np.concatenate([-e * tau2 * (1.0 + rho), np.full_like(tau2, -(1.0 + rho)),
                            1.0 + rho - e * tau2], axis=1)
        discount = np.exp(-w * (t1 + t2 + 2.0 * self.t_db))
        n = t1.shape[0]
        c = (c * discount[:, None]).reshape(-1)  # rows: (pair, axis)
        g = np.repeat(g * discount[:, None], 2, axis=0)
        z, cost = box_least_squares(c, g, self._weights, np.tile(lo, (n, 1)),
                                    np.tile(hi, (n, 1)), self.weight_boundary)
        cost = cost.reshape(n, 2).sum(axis=1) + self.weight_time * (
            (t1 - t_nom) ** 2 + (t2 - t_next_nom) ** 2)
        return cost, z.reshape(n, 2, 3)

    def _residual(self, prob, dL, t_ss, dL_next, t_next, p_next):
        """The boundary residual at the next step's end (m), from :func:`dcm_after_step`."""
        q0, p_ss, a, l_nom, b_off, l_next, b_off_next, q_off_next = prob
        first = l_nom + dL
        second = first + l_next + dL_next
        q1 = dcm_after_step(q0, p_ss, t_ss, a, first + b_off, self.t_db, self.omega0,
                            ramp=self._ramp)
        zmp = first + p_next
        q2 = dcm_after_step(q1, zmp, t_next, zmp, second + b_off_next, self.t_db, self.omega0,
                            ramp=self._ramp)
        return q2 - (second + q_off_next)


def box_least_squares(c, g, weights, lo, hi, weight_residual: float):
    """``min sum_i w_i z_i^2 + W (c + g . z)^2`` over ``lo <= z <= hi``, row by row, exactly.

    The optimum is ``z_i = clip(-W r g_i / w_i, lo_i, hi_i)`` with ``r = c + g . z`` its
    residual (the KKT conditions); ``r`` is the root of ``phi(r) = c + g . z(r) - r``, piecewise
    linear and strictly decreasing, found between its breakpoints (where a ``z_i`` meets a
    bound) by linear interpolation: no iteration.

    Args:
        c: (N,) residual at ``z = 0``; g: (N, k) its gradient; weights: (k,) ``w_i > 0``;
        lo, hi: (N, k) bounds (``lo <= hi``); weight_residual: ``W > 0``.
    Returns:
        ``z`` (N, k) and the cost (N,).
    """
    c, g = np.asarray(c, float), np.asarray(g, float)
    scale = weight_residual * g / weights  # z_i(r) = clip(-r scale_i)
    with np.errstate(divide="ignore", invalid="ignore"):
        breaks = np.concatenate([-lo / scale, -hi / scale], axis=1)
    # beyond every breakpoint phi is linear with slope -1: outside [-s, s] it has the sign
    # of -r, s bounding |c + g . z| over the box
    s = np.abs(c) + np.sum(np.abs(g) * np.maximum(np.abs(lo), np.abs(hi)), axis=1) + 1.0
    breaks = np.where(np.isfinite(breaks), breaks, s[:, None])
    breaks = np.sort(np.concatenate([breaks, -s[:, None], s[:, None]], axis=1), axis=1)
    z = np.clip(-breaks[:, :, None] * scale[:, None, :], lo[:, None, :], hi[:, None, :])
    phi = c[:, None] + np.einsum("nbk,nk->nb", z, g) - breaks
    k = np.maximum(np.argmax(phi <= 0.0, axis=1), 1)  # the first breakpoint past the root
    rows = np.arange(c.shape[0])
    r0, r1, p0, p1 = breaks[rows, k - 1], breaks[rows, k], phi[rows, k - 1], phi[rows, k]
    r = r0 + p0 * (r1 - r0) / np.maximum(p0 - p1, np.finfo(float).tiny)
    z = np.clip(-r[:, None] * scale, lo, hi)
    residual = c + np.einsum("nk,nk->n", g, z)
    return z, np.sum(weights * z * z, axis=1) + weight_residual * residual * residual

