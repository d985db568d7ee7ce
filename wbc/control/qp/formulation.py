# SPDX-License-Identifier: Apache-2.0
"""Assembly of the per-tick whole-body QP that realizes the paper's moment split.

Variables ``x = [qdd (nv); f (3 per contact corner); m_cmpl (2); m_pend (2); m_wheel (2)]``.
Joint torques are not variables: they are recovered after the solve from the actuated rows of
the dynamics, ``tau = M_j qdd + h_j - J_j^T f`` (eliminating them makes the QP 2-5x cheaper).

Equalities
    * floating-base rows of ``M qdd + h = J_c^T f`` (6);
    * each stance foot: ``J qdd + Jdot v = a_des`` (a PD on its pose error, 6 per foot), when
      ``hard_contacts``; by default this is instead a task of weight ``QpWeights.contact``
      (1e4, far above every other), which keeps the QP feasible when a hard push asks for a
      wrench outside the contact cones - then the feet give way last instead of the solver
      failing;
    * ``m_cmpl`` is the contact forces' moment about the desired ZMP (Sec. IV-V), less the
      ground-reaction feedback correction ``delta`` (Sec. V): ``R f - m_cmpl = delta``;
    * ``m_wheel`` is the centroidal angular momentum rate, seen as the flywheel (Sec. VI-C).
Inequalities
    friction pyramids, ``f_z >= f_min`` at each contact corner (so the CoP stays inside the
    support polygon), recovered torques within limits, joint position/speed limits as
    acceleration bounds, bounded yaw moment per foot, the pendulum part within the friction
    limit, and the flywheel moment of the body without its swinging leg
    (:func:`flywheel_rows`) within the upper body's angle and rate range.
Costs (weights in :class:`QpWeights`)
    the split ``m_cmpl + m_pend + m_wheel = M_stab`` (Eq. 1-2, 5, 11), the pendulum
    reference, the flywheel reference on the flywheel moment without the swinging leg (what
    a swinging leg adds to ``m_wheel`` is left to the ground rather than cancelled by turning
    the trunk), CoM height, yaw angular momentum, upper-body orientation, posture,
    force regularization.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, fields

import numpy as np

from wbc.control.qp import blocks
from wbc.control.qp.solvers import QpProblem
from wbc.control.stabilizer import WHEEL_FROM_LDOT

__all__ = [
    "QpLayout",
    "QpWeights",
    "TickQuantities",
    "WholeBodyQp",
    "build_whole_body_qp",
    "flywheel_rows",
    "recover_torques",
]


@dataclass(frozen=True)
class QpWeights:
    """Cost weights; units make each term comparable (moments in Nm, accelerations in SI)."""

    contact: float = 1.0e4
    split: float = 1.0e3
    pend_ref: float = 10.0
    wheel_ref: float = 10.0
    com_height: float = 1.0
    yaw_momentum: float = 1.0e-1
    upper_body: float = 10.0
    posture: float = 1.0e-1
    posture_legs: float = 1.0e-3
    force: float = 1.0e-3
    tangential_force: float = 1.0e-2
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
    contact_active: np.ndarray       # (k,) bool: corners touching the ground (others carry 0)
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
    m_wheel_lower: np.ndarray        # (2,) bounds of the flywheel moment (see flywheel_map)
    m_wheel_upper: np.ndarray        # (2,)
    flywheel_map: np.ndarray         # (3, nv) centroidal angular momentum less a swinging leg's
    flywheel_drift: np.ndarray       # (3,) its rate at qdd = 0
    cmpl_feedback: np.ndarray        # (2,) delta of the ground-reaction feedback
    com_height_force_des: float      # desired vertical momentum rate m zdd (N)
    yaw_momentum_rate_des: float
    mu: float
    f_min_n: float
    yaw_gamma_m: float
    m_cmpl_lower: np.ndarray | None = None  # (2,) optional bounds of M_cmpl (Nm), e.g. the
    m_cmpl_upper: np.ndarray | None = None  # paper's reduced ground-reaction moment limit

    def copy(self) -> TickQuantities:
        """An independent copy (the controller reuses some of these arrays every tick)."""
        return TickQuantities(**{
            f.name: (getattr(self, f.name).copy() if isinstance(getattr(self, f.name), np.ndarray)
                     else copy.copy(getattr(self, f.name))) for f in fields(self)})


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


class WholeBodyQp:
    """Assembles the QP of each tick into preallocated arrays.

    Blocks that do not change between ticks (friction pyramids on flat ground, the split's
    Hessian, the regularizations) are written once; the rest is written in place each tick.
    The returned :class:`QpProblem` views these arrays: copy it to keep it past the next tick.

    Args:
        nv: velocity dimension; n_contacts: contact corners; n_feet: stance feet (with
            ``n_contacts // n_feet`` corners each); mu: friction; weights: cost weights;
        hard_contacts: stance-foot accelerations as equalities rather than a heavy task.
        leg_joints: (nv - 6,) bool, joints between the base and the feet whose posture
            weight is ``weights.posture_legs`` (small: the feet and the base already decide
            them). Default: none.
    """

    def __init__(self, nv: int, n_contacts: int, n_feet: int, mu: float, weights: QpWeights,
                 hard_contacts: bool = False, leg_joints: np.ndarray | None = None):
        self.nv, self.k, self.n_feet, self.w = nv, n_contacts, n_feet, weights
        self.hard_contacts = hard_contacts
        self.layout = lay = QpLayout(nv=nv, n_forces=3 * n_contacts)
        n, nj, k = lay.n, nv - 6, n_contacts
        self._n_foot_rows = 6 * n_feet if hard_contacts else 0
        self.n_eq = 6 + self._n_foot_rows + 4
        self.n_fric, self.n_yaw = 4 * k, 2 * n_feet
        self.n_in = self.n_fric + self.n_yaw + nj + 2
        self.H, self.g = np.zeros((n, n)), np.zeros(n)
        self.A, self.b = np.zeros((self.n_eq, n)), np.zeros(self.n_eq)
        self.C = np.zeros((self.n_in, n))
        self.l, self.u = np.zeros(self.n_in), np.zeros(self.n_in)
        self.lb, self.ub = np.full(n, -np.inf), np.full(n, np.inf)
        # constant blocks (the friction rows change only with mu: see _set_friction)
        self.mu = None
        self._set_friction(mu)
        self.l[self.n_fric : self.n_fric + self.n_yaw] = -np.inf
        self.u[self.n_fric : self.n_fric + self.n_yaw] = 0.0
        row = 6 + self._n_foot_rows
        self.A[row : row + 2, lay.m_cmpl] = -np.eye(2)
        self.A[row + 2 : row + 4, lay.m_wheel] = -np.eye(2)
        self._h_const = np.zeros((n, n))
        split = np.zeros((2, n))
        split[:, lay.m_cmpl] = split[:, lay.m_pend] = split[:, lay.m_wheel] = np.eye(2)
        self._split = split
        self._h_const += weights.split * split.T @ split
        self._h_const[lay.m_pend, lay.m_pend] += weights.pend_ref * np.eye(2)
        legs = np.zeros(nj, bool) if leg_joints is None else np.asarray(leg_joints, bool)
        self.posture_weights = np.where(legs, weights.posture_legs, weights.posture)
        self._h_const[6:nv, 6:nv] += np.diag(self.posture_weights)
        # horizontal corner forces also squeeze the feet against each other; regularize them
        # more, so that this internal force is well defined (and equal for every solver)
        force_diag = np.tile([weights.tangential_force, weights.tangential_force, weights.force], k)
        self._h_const[lay.f, lay.f] += np.diag(force_diag)
        self._h_const[lay.qdd, lay.qdd] += weights.acceleration * np.eye(nv)
        # M_cmpl and M_wheel are fixed by equalities; a tiny weight keeps H positive definite
        # for solvers that need it (quadprog)
        for group in (lay.m_cmpl, lay.m_wheel):
            self._h_const[group, group] += weights.acceleration * np.eye(2)
        self._sqrt_w = np.sqrt([weights.com_height, weights.yaw_momentum] + [weights.upper_body] * 3)

    def _set_friction(self, mu: float) -> None:
        """Friction pyramids of flat ground (normals +z) for every corner."""
        c, lo, up = blocks.friction_pyramid(mu, np.tile([0.0, 0.0, 1.0], (self.k, 1)))
        self.C[: self.n_fric, self.layout.f] = c
        self.l[: self.n_fric], self.u[: self.n_fric] = lo, up
        self.mu = mu

    def build(self, t: TickQuantities) -> QpProblem:
        """Write the tick's numbers into the arrays and return the problem."""
        if t.mu != self.mu:
            self._set_friction(t.mu)
        lay, w, nv, k = self.layout, self.w, self.nv, self.k
        jc = t.contact_jacobian
        A, b, C = self.A, self.b, self.C
        # equalities: floating-base dynamics, stance feet, M_cmpl and M_wheel definitions
        A[:6, lay.qdd] = t.mass_matrix[:6]
        A[:6, lay.f] = -jc[:, :6].T
        b[:6] = -t.bias[:6]
        nf = self._n_foot_rows
        if nf:
            A[6 : 6 + nf, lay.qdd] = t.foot_jacobian
            b[6 : 6 + nf] = t.foot_acc_des - t.foot_drift
        r = 6 + nf
        A[r : r + 2, lay.f] = blocks.cop_moment_rows(t.contact_points, t.zmp_des)
        b[r : r + 2] = t.cmpl_feedback
        A[r + 2 : r + 4, lay.qdd] = WHEEL_FROM_LDOT @ t.centroidal_map[3:6]
        b[r + 2 : r + 4] = -WHEEL_FROM_LDOT @ t.centroidal_drift[3:6]
        # inequalities: yaw moment per foot, torque limits (friction rows are constant)
        row = self.n_fric
        for sl, center in zip(t.foot_corner_slices, t.foot_centers):
            c, _, _ = blocks.yaw_moment_rows(t.contact_points[sl], center, t.yaw_gamma_m)
            C[row : row + 2, lay.nv + 3 * sl.start : lay.nv + 3 * sl.stop] = c
            row += 2
        nj = nv - 6
        C[row : row + nj, : nv + 3 * k], self.l[row : row + nj], self.u[row : row + nj] = (
            blocks.torque_limit_rows(t.mass_matrix[6:], t.bias[6:], jc[:, 6:], t.torque_max))
        wheel_rows, wheel_drift = flywheel_rows(t)
        row += nj
        C[row : row + 2, lay.qdd] = wheel_rows
        self.l[row : row + 2] = t.m_wheel_lower - wheel_drift
        self.u[row : row + 2] = t.m_wheel_upper - wheel_drift
        # bounds
        self.lb[6:nv], self.ub[6:nv] = t.joint_acc_lower, t.joint_acc_upper
        self.lb[lay.f], self.ub[lay.f] = blocks.normal_force_bounds(t.f_min_n, k, t.contact_active)
        self.lb[lay.m_pend], self.ub[lay.m_pend] = -t.m_pend_limit, t.m_pend_limit
        if t.m_cmpl_lower is not None:
            self.lb[lay.m_cmpl], self.ub[lay.m_cmpl] = t.m_cmpl_lower, t.m_cmpl_upper
        # costs: constant Hessian blocks plus the tasks on qdd stacked into one product
        H, g = self.H, self.g
        H[:] = self._h_const
        g[:] = 0.0
        g -= w.split * self._split.T @ t.m_stab
        g[lay.m_pend] -= w.pend_ref * t.m_pend_ref
        ag = t.centroidal_map
        tasks = np.vstack([ag[2], ag[5], t.upper_body_jacobian]) * self._sqrt_w[:, None]
        targets = np.r_[t.com_height_force_des - t.centroidal_drift[2],
                        t.yaw_momentum_rate_des - t.centroidal_drift[5],
                        t.upper_body_acc_des - t.upper_body_drift] * self._sqrt_w
        H[:nv, :nv] += tasks.T @ tasks
        g[:nv] -= tasks.T @ targets
        if not self.hard_contacts:
            jf = t.foot_jacobian
            H[:nv, :nv] += w.contact * jf.T @ jf
            g[:nv] -= w.contact * jf.T @ (t.foot_acc_des - t.foot_drift)
        g[6:nv] -= self.posture_weights * t.posture_acc_des
        H[:nv, :nv] += w.wheel_ref * wheel_rows.T @ wheel_rows
        g[:nv] -= w.wheel_ref * wheel_rows.T @ (t.m_wheel_ref - wheel_drift)

        return QpProblem(H=H, g=g, A=A, b=b, C=C, l=self.l, u=self.u, lb=self.lb, ub=self.ub)


def build_whole_body_qp(t: TickQuantities, w: QpWeights, hard_contacts: bool = False
                        ) -> tuple[QpProblem, QpLayout]:
    """The QP of one tick as a fresh, independent problem (see :class:`WholeBodyQp`)."""
    qp = WholeBodyQp(t.mass_matrix.shape[0], t.contact_points.shape[0],
                     len(t.foot_corner_slices), t.mu, w, hard_contacts)
    return qp.build(t), qp.layout


def flywheel_rows(t: TickQuantities) -> tuple[np.ndarray, np.ndarray]:
    """The flywheel of Sec. VI-C as the body without a swinging leg: the rate of the
    centroidal angular momentum less that leg's part, ``M_wheel = F qdd + f`` in the ZMP convention of
    :data:`wbc.control.stabilizer.WHEEL_FROM_LDOT`. Returns ``(F, f)``, (2, nv) and (2,)."""
    return WHEEL_FROM_LDOT @ t.flywheel_map, WHEEL_FROM_LDOT @ t.flywheel_drift


def recover_torques(t: TickQuantities, lay: QpLayout, x: np.ndarray) -> np.ndarray:
    """Joint torques (Nm) of a QP solution: ``tau = M_j qdd + h_j - J_j^T f``."""
    qdd, f = x[lay.qdd], x[lay.f]
    return t.mass_matrix[6:] @ qdd + t.bias[6:] - t.contact_jacobian[:, 6:].T @ f
