# SPDX-License-Identifier: Apache-2.0
"""What a gait generator offers the controller, whichever it is (walking or running).

The controller reads :meth:`Gait.reference` every tick, hands the model pendulum's moment
back through :meth:`Gait.step`, and asks the generator for the few things only it knows: the
stabilizing gains of its vertical motion (running, Eq. 27/28), the planned vertical force
(the pendulum's friction bound shrinks with it), and it tells the generator where a foot
actually landed. Both :class:`gait.generator.WalkingPatternGenerator` and
:class:`gait.running_generator.RunningPatternGenerator` implement it.
"""

from __future__ import annotations

from typing import Literal, Protocol

import numpy as np

from gait.reference import GaitReference

__all__ = ["Gait", "GaitKind", "step_change_record"]

GaitKind = Literal["walk", "run"]


class Gait(Protocol):
    """A gait generator, as the controller uses it."""

    kind: GaitKind  # "walk" (standing included) or "run"

    @property
    def moving(self) -> bool:
        """Whether the gait walks or runs (``False``: it stands)."""

    @property
    def dcm_target(self) -> np.ndarray:
        """The divergent component the current step's boundary aims at (world x, y, m)."""

    def reference(self) -> GaitReference:
        """This tick's reference (ZMP, CoM, feet, contact, ...)."""

    def step(self, m_virtual_nm: np.ndarray | None = None) -> None:
        """Advance one tick; ``m_virtual_nm`` (x, y, Nm) acts on the model's pendulum."""

    def stop(self) -> None:
        """Slow down and come to stand."""

    def stabilizing_gains(self, design: str, rate_rad_s: float) -> tuple[float, float] | None:
        """The stabilizing gains ``(k_x, k_v)`` this tick calls for (running: Eq. 27 or 28
        along the vertical motion), or ``None``: the controller's fixed gains."""

    def vertical_force_ratio(self) -> float | None:
        """The planned vertical force over the weight (running: zero in flight), or
        ``None``: the weight's."""

    def foot_landed(self, foot: int, position_m: np.ndarray) -> None:
        """A foot touched down at ``position_m`` (world x, y): plans go on from there."""

    def records(self, name: str) -> list[dict]:
        """The generator's records ``name``: ``"step_changes"`` (a walking step's landing or
        duration changed, Sec. VI-A/B) or ``"landing_changes"`` (a running step's landing
        moved); each with its ``step_index``."""


def step_change_record(step_index: int, time_s: float, foot: str, landing_change_m,
                       **details) -> dict:
    """One record of a changed step, walking or running (:meth:`Gait.records`): the step's
    index in its generator, when it changed (s), which foot lands (``"left"``, ``"right"``),
    how far its landing moved (m, world x and y), and what else the generator says of it
    (``details``: a walking step's ``single_support_s``, a running step's ``support_s``,
    ...)."""
    return {"step_index": int(step_index), "time_s": float(time_s), "foot": foot,
            "landing_change_m": [float(x) for x in landing_change_m], **details}
