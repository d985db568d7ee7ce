# SPDX-License-Identifier: Apache-2.0
"""The per-tick whole-body QP that realizes the paper's moment split: tasks and constraints by
name, the contact as one wrench per foot, the equalities eliminated before the solve.

Variables ``x = [qdd (nv); w (6 per foot: force, moment at the sole centre, world axes);
m_cmpl (2); m_pend (2); m_wheel (2)]``. Joint torques are recovered after the solve,
``tau = M_j qdd + h_j - J_j^T w``.

Equalities (eliminated: :mod:`wbc.control.qp.reduced`)
    the floating base's dynamics; ``m_cmpl = R w - delta``, the wrenches' moment about the
    desired ZMP less the ground-reaction feedback correction of Sec. V; ``m_wheel`` the
    centroidal angular momentum rate (Sec. VI-C).
Constraints (:attr:`WholeBodyQp.constraints`)
    ``contact``: each supporting sole's contact wrench cone (Caron et al. 2015: friction, the
    centre of pressure within the sole, the yaw moment; :mod:`wbc.control.qp.contact`), its
    yaw moment within ``gamma f_z`` and its normal force at least ``f_min`` per corner; a
    swinging foot has no wrench. ``torque`` (recovered torques within limits),
    ``flywheel_range`` (the flywheel moment of the body without its swinging leg within the
    upper body's angle and rate range), ``joint`` (position and speed limits as acceleration
    bounds), ``pendulum`` (the pendulum part within friction), ``ground_moment_limit`` (the
    paper's reduced moment limit of Fig. 14, when set).
Tasks (:attr:`WholeBodyQp.tasks`, weights in :class:`QpWeights`)
    acceleration tasks ``J qdd = a - Jdot v``: ``flywheel_ref`` (on the flywheel moment
    without the swinging leg: what a swinging leg adds to ``m_wheel`` is left to the ground),
    ``com_height``, ``yaw_momentum``, ``upper_body``, ``feet`` (a supporting foot's rows weigh
    ``QpWeights.contact``, far above every other: the feet give way last instead of the QP
    failing when a hard push asks for a wrench outside the cones; a swinging foot's
    ``swing``); ``split`` ``m_cmpl + m_pend + m_wheel = M_stab`` (Eq. 1-2, 5, 11),
    ``pendulum_ref``, ``posture``; and a constant regularization (the wrenches' that of the
    least corner forces realizing them, so the two feet share a load as four corners each
    would).

The controller writes each object's numbers with its ``update`` method, the tick's rigid-body
quantities with :meth:`WholeBodyQp.set_state`, and calls :meth:`WholeBodyQp.problem` (the
reduced QP the solvers see) and :meth:`WholeBodyQp.expand`. :meth:`WholeBodyQp.full_problem`
builds the same QP before the elimination, in numpy: the reference the tests compare with.
A general acceleration task comes from a term of :mod:`wbc.control.terms` (``general_tasks``):
the controller writes its rows every tick.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from wbc.control.qp.contact import sole_contact_rows
from wbc.control.qp.reduced import (N_REFS, REF_CMPL_HI, REF_CMPL_LO, REF_CMPL_ON, REF_DELTA,
                                    REF_FLY_HI, REF_FLY_LO, REF_PEND_HI, REF_PEND_LO,
                                    REF_PEND_REF, REF_STAB, REF_W_ACC, REF_W_PEND, REF_W_SPLIT,
                                    REF_ZMP, WRENCH, expand_solution, reduce_qp, reduced_size)
from wbc.control.qp.solvers import QpProblem

__all__ = ["AccelerationTask", "QpSolution", "QpWeights", "WholeBodyQp", "corner_regularization"]

ACTIVE_TOLERANCE = 1e-4
"""A constraint is active when it is within this of its limit (its own units)."""
_LIMIT_NAMES = ("contact", "torque", "flywheel_range", "ground_moment_limit", "joint", "pendulum")

def _pair(start: int) -> slice:
    return slice(start, start + 2)


# the split's numbers in the kernels' ``refs``, as slices of their x and y (reduced.REF_*)
_ZMP, _DELTA, _STAB, _PEND_REF = (_pair(r) for r in (REF_ZMP, REF_DELTA, REF_STAB, REF_PEND_REF))
_W_SPLIT, _W_PEND, _W_ACC = REF_W_SPLIT, REF_W_PEND, REF_W_ACC
_FLY_LO, _FLY_HI, _PEND_LO, _PEND_HI = (_pair(r) for r in (REF_FLY_LO, REF_FLY_HI,
                                                          REF_PEND_LO, REF_PEND_HI))
_CMPL_ON, _CMPL_LO, _CMPL_HI = REF_CMPL_ON, _pair(REF_CMPL_LO), _pair(REF_CMPL_HI)
_N_REFS = N_REFS


@dataclass(frozen=True)
class QpWeights:
    """Cost weights; units make each term comparable (moments in Nm, accelerations in SI).

    ``contact`` weighs a supporting foot's rows of the task ``feet``, ``swing`` a swinging
    foot's, ten times less, as much as the moment split: a swing the legs cannot follow (a
    rear foot sent 0.6 m forward in 0.25 s by a second recovery step) lags behind its
    trajectory instead of the QP lifting the stance foot off the ground to follow it.
    ``force`` and ``tangential_force`` weigh each sole corner's normal and tangential force of
    the least corner forces that realize a wrench (:func:`corner_regularization`).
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


