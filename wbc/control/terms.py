# SPDX-License-Identifier: Apache-2.0
"""Acceleration tasks declared in one place: a term says its name, its rows, its weight and
its gains, and computes, every tick, its Jacobian ``J`` (rows over the joint accelerations),
its drift ``Jdot v`` and the acceleration it asks for; the QP then weighs
``|J qdd + Jdot v - a_des|^2``.

:func:`default_terms` is the one list the controller builds its QP's general tasks from: the
CoM height and the yaw momentum, then one term per ``[tasks.NAME]`` table of the scenario (or
the robot spec), of the kind its ``kind`` key names (:data:`TERM_KINDS`;
:func:`register_term` adds a kind). The feet, the upper body and the flywheel's reference are
tasks of the paper's structure, written by :mod:`wbc.control.task_targets` and
:mod:`wbc.control.moment_split`.

A term also gives its task-space velocity ``J v`` (and, for a position task, its position)
as functions of the configuration, so that a test checks its Jacobian and drift against
finite differences (``tests/test_terms.py``). Frames: world; ``LOCAL_WORLD_ALIGNED``
quantities; SI units.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from gait.reference import GaitReference
from wbc.control.balance_params import QpTaskGains
from wbc.control.dynamics import RobotDynamics
from wbc.control.qp.formulation import QpWeights
from wbc.control.robot_model import RobotModel
from wbc.errors import ConfigError

__all__ = ["ComHeightTask", "FramePositionTask", "TERM_KINDS", "Term", "TickState",
           "YawMomentumTask", "default_terms", "register_term"]

_LWA = pin.LOCAL_WORLD_ALIGNED


@dataclass
class TickState:
    """What a term reads in a tick: the estimated configuration ``q`` (nq) and velocity ``v``
    (nv), the rigid-body quantities ``dyn`` of that state (one Pinocchio pass with the joint
    accelerations at zero: every frame's Jacobian and classical acceleration are there), the
    gait's reference ``ref`` and the CoM reference ``com_ref`` (m, world: the gait's, moved
    with the model pendulum)."""

    q: np.ndarray
    v: np.ndarray
    dyn: RobotDynamics
    ref: GaitReference | None = None
    com_ref: np.ndarray | None = None


class Term(Protocol):
    """An acceleration task (see the module docstring)."""

    name: str
    n_rows: int
    weight: float

    def reset(self, state: TickState) -> None:
        """Called when the controller resets (a task that holds a pose takes it here)."""

    def rows(self, state: TickState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``J`` (n_rows, nv), the drift ``Jdot v`` (n_rows,) and the desired acceleration
        (n_rows,)."""

    def velocity(self, robot: RobotModel, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The task-space velocity ``J(q) v`` computed directly (for the tests' finite
        differences)."""


class ComHeightTask:
    """The CoM's height follows the reference's (a PD on it with the reference's
    acceleration as feed-forward), on the centroidal momentum: ``J = A_g[2]`` (kg m/s per
    unit ``qdd``), the desired rate ``m (z'' + kp (z_ref - z) + kd (z'_ref - z'))`` (N)."""

    name, n_rows = "com_height", 1

    def __init__(self, mass_kg: float, weight: float, kp: float, kd: float):
        self.mass, self.weight, self.kp, self.kd = mass_kg, weight, kp, kd

    def reset(self, state: TickState) -> None:
        pass

    def rows(self, state: TickState):
        dyn, ref = state.dyn, state.ref
        acc = (ref.com_acc_m_s2[2] + self.kp * (state.com_ref[2] - dyn.com[2])
               + self.kd * (ref.com_vel_m_s[2] - dyn.com_vel[2]))
        return dyn.centroidal_map[2:3], dyn.centroidal_drift[2:3], np.array([self.mass * acc])

    def velocity(self, robot: RobotModel, q, v):
        return pin.computeCentroidalMap(robot.model, robot.model.createData(), q)[2:3] @ v


class YawMomentumTask:
    """The centroidal angular momentum about the vertical damped to zero: ``J = A_g[5]``,
    the desired rate ``-2 h_yaw`` (Nm)."""

    name, n_rows = "yaw_momentum", 1

    def __init__(self, weight: float):
        self.weight = weight

    def reset(self, state: TickState) -> None:
        pass

    def rows(self, state: TickState):
        ag, drift = state.dyn.centroidal_map, state.dyn.centroidal_drift
        return ag[5:6], drift[5:6], np.array([-2.0 * (ag[5] @ state.v)])

    def velocity(self, robot: RobotModel, q, v):
        return pin.computeCentroidalMap(robot.model, robot.model.createData(), q)[5:6] @ v


class LiftOffMomentumTask:
    """The whole body's angular momentum about its CoM, about world x and y, steered in
    support to the gait model's (``ref.angular_momentum_nms``): ``J = A_g[3:5]``, the rate
    ``L'_plan + k (L_plan - L)`` (Nm), so that the robot lifts off with the momentum the
    plan has; in flight (no foot planned down) the rate asked is zero, which the robot's
    momentum, conserved there, has anyway."""

    name, n_rows = "liftoff_momentum", 2

    def __init__(self, weight: float, rate_1_s: float):
        self.weight, self.k = weight, rate_1_s

    def reset(self, state: TickState) -> None:
        pass

    def rows(self, state: TickState):
        ag, drift, ref = state.dyn.centroidal_map, state.dyn.centroidal_drift, state.ref
        if ref is None or not ref.contact.any():
            return ag[3:5], drift[3:5], np.zeros(2)
        momentum = ag[3:5] @ state.v
        return ag[3:5], drift[3:5], (ref.angular_momentum_rate_nm[:2]
                                     + self.k * (ref.angular_momentum_nms[:2] - momentum))

    def velocity(self, robot: RobotModel, q, v):
        return pin.computeCentroidalMap(robot.model, robot.model.createData(), q)[3:5] @ v


class FramePositionTask:
    """A point fixed in a frame (``offset_m`` in the frame's axes) held at a target: where it
    is when the controller resets, moved by ``target_offset_m`` (world axes). A PD with gains
    ``kp`` (1/s^2) and ``kd`` (1/s) on the point's position (m, world).

    Scenario table (``[tasks.NAME]``): ``kind = "frame_position"``, ``frame``, and optionally
    ``offset_m``, ``target_offset_m``, ``weight``, ``kp``, ``kd``.
    """

    n_rows = 3

    def __init__(self, name: str, robot: RobotModel, frame: str,
                 offset_m=(0.0, 0.0, 0.0), target_offset_m=(0.0, 0.0, 0.0),
                 weight: float = 1.0, kp: float = 100.0, kd: float = 20.0):
        self.name, self.frame = name, frame
        self.frame_id = robot.frame_id(frame)
        self.offset = np.asarray(offset_m, float).reshape(3)
        self.target_offset = np.asarray(target_offset_m, float).reshape(3)
        self.weight, self.kp, self.kd = float(weight), float(kp), float(kd)
        self.target = np.zeros(3)

    def reset(self, state: TickState) -> None:
        self.target = self.position(state.dyn) + self.target_offset

    def position(self, dyn: RobotDynamics) -> np.ndarray:
        """The point's position (m, world) at ``dyn``'s state."""
        pose = pin.updateFramePlacement(dyn.model, dyn.data, self.frame_id)
        return pose.translation + pose.rotation @ self.offset

    def rows(self, state: TickState):
        model, data = state.dyn.model, state.dyn.data
        # the tick's pass places the joints; this frame's placement is this task's to update
        pose = pin.updateFramePlacement(model, data, self.frame_id)
        arm = pose.rotation @ self.offset  # the point from the frame's origin (world axes)
        jac = pin.getFrameJacobian(model, data, self.frame_id, _LWA)
        motion = pin.getFrameVelocity(model, data, self.frame_id, _LWA)
        drift = pin.getFrameClassicalAcceleration(model, data, self.frame_id, _LWA)
        w = motion.angular
        # p = o + arm: p' = o' + w x arm; p'' at qdd = 0 = o'' + w' x arm + w x (w x arm)
        J = jac[:3] - pin.skew(arm) @ jac[3:]
        position = pose.translation + arm
        velocity = motion.linear + np.cross(w, arm)
        jdot_v = drift.linear + np.cross(drift.angular, arm) + np.cross(w, np.cross(w, arm))
        acc = self.kp * (self.target - position) - self.kd * velocity
        return J, jdot_v, acc

    def velocity(self, robot: RobotModel, q, v):
        data = robot.model.createData()
        pin.forwardKinematics(robot.model, data, q, v)
        pin.updateFramePlacements(robot.model, data)
        motion = pin.getFrameVelocity(robot.model, data, self.frame_id, _LWA)
        arm = data.oMf[self.frame_id].rotation @ self.offset
        return motion.linear + np.cross(motion.angular, arm)

    def position_at(self, robot: RobotModel, q) -> np.ndarray:
        """The point's position (m, world) at configuration ``q`` (for the tests)."""
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, q)
        pose = data.oMf[self.frame_id]
        return pose.translation + pose.rotation @ self.offset


TermFactory = Callable[..., Term]
TERM_KINDS: dict[str, TermFactory] = {"frame_position": FramePositionTask}
"""The kinds of term a ``[tasks.NAME]`` table may name: ``kind -> factory(name, robot,
**table)``."""


def register_term(kind: str, factory: TermFactory) -> None:
    """Make ``kind`` a term a ``[tasks.NAME]`` table can name (``factory(name, robot,
    **the table's other keys)``)."""
    TERM_KINDS[kind] = factory


def default_terms(robot: RobotModel, params: QpTaskGains, weights: QpWeights,
                  tables: Mapping[str, Mapping[str, Any]] | None = None) -> list[Term]:
    """The QP's general acceleration tasks: the CoM height and the yaw momentum (weights
    :class:`~wbc.control.qp.formulation.QpWeights`, gains
    :class:`~wbc.control.balance_params.QpTaskGains`), then one
    term per table of ``tables`` (``{name: {"kind": ..., ...}}``)."""
    terms: list[Term] = [ComHeightTask(robot.mass_kg, weights.com_height, params.com_height_kp,
                                       params.com_height_kd),
                         YawMomentumTask(weights.yaw_momentum)]
    if params.momentum_weight > 0:
        terms.append(LiftOffMomentumTask(params.momentum_weight, params.momentum_rate_1_s))
    for name, table in (tables or {}).items():
        table = dict(table)
        kind = table.pop("kind", None)
        if kind not in TERM_KINDS:
            raise ConfigError(f"tasks.{name}: kind {kind!r} is not a known task; known: "
                              f"{sorted(TERM_KINDS)} (a kind of your own: register_term in a "
                              "file given to wbc run --task-module)")
        try:
            terms.append(TERM_KINDS[kind](name, robot, **table))
        except TypeError as exc:
            raise ConfigError(f"tasks.{name} ({kind}): {exc}") from None
    names = [t.name for t in terms]
    if len(set(names)) != len(names):
        raise ConfigError(f"two tasks share a name: {names}")
    return terms
