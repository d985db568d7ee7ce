# SPDX-License-Identifier: Apache-2.0
"""Sensor readings the controller can trust: a non-finite reading (:class:`SensorGuard`), a
six-axis sensor that reads nothing under a foot in support (:class:`ForceSensorCheck`) or a
gyro that lies (:class:`GyroCheck`) is replaced, counted and logged, never passed on."""

from __future__ import annotations

import logging
import math

import numpy as np

from wbc.control.balance_params import EstimatorParams
from wbc.control.estimator_kernels import all_finite
from wbc.control.measurement import ForceTorque, Measurement

__all__ = ["ForceSensorCheck", "GyroCheck", "SensorGuard"]

log = logging.getLogger(__name__)


class SensorGuard:
    """Replaces each non-finite reading by the previous one (zero before there is one) and a
    non-finite time by the previous one plus the control period. :attr:`faults` counts the
    ticks whose readings it replaced.

    Args:
        dt_s: the control period.
    """

    def __init__(self, dt_s: float):
        self.dt = dt_s
        self.reset(None)

    def reset(self, measurement: Measurement | None) -> None:
        self.faults = 0
        self._last = measurement

    def clean(self, m: Measurement) -> Measurement:
        """``m``, or a copy of it with its faults replaced."""
        arrays = (m.joint_pos_rad, m.joint_vel_rad_s, m.gyro_rad_s, m.accel_m_s2,
                  m.ft_left.force_n, m.ft_left.torque_nm, m.ft_right.force_n, m.ft_right.torque_nm)
        prev = self._last
        # one check for all of them (a sum is finite only if every term is)
        if all_finite(*arrays) and math.isfinite(m.time_s):
            self._last = m
            return m
        self.faults += 1
        log.warning("non-finite sensor reading at t=%s s: using the previous one", m.time_s)
        olds = (() if prev is None else
                (prev.joint_pos_rad, prev.joint_vel_rad_s, prev.gyro_rad_s, prev.accel_m_s2,
                 prev.ft_left.force_n, prev.ft_left.torque_nm, prev.ft_right.force_n,
                 prev.ft_right.torque_nm))
        fixed = [np.where(np.isfinite(new), new, old if prev is not None else 0.0)
                 for new, old in zip(arrays, olds or [0.0] * len(arrays))]
        time_s = m.time_s if math.isfinite(m.time_s) else (
            prev.time_s + self.dt if prev is not None else 0.0)
        clean = Measurement(time_s, *fixed[:4], ForceTorque(fixed[4], fixed[5]),
                            ForceTorque(fixed[6], fixed[7]))
        self._last = clean
        return clean


