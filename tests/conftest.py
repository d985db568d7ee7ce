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
