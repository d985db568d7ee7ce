# SPDX-License-Identifier: Apache-2.0
"""QP solvers behind one interface, chosen by name.

``proxqp`` (the default) keeps one ProxSuite dense workspace alive across ticks (one per
problem size) and warm-starts it from the previous solution. ``daqp`` calls DAQP's own
``daqp.solve`` (through qpsolvers it costs about five times as much). Every other name is a
qpsolvers backend, called one-shot, so a user can compare solvers on the same problems by
installing them.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np

from wbc.control.qp.proxsuite_build import PORTABLE_BUILD, loaded_build
from wbc.control.small_math import clamp
from wbc.errors import SolverNotAvailableError

__all__ = [
    "DEFAULT_SOLVER",
    "SOLVER_ALIASES",
    "DaqpSolver",
    "ProxQpSolver",
    "QpProblem",
    "QpResult",
    "QpsolversSolver",
    "available_solvers",
    "check_solver_name",
    "make_solver",
]

DEFAULT_SOLVER = "proxqp"
# qpsolvers backends whose defaults are too loose for a whole-body QP (OSQP stops at 1e-3)
_SOLVER_OPTIONS = {
    "osqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "polishing": True, "polish_refine_iter": 50,
             "max_iter": 200000, "scaling": 20, "delta": 1e-10,
             "raise_error": False},
    "qpalm": {"eps_abs": 1e-8, "eps_rel": 1e-8},
    "clarabel": {"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9},
    "piqp": {"eps_abs": 1e-10, "eps_rel": 1e-10},
}
# further tries when the strict options do not terminate: OSQP at 1e-10 can stall on a
# degenerate problem that it solves at a looser tolerance, its polishing then making the
# solution exact; and some contact QPs (a moment far from the corners' reach, corners at zero
# force) stall it at every tolerance with this scaling but not with a fixed step-size update
# interval (its default adapts on wall time), a larger step size or no scaling. A retry
# counts if its polishing succeeded, or, at 1e-8, if its solution meets the constraints to
# _RETRY_TOL
_RETRY_OPTIONS = {"osqp": [{"eps_abs": e, "eps_rel": e} for e in (1e-8, 1e-6, 1e-5, 1e-4)]
                  + [{"eps_abs": 1e-8, "eps_rel": 1e-8, **o} for o in (
                      {"adaptive_rho_interval": 25}, {"rho": 10.0}, {"scaling": 0})]}
_RETRY_TOL = 1e-6
_SPARSE_SOLVERS = {"osqp", "clarabel", "scs", "highs", "qpalm", "ecos", "gurobi", "mosek", "kvxopt"}
_PROXQP_INF = 1e20

log = logging.getLogger(__name__)
_warned_build = False  # said once per process: which ProxSuite build is not reproducible


@dataclass
class QpProblem:
    """``min 1/2 x^T H x + g^T x`` s.t. ``A x = b``, ``l <= C x <= u``, ``lb <= x <= ub``.

    Infinite bounds are ``np.inf``; each solver converts them to what it wants.
    """

    H: np.ndarray
    g: np.ndarray
    A: np.ndarray
    b: np.ndarray
    C: np.ndarray
    l: np.ndarray
    u: np.ndarray
    lb: np.ndarray
    ub: np.ndarray

    @property
    def n(self) -> int:
        return self.H.shape[0]

    def residuals(self, x: np.ndarray) -> dict[str, float]:
        """Largest violation of each constraint group at ``x`` (0 when satisfied)."""
        cx = self.C @ x
        return {
            "eq": float(np.max(np.abs(self.A @ x - self.b), initial=0.0)),
            "in": float(max(np.max(self.l - cx, initial=0.0), np.max(cx - self.u, initial=0.0))),
            "box": float(max(np.max(self.lb - x, initial=0.0), np.max(x - self.ub, initial=0.0))),
        }

    def copy(self) -> QpProblem:
        """An independent copy (the assembler reuses its arrays every tick)."""
        return QpProblem(*(getattr(self, k).copy() for k in
                           ("H", "g", "A", "b", "C", "l", "u", "lb", "ub")))

    def save(self, path) -> None:
        np.savez(path, **{k: getattr(self, k) for k in ("H", "g", "A", "b", "C", "l", "u", "lb", "ub")})

    @classmethod
    def load(cls, path) -> QpProblem:
        with np.load(path) as f:
            return cls(**{k: f[k] for k in ("H", "g", "A", "b", "C", "l", "u", "lb", "ub")})


@dataclass
class QpResult:
    """Solution ``x`` (None on failure), whether it is usable, the solver's status, time (s)."""

    x: np.ndarray | None
    ok: bool
    status: str
    solve_s: float
    info: dict = field(default_factory=dict)


