# SPDX-License-Identifier: Apache-2.0
"""The simulator harness: sensors, pushes and the compliant sole behave physically."""

import mujoco
import numpy as np
import pytest

from wbc.control.joint_pd import JointPdController
from wbc.sim import Simulator, SoleBush
from wbc.sim.push import Push

G = 9.81


def _hold_nominal(sim, robot, seconds):
    q0 = robot.nominal_configuration()
    sim.reset(q0)
    pd = JointPdController(q0[7:], 3000.0, 60.0, sim.actuator_torque_limits())
    for _ in range(int(seconds / sim.control_period_s)):
        sim.step(pd.compute(sim.measure()).torque_nm)
    return sim.measure()


def _cop_world(sim, meas):
    """Net centre of pressure on the ground plane (z = 0) from the two six-axis sensors."""
    d = sim.data
    force, moment = np.zeros(3), np.zeros(3)
    for foot, ft in zip(sim.spec.feet, (meas.ft_left, meas.ft_right)):
        site = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_SITE, foot.ft_site)
        rot, pos = d.site_xmat[site].reshape(3, 3), d.site_xpos[site]
        f = rot @ ft.force_n
        force += f
        moment += rot @ ft.torque_nm + np.cross(pos, f)  # about the world origin
    # moment about p = (px, py, 0): m - p x f has zero horizontal part at the CoP
    return np.array([-moment[1] / force[2], moment[0] / force[2]]), force


def test_pd_stand_sensors_carry_the_weight(spec, robot):
    sim = Simulator(spec, robot.joint_names)
    meas = _hold_nominal(sim, robot, 2.0)
    fz = meas.ft_left.force_n[2] + meas.ft_right.force_n[2]
    assert fz == pytest.approx(robot.mass_kg * G, rel=0.01)
    cop, _ = _cop_world(sim, meas)
    corners = robot.corner_positions_world(sim.truth().q)
    assert corners[:, 0].min() < cop[0] < corners[:, 0].max()
    left_y, right_y = sim.truth().sole_center_world[:, 1]
    assert right_y < cop[1] < left_y
    # the IMU at rest reads gravity as +z specific force, and no rotation
    assert meas.accel_m_s2 == pytest.approx([0, 0, G], abs=0.1)
    assert np.abs(meas.gyro_rad_s).max() < 1e-2


def test_push_changes_momentum_by_impulse_at_requested_height(spec, robot):
    force, duration, height = 80.0, 0.1, 1.14
    push = Push(force_n=force, direction_deg=0.0, height_m=height, start_s=0.05,
                duration_s=duration)
    sim = Simulator(spec, robot.joint_names, gravity=False, pushes=(push,))
    q0 = robot.nominal_configuration()
    q0[2] += 0.5  # floating, away from the floor
    sim.reset(q0)
    m, d = sim.model, sim.data
    root = sim._id["root"]

    def momenta():
        mujoco.mj_subtreeVel(m, d)
        mass = m.body_subtreemass[root]
        lin = mass * d.subtree_linvel[root]
        ang = d.subtree_angmom[root] + np.cross(d.subtree_com[root], lin)  # about the origin
        return lin, ang

    lin0, ang0 = momenta()
    point_z = []
    zero = np.zeros(robot.n_joints)
    for _ in range(250):
        if push.is_active(sim.time_s):
            point_z.append(height)
        sim.step(zero)
    lin1, ang1 = momenta()
    impulse = force * duration
    assert (lin1 - lin0)[0] == pytest.approx(impulse, rel=0.01)
    assert abs((lin1 - lin0)[1]) < 1e-3 * impulse
    # for a force along +x at height z: d(L_y)/dt = z F (about the origin, y of the point ~ 0)
    lever = (ang1 - ang0)[1] / impulse
    assert lever == pytest.approx(height, rel=0.01)


def test_push_direction_and_window():
    push = Push(force_n=10.0, direction_deg=90.0, start_s=1.0, duration_s=0.5)
    np.testing.assert_allclose(push.force_world(1.2), [0.0, 10.0, 0.0], atol=1e-12)
    assert not push.force_world(0.99).any()
    assert not push.force_world(1.5).any()


def test_compliant_sole_deflects_as_its_stiffness_predicts(spec, robot):
    bush = SoleBush(vertical_stiffness_n_m=1.0e5, vertical_damping_n_s_m=2.0e3)
    sim = Simulator(spec, robot.joint_names, bush=bush)
    meas = _hold_nominal(sim, robot, 2.0)
    for foot, ft in zip(spec.feet, (meas.ft_left, meas.ft_right)):
        joint = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_JOINT,
                                  f"{foot.sole_frame}_bush_z")
        deflection = sim.data.qpos[sim.model.jnt_qposadr[joint]]  # + = compressed
        predicted = ft.force_n[2] / bush.vertical_stiffness_n_m
        assert predicted > 1e-3  # about 2.4 mm under half the weight
        assert deflection == pytest.approx(predicted, rel=0.03)


def test_rigid_sole_has_no_bush(spec, robot):
    sim = Simulator(spec, robot.joint_names)
    assert sim.model.nv == robot.nv
