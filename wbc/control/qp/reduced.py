# SPDX-License-Identifier: Apache-2.0
"""The whole-body QP with its equalities eliminated, assembled and expanded in compiled code.

The full QP's variables are ``x = (qdd, w_1 .. w_nf, m_cmpl, m_pend, m_wheel)``: the joint
accelerations (``nv``), one contact wrench per foot (``w = (f, tau)`` at the sole centre, world
axes, N and Nm) and the split's moments (Nm, ZMP convention). Three sets of equalities tie them:

* the floating base's dynamics, ``M_b qdd + h_b = sum_k J_kb^T w_k`` (6 rows);
* ``m_cmpl = R w - delta``, the wrenches' moment about the desired ZMP less the Sec. V
  correction (2 rows);
* ``m_wheel = W_A qdd + W_d``, the centroidal angular momentum rate in the ZMP convention
  (2 rows).

Each defines its variables explicitly, so they are substituted out: the solver sees
``y = (qdd_j, w_k of the supporting feet, m_pend)`` with ``x = T y + t`` where the base's
accelerations are ``qdd_b = K y + k0``, ``M_bb K = [-M_bj, J_b^T]`` and ``M_bb k0 = -h_b``
(one 6x6 Cholesky factorization). A swinging foot's wrench is zero and not a variable, so the
QP's size follows the contact pattern. Cost rows are mapped row by row (``a x - r`` becomes
``(a T) y - (r - a t)``), so ``H`` is formed in the reduced space.

:func:`reduce_qp` writes ``H, g, C, l, u, lb, ub`` of ``min 1/2 y'Hy + g'y, l <= Cy <= u,
lb <= y <= ub``; :func:`expand_solution` maps a solution back and recovers the torques. Both
are numba kernels compiled once (``cache=True``); :mod:`wbc.control.qp.formulation` gives them
their arrays. Units: SI throughout.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["WRENCH", "expand_solution", "reduce_qp", "reduced_size"]

WRENCH = 6
"""A contact wrench's size: force (3) then moment (3), world axes, at the sole centre."""

# Where the split's numbers start in the kernels' ``refs`` (the x and y pairs at +0, +1):
# the desired ZMP, the Sec. V correction delta, M_stab, the pendulum's reference, the three
# weights, the flywheel's and the pendulum's bounds, M_cmpl's limit (on or off, then bounds).
REF_ZMP, REF_DELTA, REF_STAB, REF_PEND_REF = 0, 2, 4, 6
REF_W_SPLIT, REF_W_PEND, REF_W_ACC = 8, 9, 10
REF_FLY_LO, REF_FLY_HI, REF_PEND_LO, REF_PEND_HI = 11, 13, 15, 17
REF_CMPL_ON, REF_CMPL_LO, REF_CMPL_HI = 19, 20, 22
N_REFS = 24


@njit(cache=True)
def reduced_size(nv: int, contact: np.ndarray) -> int:
    """The reduced QP's number of variables: ``nv - 6`` joint accelerations, six per supporting
    foot, the pendulum's two moments."""
    n_contact = 0
    for k in range(contact.size):
        if contact[k]:
            n_contact += 1
    return nv - 6 + WRENCH * n_contact + 2


@njit(cache=True)
def _rotate_rows(rows: np.ndarray, rot: np.ndarray, out: np.ndarray) -> None:
    """Rows on a wrench in the sole frame as rows on the wrench in world axes:
    ``a_local . (R^T f, R^T tau) = (R a_f) . f + (R a_tau) . tau``."""
    for r in range(rows.shape[0]):
        for half in range(2):
            for i in range(3):
                s = 0.0
                for j in range(3):
                    s += rot[i, j] * rows[r, 3 * half + j]
                out[r, 3 * half + i] = s