class ProxQpSolver:
    """ProxSuite's dense QP with a persistent, warm-started workspace.

    The workspace is rebuilt only when the problem's dimensions change; one is kept per
    pattern of variables fixed by their bounds (these are substituted out first). A tick
    that runs out of its ``max_iter`` is retried cold with ``retry_max_iter``; one that the
    retry does not finish either is solved exactly by DAQP where it is installed
    (``fallback``; the result's ``info["fallback"]`` says so).
    """

    name = "proxqp"

    def __init__(self, eps_abs: float = 1e-8, max_iter: int = 50, retry_max_iter: int = 1000,
                 rho: float = 1e-8, retry_rho: float = 1e-6, fallback: bool = True):
        from proxsuite import proxqp

        global _warned_build
        if (build := loaded_build()) != PORTABLE_BUILD and not _warned_build:
            _warned_build = True
            log.warning("ProxSuite's %s build is loaded (proxsuite was imported before "
                        "wbc.control, or WBC_PROXSUITE_SIMD is set): its solutions depend on "
                        "where the heap puts its memory, so a run is not repeatable bit for "
                        "bit", build)
        self._proxqp = proxqp
        self._qp = None
        self._dims: tuple[int, int, int] | None = None
        # per pattern of fixed variables: its reducer and its workspace (the QP, its dims)
        self._patterns: dict[bytes, list] = {}
        self.eps_abs = eps_abs
        self.max_iter = max_iter
        self.retry_max_iter = retry_max_iter
        # the primal proximal step: ProxSuite's default 1e-6 is made for ill-posed problems;
        # this QP's Hessian is positive definite (every variable is regularized), and at 1e-8
        # a warm-started tick takes 2 iterations instead of 6 for the same solution (to 5e-9
        # relative), 0.64x the solve time (measured on recorded walking ticks)
        self.rho = rho
        self.retry_rho = retry_rho  # the cold retry's (ProxSuite's default)
        # an exact solve when the retry too runs out of iterations: DAQP where installed
        import qpsolvers

        self._fallback = (DaqpSolver() if fallback
                          and "daqp" in qpsolvers.available_solvers else None)

    def solve(self, p: QpProblem) -> QpResult:
        t0 = time.perf_counter()
        # the variables fixed by their bounds (a foot in the air) are substituted out, with
        # one workspace per pattern of fixed variables (fixed bounds slow ProxQP down)
        pattern = self._patterns.get(key := (p.lb == p.ub).tobytes())
        if pattern is None:
            pattern = self._patterns[key] = [_FixedVariables(p), None, None]
        reducer, self._qp, self._dims = pattern
        p = reducer.reduce(p)
        dims = (p.n, p.A.shape[0], p.C.shape[0])
        inf = _PROXQP_INF
        # in variables scaled to a unit Hessian diagonal (x = D x'): the whole-body QP's
        # diagonal spans eight decades (contact tasks of 1e4 on accelerations, 1e-3 on
        # forces), at which ProxQP's warm-started ticks ran out of their 50 iterations on 914
        # of 6000 recorded G1 QPs; scaled, on none (p99 14 iterations, within 6e-7 of DAQP)
        d = 1.0 / np.sqrt(np.maximum(np.diag(p.H), 1e-12))
        args = (p.H * d[:, None] * d, p.g * d, p.A * d, p.b, p.C * d, clamp(p.l, -inf, inf),
                clamp(p.u, -inf, inf), clamp(p.lb / d, -inf, inf), clamp(p.ub / d, -inf, inf))
        try:
            result = self._solve(dims, args, t0, self.max_iter)
            if result.status == "PROXQP_MAX_ITER_REACHED":
                # a hard tick: one cold retry with a larger (still bounded) budget and the
                # proximal parameter's plain update instead of BCL. Contact QPs whose optimum
                # is degenerate (a moment far beyond the sole's reach, corners at zero force
                # with their friction rows active) took ProxSuite 0.8 up to 5314 iterations
                # with BCL (42 of 600 random ones over 1000) and at most 592 without; and the
                # count of one problem varied with where ProxSuite's memory landed (31 or
                # 2335 iterations for the same QP, alternating from one workspace to the next);
                # and at ProxSuite's own proximal step (1e-6) one that took 772 takes 31
                result = self._solve(dims, args, t0, self.retry_max_iter, bcl_update=False,
                                     rho=self.retry_rho)
        except (RuntimeError, ValueError) as exc:  # a bad problem must not end the loop
            self._qp = None
            result = QpResult(None, False, f"exception: {exc}", time.perf_counter() - t0)
        if not result.ok and self._fallback is not None:
            # still not solved (of 1200 random contact QPs with moments up to 2 m of CoP
            # beyond the feet, 40 took more than the retry's 1000 iterations and 12 more than
            # 3000): the exact active-set solver, which degeneracy does not slow down
            exact = self._fallback.solve(p)
            if exact.ok:
                result = QpResult(exact.x, True, f"solved by the {self._fallback.name} fallback",
                                  time.perf_counter() - t0, {"fallback": self._fallback.name})
        pattern[1:] = self._qp, self._dims
        if result.ok:
            result.x = reducer.expand(result.x * d if "fallback" not in result.info
                                      else result.x)
        return result

    def _solve(self, dims, args, t0: float, max_iter: int, bcl_update: bool = True,
               rho: float | None = None) -> QpResult:
        proxqp = self._proxqp
        if self._qp is None or dims != self._dims:
            self._qp = proxqp.dense.QP(*dims, True)
            self._qp.settings.bcl_update = bcl_update
            self._qp.settings.eps_abs = self.eps_abs
            self._qp.settings.eps_rel = 0.0
            self._qp.settings.default_rho = self.rho if rho is None else rho
            self._qp.settings.max_iter = max_iter
            self._qp.settings.max_iter_in = 30  # bounds the cost of a failing tick
            self._qp.settings.verbose = False
            # ProxSuite 0.8's infeasibility test flags feasible contact QPs with many active
            # bounds as primal infeasible (seen down to thresholds of 1e-14): switch it off;
            # a truly infeasible tick then ends at max_iter and is reported as a failure
            self._qp.settings.eps_primal_inf = 0.0
            self._qp.settings.eps_dual_inf = 0.0
            self._qp.init(*args)
            self._dims = dims
            self._qp.solve()
            self._qp.settings.max_iter = self.max_iter
            self._qp.settings.bcl_update = True  # warm-started ticks as always
            # only now is there a previous result to warm-start from (before the first
            # solve, ProxSuite 0.8 crashes on WARM_START_WITH_PREVIOUS_RESULT)
            self._qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        else:
            self._qp.update(*args, update_preconditioner=False)
            self._qp.solve()
        elapsed = time.perf_counter() - t0
        status = self._qp.results.info.status
        ok = status == proxqp.QPSolverOutput.PROXQP_SOLVED
        x = np.array(self._qp.results.x)
        if not ok or not math.isfinite(float(x.sum())):
            self._qp = None  # a failed workspace is not a good warm start
            return QpResult(None, False, str(status.name), elapsed)
        iterations = self._qp.results.info.iter
        if rho is not None and rho != self.rho:  # warm-started ticks at their own step
            self._qp.update(rho=self.rho)
        return QpResult(x, True, "solved", elapsed, {"iter": iterations})


