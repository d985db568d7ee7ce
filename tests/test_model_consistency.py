# SPDX-License-Identifier: Apache-2.0
"""MuJoCo and Pinocchio, loaded from the one MJCF file, describe the same robot."""

import numpy as np
import pinocchio as pin
import pytest
from conftest import assert_mujoco_and_pinocchio_agree, random_configuration

from wbc.sim import Simulator, load_robot

N_CONFIGS = 20
REL = 1e-9


@pytest.fixture(scope="module")
def sim(spec, robot):
    return Simulator(spec, robot.joint_names)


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
    sites = [s for foot in robot.spec.feet for s in (foot.sole_center_frame, *foot.corner_frames)]
    assert_mujoco_and_pinocchio_agree(robot, sim, random_configuration(robot, rng),
                                      rng.normal(size=robot.nv), sites, REL)


def test_one_loader_builds_both_models_from_one_file(spec):
    loaded = load_robot("biped130")
    assert loaded.pinocchio.spec.mjcf_path == loaded.spec.mjcf_path == spec.mjcf_path
    assert loaded.mujoco.nv == loaded.pinocchio.nv
    assert loaded.state_map.joint_names == loaded.pinocchio.joint_names
    assert float(np.sum(loaded.mujoco.body_mass)) == pytest.approx(loaded.pinocchio.mass_kg)


def test_swing_leg_momentum_mass_swings_as_the_leg(robot):
    """The running model's foot mass: a hip pitch rate alone (the rest of the robot still)
    gives the leg's bodies, summed one by one (each turning at the rate and moving at
    w x (r_i - r_hip), about the whole body's CoM), the angular momentum that the mass at the
    sole, moving as the sole point does, has."""
    model, data = robot.model, robot.model.createData()
    q0 = robot.nominal_configuration()
    mass = robot.swing_leg_momentum_mass(q0)
    pin.framesForwardKinematics(model, data, q0)
    com = pin.centerOfMass(model, data, q0)
    hip = model.getJointId(robot.spec.feet[0].pitch_joints[0])
    hip_place = data.oMi[hip]
    axis = hip_place.rotation[:, 1]
    legs = momentum = 0.0
    for j in range(hip, model.njoints):
        if hip not in model.supports[j]:
            continue
        inertia, place = model.inertias[j], data.oMi[j]
        r = place.act(inertia.lever)
        v = np.cross(axis, r - hip_place.translation)
        spin = place.rotation @ inertia.inertia @ place.rotation.T @ axis
        momentum += axis @ (spin + inertia.mass * np.cross(r - com, v))
        legs += inertia.mass
    sole = data.oMf[robot.feet[0].sole_center].translation
    sole_vel = np.cross(axis, sole - hip_place.translation)
    assert mass * (axis @ np.cross(sole - com, sole_vel)) == pytest.approx(momentum, rel=1e-9)
    walking, _ = robot.swing_leg_mass(q0)
    assert 0.0 < mass < legs and mass != pytest.approx(walking, rel=0.05)
