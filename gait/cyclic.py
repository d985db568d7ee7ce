# SPDX-License-Identifier: Apache-2.0
"""The cyclic gait and the boundary condition that connects the current step to it (Sec. II,
VI-B; refs [3][4]), on the linear inverted pendulum in discrete time (Eq. 6).

The cyclic gait is the periodic gait of a constant command: two steps (right then left) after
which every footstep has moved by the same shift. Its divergent component at the start of a
cycle, ``q_cyc``, is the one that comes back shifted after the cycle. The current step's ZMP
is adjusted so that its divergent component at the end of the step equals ``q_cyc`` placed at
the next footstep: then the pendulum does not diverge from the cyclic gait.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from gait.trajectories import zmp_double_support, zmp_single_support

__all__ = ["BoundaryConditionSolver", "cyclic_dcm", "dcm_end_of_samples", "step_zmp_samples"]


def step_zmp_samples(prev_center: np.ndarray, next_center: np.ndarray, heel_toe_m: float,
                     direction_xy: np.ndarray, double_support_s: float, single_support_s: float,
                     dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """ZMP samples (k, 2) of one step and the mask of its single-support samples.

    Double support: from the previous stance foot's toe (Q1) to the next stance foot's heel
    (Q2); single support: heel to toe of the next stance foot. Heel and toe lie ``heel_toe_m``
    behind and ahead of the sole centre along ``direction_xy`` (0 for walking in place).

    Reference form of a step's ZMP path (Sec. II, Fig. 4), sampled at the middle of each tick
    (used by the tests to build steps and cyclic gaits independently of the generator, which
    samples its phases with :func:`gait.phases.sample_phase`).
    """
    d = np.asarray(direction_xy, float)
    d = d / np.linalg.norm(d) if np.linalg.norm(d) > 0 else np.zeros(2)
    q1 = np.asarray(prev_center, float) + heel_toe_m * d
    q2 = np.asarray(next_center, float) - heel_toe_m * d
    toe = np.asarray(next_center, float) + heel_toe_m * d
    n_ds, n_ss = round(double_support_s / dt_s), round(single_support_s / dt_s)
    s_ds = (np.arange(n_ds) + 0.5) / max(n_ds, 1)
    s_ss = (np.arange(n_ss) + 0.5) / max(n_ss, 1)
    zmp = np.vstack([zmp_double_support(q1, q2, s_ds), zmp_single_support(q2, toe, s_ss)])
    single = np.r_[np.zeros(n_ds, bool), np.ones(n_ss, bool)]
    return zmp, single


def dcm_end_of_samples(q0: np.ndarray, zmp: np.ndarray, omega0: float, dt_s: float,
                       weights: np.ndarray | None = None) -> np.ndarray:
    """Eq. 6 for (x, y): the divergent component after the ZMP samples (optionally only the
    samples' weighted sum, for the sensitivity to a ZMP shift)."""
    k = zmp.shape[0]
    growth = math.exp(omega0 * k * dt_s)
    w = np.exp(-omega0 * dt_s * np.arange(k))
    if weights is not None:
        w = w * weights
    return growth * np.asarray(q0) + growth * (math.exp(-omega0 * dt_s) - 1.0) * (w @ zmp)


def cyclic_dcm(cycle_zmp: np.ndarray, shift_xy: np.ndarray, omega0: float, dt_s: float
               ) -> np.ndarray:
    """The divergent component at the start of a cycle that comes back shifted by
    ``shift_xy`` after it: ``a q + c = q + shift`` with ``a = e^{w0 N dT}`` (Eq. 6)."""
    a = math.exp(omega0 * cycle_zmp.shape[0] * dt_s)
    c = dcm_end_of_samples(np.zeros(2), cycle_zmp, omega0, dt_s)
    return (np.asarray(shift_xy) - c) / (a - 1.0)


@dataclass
class BoundaryResult:
    """The ZMP shifts (m, x and y; one row per adjustable group, or a 2-vector for a single
    group), and whether the solver succeeded (otherwise the closed form was used)."""

    zmp_shift: np.ndarray
    solved: bool


class BoundaryConditionSolver:
    """A small CasADi program: the smallest shifts of the current step's ZMP such that the
    divergent component at the end of the step equals the cyclic gait's.

    The ZMP of the rest of the step is adjustable in ``n_groups`` groups of samples (e.g. the
    single support, and a bulge of the double support); group ``g`` moves the end divergent
    component by ``sensitivity[g]`` times its shift (Eq. 6). The program is

        min  sum_g c_g |s_g|^2 + W |q_end + sum_g a_g s_g - q_target|^2
        s.t. |s_g| <= max_shift[g]   (per axis)

    - a soft equality of weight ``W`` (``weight``), so that a boundary beyond the sole gives the
    best shifts rather than no answer. Solved with ``sqpmethod`` and ``qrqp`` (about 0.1 ms
    here); a failed solve falls back to the clipped closed form.

    Args:
        max_shift_m: per-axis bound, a scalar, (2,) or (n_groups, 2) (m).
        weight: W.
        n_groups: number of shift groups.
        group_costs: c_g (default all 1).
    """

    def __init__(self, max_shift_m: float | np.ndarray = 0.1, weight: float = 1e6,
                 n_groups: int = 1, group_costs: np.ndarray | None = None):
        if n_groups < 1:
            raise ValueError(f"n_groups must be >= 1, got {n_groups!r}")
        self.n_groups = n_groups
        self.group_costs = (np.ones(n_groups) if group_costs is None
                            else np.asarray(group_costs, float).reshape(n_groups))
        shift = ca.SX.sym("shift", 2 * n_groups)
        p = ca.SX.sym("p", 4 + n_groups)  # q_end (2), target (2), sensitivities (G)
        residual = p[0:2] - p[2:4]
        cost = 0
        for g in range(n_groups):
            s_g = shift[2 * g : 2 * g + 2]
            residual = residual + p[4 + g] * s_g
            cost = cost + float(self.group_costs[g]) * ca.dot(s_g, s_g)
        nlp = {"x": shift, "p": p, "f": cost + weight * ca.dot(residual, residual)}
        opts = {"qpsol": "qrqp", "print_header": False, "print_iteration": False,
                "print_status": False,
                "print_time": False, "qpsol_options": {"print_iter": False, "print_header": False,
                                                        "error_on_fail": False},
                "error_on_fail": True}
        self._solver = ca.nlpsol("boundary", "sqpmethod", nlp, opts)
        self.max_shift_m = max_shift_m
        self.weight = weight

    def _bounds(self, max_shift_m) -> np.ndarray:
        bound = np.asarray(self.max_shift_m if max_shift_m is None else max_shift_m, float)
        return bound if bound.shape == (self.n_groups, 2) else np.broadcast_to(
            bound, (self.n_groups, 2))

    def closed_form(self, q_end: np.ndarray, sensitivity, target: np.ndarray,
                    max_shift_m=None) -> np.ndarray:
        """Minimizer of the same cost without the bounds, then clipped to them."""
        a = np.atleast_1d(np.asarray(sensitivity, float))
        c, w = self.group_costs, self.weight
        error = (np.asarray(q_end, float) - np.asarray(target, float)) / (1.0 + w * np.sum(a * a / c))
        shifts = -w * (a / c)[:, None] * error[None, :]
        bound = self._bounds(max_shift_m)
        shifts = np.clip(shifts, -bound, bound)
        return shifts[0] if self.n_groups == 1 else shifts

    def solve(self, q_end: np.ndarray, sensitivity, target: np.ndarray,
              max_shift_m=None) -> BoundaryResult:
        a = np.atleast_1d(np.asarray(sensitivity, float))
        p = np.concatenate((q_end, target, a))
        bound = self._bounds(max_shift_m).ravel()
        try:  # the solver raises on a failed solve (error_on_fail)
            x = np.array(self._solver(x0=np.zeros(2 * self.n_groups), p=p, lbx=-bound,
                                      ubx=bound)["x"]).ravel()
        except RuntimeError:
            x = np.full(2 * self.n_groups, np.nan)
        if not np.all(np.isfinite(x)):
            return BoundaryResult(self.closed_form(q_end, a, target, max_shift_m), False)
        shifts = x.reshape(self.n_groups, 2)
        return BoundaryResult(shifts[0] if self.n_groups == 1 else shifts, True)
