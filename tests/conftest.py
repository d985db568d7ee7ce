# SPDX-License-Identifier: Apache-2.0
import numpy as np
import pytest

from models import get_robot_spec
from wbc.control.robot_model import RobotModel


@pytest.fixture(scope="session")
def spec():
    return get_robot_spec("biped130")


@pytest.fixture(scope="session")
def robot(spec):
    return RobotModel(spec)


def random_configuration(robot: RobotModel, rng: np.random.Generator) -> np.ndarray:
    """A random base pose and joint positions within the joint ranges."""
    limits = robot.spec.joint_limits()
    lo = dict(zip(robot.spec.actuated_joints, limits.position_min_rad))
    hi = dict(zip(robot.spec.actuated_joints, limits.position_max_rad))
    q = np.empty(robot.nq)
    q[0:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] = [rng.uniform(lo[j], hi[j]) for j in robot.joint_names]
    return q


def balance_loop(spec, robot, pushes=(), ticks: int = 0):
    """A simulator and a balance controller (default parameters) standing from the nominal
    pose, after ``ticks`` closed-loop ticks under ``pushes``; returns ``(sim, controller)``."""
    from wbc.control.controller import BalanceController, BalanceParams
    from wbc.sim import Simulator

    sim = Simulator(spec, robot.joint_names, pushes=tuple(pushes))
    sim.reset(robot.nominal_configuration())
    controller = BalanceController(robot, BalanceParams(), None, sim.control_period_s)
    controller.reset(sim.measure())
    for _ in range(ticks):
        sim.step(controller.compute(sim.measure()).torque_nm)
    return sim, controller