@njit(cache=True)
def reduce_qp(M, h, Jc, contact, sole_rot, sole_pos, cone_rows, cone_upper, wrench_reg,
              refs, Ja, ra, wa, WA, Wd, F, Fd, post_target, w_post, qdd_lo, qdd_hi, tau_max,
              H, g, C, l, u, lb, ub, K, k0):
    """Assemble the reduced QP (see the module docstring) into ``H, g, C, l, u, lb, ub``
    (sized for ``contact``'s pattern) and the base map ``K, k0``.

    Args:
        M, h: (nv, nv) mass matrix and (nv,) bias forces.
        Jc: (6 nf, nv) the sole centres' Jacobians ([linear; angular], world axes).
        contact: (nf,) bool, which feet support.
        sole_rot, sole_pos: (nf, 3, 3) and (nf, 3) the soles' orientations and centres.
        cone_rows, cone_upper: (nf, r, 6) and (nf, r) each sole's contact rows in its frame
            (:func:`wbc.control.qp.contact.sole_contact_rows`), ``rows @ w_local <= upper``.
        wrench_reg: (nf, 6, 6) each wrench's regularization in its sole frame.
        refs: the split's numbers: ``[zmp_x, zmp_y, delta_x, delta_y, m_stab_x, m_stab_y,
            pend_ref_x, pend_ref_y, w_split, w_pend_ref, w_acc, fly_lo_x, fly_lo_y, fly_hi_x,
            fly_hi_y, pend_lo_x, pend_lo_y, pend_hi_x, pend_hi_y, cmpl_limit (0/1),
            cmpl_lo_x, cmpl_lo_y, cmpl_hi_x, cmpl_hi_y]``.
        Ja, ra, wa: (na, nv), (na,), (na,) the acceleration tasks' rows ``Ja qdd = ra`` and
            weights.
        WA, Wd: (2, nv), (2,) the flywheel moment ``m_wheel = WA qdd + Wd``.
        F, Fd: (2, nv), (2,) the flywheel range's rows (the body less its swinging legs).
        post_target, w_post: (nj,) the posture task's accelerations and weights.
        qdd_lo, qdd_hi: (nj,) joint acceleration bounds; tau_max: (nj,) torque limits.
        H, g, C, l, u, lb, ub: outputs (n, n), (n,), (m, n), (m,), (m,), (n,), (n,).
        K, k0: outputs (6, n), (6,): ``qdd_b = K y + k0``.
    """
    nj = M.shape[0] - 6
    _base_map(M, h, Jc, contact, K, k0)
    R = np.zeros((2, H.shape[0]))  # m_cmpl = R y - delta
    _cmpl_rows(contact, sole_pos, refs[REF_ZMP], refs[REF_ZMP + 1], nj, R)
    _cost(Ja, ra, wa, WA, Wd, K, k0, R, refs, post_target, w_post, contact, sole_rot,
          wrench_reg, H, g)
    row = _contact_and_torque_rows(M, h, Jc, contact, sole_rot, cone_rows, cone_upper,
                                   tau_max, K, k0, C, l, u)
    row = _flywheel_and_moment_rows(F, Fd, K, k0, R, refs, row, C, l, u)
    # bounds: joint accelerations, wrenches free (their rows bound them), the pendulum
    col_p = H.shape[0] - 2
    for j in range(nj):
        lb[j], ub[j] = qdd_lo[j], qdd_hi[j]
    for j in range(nj, col_p):
        lb[j], ub[j] = -np.inf, np.inf
    for i in range(2):
        lb[col_p + i], ub[col_p + i] = refs[REF_PEND_LO + i], refs[REF_PEND_HI + i]
    return row


