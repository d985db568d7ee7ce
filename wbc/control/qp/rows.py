# SPDX-License-Identifier: Apache-2.0
"""Tasks and constraints of the whole-body QP as small objects that own their rows.

Each object declares how many rows it needs and is then bound to views of the QP's stacked
arrays: it writes its numbers there in place every tick (``update``), so assembling the QP
costs no copies and no row bookkeeping. The same shape as the tasks of TSID and pink and
PlaCo's ``Task``/``Contact``:

* :class:`Equality` owns rows ``A x = b``;
* :class:`Inequality` owns rows ``l <= C x <= u``;
* :class:`Bound` owns a slice of ``lb <= x <= ub`` (``update(lower, upper)``);
* :class:`Task` owns rows ``Q x - r`` of the cost ``1/2 w |Q x - r|^2`` (``weight`` w may be
  one number or one per row; the assembler applies it, so an update writes plain rows).

A constraint whose rows are active at a solution says so by name (:meth:`Inequality.active`,
:meth:`Bound.active`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["Bound", "Equality", "Inequality", "Task"]

ACTIVE_TOLERANCE = 1e-4
"""A row is active when it is within this of its limit (its own units)."""


class _Rows:
    """A named block of ``n_rows`` rows, bound to views of stacked arrays."""

    def __init__(self, name: str, n_rows: int):
        self.name, self.n_rows = name, n_rows
        self.rows: slice | None = None

    def bind(self, rows: slice, **views: np.ndarray) -> None:
        self.rows = rows
        for key, view in views.items():
            setattr(self, key, view)
        self.setup()

    def setup(self) -> None:
        """Write the constant parts of the rows (called once, after binding)."""


class Equality(_Rows):
    """Rows ``A x = b`` (views ``A``, ``b``)."""

    A: np.ndarray
    b: np.ndarray


class Inequality(_Rows):
    """Rows ``l <= C x <= u`` (views ``C``, ``l``, ``u``)."""

    C: np.ndarray
    l: np.ndarray
    u: np.ndarray

    def active(self, x: np.ndarray, tol: float = ACTIVE_TOLERANCE) -> bool:
        """Whether a row is at its lower or upper limit at ``x`` (the reference form of
        :meth:`WholeBodyQp.active_limits`, which tests all objects in one pass)."""
        cx = self.C @ x
        return bool(np.any(cx >= self.u - tol) or np.any(cx <= self.l + tol))


class Bound(_Rows):
    """Bounds ``lb <= x[cols] <= ub`` on one group of variables (views ``lb``, ``ub``)."""

    lb: np.ndarray
    ub: np.ndarray

    def __init__(self, name: str, cols: slice):
        super().__init__(name, cols.stop - cols.start)
        self.cols = cols

    def update(self, lower: np.ndarray | float, upper: np.ndarray | float) -> None:
        self.lb[:], self.ub[:] = lower, upper

    def active(self, x: np.ndarray, tol: float = ACTIVE_TOLERANCE) -> bool:
        """Whether a variable that is not fixed (``lb < ub``) sits on a bound at ``x``."""
        xs = x[self.cols]
        free = self.lb < self.ub
        return bool(np.any(free & ((xs <= self.lb + tol) | (xs >= self.ub - tol))))


class Task(_Rows):
    """Cost rows ``1/2 w |Q x - r|^2`` (views ``Q``, ``r``; ``weight`` w per row).

    A task whose ``Q`` never changes sets ``constant = True``: its Hessian part is computed
    once; only ``r`` is written per tick, and its weight is fixed when the QP is built. Any
    other task's weight may change from one tick to the next (:meth:`set_weight`: the QP
    holds it as a view and applies it at every assembly).
    """

    constant = False
    Q: np.ndarray
    r: np.ndarray

    def __init__(self, name: str, n_rows: int, weight: float | np.ndarray):
        super().__init__(name, n_rows)
        self.weight = np.broadcast_to(np.asarray(weight, float), (n_rows,)).copy()

    def set_weight(self, weight: float | np.ndarray) -> None:
        """Weigh the rows by ``weight`` (one number or one per row) from the next assembly."""
        if self.constant:
            raise ValueError(f"task {self.name!r} is constant: its weight is folded into the "
                             "QP's Hessian when the QP is built")
        self.weight[:] = weight

    def cost(self, x: np.ndarray) -> float:
        """The task's cost at ``x``."""
        e = self.Q @ x - self.r
        return 0.5 * float(self.weight @ (e * e))
