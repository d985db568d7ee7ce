# SPDX-License-Identifier: Apache-2.0
"""A task of your own, in one file and one line: a hand held in front of the pelvis.

The task is a term of :mod:`wbc.control.terms`: it names its rows (3: the hand's position),
its weight and its gains, and every tick gives the QP its Jacobian, its drift and the
acceleration it wants. This one reuses :class:`~wbc.control.terms.FramePositionTask` for the
hand's rows (a point 0.20 m down biped130's forearm) and moves the target with the pelvis:
where the hand is when the controller resets, moved by ``target_offset_m`` in the pelvis's
axes. The line at the bottom makes ``kind = "hand_position"`` a task a scenario can turn on::

    [tasks.left_hand]
    kind = "hand_position"
    side = "left"
    target_offset_m = [0.10, 0.0, 0.10]   # 10 cm forward and up, pelvis axes
    weight = 1000.0                       # against the posture task's pull on the arm

(``tests/test_extend.py`` runs it and checks that the hand gets there.)
"""

from __future__ import annotations

import numpy as np

from wbc.control.terms import FramePositionTask, TickState, register_term

FOREARM = {"left": "l_forearm", "right": "r_forearm"}  # biped130's frames
HAND_IN_FOREARM_M = (0.0, 0.0, -0.20)  # the hand: the forearm's end, in its frame


class HandPositionTask(FramePositionTask):
    """The hand at a point fixed to the pelvis (the floating base's frame), critically
    damped at 5 rad/s by default (``kp`` 1/s^2, ``kd`` 1/s)."""

    def __init__(self, name: str, robot, side: str = "left",
                 target_offset_m=(0.0, 0.0, 0.0), weight: float = 1.0, kp: float = 25.0,
                 kd: float = 10.0):
        super().__init__(name, robot, FOREARM[side], offset_m=HAND_IN_FOREARM_M,
                         weight=weight, kp=kp, kd=kd)
        self.offset_in_pelvis = np.asarray(target_offset_m, float).reshape(3)
        self.target_in_pelvis = np.zeros(3)

    def reset(self, state: TickState) -> None:
        pelvis = state.dyn.data.oMi[1]  # the free flyer's placement
        self.target_in_pelvis = pelvis.actInv(self.position(state.dyn)) + self.offset_in_pelvis

    def rows(self, state: TickState):
        self.target = state.dyn.data.oMi[1].act(self.target_in_pelvis)  # moves with the pelvis
        return super().rows(state)


register_term("hand_position", HandPositionTask)
