# SPDX-License-Identifier: Apache-2.0
"""The gait lifted off the flat floor: footholds with heights and slopes.

The pattern generators plan on a floor at height 0 (the pendulum's dynamics in x and y do
not change with the ground's height under it). :class:`GroundOverlay` takes their reference
and puts it on the ground: each foot's foothold height (where it stands, or lands next), the
swing foot's height moved from its lift-off foothold to its landing one - up early on a
step up, so that the toe clears the riser before it comes over it, down late on a step down -
and the CoM raised or lowered with the support foot's foothold as the weight comes onto it.
Each height change is a quintic in the step's progress (zero velocity and acceleration at
its ends), and its velocity and acceleration are added to the reference's feed-forward.

Where the footholds' heights come from:

* known terrain (:class:`gait.terrain.Terrain`): where the whole sole comes to rest at each
  planned landing, its height and slope (:meth:`~gait.terrain.Terrain.foothold`);
* unknown ground (``terrain=None``): the height where each foot last touched down
  (:meth:`GroundOverlay.foot_landed`, the controller's touchdown); the next landing is
  planned at the height of the support foot: the plan re-anchored on the ground the robot
  stands on.
"""

from __future__ import annotations

import math

import numpy as np

from gait.reference import GaitReference
from gait.terrain import Terrain
from gait.trajectories import lift_bump, quintic

__all__ = ["GroundOverlay", "blend"]

COM_RISE_SHARE = 0.5
"""The CoM reaches its new support foot's height after the double support and this share of
the single support."""

DESCENT_LEAD = 0.2
"""Stepping down, the swing foot leaves its lift-off height this share of the swing before
its horizontal motion ends (``descent_start``), when the heel is nearly past the edge."""

STEP_DOWN_LOWERING = 0.8
"""Stepping down, the share of the drop the CoM is lowered by before the swing foot lands:
the swing leg could not otherwise reach a foothold a riser or two below the stance foot."""

UNKNOWN_LIFT_RISE = 0.3
"""Over unknown ground, the swing foot is up by the ground's uncertainty after this share of
the swing."""


def blend(s: float, a: float, b: float) -> tuple[float, float, float]:
    """The minimum-jerk step (:func:`gait.trajectories.quintic`) from 0 (``s <= a``) to 1
    (``s >= b``) and its first two derivatives in ``s``."""
    k = 1.0 / (b - a)
    value, rate, curvature = quintic((s - a) * k)
    return value, rate * k, curvature * k * k