class DaqpSolver:
    """DAQP (Arnström, Bemporad, Axehill), a dual active-set solver, through its own
    ``daqp.solve``: one call per tick, its bounds passed as simple bounds. It takes equalities
    as constraints of their own sense."""

    name = "daqp"
    _EQUALITY = 5  # DAQP's sense of an equality row

    def __init__(self):
        import daqp

        self._solve_qp = daqp.solve
        self._shape: tuple | None = None

    def _arrays(self, p: QpProblem) -> None:
        n, n_eq, n_in = p.n, p.A.shape[0], p.C.shape[0]
        self._shape = (n, n_eq, n_in)
        self._rows = np.zeros((n_eq + n_in, n))
        self._upper, self._lower = np.zeros(n + n_eq + n_in), np.zeros(n + n_eq + n_in)
        self._sense = np.zeros(n + n_eq + n_in, dtype=np.int32)
        self._sense[n:n + n_eq] = self._EQUALITY

    def solve(self, p: QpProblem) -> QpResult:
        t0 = time.perf_counter()
        if self._shape != (p.n, p.A.shape[0], p.C.shape[0]):
            self._arrays(p)
        n, n_eq = p.n, p.A.shape[0]
        rows, upper, lower = self._rows, self._upper, self._lower
        if n_eq:
            rows[:n_eq], rows[n_eq:] = p.A, p.C
            upper[n:n + n_eq] = lower[n:n + n_eq] = p.b
        else:
            rows[:] = p.C
        upper[:n], lower[:n] = p.ub, p.lb
        upper[n + n_eq:], lower[n + n_eq:] = p.u, p.l
        try:
            x, _, exitflag, info = self._solve_qp(p.H, p.g, rows, upper, lower, self._sense)
        except Exception as exc:  # noqa: BLE001 - a bad problem must not end the loop
            return QpResult(None, False, f"exception: {exc}", time.perf_counter() - t0)
        elapsed = time.perf_counter() - t0
        if exitflag != 1 or not math.isfinite(float(x.sum())):
            return QpResult(None, False, f"daqp exit flag {exitflag}", elapsed)
        return QpResult(np.asarray(x), True, "solved", elapsed, {"iter": info["iterations"]})