@njit(cache=True)
def _base_map(M, h, Jc, contact, K, k0):
    """The base's accelerations as ``qdd_b = K y + k0``: ``M_bb K = [-M_bj | J_b^T
    (supporting feet)]`` and ``M_bb k0 = -h_b``, one Cholesky factorization of ``M_bb``."""
    nj = M.shape[0] - 6
    n = K.shape[1]
    L = np.linalg.cholesky(M[:6, :6])
    rhs = np.zeros((6, n + 1))
    for i in range(6):
        for j in range(nj):
            rhs[i, j] = -M[i, 6 + j]
        rhs[i, n] = -h[i]
    c = nj  # the first wrench column
    for k in range(contact.size):
        if contact[k]:
            for i in range(6):
                for a in range(WRENCH):
                    rhs[i, c + a] = Jc[WRENCH * k + a, i]
            c += WRENCH
    # forward and back substitution with the Cholesky factor, every column at once
    for col in range(n + 1):
        for i in range(6):
            s = rhs[i, col]
            for j in range(i):
                s -= L[i, j] * rhs[j, col]
            rhs[i, col] = s / L[i, i]
        for i in range(5, -1, -1):
            s = rhs[i, col]
            for j in range(i + 1, 6):
                s -= L[j, i] * rhs[j, col]
            rhs[i, col] = s / L[i, i]
    for i in range(6):
        for j in range(n):
            K[i, j] = rhs[i, j]
        k0[i] = rhs[i, n]


@njit(cache=True)
def _cost(Ja, ra, wa, WA, Wd, K, k0, R, refs, post_target, w_post, contact, sole_rot,
          wrench_reg, H, g):
    """``H`` and ``g``: the dense cost rows (the acceleration tasks, the split, the
    eliminated variables' regularization), each scaled by the root of its weight, then the
    posture's, the pendulum reference's and the wrenches' regularization terms."""
    nj = Ja.shape[1] - 6
    n = H.shape[0]
    col_p = n - 2  # the pendulum's columns
    w_split, w_pend, w_acc = refs[REF_W_SPLIT], refs[REF_W_PEND], refs[REF_W_ACC]
    na = Ja.shape[0]
    Q = np.zeros((na + 2 + 6 + 2 + 2, n))
    r = np.zeros(Q.shape[0])
    qa = np.zeros(n)  # one row of a T
    # acceleration tasks: (a_b K + [a_j, 0, 0]) y = ra - a_b k0
    for row in range(na):
        shift = _qdd_row(Ja[row], 0.0, K, k0, nj, qa)
        sw = np.sqrt(wa[row])
        for j in range(n):
            Q[row, j] = sw * qa[j]
        r[row] = sw * (ra[row] - shift)
    # the split (Eq. 1-2, 11): m_cmpl + m_pend + m_wheel = M_stab
    wheel = np.zeros((2, n))  # m_wheel = wheel y + wheel0
    wheel0 = np.zeros(2)
    for i in range(2):
        s = _qdd_row(WA[i], Wd[i], K, k0, nj, qa)
        for j in range(n):
            wheel[i, j] = qa[j]
        wheel0[i] = s
    sw = np.sqrt(w_split)
    for i in range(2):
        for j in range(n):
            Q[na + i, j] = sw * (R[i, j] + wheel[i, j])
        Q[na + i, col_p + i] += sw
        r[na + i] = sw * (refs[REF_STAB + i] + refs[REF_DELTA + i] - wheel0[i])
    # the regularization of the eliminated variables: qdd_b, m_cmpl, m_wheel (target 0)
    sa = np.sqrt(w_acc)
    for i in range(6):
        for j in range(n):
            Q[na + 2 + i, j] = sa * K[i, j]
        r[na + 2 + i] = -sa * k0[i]
    for i in range(2):
        for j in range(n):
            Q[na + 8 + i, j] = sa * R[i, j]
            Q[na + 10 + i, j] = sa * wheel[i, j]
        r[na + 8 + i] = sa * refs[REF_DELTA + i]
        r[na + 10 + i] = -sa * wheel0[i]
    # H = Q'Q + the diagonal and block terms; g = -Q'r
    H[:, :] = Q.T @ Q
    g[:] = -(Q.T @ r)
    for j in range(nj):  # posture (and the acceleration regularization) on qdd_j
        H[j, j] += w_post[j] + w_acc
        g[j] -= w_post[j] * post_target[j]
    for i in range(2):  # the pendulum's reference
        H[col_p + i, col_p + i] += w_pend
        g[col_p + i] -= w_pend * refs[REF_PEND_REF + i]
    _wrench_regularization(contact, sole_rot, wrench_reg, nj, H)