class GroundOverlay:
    """Puts a flat-floor gait reference on the ground (see the module's docstring).

    Args:
        terrain: the ground the gait knows, or ``None`` (unknown: it learns the footholds'
            heights from the touchdowns).
        clearance_m: stepping up or down, how far (m) the swing foot is lifted above the
            higher of its two footholds besides the generator's own lift.
        unknown_lift_m: over unknown ground, how much higher (m) the swing foot is carried
            (the foothold may be that much higher than planned): up by
            :data:`UNKNOWN_LIFT_RISE` of the swing, down again from ``descent_start`` on.
        descent_start: the share of the swing after which the foot only comes down (the
            end of the generator's ``swing_horizontal_window``).
        sole_heel_toe_m: how far the sole reaches behind and ahead of its centre (m): a
            foothold on known terrain is where the whole sole rests
            (:meth:`gait.terrain.Terrain.foothold`).
        rise_share: stepping up, the swing foot reaches its landing's height (plus the
            swing's lift) by this share of the swing: early enough for the toe to clear the
            riser before it comes over it, late enough not to jerk a heavy leg up.
    """

    def __init__(self, terrain: Terrain | None, clearance_m: float = 0.03,
                 unknown_lift_m: float = 0.0, descent_start: float = 1.0,
                 sole_heel_toe_m: tuple[float, float] = (0.09, 0.13),
                 rise_share: float = 0.5):
        if clearance_m < 0.0 or unknown_lift_m < 0.0:
            raise ValueError(f"clearance_m={clearance_m!r} and unknown_lift_m="
                             f"{unknown_lift_m!r} must be >= 0")
        if terrain is not None:  # known ground: nothing unknown to lift the foot over
            unknown_lift_m = 0.0
        if not UNKNOWN_LIFT_RISE < descent_start <= 1.0 or (
                unknown_lift_m > 0.0 and descent_start == 1.0):
            raise ValueError(f"descent_start={descent_start!r} must be within "
                             f"({UNKNOWN_LIFT_RISE}, 1), or 1 without an unknown_lift_m")
        self.terrain = terrain
        self.clearance_m = clearance_m
        self.unknown_lift_m = unknown_lift_m
        self.descent_start = descent_start
        self.sole_heel_toe_m = tuple(float(v) for v in sole_heel_toe_m)
        if not 0.0 < rise_share <= 1.0:
            raise ValueError(f"rise_share={rise_share!r} must be within (0, 1]")
        self.rise_share = rise_share
        self.reset()

    @classmethod
    def from_options(cls, terrain: Terrain | None, options: dict,
                     sole_heel_toe_m: tuple[float, float] = (0.09, 0.13)) -> GroundOverlay:
        """From a walking generator's settings (:class:`gait.generator.PatternParams`'
        ``step_clearance_m``, ``unknown_ground_lift_m``, ``step_rise_share`` and
        ``swing_horizontal_window``; their defaults where ``options`` leaves them out)."""
        from gait.generator import PatternParams  # its defaults: one place for them

        defaults = PatternParams.__dataclass_fields__
        get = lambda key: options.get(key, defaults[key].default)
        return cls(terrain, float(get("step_clearance_m")), float(get("unknown_ground_lift_m")),
                   float(get("swing_horizontal_window")[1]), sole_heel_toe_m,
                   float(get("step_rise_share")))

    def reset(self) -> None:
        """Both feet on ground of height 0 (where the robot starts)."""
        self.stand_z = np.zeros(2)  # each foot's last foothold height (m)
        self.stand_pitch = np.zeros(2)  # and its slope (rad)
        self._lift_z = np.zeros(2)  # the foothold a swinging foot lifted off from
        self._lift_pitch = np.zeros(2)
        self._swinging = [False, False]  # the plan swings the foot
        self._touched = [True, True]  # the foot touched down since it lifted off
        self._planned = [(0.0, 0.0), (0.0, 0.0)]  # the swing's landing: height, slope
        self._foothold_of = [(None, (0.0, 0.0))] * 2  # each foot's landing pose, foothold
        self._com_step = None  # (support foot, step index) of the step the CoM blends in
        self._com_from = None  # the CoM offset (m) when that step began
        self._com_last = None  # the CoM offset of the last tick

    def foot_landed(self, foot: int, position_m: np.ndarray) -> None:
        """Foot ``foot`` touched down with its sole centre at ``position_m`` (m, world): its
        foothold is that high, sloped as the known terrain is there (flat if unknown)."""
        self.stand_z[foot] = float(position_m[2])
        self._touched[foot] = True
        # the slope it was planned to land on (the sole is held turned to it)
        self.stand_pitch[foot] = self._planned[foot][1] if self.terrain is not None else 0.0

    def landing(self, ref: GaitReference, foot: int) -> tuple[float, float]:
        """Where foot ``foot`` lands next: the ground's height (m) and slope (rad)."""
        if self.terrain is None:  # unknown: at the height of the foot it steps from
            return float(self.stand_z[1 - foot]), 0.0
        pose = tuple(float(v) for v in ref.landing_m[foot])
        if pose != self._foothold_of[foot][0]:  # a landing moves rarely: asked once a pose
            self._foothold_of[foot] = (pose, self.terrain.foothold(*pose,
                                                                    *self.sole_heel_toe_m))
        return self._foothold_of[foot][1]

    def apply(self, ref: GaitReference) -> GaitReference:
        """``ref`` (changed in place, and returned) on the ground."""
        for k in range(2):
            s = float(ref.swing_progress[k])
            if ref.contact[k] or math.isnan(s):
                if self._swinging[k] and not self._touched[k]:  # the plan's touchdown, not
                    # yet the foot's (late): on the planned foothold until it is felt
                    self.stand_z[k], self.stand_pitch[k] = self._planned[k]
                self._swinging[k] = False
                self._lift_z[k], self._lift_pitch[k] = self.stand_z[k], self.stand_pitch[k]
                foothold, lift = np.array([self.stand_z[k], 0.0, 0.0]), np.zeros(3)
                ref.landing_z_m[k], ref.feet_pitch_rad[k] = self.stand_z[k], self.stand_pitch[k]
            else:
                z1, pitch1 = self.landing(ref, k)
                if not self._swinging[k]:  # lift-off
                    self._swinging[k], self._touched[k] = True, False
                self._planned[k] = (z1, pitch1)
                foothold, lift, share = self._swing_offset(k, s, float(ref.swing_rate_per_s[k]),
                                                           z1)
                ref.landing_z_m[k] = z1
                ref.feet_pitch_rad[k] = self._lift_pitch[k] + share * (pitch1 - self._lift_pitch[k])
            ref.feet_pos_m[k, 2] += foothold[0] + lift[0]  # foothold: (height, rate, acc)
            ref.feet_vel_m_s[k, 2] += foothold[1] + lift[1]
            ref.feet_acc_m_s2[k, 2] += foothold[2] + lift[2]
        com = self._com_offset(ref)
        ref.com_m[2] += com[0]
        ref.com_vel_m_s[2] += com[1]
        ref.com_acc_m_s2[2] += com[2]
        return ref

    def _com_offset(self, ref: GaitReference) -> np.ndarray:
        """The CoM's height offset (m), its rate and acceleration: from where it was when
        the step began to the support foot's foothold height over the double support and
        the first :data:`COM_RISE_SHARE` of the single support (the new stance leg lifts or lowers
        the body as the weight comes onto it); stepping down, lowered further in the single
        support toward the landing (:data:`STEP_DOWN_LOWERING`); standing, the feet's
        mean."""
        k = ref.support_foot
        if k < 0:
            self._com_step, self._com_last = None, float(np.mean(self.stand_z))
            return np.array([self._com_last, 0.0, 0.0])
        if (k, ref.step_index) != self._com_step:  # a new step: blend on from where it is
            self._com_step = (k, ref.step_index)
            self._com_from = (self._com_last if self._com_last is not None
                              else float(self.stand_z[1 - k]))
        z_new = float(self.stand_z[k])
        rise_s = ref.double_support_s + COM_RISE_SHARE * ref.single_support_s
        b, db, ddb = blend(ref.phase_time_s / rise_s, 0.0, 1.0)
        dz = z_new - self._com_from
        out = np.array([self._com_from + dz * b, dz * db / rise_s, dz * ddb / rise_s**2])
        swing = 1 - k
        s = float(ref.swing_progress[swing])
        drop = float(ref.landing_z_m[swing]) - z_new
        if drop < 0.0 and not math.isnan(s):
            rate = float(ref.swing_rate_per_s[swing])
            b, db, ddb = blend(s, 0.0, 1.0)
            out += STEP_DOWN_LOWERING * drop * np.array([b, db * rate, ddb * rate * rate])
        self._com_last = float(out[0])
        return out

    def _swing_offset(self, k: int, s: float, rate: float, z1: float
                      ) -> tuple[np.ndarray, np.ndarray, float]:
        """At swing progress ``s`` toward a landing at height ``z1``: the height offset of
        the swing foot's foothold (m, its rate and acceleration), the extra lift over the
        step's edge (the same) and the share of the height change done."""
        z0 = float(self._lift_z[k])
        b, db, ddb = (blend(s, 0.0, self.rise_share) if z1 >= z0 else
                      blend(s, max(self.descent_start - DESCENT_LEAD, 0.0), 1.0))
        dz = z1 - z0
        foothold = np.array([z0 + dz * b, dz * db * rate, dz * ddb * rate * rate])
        lift = np.zeros(3)
        if abs(dz) > 1e-3:  # over the step's edge: a lift of its own, in the swing's time
            lift += lift_bump(self.clearance_m, 1.0 / rate, s / rate)
        if self.unknown_lift_m > 0.0:  # up early, down only after the horizontal motion
            up = blend(s, 0.0, UNKNOWN_LIFT_RISE)
            down = blend(s, self.descent_start, 1.0)  # descent_start < 1 here
            h = self.unknown_lift_m
            lift += (h * (up[0] - down[0]), h * (up[1] - down[1]) * rate,
                     h * (up[2] - down[2]) * rate * rate)
        return foothold, lift, b