def corner_regularization(corners_m: np.ndarray, normal_weight: float,
                          tangential_weight: float) -> np.ndarray:
    """(6, 6) ``B`` with ``w' B w = min sum_i f_i' W f_i`` over the corner forces ``f_i``
    (weights ``W`` per corner: tangential, tangential, normal) whose wrench at the origin is
    ``w``: ``B = (A W^-1 A')^-1``, ``A`` the corners' forces-to-wrench map (sole frame)."""
    corners = np.asarray(corners_m, float).reshape(-1, 3)
    A = np.zeros((6, 3 * len(corners)))
    for i, c in enumerate(corners):
        A[:3, 3 * i:3 * i + 3] = np.eye(3)
        A[3:, 3 * i:3 * i + 3] = [[0, -c[2], c[1]], [c[2], 0, -c[0]], [-c[1], c[0], 0]]
    w_inv = np.tile([1.0 / tangential_weight, 1.0 / tangential_weight, 1.0 / normal_weight],
                    len(corners))
    return np.linalg.inv((A * w_inv) @ A.T)


class AccelerationTask:
    """Cost rows ``1/2 w |J qdd - (a - Jdot v)|^2`` on the joint accelerations (the feet, the
    upper body, the CoM height, the yaw momentum, the flywheel reference): ``J`` and the
    target are views into the QP's stacked rows, written in place by :meth:`update`."""

    def __init__(self, name: str, n_rows: int, weight: float | np.ndarray):
        self.name, self.n_rows = name, n_rows
        self._weight = np.broadcast_to(np.asarray(weight, float), (n_rows,)).copy()
        self.J: np.ndarray | None = None
        self.target: np.ndarray | None = None
        self.weight: np.ndarray | None = None
        self.rows: slice | None = None

    def bind(self, rows: slice, J: np.ndarray, target: np.ndarray, weight: np.ndarray) -> None:
        self.rows, self.J, self.target, self.weight = rows, J, target, weight
        weight[:] = self._weight

    def update(self, jacobian: np.ndarray, drift: np.ndarray, acceleration: np.ndarray) -> None:
        """``J qdd = acceleration - drift``: ``jacobian`` (rows, nv), ``drift`` the rows'
        acceleration at ``qdd = 0`` (``Jdot v``)."""
        self.J[:] = jacobian
        np.subtract(acceleration, drift, out=self.target)

    def set_weight(self, weight: float | np.ndarray) -> None:
        """Weigh the rows by ``weight`` (one number or one per row) from the next assembly."""
        self.weight[:] = weight


