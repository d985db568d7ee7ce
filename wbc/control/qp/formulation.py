# SPDX-License-Identifier: Apache-2.0
"""The per-tick whole-body QP that realizes the paper's moment split, as tasks and
constraints that own their rows (:mod:`wbc.control.qp.rows`).

Variables ``x = [qdd (nv); f (3 per sole corner); m_cmpl (2); m_pend (2); m_wheel (2)]``.
Joint torques are not variables: they are recovered after the solve from the actuated rows of
the dynamics, ``tau = M_j qdd + h_j - J_j^T f`` (eliminating them makes the QP 2-5x cheaper).

Equalities (:attr:`WholeBodyQp.equalities`)
    ``dynamics``: the floating-base rows of ``M qdd + h = J_c^T f`` (6);
    ``ground_moment``: ``m_cmpl`` is the corner forces' moment about the desired ZMP (Sec.
    IV-V), less the ground-reaction feedback correction ``delta`` (Sec. V):
    ``R f - m_cmpl = delta``;
    ``flywheel``: ``m_wheel`` is the centroidal angular momentum rate (Sec. VI-C);
    ``stance_feet`` (only with ``hard_contacts``): ``J qdd + Jdot v = a_des`` per foot. By
    default this is the task ``feet`` of weight ``QpWeights.contact`` (1e4, far above every
    other), which keeps the QP feasible when a hard push asks for a wrench outside the contact
    cones - the feet then give way last instead of the solver failing; a swinging foot's rows
    weigh ``QpWeights.swing`` instead.
Inequalities
    ``friction`` (pyramids per corner), ``yaw_moment`` (per foot), ``torque`` (recovered
    torques within limits), ``flywheel_range`` (the flywheel moment of the body without its
    swinging leg within the upper body's angle and rate range).
Bounds
    ``joint`` (position and speed limits as acceleration bounds), ``unilateral`` (``f_z >=
    f_min`` per corner in contact, zero force in the air: the CoP stays in the polygon),
    ``pendulum`` (the pendulum part within friction), ``ground_moment_limit`` (the paper's
    reduced moment limit of Fig. 14, when set).
Tasks (weights in :class:`QpWeights`)
    ``split`` ``m_cmpl + m_pend + m_wheel = M_stab`` (Eq. 1-2, 5, 11), ``pendulum_ref``,
    ``flywheel_ref`` (on the flywheel moment without the swinging leg: what a swinging leg
    adds to ``m_wheel`` is left to the ground rather than cancelled by turning the trunk),
    ``com_height``, ``yaw_momentum``, ``upper_body``, ``feet``, ``posture`` and the constant
    ``regularization``.

The controller writes each object's numbers with its ``update`` method and calls
:meth:`WholeBodyQp.problem`; a test can do the same with numbers of its own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wbc.control.qp import blocks
from wbc.control.qp.rows import ACTIVE_TOLERANCE, Bound, Equality, Inequality, Task
from wbc.control.qp.solvers import QpProblem

__all__ = ["QpLayout", "QpWeights", "WholeBodyQp", "recover_torques"]


@dataclass(frozen=True)
class QpWeights:
    """Cost weights; units make each term comparable (moments in Nm, accelerations in SI).

    ``contact`` weighs a supporting foot's rows of the task ``feet``, ``swing`` a swinging
    foot's, ten times less, as much as the moment split: a swing the legs cannot follow (a
    rear foot sent 0.6 m forward in 0.25 s by a second recovery step) lags behind its
    trajectory instead of the QP lifting the stance foot off the ground to follow it
    (measured with 1e4: 1.4 kN under the stance foot, then 120 ms with none). With 1e3 the
    largest push recovered in place from behind rose from 300 to 325 N and standing from 253
    to 262 N; with 3e2, 337 N in place, but the first step out of a stand lands 100 ms late
    and the 230 N step-out falls.
    """

    contact: float = 1.0e4
    swing: float = 1.0e3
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


# -- equalities ---------------------------------------------------------------------------

class FloatingBaseDynamics(Equality):
    """The unactuated rows of ``M qdd + h = J_c^T f`` (6 rows)."""

    def __init__(self, lay: QpLayout):
        super().__init__("dynamics", 6)
        self.lay = lay

    def update(self, mass_matrix: np.ndarray, bias: np.ndarray,
               contact_jacobian_t: np.ndarray) -> None:
        """``contact_jacobian_t``: the corners' stacked Jacobian transposed, (nv, 3k)."""
        self.A[:, self.lay.qdd] = mass_matrix[:6]
        np.negative(contact_jacobian_t[:6], out=self.A[:, self.lay.f])
        np.negative(bias[:6], out=self.b)


