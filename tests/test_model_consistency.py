# SPDX-License-Identifier: Apache-2.0
"""MuJoCo and Pinocchio, loaded from the one MJCF file, describe the same robot."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from conftest import random_configuration

from wbc.sim import Simulator, load_robot

N_CONFIGS = 20
REL = 1e-9


@pytest.fixture(scope="module")
def sim(spec, robot):
    return Simulator(spec, robot.joint_names)


def _set_state(sim, q, v):
    sim.data.qpos[:] = sim.state_map.qpos_from_q(q)
    sim.data.qvel[:] = sim.state_map.qvel_from_v(q, v)
    mujoco.mj_forward(sim.model, sim.data)


def _assert_rel(a, b, rel=REL):
    scale = max(1.0, float(np.max(np.abs(b))))
    np.testing.assert_allclose(a, b, rtol=0, atol=rel * scale)


def test_mass_and_dimensions(spec, robot, sim):
    assert robot.mass_kg == pytest.approx(float(np.sum(sim.model.body_mass)), rel=REL)
    assert 48.0 <= robot.mass_kg <= 54.0
    assert robot.nv == sim.model.nv == 25
    assert robot.sole_size_m() == pytest.approx((0.22, 0.12), abs=0.01)


def test_leg_mass_is_about_a_third(spec, robot):
    legs = sum(robot.model.inertias[j].mass for j in range(robot.model.njoints)
               if robot.model.names[j][:2] in ("l_", "r_")
               and not any(a in robot.model.names[j] for a in ("shoulder", "elbow")))
    assert 0.28 <= legs / robot.mass_kg <= 0.40


def test_swing_leg_mass_is_what_follows_the_foot(robot):
    """To first order in a hip pitch rotation of the stance pose, the leg's sum m_i dx_i is
    the swing-leg mass times the sole's dx, and its sum m_i z_i dx_i that mass times its
    height times dx (finite differences on the leg's bodies)."""
    model, data = robot.model, robot.model.createData()
    q0 = robot.nominal_configuration()
    mass, height = robot.swing_leg_mass(q0)
    hip = model.getJointId(robot.spec.feet[0].pitch_joints[0])
    leg = [j for j in range(1, model.njoints) if hip in model.supports[j]]

    def bodies_and_sole(q):
        pin.framesForwardKinematics(model, data, q)
        coms = np.array([data.oMi[j].act(model.inertias[j].lever) for j in leg])
        return coms, data.oMf[robot.feet[0].sole_center].translation.copy()

    coms0, sole0 = bodies_and_sole(q0)
    q = q0.copy()
    q[model.joints[hip].idx_q] += 1e-6
    coms, sole = bodies_and_sole(q)
    masses = np.array([model.inertias[j].mass for j in leg])
    dx = coms[:, 0] - coms0[:, 0]
    assert masses @ dx == pytest.approx(mass * (sole[0] - sole0[0]), rel=1e-4)
    assert masses @ (dx * (coms0[:, 2] - sole0[2])) == pytest.approx(
        mass * height * (sole[0] - sole0[0]), rel=1e-4)
    assert 0.0 < mass < masses.sum() and 0.0 < height < 0.5


@pytest.mark.parametrize("seed", range(N_CONFIGS))
def test_com_jacobians_and_mass_matrix_agree(robot, sim, seed):
    rng = np.random.default_rng(seed)
    q = random_configuration(robot, rng)
    v = rng.normal(size=robot.nv)
    _set_state(sim, q, v)
    m, d = sim.model, sim.data
    model, data = robot.model, robot.data

    _assert_rel(pin.centerOfMass(model, data, q), d.subtree_com[sim._id["root"]])

    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    t = sim.state_map.velocity_jacobian(q)
    for foot in robot.spec.feet:
        for site in (foot.sole_center_frame, *foot.corner_frames):
            site_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, site)
            jac_pos, jac_rot = np.zeros((3, m.nv)), np.zeros((3, m.nv))
            mujoco.mj_jacSite(m, d, jac_pos, jac_rot, site_id)
            j_pin = pin.getFrameJacobian(model, data, robot.frame_id(site),
                                         pin.LOCAL_WORLD_ALIGNED)
            _assert_rel(j_pin[:3], jac_pos @ t)
            _assert_rel(j_pin[3:], jac_rot @ t)

    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    mass_pin = pin.crba(model, data, q)
    mass_pin = np.triu(mass_pin) + np.triu(mass_pin, 1).T
    _assert_rel(mass_pin, t.T @ full @ t)


def test_one_loader_builds_both_models_from_one_file(spec):
    loaded = load_robot("biped130")
    assert loaded.pinocchio.spec.mjcf_path == loaded.spec.mjcf_path == spec.mjcf_path
    assert loaded.mujoco.nv == loaded.pinocchio.nv
    assert loaded.state_map.joint_names == loaded.pinocchio.joint_names
    assert float(np.sum(loaded.mujoco.body_mass)) == pytest.approx(loaded.pinocchio.mass_kg)
