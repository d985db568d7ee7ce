# SPDX-License-Identifier: Apache-2.0
"""Which feet support the robot this tick: the gait's plan, corrected by the six-axis
sensors when a foot lands early or late; a foot that lands is held where it landed."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from gait.reference import GaitReference
from wbc.control.balance_params import SupervisorParams
from wbc.control.measurement import Measurement
from wbc.control.small_math import pitch_rotation, yaw_of, yaw_rotation

__all__ = ["Touchdown", "flat_pose", "foothold_pose"]


def flat_pose(pose: pin.SE3) -> pin.SE3:
    """The pose on flat ground under ``pose``: same x, y and yaw, z = 0, no tilt."""
    return pin.SE3(yaw_rotation(yaw_of(pose.rotation)),
                   np.array([pose.translation[0], pose.translation[1], 0.0]))


def foothold_pose(pose: pin.SE3, pitch_rad: float) -> pin.SE3:
    """The foothold a sole landed on at ``pose``: the same position and yaw, turned about the
    sole's y axis by the ground's slope ``pitch_rad`` (positive toe up), no roll."""
    rotation = yaw_rotation(yaw_of(pose.rotation)) @ pitch_rotation(pitch_rad)
    return pin.SE3(rotation, pose.translation.copy())


class Touchdown:
    """The feet's contact state and where the supporting ones are held.

    A swing foot the sensor finds loaded (above ``touchdown_force_n``) in the last
    ``touchdown_height_m`` of its descent has landed early; a foot the plan puts down while
    its sensor feels nothing is late, and keeps swinging down (the feet task's target goes on
    below the planned landing) until it is loaded, for ``late_touchdown_max_s`` at most.
    On a flat floor (``flat_floor``) a landed foot is held at height 0, level; off it, where
    it is, turned to the gait's planned slope, taken again every tick for ``settle_s`` after
    the touchdown while the sole settles onto the ground (the estimator follows it as long:
    ``estimator.touchdown_settle_s``) (a sole that lands on an edge or a
    corner first sinks a centimetre or more).

    Attributes:
        contact: (feet,) which feet support now.
        late_s: (feet,) how long each foot has been late (s; NaN: not late).
        holds: the sole poses (world) the supporting feet are held at.
        corner_active: (corners,) which sole corners support (the split's polygon).
    """

    def __init__(self, n_feet: int, corner_rows: list[slice], dt_s: float,
                 touchdown_force_n: float, touchdown_height_m: float,
                 late_touchdown_max_s: float, flat_floor: bool = True,
                 settle_s: float = 0.02):
        self.flat_floor, self.settle_s = flat_floor, settle_s
        self.n_feet, self.corner_rows, self.dt = n_feet, corner_rows, dt_s
        self.touchdown_force_n = touchdown_force_n
        self.touchdown_height_m = touchdown_height_m
        self.late_touchdown_max_s = late_touchdown_max_s
        self.holds: list[pin.SE3] = []
        self.retaken: list[int] = []  # the feet whose hold was taken on the last tick

    @classmethod
    def from_params(cls, params: SupervisorParams, n_feet: int, corner_rows: list[slice],
                    dt_s: float, flat_floor: bool = True, settle_s: float = 0.02) -> Touchdown:
        """From the supervisors' settings (and the contact's ``flat_floor``, the
        estimator's ``touchdown_settle_s``)."""
        return cls(n_feet, corner_rows, dt_s, params.touchdown_force_n,
                   params.touchdown_height_m, params.late_touchdown_max_s, flat_floor, settle_s)

    def reset(self, holds: list[pin.SE3]) -> None:
        """Both feet down, held at ``holds``."""
        self.holds = list(holds)
        self.contact = np.ones(self.n_feet, bool)
        self._early = np.zeros(self.n_feet, bool)
        self.late_s = np.full(self.n_feet, np.nan)
        self._down_s = np.full(self.n_feet, np.inf)  # time in contact since the touchdown
        self.retaken = []
        self.corner_active = np.ones(self.corner_rows[-1].stop, bool)

    def update(self, ref: GaitReference, meas: Measurement, foot_pose: list[pin.SE3]
               ) -> list[int]:
        """This tick's :attr:`contact`; returns the feet that touched down on it (each now
        held at :func:`flat_pose` of its pose in ``foot_pose``, or off a flat floor at
        :func:`foothold_pose`)."""
        fz = (meas.ft_left.force_n[2], meas.ft_right.force_n[2])
        landed = []
        for k, rows in enumerate(self.corner_rows):
            if ref.contact[k]:
                self._early[k] = False
            elif not self._early[k]:
                self._early[k] = self._landed_early(k, ref, fz[k])
            contact = ref.contact[k] or self._early[k]
            if contact and not self.contact[k]:
                contact = self._not_late(k, fz[k])
            elif not contact:
                self.late_s[k] = np.nan
            if contact and not self.contact[k]:  # touchdown: hold where it landed
                self._down_s[k] = 0.0
                landed.append(k)
            elif contact:
                self._down_s[k] += self.dt
            if contact and self._settling(k):
                self.holds[k] = (flat_pose(foot_pose[k]) if self.flat_floor else
                                 foothold_pose(foot_pose[k], float(ref.feet_pitch_rad[k])))
            self.contact[k] = contact
            self.corner_active[rows] = contact
        self.retaken = landed if self.flat_floor else [
            k for k in range(self.n_feet) if self.contact[k] and self._settling(k)]
        return landed

    def _settling(self, k: int) -> bool:
        """Whether foot ``k``'s hold is (re)taken this tick: at its touchdown, and off a flat
        floor for ``settle_s`` after it."""
        return self._down_s[k] == 0.0 or (not self.flat_floor
                                         and self._down_s[k] < self.settle_s - 1e-9)

    def _not_late(self, k: int, fz_n: float) -> bool:
        """The plan puts foot ``k`` down: whether it is down, or late (its sensor does not
        feel the ground yet, and then it keeps swinging down until it does, for a while at
        most)."""
        unloaded = fz_n <= self.touchdown_force_n
        if math.isnan(self.late_s[k]):
            self.late_s[k] = 0.0 if unloaded and self.late_touchdown_max_s > 0 else np.nan
        else:
            self.late_s[k] += self.dt
            if not unloaded or self.late_s[k] >= self.late_touchdown_max_s:
                self.late_s[k] = np.nan
        return math.isnan(self.late_s[k])

    def _landed_early(self, k: int, ref: GaitReference, fz_n: float) -> bool:
        """A swing foot that the six-axis sensor finds loaded while the gait lowers it to the
        ground is treated as landed (the touchdown came before the planned one)."""
        height = ref.feet_pos_m[k, 2] - ref.landing_z_m[k]  # above its planned foothold
        landing = ref.feet_vel_m_s[k, 2] < 0.0 and height < self.touchdown_height_m
        return landing and fz_n > self.touchdown_force_n