class GroundMomentDefinition(Equality):
    """``M_cmpl`` is the corner forces' moment about the desired ZMP (ZMP convention, Sec.
    IV-V) less the feedback correction ``delta`` of Sec. V: ``R f - m_cmpl = delta`` (2)."""

    def __init__(self, lay: QpLayout):
        super().__init__("ground_moment", 2)
        self.lay = lay

    def setup(self) -> None:
        self.A[:, self.lay.m_cmpl] = -np.eye(2)

    def update(self, contact_points: np.ndarray, zmp_des: np.ndarray, feedback_nm: np.ndarray
               ) -> None:
        """The rows of :func:`blocks.cop_moment_rows`, written in place."""
        fz = slice(self.lay.nv + 2, self.lay.nv + self.lay.n_forces, 3)
        self.A[0, fz] = contact_points[:, 0] - zmp_des[0]
        self.A[1, fz] = contact_points[:, 1] - zmp_des[1]
        self.b[:] = feedback_nm


class FlywheelDefinition(Equality):
    """``M_wheel`` is the centroidal angular momentum rate in the ZMP convention (Sec. VI-C),
    ``W (A_g qdd + Adot_g v) = m_wheel`` (2 rows)."""

    def __init__(self, lay: QpLayout):
        super().__init__("flywheel", 2)
        self.lay = lay

    def setup(self) -> None:
        self.A[:, self.lay.m_wheel] = -np.eye(2)

    def update(self, rows: np.ndarray, drift: np.ndarray) -> None:
        """``rows`` (2, nv), ``drift`` (2,): ``W A_g`` and ``W Adot_g v`` for the angular
        rows of the centroidal map, with ``W`` :data:`wbc.control.stabilizer.WHEEL_FROM_LDOT`
        (``M_x = dL_y/dt``, ``M_y = -dL_x/dt``)."""
        self.A[:, self.lay.qdd] = rows
        np.negative(drift, out=self.b)


class StanceFeet(Equality):
    """Hard stance-foot accelerations ``J qdd = a_des - Jdot v`` (6 rows per foot)."""

    def __init__(self, lay: QpLayout, n_feet: int):
        super().__init__("stance_feet", 6 * n_feet)
        self.lay = lay

    def update(self, jacobian: np.ndarray, drift: np.ndarray, acc_des: np.ndarray) -> None:
        self.A[:, self.lay.qdd] = jacobian
        self.b[:] = acc_des - drift


# -- inequalities -------------------------------------------------------------------------

class FrictionPyramids(Inequality):
    """Linearized friction cones of flat ground (normals +z), 4 rows per corner."""

    def __init__(self, lay: QpLayout, n_corners: int, mu: float):
        super().__init__("friction", 4 * n_corners)
        self.lay, self.n_corners, self.mu = lay, n_corners, mu

    def setup(self) -> None:
        self.set_mu(self.mu)

    def set_mu(self, mu: float) -> None:
        c, lo, up = blocks.friction_pyramid(mu, np.tile([0.0, 0.0, 1.0], (self.n_corners, 1)))
        self.C[:, self.lay.f], self.l[:], self.u[:] = c, lo, up
        self.mu = mu


class YawMoments(Inequality):
    """``|yaw moment| <= gamma f_z`` per foot about its sole centre (2 rows per foot; the
    rows of :func:`blocks.yaw_moment_rows`, written for all feet at once)."""

    def __init__(self, lay: QpLayout, corner_rows: list[slice]):
        super().__init__("yaw_moment", 2 * len(corner_rows))
        self.lay, self.corner_rows = lay, corner_rows

    def setup(self) -> None:
        self.l[:], self.u[:] = -np.inf, 0.0
        self._gamma = None

    def update(self, contact_points: np.ndarray, centers, gamma_m: float) -> None:
        """``centers``: each foot's sole centre (the point the yaw moment is taken about)."""
        f0 = self.lay.nv
        for k, (sl, center) in enumerate(zip(self.corner_rows, centers)):
            # (r x f)_z = r_x f_y - r_y f_x, for the corners' f_x, f_y (strided columns)
            arm = contact_points[sl] - center
            fx = slice(f0 + 3 * sl.start, f0 + 3 * sl.stop, 3)
            fy = slice(f0 + 3 * sl.start + 1, f0 + 3 * sl.stop, 3)
            row = self.C[2 * k : 2 * k + 2]
            np.negative(arm[:, 1], out=row[0, fx])
            row[0, fy] = arm[:, 0]
            row[1, fx] = arm[:, 1]
            np.negative(arm[:, 0], out=row[1, fy])
            if gamma_m != self._gamma:
                row[:, f0 + 3 * sl.start + 2 : f0 + 3 * sl.stop : 3] = -gamma_m
        self._gamma = gamma_m