class QpsolversSolver:
    """Any qpsolvers backend by name, called one-shot."""

    def __init__(self, name: str):
        name = check_solver_name(name)
        import qpsolvers

        self._qpsolvers = qpsolvers
        self.name = name

    def solve(self, p: QpProblem) -> QpResult:
        reduced, expand = _without_fixed_variables(p)
        result = self._solve(reduced)
        if result.ok:
            result.x = expand(result.x)
        return result

    def _solve(self, p: QpProblem) -> QpResult:
        qps = self._qpsolvers
        finite_l, finite_u = np.isfinite(p.l), np.isfinite(p.u)
        g_rows = np.vstack([p.C[finite_u], -p.C[finite_l]])
        h = np.concatenate([p.u[finite_u], -p.l[finite_l]])
        matrices = [p.H, g_rows, p.A if p.A.shape[0] else None]
        if self.name in _SPARSE_SOLVERS:
            import scipy.sparse as sp

            matrices = [None if m is None else sp.csc_matrix(m) for m in matrices]
        problem = qps.Problem(matrices[0], p.g, matrices[1], h, matrices[2],
                              p.b if p.A.shape[0] else None, p.lb, p.ub)
        t0 = time.perf_counter()
        options = _SOLVER_OPTIONS.get(self.name, {})
        tries = [options] + [{**options, **r} for r in _RETRY_OPTIONS.get(self.name, [])]
        for i, opts in enumerate(tries):
            try:
                solution = qps.solve_problem(problem, solver=self.name, **opts)
            except Exception as exc:  # noqa: BLE001 - a backend may raise on a hard problem: report, not crash
                return QpResult(None, False, f"exception: {exc}", time.perf_counter() - t0)
            x = solution.x
            if x is None or not solution.found or not np.all(np.isfinite(x)):
                continue
            polished = getattr(solution.extras.get("info"), "status_polish", 0) == 1
            tight = opts.get("eps_abs", 1.0) <= 1e-8 and max(
                p.residuals(x).values()) <= _RETRY_TOL * max(1.0, float(np.abs(x).max()))
            if i == 0 or polished or tight:
                return QpResult(np.asarray(x, dtype=float), True, "solved",
                                time.perf_counter() - t0)
        return QpResult(None, False, "not found", time.perf_counter() - t0)