class ForceSensorCheck:
    """A six-axis sensor that reads nothing (its force below ``dead_force_n``) under a foot
    in support for longer than ``dead_after_s`` is flagged, and its reading replaced by the
    model's for as long as it does.

    A foot in support carries its share of the weight; a sensor whose cable broke or whose
    amplifier died reads zero. A loaded sole can bounce off the ground for a tick or two as
    it lifts or lands (the G1 running: 23 readings below 0.1 N under a foot in support in
    10 s, none longer than 2 ms), so a reading of nothing is believed that long. The
    replacement is what the other foot leaves of the weight (all of it with the other foot
    not in support or flagged too, half each with both flagged), vertical in the sensor's
    frame, with no moment: the centre of pressure under the sensor. :attr:`flagged` counts
    the ticks a flagged sensor read nothing, from the first.

    Args:
        weight_n: the robot's weight (N).
        dt_s: the control period (s).
        dead_force_n: a reading whose force is below this (N, norm) reads nothing.
        dead_after_s: how long a sensor under a foot in support reads nothing before it is
            flagged (s).
    """

    def __init__(self, weight_n: float, dt_s: float, dead_force_n: float = 0.1,
                 dead_after_s: float = 0.005):
        self.weight_n = weight_n
        self.dead_force_n = dead_force_n
        self.dt = dt_s
        self.dead_after_ticks = max(1, round(dead_after_s / dt_s))
        self.reset()

    def reset(self) -> None:
        self.flagged = 0
        self._quiet_ticks = [0, 0]  # ticks in a row each has read nothing under support
        self._read = [False, False]  # whether each has read anything since the reset

    def check(self, m: Measurement, in_support) -> Measurement:
        """``m``, or a copy with the readings of dead sensors under feet ``in_support``
        (left, right; the controller's contact of the last tick) replaced. A sensor is
        judged only once it has read something (a simulation's first reading, before any
        contact force, is zero)."""
        readings = (m.ft_left, m.ft_right)
        dead = [False, False]
        any_before = max(self._quiet_ticks) >= self.dead_after_ticks
        for k, (r, side) in enumerate(zip(readings, ("left", "right"))):
            quiet = math.hypot(*r.force_n.tolist()) < self.dead_force_n
            was = self._quiet_ticks[k] >= self.dead_after_ticks
            self._quiet_ticks[k] = (self._quiet_ticks[k] + 1
                                    if quiet and in_support[k] and self._read[k] else 0)
            self._read[k] = self._read[k] or not quiet
            dead[k] = self._quiet_ticks[k] >= self.dead_after_ticks
            if dead[k] and not was:
                log.warning("six-axis sensor %s has read nothing under a foot in support "
                            "since t=%.3f s: the model's force used", side,
                            m.time_s - (self.dead_after_ticks - 1) * self.dt)
            elif was and not dead[k]:
                log.warning("six-axis sensor %s at t=%.3f s: reads again", side, m.time_s)
        if any(dead) and not any_before:  # the ticks it was believed count too
            self.flagged += self.dead_after_ticks - 1
        if not any(dead):
            return m
        self.flagged += 1
        live_n = sum(max(float(r.force_n[2]), 0.0) for r, d in zip(readings, dead) if not d)
        share = max(self.weight_n - live_n, 0.0) / sum(dead)
        model = ForceTorque(np.array([0.0, 0.0, share]), np.zeros(3))
        left, right = (model if d else r for r, d in zip(readings, dead))
        return Measurement(m.time_s, m.joint_pos_rad, m.joint_vel_rad_s, m.gyro_rad_s,
                           m.accel_m_s2, left, right)