class TorqueLimits(Inequality):
    """Recovered joint torques within their limits, ``|M_j qdd + h_j - J_j^T f| <= tau_max``."""

    def __init__(self, lay: QpLayout):
        super().__init__("torque", lay.nv - 6)
        self.lay = lay

    def update(self, mass_matrix, bias, contact_jacobian_t, torque_max) -> None:
        """``contact_jacobian_t``: the corners' stacked Jacobian transposed, (nv, 3k)."""
        lay = self.lay
        self.C[:, lay.qdd] = mass_matrix[6:]
        np.negative(contact_jacobian_t[6:], out=self.C[:, lay.f])
        np.subtract(-torque_max, bias[6:], out=self.l)
        np.subtract(torque_max, bias[6:], out=self.u)


class FlywheelRange(Inequality):
    """The flywheel moment of the body without its swinging leg (``F qdd + f``) within the
    upper body's angle and rate range (2 rows)."""

    def __init__(self, lay: QpLayout):
        super().__init__("flywheel_range", 2)
        self.lay = lay

    def update(self, rows: np.ndarray, drift: np.ndarray, lower_nm: np.ndarray,
               upper_nm: np.ndarray) -> None:
        self.C[:, self.lay.qdd] = rows
        self.l[:] = lower_nm - drift
        self.u[:] = upper_nm - drift


# -- bounds -------------------------------------------------------------------------------

