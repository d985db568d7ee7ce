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

__all__ = ["BoundaryConditionSolver", "cyclic_dcm", "dcm_end_of_samples", "step_zmp_samples"]


def step_zmp_samples(prev_center: np.ndarray, next_center: np.ndarray, heel_toe_m: float,
                     direction_xy: np.ndarray, double_support_s: float, single_support_s: float,
                     dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """ZMP samples (k, 2) of one step and the mask of its single-support samples.

    Double support: from the previous stance foot's toe (Q1) to the next stance foot's heel
    (Q2); single support: heel to toe of the next stance foot. Heel and toe lie ``heel_toe_m``
    behind and ahead of the sole centre along ``direction_xy`` (0 for walking in place).
    """
    d = np.asarray(direction_xy, float)
    d = d / np.linalg.norm(d) if np.linalg.norm(d) > 0 else np.zeros(2)
    q1 = np.asarray(prev_center, float) + heel_toe_m * d
    q2 = np.asarray(next_center, float) - heel_toe_m * d
    toe = np.asarray(next_center, float) + heel_toe_m * d
    n_ds, n_ss = int(round(double_support_s / dt_s)), int(round(single_support_s / dt_s))
    s_ds = (np.arange(n_ds) + 0.5) / max(n_ds, 1)
    s_ss = (np.arange(n_ss) + 0.5) / max(n_ss, 1)
    zmp = np.vstack([q1 + s_ds[:, None] * (q2 - q1), q2 + s_ss[:, None] * (toe - q2)])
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
    """The ZMP shift of the current step's single support (m, x and y), and whether the solver
    succeeded (otherwise the closed form was used)."""

    zmp_shift: np.ndarray
    solved: bool


class BoundaryConditionSolver:
    """A small CasADi program: the smallest shift of the current step's single-support ZMP,
    within ``|shift| <= max_shift_m`` (the sole), such that the divergent component at the end
    of the step equals the cyclic gait's (a soft equality of weight ``weight``, so that a
    boundary beyond the sole gives the best shift rather than no answer).

    Solved with ``sqpmethod`` and ``qrqp`` (about 0.1 ms here); a failed solve falls back to
    the clipped closed form.
    """

    def __init__(self, max_shift_m: float = 0.1, weight: float = 1e6):
        shift = ca.SX.sym("shift", 2)
        p = ca.SX.sym("p", 5)  # q_end without shift (2), sensitivity (1), target (2)
        residual = p[0:2] + p[2] * shift - p[3:5]
        nlp = {"x": shift, "p": p, "f": ca.dot(shift, shift) + weight * ca.dot(residual, residual)}
        opts = {"qpsol": "qrqp", "print_header": False, "print_iteration": False,
                "print_status": False,
                "print_time": False, "qpsol_options": {"print_iter": False, "print_header": False,
                                                        "error_on_fail": False},
                "error_on_fail": False}
        self._solver = ca.nlpsol("boundary", "sqpmethod", nlp, opts)
        self.max_shift_m = max_shift_m
        self.weight = weight

    def closed_form(self, q_end: np.ndarray, sensitivity: float, target: np.ndarray) -> np.ndarray:
        """Minimizer of the same cost without the bound, then clipped."""
        s, w = sensitivity, self.weight
        shift = w * s * (np.asarray(target) - q_end) / (1.0 + w * s * s)
        return np.clip(shift, -self.max_shift_m, self.max_shift_m)

    def solve(self, q_end: np.ndarray, sensitivity: float, target: np.ndarray) -> BoundaryResult:
        p = np.r_[q_end, sensitivity, target]
        bound = np.full(2, self.max_shift_m)
        sol = self._solver(x0=np.zeros(2), p=p, lbx=-bound, ubx=bound)
        x = np.array(sol["x"]).ravel()
        if not self._solver.stats()["success"] or not np.all(np.isfinite(x)):
            return BoundaryResult(self.closed_form(q_end, sensitivity, target), False)
        return BoundaryResult(x, True)
