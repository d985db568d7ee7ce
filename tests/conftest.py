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


def corner_wrench_map(corners) -> np.ndarray:
    """(6, 3k): the net wrench (force; moment about the origin) of forces at the corners,
    written out for the tests (independently of wbc.control.qp)."""
    corners = np.asarray(corners, float).reshape(-1, 3)
    A = np.zeros((6, 3 * len(corners)))
    for i, c in enumerate(corners):
        A[:3, 3 * i:3 * i + 3] = np.eye(3)
        A[3:, 3 * i:3 * i + 3] = [[0, -c[2], c[1]], [c[2], 0, -c[0]], [-c[1], c[0], 0]]
    return A


def friction_pyramid_rows(k: int, mu: float) -> np.ndarray:
    """(4k, 3k) ``P`` with ``P f <= 0``: each of ``k`` corner forces within
    ``|f_x|, |f_y| <= mu f_z``."""
    rows = []
    for i in range(k):
        for t in (0, 1):
            for sign in (1.0, -1.0):
                row = np.zeros(3 * k)
                row[3 * i + t], row[3 * i + 2] = sign, -mu
                rows.append(row)
    return np.array(rows)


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


def assert_mujoco_and_pinocchio_agree(robot: RobotModel, sim, q: np.ndarray, v: np.ndarray,
                                      sites, rel: float = 1e-9) -> None:
    """At state ``(q, v)``: the CoM, the Jacobians of ``sites`` and the mass matrix of
    Pinocchio (``robot``) and MuJoCo (``sim``, through its state map) agree to ``rel`` of
    their scale."""
    import mujoco
    import pinocchio as pin

    def close(a, b):
        np.testing.assert_allclose(a, b, rtol=0, atol=rel * max(1.0, float(np.max(np.abs(b)))))

    sim.data.qpos[:] = sim.state_map.qpos_from_q(q)
    sim.data.qvel[:] = sim.state_map.qvel_from_v(q, v)
    mujoco.mj_forward(sim.model, sim.data)
    m, d, model, data = sim.model, sim.data, robot.model, robot.data
    close(pin.centerOfMass(model, data, q), d.subtree_com[sim._id["root"]])
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    t = sim.state_map.velocity_jacobian(q)
    for site in sites:
        site_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, site)
        jac_pos, jac_rot = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jac_pos, jac_rot, site_id)
        j_pin = pin.getFrameJacobian(model, data, robot.frame_id(site), pin.LOCAL_WORLD_ALIGNED)
        close(j_pin[:3], jac_pos @ t)
        close(j_pin[3:], jac_rot @ t)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    mass_pin = pin.crba(model, data, q)
    close(np.triu(mass_pin) + np.triu(mass_pin, 1).T, t.T @ full @ t)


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