class UnilateralContacts(Bound):
    """``f_z >= f_min`` at each corner in contact, no force at a corner in the air."""

    def __init__(self, lay: QpLayout):
        super().__init__("unilateral", lay.f)
        self._bounds: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}

    def update(self, f_min_n: float, corner_in_contact: np.ndarray) -> None:
        """The bounds of :func:`blocks.normal_force_bounds` (computed once per force floor
        and pattern of corners in contact), written in place."""
        key = (f_min_n, corner_in_contact.tobytes())
        bounds = self._bounds.get(key)
        if bounds is None:
            bounds = self._bounds[key] = blocks.normal_force_bounds(
                f_min_n, self.n_rows // 3, corner_in_contact)
        np.copyto(self.lb, bounds[0])
        np.copyto(self.ub, bounds[1])


# -- tasks --------------------------------------------------------------------------------

class SelectionTask(Task):
    """``x[g_1] + x[g_2] + ... = target`` over groups of variables of one size: rows that
    only pick variables, so only the target changes per tick. The split ``m_cmpl + m_pend +
    m_wheel = M_stab`` (Eq. 1-2 and 11), the pendulum reference, the posture (a weight per
    joint) and the regularization (target zero) are such tasks."""

    constant = True

    def __init__(self, name: str, groups: tuple[slice, ...], weight: float | np.ndarray):
        super().__init__(name, groups[0].stop - groups[0].start, weight)
        self.groups = groups

    def setup(self) -> None:
        for group in self.groups:
            self.Q[:, group] = np.eye(self.n_rows)

    def update(self, target: np.ndarray) -> None:
        self.r[:] = target


class AccelerationTask(Task):
    """``J qdd = a_des - Jdot v``: a task on the joint accelerations (the flywheel reference,
    the CoM height, the yaw momentum, the upper body, the feet)."""

    def __init__(self, name: str, lay: QpLayout, n_rows: int, weight: float):
        super().__init__(name, n_rows, weight)
        self.lay = lay

    def update(self, jacobian: np.ndarray, drift: np.ndarray, target: np.ndarray) -> None:
        self.Q[:, : self.lay.nv] = jacobian
        np.subtract(target, drift, out=self.r)


def _regularization_weights(lay: QpLayout, w: QpWeights) -> np.ndarray:
    """Small weights on every variable: forces (horizontal ones 10x more, which defines the
    internal force squeezing the feet the same for every solver), accelerations, and the
    moments fixed by equalities (keeps the Hessian positive definite for quadprog); none on
    the pendulum part, which its reference task weighs."""
    weights = np.full(lay.n, w.acceleration)
    weights[lay.f] = np.tile([w.tangential_force, w.tangential_force, w.force],
                             lay.n_forces // 3)
    weights[lay.m_pend] = 0.0
    return weights


# -- the QP -------------------------------------------------------------------------------

class WholeBodyQp:
    """The tasks and constraints above, bound to one set of preallocated QP arrays.

    Blocks that do not change between ticks (friction pyramids on flat ground, the constant
    tasks' Hessian) are written once; the rest is written in place by the objects' ``update``
    methods. :meth:`problem` returns a :class:`QpProblem` that views these arrays: copy it to
    keep it past the next tick.

    Args:
        nv: velocity dimension; corner_rows: each foot's corners (slices into the stacked
            corners); mu: friction; weights: cost weights;
        hard_contacts: stance-foot accelerations as equalities rather than a heavy task.
        leg_joints: (nv - 6,) bool, joints between the base and the feet whose posture
            weight is ``weights.posture_legs`` (small: the feet and the base already decide
            them). Default: none.

    Attributes:
        equalities, inequalities, bounds, tasks: the objects by name (``qp.tasks["feet"]``).
    """

    def __init__(self, nv: int, corner_rows: list[slice], mu: float, weights: QpWeights,
                 hard_contacts: bool = False, leg_joints: np.ndarray | None = None):
        n_corners = corner_rows[-1].stop
        self.layout = lay = QpLayout(nv=nv, n_forces=3 * n_corners)
        self.weights, self.hard_contacts = weights, hard_contacts
        n, nj, n_feet = lay.n, nv - 6, len(corner_rows)
        legs = np.zeros(nj, bool) if leg_joints is None else np.asarray(leg_joints, bool)
        self.posture_weights = np.where(legs, weights.posture_legs, weights.posture)
        equalities = [FloatingBaseDynamics(lay)]
        if hard_contacts:
            equalities.append(StanceFeet(lay, n_feet))
        equalities += [GroundMomentDefinition(lay), FlywheelDefinition(lay)]
        inequalities = [FrictionPyramids(lay, n_corners, mu), YawMoments(lay, corner_rows),
                        TorqueLimits(lay), FlywheelRange(lay)]
        bounds = [Bound("joint", slice(6, nv)), UnilateralContacts(lay),
                  Bound("pendulum", lay.m_pend), Bound("ground_moment_limit", lay.m_cmpl)]
        tasks = [AccelerationTask("flywheel_ref", lay, 2, weights.wheel_ref),
                 AccelerationTask("com_height", lay, 1, weights.com_height),
                 AccelerationTask("yaw_momentum", lay, 1, weights.yaw_momentum),
                 AccelerationTask("upper_body", lay, 3, weights.upper_body)]
        if not hard_contacts:
            tasks.append(AccelerationTask("feet", lay, 6 * n_feet, weights.contact))
        tasks += [SelectionTask("split", (lay.m_cmpl, lay.m_pend, lay.m_wheel), weights.split),
                  SelectionTask("pendulum_ref", (lay.m_pend,), weights.pend_ref),
                  SelectionTask("posture", (slice(6, nv),), self.posture_weights),
                  SelectionTask("regularization", (slice(0, n),),
                                _regularization_weights(lay, weights))]
        # tasks whose matrix changes every tick first: only their rows enter H per tick
        tasks = [t for t in tasks if not t.constant] + [t for t in tasks if t.constant]

        self.A, self.b = self._stack(equalities, n, ("A", "b"))
        self.C, self.l, self.u = self._stack(inequalities, n, ("C", "l", "u"))
        self.Q, self.r = self._stack(tasks, n, ("Q", "r"))
        self.task_weights = np.concatenate([t.weight for t in tasks])
        for task in tasks:  # a task's weight is a view: set_weight reaches the assembly
            task.weight = self.task_weights[task.rows]
        self.lb, self.ub = np.full(n, -np.inf), np.full(n, np.inf)
        for bound in bounds:
            bound.bind(bound.cols, lb=self.lb[bound.cols], ub=self.ub[bound.cols])
        self.equalities = {c.name: c for c in equalities}
        self.inequalities = {c.name: c for c in inequalities}
        self.bounds = {c.name: c for c in bounds}
        self.tasks = {t.name: t for t in tasks}
        # one reduceat per kind over the objects' rows (objects without rows are never active)
        inequalities = [c for c in inequalities if c.n_rows]
        bounds = [b for b in bounds if b.n_rows]
        self._in_starts = np.array([c.rows.start for c in inequalities], int)
        order = [np.arange(b.cols.start, b.cols.stop) for b in bounds]
        self._box_order = np.concatenate(order)
        self._box_starts = np.cumsum([0] + [o.size for o in order[:-1]])
        self._active_names = [c.name for c in inequalities] + [b.name for b in bounds]
        self._never_active = dict.fromkeys(
            (set(self.inequalities) | set(self.bounds)) - set(self._active_names), False)
        self._n_varying = nv_rows = sum(t.n_rows for t in tasks if not t.constant)
        constant, w_constant = self.Q[nv_rows:], self.task_weights[nv_rows:]
        self._h_constant = (constant * w_constant[:, None]).T @ constant
        self._w_varying = self.task_weights[:nv_rows, None]
        self._weighted = np.zeros((nv_rows, n))
        self._wr = np.zeros(self.r.size)
        self.H, self.g = np.zeros((n, n)), np.zeros(n)

    @staticmethod
    def _stack(objects, n: int, names: tuple[str, ...]):
        rows = sum(o.n_rows for o in objects)
        matrix = np.zeros((rows, n))
        vectors = [np.zeros(rows) for _ in names[1:]]
        start = 0
        for o in objects:
            sl = slice(start, start + o.n_rows)
            o.bind(sl, **{names[0]: matrix[sl]}, **{k: v[sl] for k, v in zip(names[1:], vectors)})
            start += o.n_rows
        return (matrix, *vectors)

    def set_friction(self, mu: float) -> None:
        """Change the friction coefficient of the pyramids."""
        self.inequalities["friction"].set_mu(mu)

    def problem(self) -> QpProblem:
        """The QP from the numbers the objects hold now: ``H = Q^T W Q``, ``g = -Q^T W r``
        (W the tasks' weights)."""
        varying = self.Q[: self._n_varying]
        np.multiply(varying, self._w_varying, out=self._weighted)
        np.matmul(self._weighted.T, varying, out=self.H)
        self.H += self._h_constant
        np.multiply(self.task_weights, self.r, out=self._wr)
        np.matmul(self.Q.T, self._wr, out=self.g)
        np.negative(self.g, out=self.g)
        return QpProblem(H=self.H, g=self.g, A=self.A, b=self.b, C=self.C, l=self.l, u=self.u,
                         lb=self.lb, ub=self.ub)

    @property
    def limit_names(self) -> list[str]:
        """The names of the inequalities and bounds, the keys of :meth:`active_limits`."""
        return [*self.inequalities, *self.bounds]

    def active_limits(self, x: np.ndarray, tol: float = ACTIVE_TOLERANCE) -> dict[str, bool]:
        """Which inequalities and bounds are at a limit at the solution ``x``, by name (the
        equality-like bounds of a foot in the air excluded): the smallest slack of each
        object's rows, in one pass (the same test as each object's ``active``)."""
        cx = self.C @ x
        slack_in = np.minimum(cx - self.l, self.u - cx)
        slack_box = np.minimum(x - self.lb, self.ub - x)
        slack_box[self.lb == self.ub] = np.inf
        smallest = np.concatenate((np.minimum.reduceat(slack_in, self._in_starts),
                                   np.minimum.reduceat(slack_box[self._box_order],
                                                       self._box_starts)))
        return {**self._never_active, **dict(zip(self._active_names, (smallest <= tol).tolist()))}


def recover_torques(mass_matrix: np.ndarray, bias: np.ndarray, contact_jacobian: np.ndarray,
                    lay: QpLayout, x: np.ndarray) -> np.ndarray:
    """Joint torques (Nm) of a QP solution: ``tau = M_j qdd + h_j - J_j^T f``."""
    return mass_matrix[6:] @ x[lay.qdd] + bias[6:] - contact_jacobian[:, 6:].T @ x[lay.f]
