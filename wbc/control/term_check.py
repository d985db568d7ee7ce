# SPDX-License-Identifier: Apache-2.0
"""A term's contract checked against finite differences (:mod:`wbc.control.terms`).

Every term, the built-in ones and yours, keeps the same contract: its rows have the size it
declares and are finite, its weight is positive, its Jacobian ``J`` is the derivative of its
task-space velocity (:meth:`Term.velocity`) with respect to ``v``, its drift ``Jdot v`` is
that velocity's rate along ``q' = v`` at zero acceleration, and, for a position task (one
with ``position_at``), ``J v`` is the rate of its position. :func:`check_term` measures each
on a moving state away from the standing one; ``tests/test_terms.py`` runs it over every
term kind, and ``wbc check-terms`` over a scenario's terms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.control.dynamics import RobotDynamics
from wbc.control.robot_model import RobotModel
from wbc.control.terms import Term, TickState

__all__ = ["TermCheck", "check_term", "moving_state"]

EPS = 1e-6
"""The finite differences' step (in ``v`` and in time, s)."""


@dataclass(frozen=True)
class TermCheck:
    """What :func:`check_term` measured of one term. The errors are the largest difference
    between the term's rows and the finite differences, over ``1 +`` the largest finite
    difference (relative for large values, absolute for small ones)."""

    name: str
    shapes_ok: bool
    finite: bool
    weight_positive: bool
    jacobian_error: float
    drift_error: float
    position_error: float | None = None  # a position task's J v against its position's rate

    def ok(self, jacobian_tol: float = 1e-5, drift_tol: float = 1e-4) -> bool:
        """Whether the term keeps its contract within these tolerances (finite differences
        of step :data:`EPS` agree to about 1e-8 on a correct term)."""
        position = self.position_error is None or self.position_error <= jacobian_tol
        return (self.shapes_ok and self.finite and self.weight_positive and position
                and self.jacobian_error <= jacobian_tol and self.drift_error <= drift_tol)

    def __str__(self) -> str:
        position = "-" if self.position_error is None else f"{self.position_error:.1e}"
        return (f"{self.name:16s} {'ok' if self.ok() else 'FAILS':5s} shapes "
                f"{'ok' if self.shapes_ok else 'WRONG'}, finite {self.finite}, weight > 0 "
                f"{self.weight_positive}; Jacobian {self.jacobian_error:.1e}, drift "
                f"{self.drift_error:.1e}, position {position}")


def moving_state(robot: RobotModel, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """A configuration ``q`` away from the standing one (every joint moved, the base turned)
    and a velocity ``v`` (every joint and the base moving), drawn from ``seed``."""
    rng = np.random.default_rng(seed)
    q = pin.integrate(robot.model, robot.nominal_configuration(), rng.normal(size=robot.nv) * 0.2)
    return q, rng.normal(size=robot.nv) * 0.8


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape or not (np.isfinite(a).all() and np.isfinite(b).all()):
        return math.inf
    return float(np.max(np.abs(a - b), initial=0.0) / (1.0 + np.max(np.abs(b), initial=0.0)))


def check_term(term: Term, robot: RobotModel, q: np.ndarray | None = None,
               v: np.ndarray | None = None, state: TickState | None = None) -> TermCheck:
    """Measure ``term``'s contract at ``(q, v)`` (default: :func:`moving_state`).

    ``state`` is the :class:`TickState` the term's rows are read from; by default one of
    ``(q, v)`` with a still gait reference at the CoM (what a term that follows the gait's
    reference reads). The term is reset at that state first, as the controller does.
    """
    if q is None or v is None:
        q, v = moving_state(robot)
    model = robot.model
    if state is None:
        dyn = RobotDynamics(robot, np.zeros(robot.nv - 6))
        dyn.update(q, v)
        state = TickState(q, v, dyn, ref=_StillReference(), com_ref=dyn.com.copy())
    term.reset(state)
    J, drift, acc = (np.asarray(x, float) for x in term.rows(state))
    shapes_ok = (J.shape == (term.n_rows, robot.nv) and drift.shape == (term.n_rows,)
                 and acc.shape == (term.n_rows,))
    finite = bool(np.isfinite(J).all() and np.isfinite(drift).all() and np.isfinite(acc).all())
    weight_positive = bool(np.all(np.asarray(term.weight, float) > 0))
    if not shapes_ok:
        return TermCheck(term.name, False, finite, weight_positive, math.inf, math.inf)
    # J = d(velocity)/dv: the velocity is linear in v
    dv = np.random.default_rng(1).normal(size=robot.nv)
    dvel = (term.velocity(robot, q, v + EPS * dv) - term.velocity(robot, q, v - EPS * dv))
    jacobian_error = _relative(J @ dv, dvel / (2 * EPS))
    # drift = d(J(q) v)/dt along q' = v, at zero acceleration
    ahead, behind = pin.integrate(model, q, EPS * v), pin.integrate(model, q, -EPS * v)
    rate = (term.velocity(robot, ahead, v) - term.velocity(robot, behind, v)) / (2 * EPS)
    drift_error = _relative(drift, rate)
    position_error = None
    if callable(position_at := getattr(term, "position_at", None)):
        moved = (position_at(robot, ahead) - position_at(robot, behind)) / (2 * EPS)
        position_error = _relative(J @ v, moved)
    return TermCheck(term.name, shapes_ok, finite, weight_positive, jacobian_error,
                     drift_error, position_error)


class _StillReference:
    """A gait reference standing still at the CoM: what a term reads of the gait."""

    com_acc_m_s2 = np.zeros(3)
    com_vel_m_s = np.zeros(3)
    contact = np.ones(2, bool)
    angular_momentum_nms = np.zeros(3)
    angular_momentum_rate_nm = np.zeros(3)
