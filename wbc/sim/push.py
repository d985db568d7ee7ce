# SPDX-License-Identifier: Apache-2.0
"""External pushes, as the paper's experiments give them (force, direction, height, timing)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wbc.errors import ConfigError

__all__ = ["Push"]


@dataclass(frozen=True)
class Push:
    """A horizontal push on the upper body.

    Attributes:
        force_n: magnitude (N), >= 0.
        direction_deg: direction in the ground plane (deg); 0 pushes along +x (the robot's
            forward), 90 along +y (to its left).
        height_m: height above the ground of the point of application (m); the paper uses 1.14.
        start_s: start time (s), >= 0.
        duration_s: duration (s), >= 0.
    """

    force_n: float = 0.0
    direction_deg: float = 0.0
    height_m: float = 1.14
    start_s: float = 1.0
    duration_s: float = 0.1

    def __post_init__(self) -> None:
        for name in ("force_n", "direction_deg", "height_m", "start_s", "duration_s"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ConfigError(f"push.{name} must be finite, got {value!r}")
        for name in ("force_n", "height_m", "start_s", "duration_s"):
            if getattr(self, name) < 0:
                raise ConfigError(f"push.{name} must be >= 0, got {getattr(self, name)!r}")

    def is_active(self, time_s: float) -> bool:
        return self.force_n > 0 and self.start_s <= time_s < self.start_s + self.duration_s

    def force_world(self, time_s: float) -> np.ndarray:
        """Force vector (N, world) at ``time_s``: zero outside the push window."""
        if not self.is_active(time_s):
            return np.zeros(3)
        a = math.radians(self.direction_deg)
        return self.force_n * np.array([math.cos(a), math.sin(a), 0.0])
