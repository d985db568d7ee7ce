# SPDX-License-Identifier: Apache-2.0
"""Desired ZMP and swing-foot trajectories of a step (paper Sec. II, V, Fig. 4).

* ZMP: in single support it moves from the stance sole's heel to its toe; in double support it
  is handed from the rear foot's toe (Q1) to the front foot's heel (Q2). Walking in place
  (no forward progress), heel and toe collapse onto the sole centre.
* Swing foot: a quintic in time for the horizontal motion and a lift-and-land profile for the
  height, so the foot lifts off and lands with zero velocity and acceleration.
"""

from __future__ import annotations

import numpy as np

__all__ = ["eval_quintic", "heel_toe_travel", "lift_bump", "quintic", "quintic_between",
           "quintic_coefficients", "running_swing", "swing_foot", "zmp_double_support",
           "zmp_single_support"]


def heel_toe_travel(length_m: float, heel_toe_m: float, full_length_m: float) -> float:
    """How far (m) ahead of the sole centre a single support's ZMP ends, and behind it it
    starts, on a step of ``length_m`` along the foot's heading: ``heel_toe_m`` from a step of
    ``full_length_m`` on, in proportion below; negative on a step backward, where the ZMP runs
    from the sole's front to its back (toward the travel). Walking and running share it."""
    travel = (heel_toe_m * min(1.0, abs(length_m) / full_length_m) if full_length_m > 0
              else heel_toe_m)
    return travel if length_m >= 0 else -travel