class _FixedVariables:
    """Substitutes out the variables that a problem's bounds fix (``lb == ub``: the forces
    of a foot in the air), for every problem with the same fixed pattern: the index sets are
    computed once. Rows left with no free variable are dropped (they hold for the fixed
    values, or the problem is returned unreduced for the solver to report it): active-set
    solvers such as quadprog report such degenerate rows as inconsistent constraints."""

    def __init__(self, p: QpProblem):
        fixed = p.lb == p.ub
        self.any_fixed = bool(fixed.any())
        self.n = p.n
        self.free = np.flatnonzero(~fixed)
        self.fixed = np.flatnonzero(fixed)
        self._x_fixed = None
        self._keep_eq = self._keep_in = self._drop_eq = self._drop_in = None

    def reduce(self, p: QpProblem) -> QpProblem:
        """The problem with the fixed variables substituted out."""
        if not self.any_fixed:
            self._x_fixed = None
            return p
        free, fixed = self.free, self.fixed
        x_fixed = p.lb[fixed]
        a_free, c_free = p.A[:, free], p.C[:, free]
        if self._keep_eq is None or (
                np.abs(a_free[self._drop_eq]).sum() + np.abs(c_free[self._drop_in]).sum() > 0.0):
            # the rows left without a free variable: found once per pattern, and again only
            # if one of them gains a coefficient
            self._keep_eq = np.flatnonzero(np.count_nonzero(a_free, axis=1))
            self._keep_in = np.flatnonzero(np.count_nonzero(c_free, axis=1))
            self._drop_eq = np.setdiff1d(np.arange(a_free.shape[0]), self._keep_eq)
            self._drop_in = np.setdiff1d(np.arange(c_free.shape[0]), self._keep_in)
        shift_eq, shift_in = p.A[:, fixed] @ x_fixed, p.C[:, fixed] @ x_fixed
        b, l, u = p.b - shift_eq, p.l - shift_in, p.u - shift_in
        tol = 1e-9
        drop_eq, drop_in = self._drop_eq, self._drop_in
        if (drop_eq.size and np.abs(b[drop_eq]).max() > tol) or (
                drop_in.size and (l[drop_in].max() > tol or u[drop_in].min() < -tol)):
            self._x_fixed = None
            return p  # infeasible as posed: let the solver say so
        self._x_fixed = x_fixed
        keep_eq, keep_in = self._keep_eq, self._keep_in
        return QpProblem(
            H=p.H[free[:, None], free], g=p.g[free] + p.H[free[:, None], fixed] @ x_fixed,
            A=a_free[keep_eq], b=b[keep_eq], C=c_free[keep_in], l=l[keep_in], u=u[keep_in],
            lb=p.lb[free], ub=p.ub[free])

    def expand(self, x_reduced: np.ndarray) -> np.ndarray:
        """The full solution from the reduced one (of the last :meth:`reduce`)."""
        if self._x_fixed is None:
            return x_reduced
        x = np.empty(self.n)
        x[self.free], x[self.fixed] = x_reduced, self._x_fixed
        return x


def _without_fixed_variables(p: QpProblem):
    """The problem with the variables its bounds fix substituted out, and the map back to
    the full solution (see :class:`_FixedVariables`)."""
    reducer = _FixedVariables(p)
    return reducer.reduce(p), reducer.expand


def available_solvers() -> list[str]:
    """Solver names usable here: ``proxqp`` (persistent workspace) and every installed
    qpsolvers backend."""
    import qpsolvers

    names = set(qpsolvers.available_solvers)
    return sorted(names | {DEFAULT_SOLVER})


SOLVER_ALIASES = {"proxsuite": "proxqp", "highspy": "highs", "qpalm-python": "qpalm"}
"""Package names accepted for the qpsolvers names they install (``pip install proxsuite``
gives ``proxqp``)."""


def check_solver_name(name: str) -> str:
    """The solver's name as :func:`make_solver` knows it (case ignored, a package name of
    :data:`SOLVER_ALIASES` taken for its solver); raise :class:`SolverNotAvailableError`
    listing the available solvers if it is not one of them."""
    available = available_solvers()
    key = str(name).strip().lower()
    key = SOLVER_ALIASES.get(key, key)
    if key not in available:
        raise SolverNotAvailableError(
            f"QP solver {name!r} is unknown or not installed; available: "
            + ", ".join(available) + " (package names work too: "
            + ", ".join(f"{alias} for {solver}" for alias, solver in SOLVER_ALIASES.items())
            + ")")
    return key


def make_solver(name: str | None = None):
    """A solver object by name (``None``: the default, ``proxqp``; see
    :func:`check_solver_name`)."""
    name = check_solver_name(DEFAULT_SOLVER if name is None else name)
    if name == DEFAULT_SOLVER:
        return ProxQpSolver()
    if name == DaqpSolver.name:
        return DaqpSolver()
    return QpsolversSolver(name)
