# SPDX-License-Identifier: Apache-2.0
"""When the virtual moment replans a gait (Sec. VI-B), the same for walking and running.

``M_virtual`` (the model ZMP control's pendulum part, handed to the gait) always moves the
model's pendulum; only a moment whose norm exceeds ``deadband_nm`` starts periodic replans
(every ``period_s``), and for ``hold_s`` after the last such moment smaller ones keep them
going, so that the recovery from a push, whose moments fall below the deadband before the
pendulum is back, replans as it would without a deadband; calm walking's fraction of a
newton-metre does not replan every 20 ms.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["VirtualMomentReplans"]


class VirtualMomentReplans:
    """The replan policy of a generator's virtual moment.

    Args:
        deadband_nm: the largest moment norm (x, y; Nm) that starts no replans.
        hold_s: how long after a moment above it smaller ones still do (s).
        period_s: the replans' period while they are due (s).
        dt_s: the generator's tick (s).
    """

    def __init__(self, deadband_nm: float, hold_s: float, period_s: float, dt_s: float):
        self.deadband_nm, self.period_s, self.dt = deadband_nm, period_s, dt_s
        self.hold_ticks = round(hold_s / dt_s)
        self.acted = False  # a moment since the last replan called for one
        self.last_replan_tick = 0
        self._hold_until_tick = -1

    def acting(self, m_virtual_nm: np.ndarray | None, tick: int) -> bool:
        """Whether ``m_virtual_nm`` acts on the pendulum at ``tick`` (it is finite and not
        zero; a NaN moment counts as zero), and whether it calls for replans (:attr:`acted`)."""
        if m_virtual_nm is None:
            return False
        norm = math.hypot(m_virtual_nm[0], m_virtual_nm[1])
        if not (math.isfinite(norm) and norm > 0.0):
            return False
        if norm > self.deadband_nm:
            self.acted = True
            self._hold_until_tick = tick + self.hold_ticks
        elif tick < self._hold_until_tick:
            self.acted = True
        return True

    def due(self, tick: int) -> bool:
        """A periodic replan is due at ``tick``."""
        return self.acted and (tick - self.last_replan_tick) * self.dt >= self.period_s

    def replanned(self, tick: int) -> None:
        """A replan (of any kind) at ``tick``: the moments so far are planned for."""
        self.acted = False
        self.last_replan_tick = tick
