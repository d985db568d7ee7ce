# SPDX-License-Identifier: Apache-2.0
"""The estimator's per-tick arithmetic, compiled (numba, ``cache=True``): the tilt filter's
step, the leg odometry's weighting of the feet, the estimate's orientation and velocities, and
the sanitizer's test of the readings. The same equations as the docstrings of
:class:`wbc.control.estimator.ImuTiltFilter` and
:class:`wbc.control.estimator.KinematicInertialEstimator`; the state lives in the caller's
arrays, written in place. Quaternions are (w, x, y, z)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gait.lipm import GRAVITY_M_S2

__all__ = ["all_finite", "finish_estimate", "leg_odometry", "tilt_filter_step"]

_G = GRAVITY_M_S2


@njit(cache=True)
def _qmul(a, b, out):
    aw, ax, ay, az = a[0], a[1], a[2], a[3]
    bw, bx, by, bz = b[0], b[1], b[2], b[3]
    out[0] = aw * bw - ax * bx - ay * by - az * bz
    out[1] = aw * bx + ax * bw + ay * bz - az * by
    out[2] = aw * by - ax * bz + ay * bw + az * bx
    out[3] = aw * bz + ax * by - ay * bx + az * bw


@njit(cache=True)
def _qrotvec(x, y, z, out):
    angle = math.sqrt(x * x + y * y + z * z)
    if angle < 1e-12:
        out[0], out[1], out[2], out[3] = 1.0, 0.5 * x, 0.5 * y, 0.5 * z
    else:
        s = math.sin(0.5 * angle) / angle
        out[0], out[1], out[2], out[3] = math.cos(0.5 * angle), s * x, s * y, s * z


@njit(cache=True)
def _qmat(q, R):
    w, x, y, z = q[0], q[1], q[2], q[3]
    n = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w * n, x * n, y * n, z * n
    R[0, 0] = 1 - 2 * (y * y + z * z)
    R[0, 1] = 2 * (x * y - w * z)
    R[0, 2] = 2 * (x * z + w * y)
    R[1, 0] = 2 * (x * y + w * z)
    R[1, 1] = 1 - 2 * (x * x + z * z)
    R[1, 2] = 2 * (y * z - w * x)
    R[2, 0] = 2 * (x * z - w * y)
    R[2, 1] = 2 * (y * z + w * x)
    R[2, 2] = 1 - 2 * (x * x + y * y)


@njit(cache=True)
def tilt_filter_step(quat, bias, sf_world, sf_valid, rot_out, gyro, accel, dt, acc_imu_world,
                     tilt_tau, sf_tau, k_i, bias_max, gate_acc, gate_rate, estimate_bias):
    """One step of the tilt filter (see :class:`wbc.control.estimator.ImuTiltFilter`), the
    calibration excepted: integrate ``gyro - bias``, correct the tilt towards the low-passed
    specific force less ``acc_imu_world``, and, with ``estimate_bias``, integrate the bias.
    State in place: ``quat`` (4), ``bias`` (3), ``sf_world`` (3, the low-passed specific
    force), ``sf_valid`` (1: 0 until the first sample); ``rot_out`` (3, 3) the new rotation."""
    r0, r1, r2 = gyro[0] - bias[0], gyro[1] - bias[1], gyro[2] - bias[2]
    dq = np.empty(4)
    q = np.empty(4)
    _qrotvec(r0 * dt, r1 * dt, r2 * dt, dq)
    _qmul(quat, dq, q)
    rot = np.empty((3, 3))
    _qmat(q, rot)
    up = np.empty(3)
    for i in range(3):
        up[i] = rot[i, 0] * accel[0] + rot[i, 1] * accel[1] + rot[i, 2] * accel[2]
    if sf_tau > 0.0:
        if sf_valid[0] == 0.0:
            sf_world[:] = up
            sf_valid[0] = 1.0
        elif dt > 0:
            a = dt / (dt + sf_tau)
            for i in range(3):
                sf_world[i] += a * (up[i] - sf_world[i])
        up[:] = sf_world
    for i in range(3):
        up[i] -= acc_imu_world[i]
    norm = math.sqrt(up[0] * up[0] + up[1] * up[1] + up[2] * up[2])
    if 0.8 * _G < norm < 1.2 * _G and dt > 0:
        ux, uy = up[0] / norm, up[1] / norm
        gain = dt / tilt_tau
        _qrotvec(uy * gain, -ux * gain, 0.0, dq)
        q2 = np.empty(4)
        _qmul(dq, q, q2)
        q[:] = q2
        if (k_i > 0.0 and estimate_bias and abs(norm - _G) < gate_acc
                and r0 * r0 + r1 * r1 + r2 * r2 < gate_rate * gate_rate):
            for i in range(3):  # err_imu = rot^T (u_y, -u_x, 0)
                err = rot[0, i] * uy - rot[1, i] * ux
                b = bias[i] - k_i * dt * err
                bias[i] = min(max(b, -bias_max), bias_max)
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    for i in range(4):
        quat[i] = q[i] / n
    _qmat(quat, rot_out)


@njit(cache=True)
def leg_odometry(rot_imu, rate_imu, rot_imu_rel, omega_imu_rel, sole_rel, sole_vel_rel, fz,
                 contact, held, anchors, bush_stiffness, rot_base, omega_world, out):
    """The base from the feet (see :class:`wbc.control.estimator.KinematicInertialEstimator`):
    ``rot_base = R_imu R_imu_rel^T`` and ``omega_world = R_imu rate - R_base omega_imu_rel``
    (written into ``rot_base`` (3, 3) and ``omega_world`` (3)); each foot in contact adds its
    load-weighted velocity ``-(omega x r + R_base v_foot)``, each ``held`` one its anchored
    position ``anchor - r`` (lowered by ``f_z / bush_stiffness`` on bushes; 0: rigid).
    ``out`` (9): the weighted velocity sum (3) and its weight, the weighted position sum (3)
    and its weight, unused; ``sole_rel`` (nf, 3) is overwritten with each foot's ``r``
    (world axes, from the base)."""
    for i in range(3):
        for j in range(3):
            s = 0.0
            for k in range(3):
                s += rot_imu[i, k] * rot_imu_rel[j, k]
            rot_base[i, j] = s
    for i in range(3):
        s = 0.0
        for k in range(3):
            s += rot_imu[i, k] * rate_imu[k] - rot_base[i, k] * omega_imu_rel[k]
        omega_world[i] = s
    for i in range(9):
        out[i] = 0.0
    r = np.empty(3)
    for f in range(fz.size):
        for i in range(3):
            r[i] = (rot_base[i, 0] * sole_rel[f, 0] + rot_base[i, 1] * sole_rel[f, 1]
                    + rot_base[i, 2] * sole_rel[f, 2])
        if contact[f]:
            w = fz[f]
            cx = omega_world[1] * r[2] - omega_world[2] * r[1]
            cy = omega_world[2] * r[0] - omega_world[0] * r[2]
            cz = omega_world[0] * r[1] - omega_world[1] * r[0]
            for i in range(3):
                v = (rot_base[i, 0] * sole_vel_rel[f, 0] + rot_base[i, 1] * sole_vel_rel[f, 1]
                     + rot_base[i, 2] * sole_vel_rel[f, 2])
                c = cx if i == 0 else cy if i == 1 else cz
                out[i] -= w * (c + v)
            out[3] += w
            if held[f]:
                for i in range(3):
                    a = anchors[f, i]
                    if i == 2 and bush_stiffness > 0.0:
                        a -= fz[f] / bush_stiffness
                    out[4 + i] += w * (a - r[i])
                out[7] += w
        sole_rel[f, 0], sole_rel[f, 1], sole_rel[f, 2] = r[0], r[1], r[2]


@njit(cache=True)
def finish_estimate(rot_base, lin_world, omega_world, imu_rel, imu_vel_rel, ub_rot_rel, dt,
                    acc_tau, vel_imu, vel_valid, acc_imu, q, v, tilt):
    """The estimate's orientation and velocity, and what the next tick's tilt filter needs:
    ``q[3:7]`` the base's quaternion (x, y, z, w: Pinocchio's order), ``v[0:6]`` its linear
    and angular velocity in its own frame; the IMU's world velocity ``vel_imu`` and, from its
    change, its low-passed acceleration ``acc_imu`` (time constant ``acc_tau``; ``vel_valid``
    0 until a first velocity); ``tilt`` (2) the upper body's, :func:`tilt_of` convention."""
    # Shepperd's method, the largest of w, x, y, z first
    a, b, c = rot_base[0, 0], rot_base[0, 1], rot_base[0, 2]
    d, e, f = rot_base[1, 0], rot_base[1, 1], rot_base[1, 2]
    g, h, i = rot_base[2, 0], rot_base[2, 1], rot_base[2, 2]
    trace = a + e + i
    if trace > 0.0:
        s = 0.5 / math.sqrt(trace + 1.0)
        w, x, y, z = 0.25 / s, (h - f) * s, (c - g) * s, (d - b) * s
    elif a > e and a > i:
        s = 2.0 * math.sqrt(1.0 + a - e - i)
        w, x, y, z = (h - f) / s, 0.25 * s, (b + d) / s, (c + g) / s
    elif e > i:
        s = 2.0 * math.sqrt(1.0 + e - a - i)
        w, x, y, z = (c - g) / s, (b + d) / s, 0.25 * s, (f + h) / s
    else:
        s = 2.0 * math.sqrt(1.0 + i - a - e)
        w, x, y, z = (d - b) / s, (c + g) / s, (f + h) / s, 0.25 * s
    n = math.sqrt(w * w + x * x + y * y + z * z)
    q[3], q[4], q[5], q[6] = x / n, y / n, z / n, w / n
    for j in range(3):
        v[j] = (rot_base[0, j] * lin_world[0] + rot_base[1, j] * lin_world[1]
                + rot_base[2, j] * lin_world[2])
        v[3 + j] = (rot_base[0, j] * omega_world[0] + rot_base[1, j] * omega_world[1]
                    + rot_base[2, j] * omega_world[2])
    # the IMU's world velocity: the base's, the rotation's share and the legs'
    r = np.empty(3)
    vel = np.empty(3)
    for j in range(3):
        r[j] = rot_base[j, 0] * imu_rel[0] + rot_base[j, 1] * imu_rel[1] + rot_base[j, 2] * imu_rel[2]
    cross = (omega_world[1] * r[2] - omega_world[2] * r[1],
             omega_world[2] * r[0] - omega_world[0] * r[2],
             omega_world[0] * r[1] - omega_world[1] * r[0])
    for j in range(3):
        vel[j] = (lin_world[j] + cross[j] + rot_base[j, 0] * imu_vel_rel[0]
                  + rot_base[j, 1] * imu_vel_rel[1] + rot_base[j, 2] * imu_vel_rel[2])
    if vel_valid[0] > 0.0 and dt > 0:
        alpha = dt / (dt + acc_tau)
        for j in range(3):
            acc_imu[j] += alpha * ((vel[j] - vel_imu[j]) / dt - acc_imu[j])
    vel_imu[:] = vel
    vel_valid[0] = 1.0
    # the upper body's tilt: (x, y) of e_z x its z axis, R = R_base R_ub_rel
    zx = rot_base[0, 0] * ub_rot_rel[0, 2] + rot_base[0, 1] * ub_rot_rel[1, 2] + rot_base[0, 2] * ub_rot_rel[2, 2]
    zy = rot_base[1, 0] * ub_rot_rel[0, 2] + rot_base[1, 1] * ub_rot_rel[1, 2] + rot_base[1, 2] * ub_rot_rel[2, 2]
    tilt[0], tilt[1] = -zy, zx


@njit(cache=True)
def all_finite(joint_pos, joint_vel, gyro, accel, f_left, t_left, f_right, t_right):
    """Whether every reading is finite (a sum is finite only if every term is): the
    sanitizer's test per tick."""
    total = 0.0
    for a in (joint_pos, joint_vel, gyro, accel, f_left, t_left, f_right, t_right):
        for i in range(a.size):
            total += a[i]
    return math.isfinite(total)
