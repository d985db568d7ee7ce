# SPDX-License-Identifier: Apache-2.0
"""The tick's supervisors: each watches one thing and acts on it, in a module of its own.

Every supervisor has ``reset(...)``, called when the controller resets, and one method the
tick calls at its place in the pipeline (:mod:`wbc.control.controller`):

- :class:`SensorGuard` (``clean``, first): non-finite readings replaced, counted and logged;
  :class:`ForceSensorCheck` (``check``, next): a six-axis sensor reading nothing under a
  foot in support flagged and the model's force used.
  :class:`GyroCheck` (``check``, inside the estimator, which has the legs' kinematics): a
  gyro that disagrees with the stance legs rejected while it does, counted and logged.
- :class:`Touchdown` (``update``, before the QP): which feet support, the plan's or the
  six-axis sensors' when a foot lands early or late; a landed foot is held where it landed.
- :class:`TorqueFallback` (``failed`` / ``solved``, after the solve): the torques sent when
  the QP fails.
- :class:`StepOut` and :class:`StepAtOnce` (``update``, after the gait's tick): a push the
  feet cannot hold handed to the gait, standing (a step out) or walking (the step search
  answers it at once).
"""

from wbc.control.supervisors.fallback import TorqueFallback
from wbc.control.supervisors.sensors import ForceSensorCheck, GyroCheck, SensorGuard
from wbc.control.supervisors.stepping import StepAtOnce, StepOut
from wbc.control.supervisors.touchdown import Touchdown

__all__ = ["ForceSensorCheck", "GyroCheck", "SensorGuard", "StepAtOnce", "StepOut", "TorqueFallback", "Touchdown"]
