# SPDX-License-Identifier: Apache-2.0
"""The moment split of one tick (Sec. III-VI), planned in compiled code: what the QP's split
tasks and limits are asked.

:func:`plan_split` computes, from the measured CoM and the gait's reference, the stabilizing
moment ``M_stab`` (Eq. 1), the support polygon's bound on ``M_cmpl`` (Sec. IV; the weight
times the desired ZMP's distance to the box of the supporting corners, less a margin), the
flywheel's return to upright and its range (Sec. VI-C), the references of the pendulum and
flywheel parts (Eq. 2, 5, 12: :func:`wbc.control.stabilizer.moment_split_references`) and the
Sec. V correction ``delta`` of the ground reaction. Its result is a :class:`SplitPlan`, whose
fields are views of one array the kernel writes in place.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from wbc.control.qp.blocks import wheel_moment_bounds_into
from wbc.control.stabilizer import split_references_into

__all__ = ["SplitPlan", "plan_split"]

_FIELDS = (("m_stab", 2), ("x_err", 2), ("xdot_err", 2), ("support_box", 4),
           ("cmpl_lower", 2), ("cmpl_upper", 2), ("wheel_lower", 2), ("wheel_upper", 2),
           ("wheel_return", 2), ("m_pend_stab", 2), ("pend_ref", 2), ("wheel_ref", 2),
           ("predicted", 2), ("split_target", 2), ("airborne", 1))
_SLICES = {}
_start = 0
for _name, _size in _FIELDS:
    _SLICES[_name] = slice(_start, _start + _size)
    _start += _size
_SIZE = _start
# the fields' offsets in ``values``, as compile-time constants of the kernel
_M_STAB, _X_ERR, _XDOT_ERR = (_SLICES[k].start for k in ("m_stab", "x_err", "xdot_err"))
_BOX, _CMPL_LO, _CMPL_HI = (_SLICES[k].start for k in ("support_box", "cmpl_lower", "cmpl_upper"))
_WHEEL_LO, _WHEEL_HI, _RETURN = (_SLICES[k].start for k in ("wheel_lower", "wheel_upper",
                                                             "wheel_return"))
_PEND_STAB, _PEND_REF, _WHEEL_REF = (_SLICES[k].start for k in ("m_pend_stab", "pend_ref",
                                                               "wheel_ref"))
_PREDICTED, _TARGET, _AIRBORNE = (_SLICES[k].start for k in ("predicted", "split_target",
                                                            "airborne"))


class SplitPlan:
    """The split of one tick (Nm and m, ZMP convention, per horizontal axis): ``m_stab``
    (Eq. 1), the pendulum's displacement and velocity errors ``x_err``, ``xdot_err``, the
    supporting corners' box ``support_box`` (rows lower, upper corner; NaN in flight),
    ``M_cmpl``'s planned bounds ``cmpl_lower``/``cmpl_upper``, the flywheel's range
    ``wheel_lower``/``wheel_upper`` and its return to upright ``wheel_return``, the pendulum's
    stabilization ``m_pend_stab`` (Eq. 5), the references ``pend_ref`` and ``wheel_ref``,
    ``predicted`` (``M_model_zmp`` by the polygon, Eq. 2), the split task's ``split_target``
    and whether no corner supports (``airborne``). Fields are views of :attr:`values`."""

    __slots__ = ("values", *_SLICES)

    def __init__(self, values: np.ndarray | None = None):
        self.values = np.zeros(_SIZE) if values is None else values
        for name, rows in _SLICES.items():
            view = self.values[rows]
            setattr(self, name, view.reshape(2, 2) if name == "support_box" else view)

    def snapshot(self) -> SplitPlan:
        """This tick's split on a copy of :attr:`values` (the kernel writes the next tick's
        into this one)."""
        return SplitPlan(self.values.copy())


@njit(cache=True)
def plan_split(com, com_vel, com_ref, com_vel_ref, pend_x, pend_xdot, gains, corners, active,
               zmp_des, bound, tilt, ub_rate, ub_acc, wheel, pend_limit, lowpass, out):
    """Write the tick's split into ``out`` (a :class:`SplitPlan`'s ``values``) and advance the
    low-pass ``lowpass`` (2) of ``M_model_zmp``.

    Args:
        com, com_vel: the measured CoM (3, m) and its velocity (3, m/s), world.
        com_ref, com_vel_ref: the gait's CoM and velocity with the model pendulum's
            displacement (world, m and m/s).
        pend_x, pend_xdot: the model pendulum (2): its stabilizing term (Eq. 5).
        gains: ``[k_x, k_v, k_x_pend, k_v_pend]``: Eq. 1's and Eq. 5's gains (N, N s).
        corners, active: (k, 3) the soles' corners and which support (k,).
        zmp_des: (2,) the desired ZMP.
        bound: ``[margin_m, cmpl_limit_m (0: none), weight_n, model_zmp (0/1), lowpass_alpha]``.
        tilt, ub_rate, ub_acc: the upper body's tilt (2, rad), angular velocity (3, rad/s)
            and its orientation task's acceleration (3, rad/s^2), world.
        wheel: ``[inertia_x, inertia_y, axis_inertia_x, axis_inertia_y, angle_max_rad,
            rate_max_rad_s, horizon_s, moment_max_nm]``: the flywheel's (``inertia`` per world
            axis; ``axis_inertia`` per flywheel axis).
        pend_limit: (2,) the pendulum part's friction bound (Nm).
    """
    if out.size != _SIZE:
        raise ValueError("plan_split: out must be a SplitPlan's values")
    k_x, k_v, kp_x, kp_v = gains[0], gains[1], gains[2], gains[3]
    m_stab = out[_M_STAB:_M_STAB + 2]
    for i in range(2):  # Eq. 1 on the pendulum's displacement error
        out[_X_ERR + i] = com[i] - com_ref[i]
        out[_XDOT_ERR + i] = com_vel[i] - com_vel_ref[i]
        m_stab[i] = k_x * out[_X_ERR + i] + k_v * out[_XDOT_ERR + i]
    airborne = _polygon_bound(corners, active, zmp_des, bound, out)
    cmpl_lo, cmpl_hi = out[_CMPL_LO:_CMPL_LO + 2], out[_CMPL_HI:_CMPL_HI + 2]
    # the flywheel (Sec. VI-C): its angle is the upper body's pitch for x, minus its roll for y
    ret = out[_RETURN:_RETURN + 2]
    ret[0], ret[1] = wheel[1] * ub_acc[1], -wheel[0] * ub_acc[0]
    angle = np.array([tilt[1], -tilt[0]])
    rate = np.array([ub_rate[1], -ub_rate[0]])
    wheel_lo, wheel_hi = out[_WHEEL_LO:_WHEEL_LO + 2], out[_WHEEL_HI:_WHEEL_HI + 2]
    wheel_moment_bounds_into(angle, rate, wheel[4], wheel[5], wheel[2:4], wheel[6], wheel[7],
                             wheel_lo, wheel_hi)
    pend_stab = out[_PEND_STAB:_PEND_STAB + 2]
    for i in range(2):
        wheel_lo[i], wheel_hi[i] = min(wheel_lo[i], ret[i]), max(wheel_hi[i], ret[i])
        pend_stab[i] = -(kp_x * pend_x[i] + kp_v * pend_xdot[i])  # Eq. 5
    pend_ref, wheel_ref = out[_PEND_REF:_PEND_REF + 2], out[_WHEEL_REF:_WHEEL_REF + 2]
    predicted, target = out[_PREDICTED:_PREDICTED + 2], out[_TARGET:_TARGET + 2]
    if airborne:
        # in flight the upper body's turning is the legs' reaction (the angular momentum is
        # conserved): no range, and nothing for the ground or the pendulum
        wheel_lo[:], wheel_hi[:] = -np.inf, np.inf
        pend_ref[:] = 0.0
        wheel_ref[:] = ret
        predicted[:] = m_stab
        target[:] = 0.0
    elif bound[3] > 0:  # model ZMP control
        split_references_into(m_stab, cmpl_lo, cmpl_hi, pend_stab, ret, lowpass, bound[4],
                              pend_limit, predicted, pend_ref, wheel_ref)
        target[:] = m_stab
    else:
        # ground reaction force control only: what the polygon cannot take is dropped, the
        # pendulum stays put and the upper body only returns to upright
        pend_ref[:] = 0.0
        wheel_ref[:] = ret
        for i in range(2):
            clipped = min(max(m_stab[i], cmpl_lo[i]), cmpl_hi[i])
            predicted[i] = m_stab[i] - clipped
            target[i] = clipped  # the ground also cancels the return moment


@njit(cache=True)
def _polygon_bound(corners, active, zmp_des, bound, out) -> bool:
    """The supporting corners' box and the bound on ``M_cmpl`` (Sec. IV: the weight times the
    desired ZMP's distance to the box's edges, less the margin, within the moment limit when
    set), written into ``out``; returns whether no corner supports (in flight: no box).

    On an axis where the desired ZMP lies further outside the box than the moment limit
    (just after a changed step lands, the gait's ZMP still on its way to the new foot) the
    limit's band and the box's do not meet: the box's bound is kept there, not the empty
    band (with it the QP had no solution: push-in-place at 200 N and the 20 mm limit, three
    ticks 28 ms after the landing)."""
    margin, limit, weight = bound[0], bound[1], bound[2]
    lo0 = lo1 = np.inf
    hi0 = hi1 = -np.inf
    for c in range(corners.shape[0]):
        if active[c]:
            lo0, lo1 = min(lo0, corners[c, 0]), min(lo1, corners[c, 1])
            hi0, hi1 = max(hi0, corners[c, 0]), max(hi1, corners[c, 1])
    airborne = lo0 == np.inf
    out[_AIRBORNE] = 1.0 if airborne else 0.0
    if airborne:
        out[_BOX:_BOX + 4] = np.nan
        lo_x = lo_y = hi_x = hi_y = 0.0
    else:
        out[_BOX], out[_BOX + 1], out[_BOX + 2], out[_BOX + 3] = lo0, lo1, hi0, hi1
        lo_x, lo_y = lo0 + margin - zmp_des[0], lo1 + margin - zmp_des[1]
        hi_x, hi_y = hi0 - margin - zmp_des[0], hi1 - margin - zmp_des[1]
    if limit > 0:
        if max(lo_x, -limit) <= min(hi_x, limit):
            lo_x, hi_x = max(lo_x, -limit), min(hi_x, limit)
        if max(lo_y, -limit) <= min(hi_y, limit):
            lo_y, hi_y = max(lo_y, -limit), min(hi_y, limit)
    out[_CMPL_LO], out[_CMPL_LO + 1] = weight * lo_x, weight * lo_y
    out[_CMPL_HI], out[_CMPL_HI + 1] = weight * hi_x, weight * hi_y
    return airborne