def quintic(s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk blend ``b(s) = 10 s^3 - 15 s^4 + 6 s^5`` on s in [0, 1] and its first two
    derivatives (with respect to s): zero slope and curvature at both ends.

    The rest-to-rest case of :func:`quintic_coefficients`; used by :func:`swing_foot` (the
    tests' reference swing) and :mod:`gait.ground`'s height blends, not by the generator."""
    if isinstance(s, float):  # one value (the ground overlay's, every tick): no arrays
        s = min(max(s, 0.0), 1.0)
    else:
        s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    b = s**3 * (10 - 15 * s + 6 * s**2)
    db = 30 * s**2 * (1 - s) ** 2
    ddb = 60 * s * (1 - s) * (1 - 2 * s)
    return b, db, ddb


def zmp_single_support(heel_xy: np.ndarray, toe_xy: np.ndarray, phase: np.ndarray | float):
    """Desired ZMP (x, y) at ``phase`` in [0, 1] of a single support: heel to toe, linearly
    (``phase`` is clipped to [0, 1]; an array of n phases gives (n, 2))."""
    phase = np.clip(np.asarray(phase, dtype=float), 0.0, 1.0)[..., None]
    heel = np.asarray(heel_xy, dtype=float)
    return heel + phase * (np.asarray(toe_xy, dtype=float) - heel)


def zmp_double_support(q1_xy: np.ndarray, q2_xy: np.ndarray, phase: np.ndarray | float):
    """Desired ZMP at ``phase`` in [0, 1] of a double support: from Q1 (rear toe) to Q2 (front
    heel), linearly (the triangle of Fig. 7 when the step moves)."""
    return zmp_single_support(q1_xy, q2_xy, phase)


def swing_foot(start_m: np.ndarray, end_m: np.ndarray, height_m: float, duration_s: float,
               t_s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """Swing-foot position and velocity (world, m and m/s) at times ``t_s`` in [0, duration].

    Horizontal: quintic blend from ``start`` to ``end``. Vertical: ``start_z + h * 64 s^3 (1-s)^3``
    on top of the blend of the two heights, which peaks at ``h`` above it mid-swing and has
    zero velocity at lift-off and touchdown.

    Reference form of a swing from rest to rest (used by the tests only; the generator plans
    its swings with :func:`quintic_coefficients`, :func:`eval_quintic` and :func:`lift_bump`,
    the same curves when the foot starts at rest, so that it can replan a moving foot).
    """
    if duration_s <= 0:
        raise ValueError(f"swing duration must be > 0, got {duration_s!r}")
    t = np.asarray(t_s, dtype=float)
    s = np.clip(t / duration_s, 0.0, 1.0)
    b, db, _ = quintic(s)
    start, end = np.asarray(start_m, float), np.asarray(end_m, float)
    pos = start + (end - start) * b[..., None]
    vel = (end - start) * (db / duration_s)[..., None]
    bump, dbump, _ = lift_bump(height_m, duration_s, t)
    pos[..., 2] += bump
    vel[..., 2] += dbump
    return pos, vel


def quintic_coefficients(p0: np.ndarray, v0: np.ndarray, a0: np.ndarray, p1: np.ndarray,
                         duration_s: float) -> np.ndarray:
    """Coefficients ``c`` (6, d), lowest power first, of the quintic from position ``p0``,
    velocity ``v0`` and acceleration ``a0`` to ``p1`` at rest (zero velocity and acceleration)
    after ``duration_s``: ``p(t) = sum_i c_i t^i``. Used to replan a swing foot from wherever it
    is, so that the new trajectory continues the old one in position, velocity and acceleration.
    """
    zero = np.zeros_like(np.asarray(p1, dtype=float).reshape(-1))
    return quintic_between(p0, v0, a0, p1, zero, zero, duration_s)


def quintic_between(p0, v0, a0, p1, v1, a1, duration_s: float) -> np.ndarray:
    """Coefficients (6, d), lowest power first, of the quintic from ``(p0, v0, a0)`` to
    ``(p1, v1, a1)`` (position, velocity, acceleration) in ``duration_s``."""
    if duration_s <= 0:
        raise ValueError(f"quintic duration must be > 0, got {duration_s!r}")
    p0, v0, a0, p1, v1, a1 = (np.asarray(a, dtype=float).reshape(-1)
                              for a in (p0, v0, a0, p1, v1, a1))
    t = duration_s
    d = p1 - p0 - v0 * t - 0.5 * a0 * t * t  # what the cubic..quintic part must add at t
    # the end conditions p(t) = p1, p'(t) = v1, p''(t) = a1 solved for c3, c4, c5
    dv = v1 - v0 - a0 * t
    da = a1 - a0
    c3 = (10 * d - 4 * dv * t + 0.5 * da * t * t) / t**3
    c4 = (-15 * d + 7 * dv * t - da * t * t) / t**4
    c5 = (6 * d - 3 * dv * t + 0.5 * da * t * t) / t**5
    return np.vstack([p0, v0, 0.5 * a0, c3, c4, c5])


def eval_quintic(coefficients: np.ndarray, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                        np.ndarray]:
    """Position, velocity and acceleration (n, d) of :func:`quintic_coefficients` at times
    ``t_s`` (n,) since its start (within its duration)."""
    t = np.asarray(t_s, float)
    powers = np.empty((t.shape[0], 6))
    powers[:, 0] = 1.0
    for k in range(1, 6):
        powers[:, k] = powers[:, k - 1] * t
    c = coefficients
    pos = powers @ c
    vel = powers[:, :5] @ (c[1:] * _VEL_FACTORS)
    acc = powers[:, :4] @ (c[2:] * _ACC_FACTORS)
    return pos, vel, acc


_VEL_FACTORS = np.arange(1.0, 6.0)[:, None]
_ACC_FACTORS = np.array([2.0, 6.0, 12.0, 20.0])[:, None]


def lift_bump(height_m: float, duration_s: float, t_s: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The swing foot's lift ``h 64 s^3 (1 - s)^3``, s = t / T, and its first two time
    derivatives: peak ``h`` mid-swing, zero value, velocity and acceleration at both ends."""
    if isinstance(t_s, float):  # one time (the ground overlay's, every tick): no arrays
        s = min(max(t_s / duration_s, 0.0), 1.0)
    else:
        s = np.clip(np.asarray(t_s, float) / duration_s, 0.0, 1.0)
    u = 1.0 - s
    pos = 64.0 * height_m * s**3 * u**3
    vel = 64.0 * height_m * 3.0 * s**2 * u**2 * (u - s) / duration_s
    acc = 64.0 * height_m * 6.0 * s * u * (u * u - 3.0 * s * u + s * s) / duration_s**2
    return pos, vel, acc


def running_swing(state: np.ndarray, landing_xy: np.ndarray, duration_s: float, t_s: np.ndarray,
                  height_m: float, touchdown_speed_m_s: float, apex_s: float) -> np.ndarray:
    """A running swing foot at times ``t_s`` (from 0 to ``duration_s``): (n, 3, 3) position,
    velocity and acceleration (world, m, m/s, m/s^2), from ``state`` (3, 3: the same, at
    time 0) to ``landing_xy`` at ``duration_s``: a quintic horizontally, landing at rest;
    vertically a quintic up to ``height_m`` at rest at ``apex_s`` and one down to the ground
    at ``touchdown_speed_m_s`` downward (none up when ``apex_s`` is not after time 0)."""
    state = np.asarray(state, float)
    t = np.asarray(t_s, float)
    out = np.empty((t.size, 3, 3))
    horizontal = quintic_coefficients(state[0, :2], state[1, :2], state[2, :2],
                                      np.asarray(landing_xy, float)[:2], duration_s)
    pos, vel, acc = eval_quintic(horizontal, t)
    out[:, 0, :2], out[:, 1, :2], out[:, 2, :2] = pos, vel, acc
    z = np.empty((t.size, 3))
    if apex_s > 0.0:
        up = quintic_between([state[0, 2]], [state[1, 2]], [state[2, 2]], [height_m], [0.0],
                             [0.0], apex_s)
        down = quintic_between([height_m], [0.0], [0.0], [0.0], [-touchdown_speed_m_s], [0.0],
                               duration_s - apex_s)
        early = t < apex_s
        for sel, coeffs, t0 in ((early, up, 0.0), (~early, down, apex_s)):
            if sel.any():
                zp, zv, za = eval_quintic(coeffs, t[sel] - t0)
                z[sel] = np.c_[zp, zv, za]
    else:
        down = quintic_between([state[0, 2]], [state[1, 2]], [state[2, 2]], [0.0],
                               [-touchdown_speed_m_s], [0.0], duration_s)
        zp, zv, za = eval_quintic(down, t)
        z[:] = np.c_[zp, zv, za]
    out[:, :, 2] = z
    return out
