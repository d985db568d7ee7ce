# SPDX-License-Identifier: Apache-2.0
"""Assembly of the per-tick whole-body QP that realizes the paper's moment split.

Variables ``x = [qdd (nv); f (3 per contact corner); m_cmpl (2); m_pend (2); m_wheel (2)]``.
Joint torques are not variables: they are recovered after the solve from the actuated rows of
the dynamics, ``tau = M_j qdd + h_j - J_j^T f`` (eliminating them makes the QP 2-5x cheaper).

Equalities
    * floating-base rows of ``M qdd + h = J_c^T f`` (6);
    * each stance foot: ``J qdd + Jdot v = a_des`` (a PD on its pose error, 6 per foot);
    * ``m_cmpl`` is the contact forces' moment about the desired ZMP (Sec. IV-V), less the
      ground-reaction feedback correction ``delta`` (Sec. V): ``R f - m_cmpl = delta``;
    * ``m_wheel`` is the centroidal angular momentum rate, seen as the flywheel (Sec. VI-C).
Inequalities
    friction pyramids, ``f_z >= f_min`` at each contact corner (so the CoP stays inside the
    support polygon), recovered torques within limits, joint position/speed limits as
    acceleration bounds, bounded yaw moment per foot, the pendulum part within the friction
    limit and the flywheel part within the upper body's angle and rate range.
Costs (weights in :class:`QpWeights`)
    the split ``m_cmpl + m_pend + m_wheel = M_stab`` (Eq. 1-2, 5, 11), the pendulum and
    flywheel references, CoM height, yaw angular momentum, upper-body orientation, posture,
    force regularization.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wbc.qp import blocks
from wbc.qp.solvers import QpProblem
from wbc.stabilizer import WHEEL_FROM_LDOT

__all__ = ["QpLayout", "QpWeights", "TickQuantities", "build_whole_body_qp", "recover_torques"]


@dataclass(frozen=True)
class QpWeights:
    """Cost weights; units make each term comparable (moments in Nm, accelerations in SI)."""

    split: float = 1.0e3
    pend_ref: float = 10.0
    wheel_ref: float = 10.0
    com_height: float = 1.0
    yaw_momentum: float = 1.0e-1
    upper_body: float = 10.0
    posture: float = 1.0e-1
    force: float = 1.0e-5
    acceleration: float = 1.0e-6


@dataclass
class TickQuantities:
    """Numbers of one tick the QP is built from (world frame, SI units).

    Shapes: ``nv`` velocity dimension, ``nj = nv - 6`` joints, ``k`` contact corners,
    ``s`` stance feet.
    """

    mass_matrix: np.ndarray          # (nv, nv)
    bias: np.ndarray                 # (nv,) h = C v + g (+ joint damping)
    contact_points: np.ndarray       # (k, 3) corner positions
    contact_jacobian: np.ndarray     # (3k, nv) corner linear Jacobians
    foot_jacobian: np.ndarray        # (6s, nv)
    foot_drift: np.ndarray           # (6s,) Jdot v
    foot_acc_des: np.ndarray         # (6s,)
    foot_corner_slices: list[slice]  # contact corners of each stance foot, into range(k)
    foot_centers: np.ndarray         # (s, 3)
    centroidal_map: np.ndarray       # (6, nv) A_g: [linear; angular] momentum
    centroidal_drift: np.ndarray     # (6,) Adot_g v
    upper_body_jacobian: np.ndarray  # (3, nv) angular
    upper_body_drift: np.ndarray     # (3,)
    upper_body_acc_des: np.ndarray   # (3,)
    posture_acc_des: np.ndarray      # (nj,)
    joint_acc_lower: np.ndarray      # (nj,)
    joint_acc_upper: np.ndarray      # (nj,)
    torque_max: np.ndarray           # (nj,)
    zmp_des: np.ndarray              # (2,) or (3,)
    m_stab: np.ndarray               # (2,)
    m_pend_ref: np.ndarray           # (2,)
    m_wheel_ref: np.ndarray          # (2,)
    m_pend_limit: np.ndarray         # (2,) |m_pend| <= limit
    m_wheel_lower: np.ndarray        # (2,)
    m_wheel_upper: np.ndarray        # (2,)
    cmpl_feedback: np.ndarray        # (2,) delta of the ground-reaction feedback
    com_height_force_des: float      # desired total vertical force m (g + zdd) ... as momentum rate
    yaw_momentum_rate_des: float
    mu: float
    f_min_n: float
    yaw_gamma_m: float


@dataclass(frozen=True)
class QpLayout:
    """Where each variable group sits in ``x``."""

    nv: int
    n_forces: int

    @property
    def qdd(self) -> slice:
        return slice(0, self.nv)

    @property
    def f(self) -> slice:
        return slice(self.nv, self.nv + self.n_forces)

    @property
    def m_cmpl(self) -> slice:
        s = self.nv + self.n_forces
        return slice(s, s + 2)

    @property
    def m_pend(self) -> slice:
        s = self.nv + self.n_forces + 2
        return slice(s, s + 2)

    @property
    def m_wheel(self) -> slice:
        s = self.nv + self.n_forces + 4
        return slice(s, s + 2)

    @property
    def n(self) -> int:
        return self.nv + self.n_forces + 6


def _add_least_squares(H, g, cols, A, b, w):
    """Add ``w ||A x[cols] - b||^2`` (times 1/2 convention folded in) to (H, g)."""
    H[cols, cols] += w * A.T @ A
    g[cols] -= w * A.T @ b


def build_whole_body_qp(t: TickQuantities, w: QpWeights) -> tuple[QpProblem, QpLayout]:
    """The QP of one tick (see the module docstring)."""
    nv = t.mass_matrix.shape[0]
    nj = nv - 6
    k = t.contact_points.shape[0]
    lay = QpLayout(nv=nv, n_forces=3 * k)
    n = lay.n
    jc = t.contact_jacobian

    # --- equalities
    rows_a, rows_b = [], []
    a = np.zeros((6, n))
    a[:, lay.qdd] = t.mass_matrix[:6]
    a[:, lay.f] = -jc[:, :6].T
    rows_a.append(a)
    rows_b.append(-t.bias[:6])
    if t.foot_jacobian.shape[0]:
        a = np.zeros((t.foot_jacobian.shape[0], n))
        a[:, lay.qdd] = t.foot_jacobian
        rows_a.append(a)
        rows_b.append(t.foot_acc_des - t.foot_drift)
    a = np.zeros((2, n))
    a[:, lay.f] = blocks.cop_moment_rows(t.contact_points, t.zmp_des)
    a[:, lay.m_cmpl] = -np.eye(2)
    rows_a.append(a)
    rows_b.append(np.asarray(t.cmpl_feedback, float))
    a = np.zeros((2, n))
    a[:, lay.qdd] = WHEEL_FROM_LDOT @ t.centroidal_map[3:6]
    a[:, lay.m_wheel] = -np.eye(2)
    rows_a.append(a)
    rows_b.append(-WHEEL_FROM_LDOT @ t.centroidal_drift[3:6])
    A, b = np.vstack(rows_a), np.concatenate(rows_b)

    # --- inequalities
    rows_c, rows_l, rows_u = [], [], []
    if k:
        normals = np.tile([0.0, 0.0, 1.0], (k, 1))
        c, lo, up = blocks.friction_pyramid(t.mu, normals)
        full = np.zeros((c.shape[0], n))
        full[:, lay.f] = c
        rows_c.append(full), rows_l.append(lo), rows_u.append(up)
        for sl, center in zip(t.foot_corner_slices, t.foot_centers):
            c, lo, up = blocks.yaw_moment_rows(t.contact_points[sl], center, t.yaw_gamma_m)
            full = np.zeros((2, n))
            full[:, lay.nv + 3 * sl.start : lay.nv + 3 * sl.stop] = c
            rows_c.append(full), rows_l.append(lo), rows_u.append(up)
    c, lo, up = blocks.torque_limit_rows(t.mass_matrix[6:], t.bias[6:], jc[:, 6:], t.torque_max)
    full = np.zeros((nj, n))
    full[:, : nv + 3 * k] = c
    rows_c.append(full), rows_l.append(lo), rows_u.append(up)
    C, l, u = np.vstack(rows_c), np.concatenate(rows_l), np.concatenate(rows_u)

    lb, ub = np.full(n, -np.inf), np.full(n, np.inf)
    lb[6:nv], ub[6:nv] = t.joint_acc_lower, t.joint_acc_upper
    lb[lay.f], ub[lay.f] = blocks.normal_force_bounds(t.f_min_n, k)
    lb[lay.m_pend], ub[lay.m_pend] = -t.m_pend_limit, t.m_pend_limit
    lb[lay.m_wheel], ub[lay.m_wheel] = t.m_wheel_lower, t.m_wheel_upper

    # --- costs
    H, g = np.zeros((n, n)), np.zeros(n)
    split = np.zeros((2, n))
    split[:, lay.m_cmpl] = split[:, lay.m_pend] = split[:, lay.m_wheel] = np.eye(2)
    _add_least_squares(H, g, slice(None), split, t.m_stab, w.split)
    _add_least_squares(H, g, lay.m_pend, np.eye(2), t.m_pend_ref, w.pend_ref)
    _add_least_squares(H, g, lay.m_wheel, np.eye(2), t.m_wheel_ref, w.wheel_ref)
    ag = t.centroidal_map
    _add_least_squares(H, g, lay.qdd, ag[2:3], np.array([t.com_height_force_des])
                       - t.centroidal_drift[2:3], w.com_height)
    _add_least_squares(H, g, lay.qdd, ag[5:6], np.array([t.yaw_momentum_rate_des])
                       - t.centroidal_drift[5:6], w.yaw_momentum)
    _add_least_squares(H, g, lay.qdd, t.upper_body_jacobian,
                       t.upper_body_acc_des - t.upper_body_drift, w.upper_body)
    H[6:nv, 6:nv] += w.posture * np.eye(nj)
    g[6:nv] -= w.posture * t.posture_acc_des
    H[lay.f, lay.f] += w.force * np.eye(3 * k)
    H[lay.qdd, lay.qdd] += w.acceleration * np.eye(nv)
    return QpProblem(H=H, g=g, A=A, b=b, C=C, l=l, u=u, lb=lb, ub=ub), lay


def recover_torques(t: TickQuantities, lay: QpLayout, x: np.ndarray) -> np.ndarray:
    """Joint torques (Nm) of a QP solution: ``tau = M_j qdd + h_j - J_j^T f``."""
    qdd, f = x[lay.qdd], x[lay.f]
    return t.mass_matrix[6:] @ qdd + t.bias[6:] - t.contact_jacobian[:, 6:].T @ f