class GyroCheck:
    """The gyro's reading checked against what the legs say: a spike, or an axis that
    drifts away, rejected for as long as it lies.

    A reading is taken to lie from the tick it jumps by more than ``jump_max_rad_s`` on an
    axis from the last one accepted (no body turns that fast: 1000 rad/s^2 at 1 kHz), or,
    with a foot down that carries more than ``load_ratio`` of the weight, from the tick its
    corrected rate is more than ``onset_rad_s`` away on an axis from the rate the joint
    encoders give for such feet taken not to turn (:meth:`check`'s ``legs_rate_rad_s``).
    From there, with such a foot down, it lies until it has been within ``agree_rad_s`` of
    the legs' rate for ``agree_ticks`` ticks in a row (a foot rolling off its toe at lift-off
    can turn as fast as a spike for a tick or two), the legs' rate used meanwhile. With no
    such foot down (a flight, a foot lightly loaded as it lands or rolls onto its toe) the
    last reading accepted is used while the reading stays ``jump_max_rad_s`` away from it:
    through the whole flight if the legs saw the lie, else for at most ``reject_max_ticks``
    ticks in a row, when a real change that fast is believed until a loaded foot is down to
    judge it. :attr:`rejected` counts the ticks with the reading replaced.

    The thresholds, measured on the stance legs with an exact gyro: the corrected rate and
    the legs' differ by up to 0.9 rad/s on biped130 standing, walking and pushed (running at
    6 km/h 1.8 rad/s at a landing, 0.59 at the 99th percentile), by up to 3.3 rad/s on the G1
    walking (its loaded sole tipping, a few ticks a step), and by up to 10 rad/s at the edge
    of the capture bound (a 420 N push, the sole tipping as the robot steps out): a reading
    that jumped is believed again within ``agree_rad_s`` = 1 rad/s of the legs, and the
    onset without a jump is off by default (``onset_rad_s`` infinite; 4 rad/s made the
    420 N push fail).

    Args:
        onset_rad_s, agree_rad_s: the disagreement with the legs that starts a lie without a
            jump, and the one within which the reading is believed again (rad/s).
        jump_max_rad_s: the largest change in one tick believed (rad/s).
        reject_max_ticks: the longest rejection without the legs' rate (ticks).
        load_ratio: a foot's share of the weight (its vertical force over m g) above which
            it is taken not to turn.
        agree_ticks: how long a lying reading agrees with the legs before it is believed.
    """

    def __init__(self, onset_rad_s: float, agree_rad_s: float, jump_max_rad_s: float,
                 reject_max_ticks: int, load_ratio: float, agree_ticks: int = 5):
        self.onset_rad_s, self.agree_rad_s = onset_rad_s, agree_rad_s
        self.jump_max_rad_s = jump_max_rad_s
        self.reject_max_ticks = reject_max_ticks
        self.load_ratio = load_ratio
        self.agree_ticks = agree_ticks
        self.reset()

    @classmethod
    def from_params(cls, params: EstimatorParams) -> GyroCheck:
        """From the estimator's settings."""
        return cls(params.gyro_kinematics_onset_rad_s, params.gyro_kinematics_agree_rad_s,
                   params.gyro_jump_max_rad_s, params.gyro_reject_max_ticks,
                   params.gyro_kinematics_load_ratio, params.gyro_kinematics_agree_ticks)

    def reset(self) -> None:
        self.rejected = 0
        self.disagreement_rad_s = 0.0  # this tick's, with a loaded foot down (0 without)
        self._last_gyro = None  # the last reading accepted (rad/s, IMU frame)
        self._in_a_row = 0  # readings rejected in a row without the legs' rate
        self._lying = False
        self._confirmed = False  # the legs have seen the lie: no cap without them
        self._agreeing = 0  # ticks in a row a lying reading has agreed with the legs
        self._unjudged = False  # a jump believed with no foot down, not yet judged by the legs

    def check(self, gyro_rad_s: np.ndarray, bias_rad_s: np.ndarray,
              legs_rate_rad_s: np.ndarray | None, time_s: float) -> np.ndarray:
        """The gyro reading to use (rad/s, IMU frame, the bias still in it): ``gyro_rad_s``,
        or in its place ``legs_rate_rad_s + bias_rad_s`` (the legs' rate, IMU frame, or
        ``None`` with no loaded foot down) or the last reading accepted."""
        last = self._last_gyro
        jumped = last is not None and float(np.max(np.abs(gyro_rad_s - last))) > (
            self.jump_max_rad_s)
        if legs_rate_rad_s is not None:
            self.disagreement_rad_s = float(np.max(np.abs(gyro_rad_s - bias_rad_s
                                                          - legs_rate_rad_s)))
            limit = (self.agree_rad_s if (self._lying or jumped or self._unjudged)
                     else self.onset_rad_s)
            self._unjudged = False
            self._in_a_row = 0
            legs = legs_rate_rad_s + bias_rad_s
            if self.disagreement_rad_s > limit:
                self._confirmed, self._agreeing = True, 0
                return self._reject(legs, time_s, (
                    f"{self.disagreement_rad_s:.2f} rad/s off the legs' rate: using theirs"))
            if self._lying:  # believed again once it has agreed a while, not by chance
                self._agreeing += 1
                if self._agreeing < self.agree_ticks:
                    return self._reject(legs, time_s, "")
            return self._accept(gyro_rad_s, time_s)
        self.disagreement_rad_s = 0.0
        if not jumped:  # back within a tick's change of the last good reading
            return self._accept(gyro_rad_s, time_s)
        if self._lying and self._confirmed:  # the legs saw it lie: held through the flight
            return self._reject(last, time_s, "")
        if self._in_a_row >= self.reject_max_ticks:  # believed, to be judged at the landing
            self._unjudged = True
            return self._accept(gyro_rad_s, time_s)
        self._in_a_row += 1
        return self._reject(last, time_s, "a jump, no loaded foot down: the last good rate")

    def _accept(self, gyro_rad_s: np.ndarray, time_s: float) -> np.ndarray:
        if self._lying:
            log.warning("gyro believed again at t=%.3f s (%d ticks rejected so far)", time_s,
                        self.rejected)
        self._lying, self._confirmed, self._agreeing, self._in_a_row = False, False, 0, 0
        self._last_gyro = gyro_rad_s
        return gyro_rad_s

    def _reject(self, used: np.ndarray, time_s: float, why: str) -> np.ndarray:
        self.rejected += 1
        if not self._lying:  # (a lie goes on with ``why`` empty)
            log.warning("gyro rejected at t=%.3f s (%s)", time_s, why)
        self._lying = True
        return used
