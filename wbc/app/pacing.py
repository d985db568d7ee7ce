# SPDX-License-Identifier: Apache-2.0
"""A closed loop held to the wall clock (``wbc run --realtime``): tick ``k`` of the control
period ``T`` ends no earlier than ``k T`` after the start, as on a robot, so what the loop
does late shows: a tick that ends past its slot is a deadline miss, and a planner answer that
has not come is used when it comes (``gait.planner``, ``paced``)."""

from __future__ import annotations

import time
from typing import Any

__all__ = ["WallClockPacer"]


class WallClockPacer:
    """Sleeps each tick out to its slot of the wall clock and counts the ticks that end
    past it. After a miss the slots start again from then (the loop does not race to catch
    up, as a robot's would not).

    Args:
        period_s: the control period (s).
    """

    def __init__(self, period_s: float):
        if not period_s > 0.0:
            raise ValueError(f"period_s must be positive, got {period_s!r}")
        self.period_s = float(period_s)
        self.deadline_misses = 0
        self.worst_overrun_s = 0.0
        self.ticks = 0
        self._anchor = time.perf_counter()
        self._slot = 0

    def start(self) -> None:
        """The first tick starts now."""
        self._anchor, self._slot = time.perf_counter(), 0

    def end_tick(self) -> None:
        """The tick's work is done: wait for its slot's end, or count the miss."""
        self.ticks += 1
        self._slot += 1
        deadline = self._anchor + self._slot * self.period_s
        now = time.perf_counter()
        if now > deadline:
            self.deadline_misses += 1
            self.worst_overrun_s = max(self.worst_overrun_s, now - deadline)
            self._anchor, self._slot = now, 0
        else:
            time.sleep(deadline - now)

    def summary(self) -> dict[str, Any]:
        """The summary's ``realtime`` entry: ticks run, deadline misses, the worst overrun
        (ms)."""
        return {"ticks": self.ticks, "deadline_misses": self.deadline_misses,
                "worst_overrun_ms": self.worst_overrun_s * 1e3,
                "period_ms": self.period_s * 1e3}