class _Target:
    """A task on variables that are not joint accelerations (the split, the pendulum's
    reference) or on the joints one by one (the posture): only its target changes."""

    def __init__(self, name: str, target: np.ndarray, weight: np.ndarray | None = None):
        self.name, self.target = name, target
        self.weight = weight  # a view the assembly reads (the posture's), else None

    def update(self, target: np.ndarray) -> None:
        self.target[:] = target


class _Limits:
    """A pair of limits the controller writes per tick (``update(lower, upper)``)."""

    def __init__(self, name: str, lower: np.ndarray, upper: np.ndarray):
        self.name, self.lower, self.upper = name, lower, upper

    def update(self, lower, upper) -> None:
        self.lower[:], self.upper[:] = lower, upper


class _TorqueLimits:
    """The recovered torques within ``+-torque_max`` (Nm, per joint)."""

    name = "torque"

    def __init__(self, torque_max: np.ndarray):
        self.torque_max = torque_max

    def update(self, torque_max: np.ndarray) -> None:
        self.torque_max[:] = torque_max


class _FlywheelRange(_Limits):
    def __init__(self, rows: np.ndarray, drift: np.ndarray, lower, upper):
        super().__init__("flywheel_range", lower, upper)
        self.F, self.drift = rows, drift

    def update(self, rows, drift, lower, upper) -> None:
        """``lower <= rows qdd + drift <= upper``: the flywheel moment of the body without
        its swinging leg (Nm)."""
        self.F[:], self.drift[:] = rows, drift
        super().update(lower, upper)


class _MomentLimit(_Limits):
    """The paper's reduced moment limit on ``m_cmpl`` (Fig. 14): off until updated."""

    def __init__(self, refs: np.ndarray):
        super().__init__("ground_moment_limit", refs[_CMPL_LO], refs[_CMPL_HI])
        self._refs = refs

    def update(self, lower, upper) -> None:
        super().update(lower, upper)
        self._refs[_CMPL_ON] = 1.0


@dataclass
class QpSolution:
    """A solution mapped back to the full variables: ``qdd`` (nv), ``wrench`` (nf, 6: force,
    moment at the sole centre, world axes; zero for a foot in the air), the split's
    ``m_cmpl``, ``m_pend``, ``m_wheel`` (Nm) and the joint torques ``tau`` (nj, Nm)."""

    qdd: np.ndarray
    wrench: np.ndarray
    split: np.ndarray = field(repr=False)
    tau: np.ndarray

    @property
    def m_cmpl(self) -> np.ndarray:
        return self.split[0:2]

    @property
    def m_pend(self) -> np.ndarray:
        return self.split[2:4]

    @property
    def m_wheel(self) -> np.ndarray:
        return self.split[4:6]


class _Pattern:
    """The reduced QP's arrays for one pattern of supporting feet (their sizes differ)."""

    def __init__(self, nv: int, contact: np.ndarray, n_cone_rows: int):
        n = reduced_size(nv, contact)
        m = int(contact.sum()) * n_cone_rows + (nv - 6) + 2 + 2
        self.H, self.g = np.zeros((n, n)), np.zeros(n)
        self.C, self.l, self.u = np.zeros((m, n)), np.zeros(m), np.zeros(m)
        self.lb, self.ub = np.zeros(n), np.zeros(n)
        self.K, self.k0 = np.zeros((6, n)), np.zeros(6)
        self.n_cone = int(contact.sum()) * n_cone_rows
        self.problem: QpProblem | None = None


