# SPDX-License-Identifier: Apache-2.0
"""The MuJoCo <-> Pinocchio state mapping round-trips and agrees on point velocities."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from conftest import random_configuration

from wbc.control.small_math import quat_wxyz_to_matrix
from wbc.sim import Simulator, SoleBush
from wbc.sim.state_map import StateMap


@pytest.fixture(scope="module")
def sim(spec, robot):
    return Simulator(spec, robot.joint_names)


def test_quaternion_matrix_matches_pinocchio():
    rng = np.random.default_rng(0)
    for _ in range(10):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        expected = pin.Quaternion(quat[0], quat[1], quat[2], quat[3]).toRotationMatrix()
        np.testing.assert_allclose(quat_wxyz_to_matrix(quat), expected, atol=1e-12)


@pytest.mark.parametrize("seed", range(10))
def test_round_trip(robot, sim, seed):
    rng = np.random.default_rng(seed)
    sm = sim.state_map
    q = random_configuration(robot, rng)
    v = rng.normal(size=robot.nv)
    np.testing.assert_allclose(sm.q_from_qpos(sm.qpos_from_q(q)), q, atol=1e-15)
    np.testing.assert_allclose(sm.v_from_qvel(sm.qpos_from_q(q), sm.qvel_from_v(q, v)), v,
                               atol=1e-12)


@pytest.mark.parametrize("seed", range(10))
def test_sole_corner_world_velocity_agrees(robot, sim, seed):
    rng = np.random.default_rng(100 + seed)
    q = random_configuration(robot, rng)
    v = rng.normal(size=robot.nv)
    sm = sim.state_map
    sim.data.qpos[:] = sm.qpos_from_q(q)
    sim.data.qvel[:] = sm.qvel_from_v(q, v)
    mujoco.mj_forward(sim.model, sim.data)
    pin.forwardKinematics(robot.model, robot.data, q, v)
    pin.updateFramePlacements(robot.model, robot.data)
    for foot in robot.spec.feet:
        for corner in foot.corner_frames:
            site = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_SITE, corner)
            vel = np.zeros(6)  # [angular, linear], world orientation, at the site
            mujoco.mj_objectVelocity(sim.model, sim.data, mujoco.mjtObj.mjOBJ_SITE, site, vel, 0)
            v_pin = pin.getFrameVelocity(robot.model, robot.data, robot.frame_id(corner),
                                         pin.LOCAL_WORLD_ALIGNED)
            np.testing.assert_allclose(v_pin.linear, vel[3:], atol=1e-10)
            np.testing.assert_allclose(v_pin.angular, vel[:3], atol=1e-10)


def test_acceleration_mapping_matches_finite_difference(robot, sim):
    """a_from_qacc is the derivative of v_from_qvel along a simulated trajectory."""
    rng = np.random.default_rng(7)
    q = robot.nominal_configuration()
    q[2] += 1.0
    v = rng.normal(size=robot.nv) * 0.5
    sim.reset(q, v)
    sim.model.opt.gravity[:] = 0.0
    sm, d = sim.state_map, sim.data
    mujoco.mj_forward(sim.model, d)
    a = sm.a_from_qacc(d.qpos, d.qvel, d.qacc)
    v0 = sm.v_from_qvel(d.qpos, d.qvel)
    h = 1e-6
    sim.model.opt.timestep = h
    sim.model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    mujoco.mj_step(sim.model, d)
    v1 = sm.v_from_qvel(d.qpos, d.qvel)
    sim.model.opt.timestep = 0.001
    sim.model.opt.gravity[:] = [0, 0, -9.81]
    sim.model.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    np.testing.assert_allclose((v1 - v0) / h, a, atol=2e-3 * max(1.0, np.abs(a).max()))


def test_bush_joints_are_invisible_to_the_map(spec, robot):
    sim = Simulator(spec, robot.joint_names, bush=SoleBush())
    assert sim.model.nv == robot.nv + 6
    q = robot.nominal_configuration()
    sim.reset(q)
    np.testing.assert_allclose(sim.state_map.q_from_qpos(sim.data.qpos), q, atol=1e-15)


def test_missing_joint_is_named():
    with pytest.raises(KeyError, match="knee"):
        StateMap.from_tables(["knee"], {"hip": 7}, {"hip": 6}, 8, 7)
