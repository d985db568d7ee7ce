# SPDX-License-Identifier: Apache-2.0
"""The MuJoCo harness: the robot simulated (physics, sensors and their errors, pushes), the
MuJoCo <-> Pinocchio state map and video. The only package that imports MuJoCo; the controller
(:mod:`wbc.control`) never sees it."""

import os
import sys

# offscreen rendering (``--video``) on a Linux machine without a display needs EGL; MuJoCo
# reads the choice when it is first imported
if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

from wbc.sim.faults import FailingSolver, Fault
from wbc.sim.model_errors import ModelErrors
from wbc.sim.push import Push
from wbc.sim.simulator import (
    ImuNoise,
    LoadedRobot,
    Simulator,
    SoleBush,
    load_mujoco_model,
    load_robot,
    state_map_for,
)
from wbc.sim.state_map import StateMap
from wbc.sim.video import VideoError, VideoRecorder

__all__ = [
    "FailingSolver", "Fault", "ImuNoise", "LoadedRobot", "ModelErrors", "Push", "Simulator",
    "SoleBush", "StateMap", "VideoError",
    "VideoRecorder", "load_mujoco_model", "load_robot", "state_map_for",
]