@njit(cache=True)
def _wrench_regularization(contact, sole_rot, wrench_reg, col_w, H):
    """Each supporting wrench's regularization, rotated to world axes: ``R6 B R6^T``."""
    c = col_w
    for k in range(contact.size):
        if contact[k]:
            rot = sole_rot[k]
            for a in range(WRENCH):
                for b in range(WRENCH):
                    s = 0.0
                    for p in range(3):
                        for q in range(3):
                            s += (rot[a % 3, p] * wrench_reg[k, 3 * (a // 3) + p, 3 * (b // 3) + q]
                                  * rot[b % 3, q])
                    H[c + a, c + b] += s
            c += WRENCH


@njit(cache=True)
def _contact_and_torque_rows(M, h, Jc, contact, sole_rot, cone_rows, cone_upper, tau_max,
                             K, k0, C, l, u) -> int:
    """The first rows of ``C``: each supporting sole's contact rows on its world wrench, then
    the torques ``tau = M_j qdd + h_j - J_cj^T w`` within ``+-tau_max``; returns the next
    row."""
    nj = M.shape[0] - 6
    n = C.shape[1]
    qa = np.zeros(n)
    row = 0
    c = nj
    n_cone = cone_rows.shape[1]
    world = np.zeros((n_cone, WRENCH))
    for k in range(contact.size):
        if contact[k]:
            _rotate_rows(cone_rows[k], sole_rot[k], world)
            for i in range(n_cone):
                for j in range(n):
                    C[row, j] = 0.0
                for a in range(WRENCH):
                    C[row, c + a] = world[i, a]
                l[row] = -np.inf
                u[row] = cone_upper[k, i]
                row += 1
            c += WRENCH
    for i in range(nj):
        s = _qdd_row(M[6 + i], h[6 + i], K, k0, nj, qa)
        c = nj
        for k in range(contact.size):
            if contact[k]:
                for a in range(WRENCH):
                    qa[c + a] -= Jc[WRENCH * k + a, 6 + i]
                c += WRENCH
        for j in range(n):
            C[row, j] = qa[j]
        l[row] = -tau_max[i] - s
        u[row] = tau_max[i] - s
        row += 1
    return row


@njit(cache=True)
def _flywheel_and_moment_rows(F, Fd, K, k0, R, refs, row, C, l, u) -> int:
    """From ``row`` on: the flywheel range ``F qdd + Fd`` within ``[fly_lo, fly_hi]``, and,
    when set, the paper's reduced moment limit (Fig. 14) on ``m_cmpl``; returns the next
    row."""
    n = C.shape[1]
    nj = F.shape[1] - 6
    qa = np.zeros(n)
    for i in range(2):
        s = _qdd_row(F[i], Fd[i], K, k0, nj, qa)
        for j in range(n):
            C[row, j] = qa[j]
        l[row] = refs[REF_FLY_LO + i] - s
        u[row] = refs[REF_FLY_HI + i] - s
        row += 1
    if refs[REF_CMPL_ON] > 0.0:
        for i in range(2):
            for j in range(n):
                C[row, j] = R[i, j]
            l[row] = refs[REF_CMPL_LO + i] + refs[REF_DELTA + i]
            u[row] = refs[REF_CMPL_HI + i] + refs[REF_DELTA + i]
            row += 1
    return row


@njit(cache=True)
def _qdd_row(a, d, K, k0, nj, out):
    """The affine row ``a qdd + d`` in the reduced variables: writes ``a T`` into ``out``
    (``a_b K`` plus ``a_j`` on the joint columns) and returns its constant ``d + a_b k0``."""
    n = K.shape[1]
    for j in range(n):
        s = 0.0
        for b in range(6):
            s += a[b] * K[b, j]
        out[j] = s
    for j in range(nj):
        out[j] += a[6 + j]
    s = d
    for b in range(6):
        s += a[b] * k0[b]
    return s


@njit(cache=True)
def _cmpl_rows(contact, sole_pos, zx, zy, col_w, R):
    """``R y``: the supporting wrenches' moment about the desired ZMP ``(zx, zy, 0)``, ZMP
    convention: ``m_x = (p_x - z_x) f_z - p_z f_x - tau_y``, ``m_y = (p_y - z_y) f_z - p_z f_y
    + tau_x`` per foot (Sec. IV-V)."""
    c = col_w
    for k in range(contact.size):
        if contact[k]:
            px, py, pz = sole_pos[k, 0], sole_pos[k, 1], sole_pos[k, 2]
            R[0, c + 0] = -pz
            R[0, c + 2] = px - zx
            R[0, c + 4] = -1.0
            R[1, c + 1] = -pz
            R[1, c + 2] = py - zy
            R[1, c + 3] = 1.0
            c += WRENCH


@njit(cache=True)
def expand_solution(y, M, h, Jc, contact, sole_pos, refs, WA, Wd, K, k0, C, l, u, lb, ub,
                    n_cone, tol, qdd, wrench, split, tau, active):
    """From a solution ``y``: ``qdd`` (nv), every foot's ``wrench`` (nf, 6; zero in the air),
    ``split`` = ``[m_cmpl, m_pend, m_wheel]`` (6), the joint torques ``tau`` (nj, Nm):
    ``tau = M_j qdd + h_j - J_cj^T w``, and ``active`` (6): 1 where a group of constraints is
    within ``tol`` of a limit (the contact rows, the first ``n_cone`` of ``C``; the torques;
    the flywheel range; the moment limit; the joints' bounds; the pendulum's)."""
    nv = M.shape[0]
    nj = nv - 6
    n = y.size
    for i in range(6):
        s = k0[i]
        for j in range(n):
            s += K[i, j] * y[j]
        qdd[i] = s
    for j in range(nj):
        qdd[6 + j] = y[j]
    c = nj
    for k in range(contact.size):
        for a in range(6):
            wrench[k, a] = 0.0
        if contact[k]:
            for a in range(6):
                wrench[k, a] = y[c + a]
            c += 6
    zx, zy = refs[REF_ZMP], refs[REF_ZMP + 1]
    mx = my = 0.0
    for k in range(contact.size):
        w = wrench[k]
        px, py, pz = sole_pos[k, 0], sole_pos[k, 1], sole_pos[k, 2]
        mx += (px - zx) * w[2] - pz * w[0] - w[4]
        my += (py - zy) * w[2] - pz * w[1] + w[3]
    split[0], split[1] = mx - refs[REF_DELTA], my - refs[REF_DELTA + 1]
    split[2], split[3] = y[n - 2], y[n - 1]
    for i in range(2):
        s = Wd[i]
        for j in range(nv):
            s += WA[i, j] * qdd[j]
        split[4 + i] = s
    for i in range(nj):
        s = h[6 + i]
        for j in range(nv):
            s += M[6 + i, j] * qdd[j]
        for k in range(contact.size):
            for a in range(6):
                s -= Jc[6 * k + a, 6 + i] * wrench[k, a]
        tau[i] = s
    # which limits are active: the smallest slack per group
    starts = (0, n_cone, n_cone + nj, n_cone + nj + 2, C.shape[0])
    for g in range(4):
        smallest = np.inf
        for r in range(starts[g], starts[g + 1]):
            cy = 0.0
            for j in range(n):
                cy += C[r, j] * y[j]
            smallest = min(smallest, cy - l[r], u[r] - cy)
        active[g] = 1.0 if smallest <= tol else 0.0
    smallest = np.inf
    for j in range(nj):
        smallest = min(smallest, y[j] - lb[j], ub[j] - y[j])
    active[4] = 1.0 if smallest <= tol else 0.0
    smallest = min(y[n - 2] - lb[n - 2], ub[n - 2] - y[n - 2], y[n - 1] - lb[n - 1],
                   ub[n - 1] - y[n - 1])
    active[5] = 1.0 if smallest <= tol else 0.0