class WholeBodyQp:
    """The QP's tasks and constraints (see the module docstring), bound to preallocated
    arrays.

    Args:
        nv: velocity dimension.
        sole_corners_m: per foot, (k, 3) its sole's corners in its sole frame (m).
        mu: friction coefficient; f_min_n: the least normal force per sole corner (N);
        gamma_m: yaw moment per unit normal force (m).
        weights: cost weights.
        leg_joints: (nv - 6,) bool, joints between the base and the feet whose posture weight
            is ``weights.posture_legs`` (the feet and the base already decide them).
        general_tasks: ``(name, rows, weight)`` of the acceleration tasks beside the feet, the
            upper body and the flywheel's reference (:func:`wbc.control.terms.default_terms`;
            default: the CoM height and the yaw momentum).

    Attributes:
        tasks, constraints: the objects by name (``qp.tasks["feet"].update(...)``).
    """

    def __init__(self, nv: int, sole_corners_m: list[np.ndarray], mu: float, weights: QpWeights,
                 f_min_n: float = 3.0, gamma_m: float = 0.02,
                 leg_joints: np.ndarray | None = None,
                 general_tasks: list[tuple[str, int, float]] | None = None):
        self.nv, self.n_feet = nv, len(sole_corners_m)
        nj = nv - 6
        self.sole_corners_m = [np.asarray(c, float) for c in sole_corners_m]
        self.f_min_n, self.gamma_m = f_min_n, gamma_m
        self.wrench_reg = np.array([corner_regularization(c, weights.force,
                                                          weights.tangential_force)
                                    for c in self.sole_corners_m])
        self.set_friction(mu)
        nf = self.n_feet
        if general_tasks is None:  # wbc.control.terms.default_terms's, without a table
            general_tasks = [("com_height", 1, weights.com_height),
                             ("yaw_momentum", 1, weights.yaw_momentum)]
        accel = [AccelerationTask("flywheel_ref", 2, weights.wheel_ref),
                 *(AccelerationTask(*task) for task in general_tasks),
                 AccelerationTask("upper_body", 3, weights.upper_body),
                 AccelerationTask("feet", WRENCH * nf, weights.contact)]
        n_accel = sum(t.n_rows for t in accel)
        self.Ja, self.ra, self.wa = np.zeros((n_accel, nv)), np.zeros(n_accel), np.zeros(n_accel)
        start = 0
        for task in accel:
            rows = slice(start, start + task.n_rows)
            task.bind(rows, self.Ja[rows], self.ra[rows], self.wa[rows])
            start = rows.stop
        self.refs = np.zeros(_N_REFS)
        self.refs[_W_SPLIT], self.refs[_W_PEND] = weights.split, weights.pend_ref
        self.refs[_W_ACC] = weights.acceleration
        self.refs[_FLY_LO], self.refs[_FLY_HI] = -np.inf, np.inf
        self.refs[_PEND_LO], self.refs[_PEND_HI] = -np.inf, np.inf
        legs = np.zeros(nj, bool) if leg_joints is None else np.asarray(leg_joints, bool)
        self.posture_weights = np.where(legs, weights.posture_legs, weights.posture)
        self.posture_target = np.zeros(nj)
        self.tasks = {t.name: t for t in accel}
        # the split's and the pendulum reference's weights are refs[_W_SPLIT], refs[_W_PEND]
        self.tasks["split"] = _Target("split", self.refs[_STAB])
        self.tasks["pendulum_ref"] = _Target("pendulum_ref", self.refs[_PEND_REF])
        self.tasks["posture"] = _Target("posture", self.posture_target, self.posture_weights)
        self.WA, self.Wd = np.zeros((2, nv)), np.zeros(2)
        self.F, self.Fd = np.zeros((2, nv)), np.zeros(2)
        self.qdd_lo, self.qdd_hi = np.full(nj, -np.inf), np.full(nj, np.inf)
        self.tau_max = np.full(nj, np.inf)
        self.constraints = {
            "joint": _Limits("joint", self.qdd_lo, self.qdd_hi),
            "torque": _TorqueLimits(self.tau_max),
            "flywheel_range": _FlywheelRange(self.F, self.Fd, self.refs[_FLY_LO],
                                             self.refs[_FLY_HI]),
            "pendulum": _Limits("pendulum", self.refs[_PEND_LO], self.refs[_PEND_HI]),
            "ground_moment_limit": _MomentLimit(self.refs),
        }
        # the tick's rigid-body quantities (set_state)
        self.M, self.h = np.zeros((nv, nv)), np.zeros(nv)
        self.Jc = np.zeros((WRENCH * nf, nv))
        self.contact = np.ones(nf, bool)
        self.sole_rot = np.tile(np.eye(3), (nf, 1, 1))
        self.sole_pos = np.zeros((nf, 3))
        self._patterns: dict[bytes, _Pattern] = {}
        self._pattern: _Pattern | None = None
        self._qdd, self._wrench = np.zeros(nv), np.zeros((nf, WRENCH))
        self._split, self._tau = np.zeros(6), np.zeros(nj)
        self._active = np.zeros(len(_LIMIT_NAMES))

    # -- per-tick inputs ---------------------------------------------------------------------

    def set_friction(self, mu: float) -> None:
        """The contact rows for friction coefficient ``mu`` (computed once per value)."""
        if mu <= 0:
            raise ValueError(f"friction coefficient must be > 0, got {mu!r}")
        rows = [sole_contact_rows(c, mu, self.f_min_n * len(c), self.gamma_m)
                for c in self.sole_corners_m]
        n_rows = max(r.shape[0] for r, _ in rows)
        self.cone_rows = np.zeros((self.n_feet, n_rows, WRENCH))
        self.cone_upper = np.full((self.n_feet, n_rows), np.inf)  # padding: no constraint
        for k, (r, up) in enumerate(rows):
            self.cone_rows[k, :len(r)], self.cone_upper[k, :len(up)] = r, up
        self.mu = mu
        self._patterns = {}

    def set_state(self, mass_matrix: np.ndarray, bias: np.ndarray, sole_jacobian: np.ndarray,
                  contact: np.ndarray, sole_rotation: np.ndarray, sole_position: np.ndarray,
                  zmp_des: np.ndarray, cmpl_feedback: np.ndarray) -> None:
        """The tick's rigid-body quantities: ``M``, ``h`` (with joint damping), the soles'
        Jacobians (6 nf, nv), which feet support, the soles' orientations (nf, 3, 3) and
        centres (nf, 3), the desired ZMP and the Sec. V correction ``delta``."""
        self.M[:], self.h[:], self.Jc[:] = mass_matrix, bias, sole_jacobian
        self.contact[:], self.sole_rot[:], self.sole_pos[:] = contact, sole_rotation, sole_position
        self.refs[_ZMP], self.refs[_DELTA] = zmp_des[:2], cmpl_feedback

    def set_flywheel(self, rows: np.ndarray, drift: np.ndarray) -> None:
        """``m_wheel = rows qdd + drift`` (2, nv), (2,): the centroidal angular momentum rate
        in the ZMP convention (Sec. VI-C)."""
        self.WA[:], self.Wd[:] = rows, drift

    # -- the reduced QP ----------------------------------------------------------------------

    def problem(self) -> QpProblem:
        """The reduced QP of this tick (:func:`wbc.control.qp.reduced.reduce_qp`): views of
        arrays kept per contact pattern, rewritten by the next call."""
        key = self.contact.tobytes()
        pattern = self._patterns.get(key)
        if pattern is None:
            pattern = self._patterns[key] = _Pattern(self.nv, self.contact,
                                                     self.cone_rows.shape[1])
        self._pattern = p = pattern
        m = reduce_qp(self.M, self.h, self.Jc, self.contact, self.sole_rot, self.sole_pos,
                      self.cone_rows, self.cone_upper, self.wrench_reg, self.refs, self.Ja,
                      self.ra, self.wa, self.WA, self.Wd, self.F, self.Fd, self.posture_target,
                      self.posture_weights, self.qdd_lo, self.qdd_hi, self.tau_max, p.H, p.g,
                      p.C, p.l, p.u, p.lb, p.ub, p.K, p.k0)
        if p.problem is None or m != p.problem.C.shape[0]:
            p.problem = QpProblem(H=p.H, g=p.g, A=np.zeros((0, p.H.shape[0])), b=np.zeros(0),
                                  C=p.C[:m], l=p.l[:m], u=p.u[:m], lb=p.lb, ub=p.ub)
        return p.problem

    def expand(self, y: np.ndarray) -> QpSolution:
        """The last :meth:`problem`'s solution ``y`` in the full variables, with the torques
        (arrays rewritten by the next call: copy to keep)."""
        p = self._pattern
        problem = p.problem
        expand_solution(y, self.M, self.h, self.Jc, self.contact, self.sole_pos, self.refs,
                        self.WA, self.Wd, p.K, p.k0, problem.C, problem.l, problem.u,
                        problem.lb, problem.ub, p.n_cone, ACTIVE_TOLERANCE, self._qdd,
                        self._wrench, self._split, self._tau, self._active)
        return QpSolution(self._qdd, self._wrench, self._split, self._tau)

    @property
    def limit_names(self) -> list[str]:
        """The names :meth:`active_limits` reports."""
        return list(_LIMIT_NAMES)

    def active_limits(self, y: np.ndarray | None = None) -> dict[str, bool]:
        """Which constraints are within :data:`ACTIVE_TOLERANCE` of a limit at the solution
        :meth:`expand` last mapped (or at ``y``, mapped now), by name."""
        if y is not None:
            self.expand(y)
        return dict(zip(_LIMIT_NAMES, (self._active > 0.0).tolist()))

    # -- the same QP before the elimination (reference) --------------------------------------

    def full_problem(self) -> tuple[QpProblem, dict[str, slice]]:
        """The QP over ``x = [qdd; w (all feet); m_cmpl; m_pend; m_wheel]`` with its
        equalities, built in numpy from the same numbers as :meth:`problem` (a swinging foot's
        wrench fixed at zero by its bounds); and where each group sits in ``x``."""
        nv, nf = self.nv, self.n_feet
        n = nv + WRENCH * nf + 6
        lay = {"qdd": slice(0, nv), "w": slice(nv, nv + WRENCH * nf),
               "m_cmpl": slice(n - 6, n - 4), "m_pend": slice(n - 4, n - 2),
               "m_wheel": slice(n - 2, n)}
        H, g = self._full_cost(n, lay)
        A, b = self._full_equalities(n, lay)
        C, lows, ups = self._full_inequalities(n, lay)
        refs = self.refs
        lb, ub = np.full(n, -np.inf), np.full(n, np.inf)
        lb[6:nv], ub[6:nv] = self.qdd_lo, self.qdd_hi
        for k in range(nf):
            if not self.contact[k]:
                lb[nv + WRENCH * k: nv + WRENCH * (k + 1)] = 0.0
                ub[nv + WRENCH * k: nv + WRENCH * (k + 1)] = 0.0
        lb[lay["m_pend"]], ub[lay["m_pend"]] = refs[_PEND_LO], refs[_PEND_HI]
        return QpProblem(H=H, g=g, A=A, b=b, C=C, l=lows, u=ups, lb=lb, ub=ub), lay

    def _full_cost(self, n: int, lay: dict[str, slice]) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`full_problem`'s ``H`` and ``g``: every task's row, target and weight."""
        nv, nj, refs = self.nv, self.nv - 6, self.refs
        rows, targets, weights = [], [], []

        def cost(row, target, weight):
            rows.append(row)
            targets.append(target)
            weights.append(weight)

        for i in range(self.Ja.shape[0]):
            row = np.zeros(n)
            row[lay["qdd"]] = self.Ja[i]
            cost(row, self.ra[i], self.wa[i])
        for i in range(2):
            row = np.zeros(n)
            for group in ("m_cmpl", "m_pend", "m_wheel"):
                row[lay[group].start + i] = 1.0
            cost(row, refs[_STAB][i], refs[_W_SPLIT])
            row = np.zeros(n)
            row[lay["m_pend"].start + i] = 1.0
            cost(row, refs[_PEND_REF][i], refs[_W_PEND])
        for j in range(nj):
            row = np.zeros(n)
            row[6 + j] = 1.0
            cost(row, self.posture_target[j], self.posture_weights[j])
        for j in [*range(nv), *range(n - 6, n - 4), *range(n - 2, n)]:
            row = np.zeros(n)
            row[j] = 1.0
            cost(row, 0.0, refs[_W_ACC])
        Q, r, W = np.array(rows), np.array(targets), np.array(weights)
        H = (Q * W[:, None]).T @ Q
        g = -(Q.T @ (W * r))
        for k in range(self.n_feet):  # the wrenches' regularization, world axes
            R6 = np.kron(np.eye(2), self.sole_rot[k])
            cols = slice(nv + WRENCH * k, nv + WRENCH * (k + 1))
            H[cols, cols] += R6 @ self.wrench_reg[k] @ R6.T
        return H, g

    def _full_equalities(self, n: int, lay: dict[str, slice]) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`full_problem`'s equalities: the base's dynamics, ``m_cmpl``'s and
        ``m_wheel``'s definitions."""
        nv, refs = self.nv, self.refs
        A = np.zeros((10, n))
        b = np.zeros(10)
        A[:6, lay["qdd"]] = self.M[:6]
        A[:6, lay["w"]] = -self.Jc[:, :6].T
        b[:6] = -self.h[:6]
        zx, zy = refs[_ZMP]
        for k in range(self.n_feet):
            px, py, pz = self.sole_pos[k]
            c = nv + WRENCH * k
            A[6, [c, c + 2, c + 4]] = [-pz, px - zx, -1.0]
            A[7, [c + 1, c + 2, c + 3]] = [-pz, py - zy, 1.0]
        A[6:8, lay["m_cmpl"]] = -np.eye(2)
        b[6:8] = refs[_DELTA]
        A[8:10, lay["qdd"]] = self.WA
        A[8:10, lay["m_wheel"]] = -np.eye(2)
        b[8:10] = -self.Wd
        return A, b

    def _full_inequalities(self, n: int, lay: dict[str, slice]
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`full_problem`'s ``C, l, u``: the contact rows, the torques, the flywheel
        range, the moment limit."""
        nv, nj, refs = self.nv, self.nv - 6, self.refs
        C_rows, lows, ups = [], [], []
        for k in range(self.n_feet):
            if not self.contact[k]:
                continue
            R6 = np.kron(np.eye(2), self.sole_rot[k])
            for a, upper in zip(self.cone_rows[k], self.cone_upper[k]):
                row = np.zeros(n)
                row[nv + WRENCH * k: nv + WRENCH * (k + 1)] = R6 @ a
                C_rows.append(row)
                lows.append(-np.inf)
                ups.append(upper)
        torque = np.zeros((nj, n))
        torque[:, lay["qdd"]] = self.M[6:]
        torque[:, lay["w"]] = -self.Jc[:, 6:].T
        C_rows += list(torque)
        lows += list(-self.tau_max - self.h[6:])
        ups += list(self.tau_max - self.h[6:])
        fly = np.zeros((2, n))
        fly[:, lay["qdd"]] = self.F
        C_rows += list(fly)
        lows += list(refs[_FLY_LO] - self.Fd)
        ups += list(refs[_FLY_HI] - self.Fd)
        if refs[_CMPL_ON] > 0:
            limit = np.zeros((2, n))
            limit[:, lay["m_cmpl"]] = np.eye(2)
            C_rows += list(limit)
            lows += list(refs[_CMPL_LO])
            ups += list(refs[_CMPL_HI])
        return np.array(C_rows), np.array(lows), np.array(ups)
