# SPDX-License-Identifier: Apache-2.0
"""The Unitree G1, built from example-robot-data's URDF (models/g1.py): MuJoCo and Pinocchio,
loaded from the one built MJCF, describe the same robot, and that robot is the URDF's."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from conftest import assert_mujoco_and_pinocchio_agree, random_configuration

from models import get_robot_spec
from models.g1 import g1_urdf_path, urdf_joint_limits
from wbc.control.robot_model import RobotModel
from wbc.sim import Simulator

REL = 1e-9


@pytest.fixture(scope="module")
def g1():
    spec = get_robot_spec("g1")
    robot = RobotModel(spec)
    return spec, robot, Simulator(spec, robot.joint_names)


def _assert_rel(a, b, rel=REL):
    scale = max(1.0, float(np.max(np.abs(b))))
    np.testing.assert_allclose(a, b, rtol=0, atol=rel * scale)


def test_the_g1_is_the_urdfs_robot(g1):
    """Mass and CoM as Pinocchio reads them from the URDF itself, with a free flyer (to 1e-6:
    MuJoCo's MJCF writer keeps six significant digits of each link's inertia); the joint
    limits, efforts and speeds as the URDF gives them."""
    spec, robot, sim = g1
    urdf = pin.buildModelFromUrdf(str(g1_urdf_path()), pin.JointModelFreeFlyer())
    assert robot.mass_kg == pytest.approx(sum(i.mass for i in urdf.inertias), rel=1e-6)
    assert robot.mass_kg == pytest.approx(float(np.sum(sim.model.body_mass)), rel=REL)
    assert robot.nv == sim.model.nv == urdf.nv == 35 and sim.model.nu == 29
    q_urdf = pin.neutral(urdf)
    q = pin.neutral(robot.model)
    for name in robot.joint_names:  # the same joint positions by name
        q_urdf[urdf.joints[urdf.getJointId(name)].idx_q] = 0.3
        q[robot.model.joints[robot.model.getJointId(name)].idx_q] = 0.3
    _assert_rel(pin.centerOfMass(robot.model, robot.data, q),
                pin.centerOfMass(urdf, urdf.createData(), q_urdf), rel=1e-6)
    limits, urdf_limits = spec.joint_limits(), urdf_joint_limits(g1_urdf_path())
    order = spec.actuated_joints
    assert order == tuple(urdf_limits)
    for k, name in enumerate(order):
        lower, upper, effort, speed = urdf_limits[name]
        assert limits.position_min_rad[k] == pytest.approx(lower, abs=1e-4)
        assert limits.position_max_rad[k] == pytest.approx(upper, abs=1e-4)
        assert limits.torque_max_nm[k] == effort and limits.velocity_max_rad_s[k] == speed


def test_the_sole_is_the_urdfs_four_spheres(g1):
    """Four corner contacts per foot on one plane 35 mm below the ankle roll axis, at the
    URDF's sole spheres (0.17 m long, 0.06 m wide at the toe), and nothing else of the foot
    touching the floor."""
    spec, robot, sim = g1
    assert robot.sole_size_m() == pytest.approx((0.17, 0.06), abs=1e-9)
    q = robot.nominal_configuration()
    corners = robot.corner_positions_world(q)
    np.testing.assert_allclose(corners[:, 2], 0.0, atol=1e-9)  # standing flat on the ground
    m = sim.model
    for foot in spec.feet:
        sole = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, foot.sole_frame)
        ankle = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, foot.ankle_frame)
        floor_contacts = [g for g in range(m.ngeom) if m.geom_bodyid[g] in (sole, ankle)
                          and m.geom_contype[g] & 1]  # the floor's conaffinity bit
        assert len(floor_contacts) == 0
        corner_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == sole
                        and m.geom_conaffinity[g] & 1]
        assert len(corner_geoms) == 4 and m.body_mass[sole] == 0.0


@pytest.mark.parametrize("seed", range(8))
def test_com_jacobians_and_mass_matrix_agree(g1, seed):
    """At random configurations: CoM, the sole sites' Jacobians and the mass matrix (armature
    included) of Pinocchio and MuJoCo agree to 1e-9, through the state map."""
    spec, robot, sim = g1
    rng = np.random.default_rng(seed)
    sites = [s for foot in spec.feet for s in (foot.sole_center_frame, foot.ft_site,
                                                *foot.corner_frames)]
    assert_mujoco_and_pinocchio_agree(robot, sim, random_configuration(robot, rng),
                                      rng.normal(size=robot.nv), sites, REL)


@pytest.mark.parametrize("field, value, message", [
    ("upper_body", "chest_link", "body named 'chest_link'"),
    ("gyro_sensor", "imu_gyroscope", "sensor named 'imu_gyroscope'"),
    ("imu_site", "imu_site", "site named 'imu_site'"),
])
def test_a_name_missing_from_the_mujoco_model_is_named(g1, field, value, message):
    """A spec name MuJoCo does not know is an error naming it, never the index -1 (which
    would read the last element's data)."""
    import dataclasses

    from models import ModelError

    spec, robot, _ = g1
    with pytest.raises(ModelError, match=message):
        Simulator(dataclasses.replace(spec, **{field: value}), robot.joint_names)


@pytest.mark.parametrize("change, message", [
    ({"waist_joint": "waist_joint"}, "joint 'waist_joint' not found"),
    ({"leg_joints": ("left_hip_pitch_joint", "left_hip_yaw_joint", "left_knee_joint",
                     "left_ankle_pitch_joint", "left_ankle_roll_joint")}, "not a chain"),
    ({"hip_yaw_joint": "waist_yaw_joint"}, "'waist_yaw_joint' is not one of its leg_joints"),
    ({"ankle_frame": "left_knee_link"}, "does not move with the leg's last joint"),
    ({"corner_frames": ("left_toe_left", "left_heel_left")}, "3 or more corner frames"),
    ({"sole_center_frame": "left_sole_centre"}, "frame 'left_sole_centre' not found"),
])
def test_a_spec_that_does_not_fit_the_model_is_named(g1, change, message):
    """The robot's roles in its spec are checked against the model: a missing joint or frame,
    a leg that is not a chain from the base to its ankle, too few corners."""
    import dataclasses

    from models import ModelError

    spec, _, _ = g1
    if "waist_joint" in change:
        bad = dataclasses.replace(spec, **change)
    else:
        bad = dataclasses.replace(spec, feet=(dataclasses.replace(spec.feet[0], **change),
                                              spec.feet[1]))
    with pytest.raises(ModelError, match=message):
        RobotModel(bad)


def test_each_installation_builds_its_own_mjcf(tmp_path, monkeypatch):
    """The cached MJCF names the meshes of the installation that built it: a second one (here
    the URDF in another folder, its meshes linked there) gets a file of its own whose meshes
    are its own, and the first keeps its file."""
    import models.g1 as g1_module

    monkeypatch.setenv("WBC_MODEL_CACHE", str(tmp_path / "cache"))
    installed = g1_urdf_path()
    first = g1_module.g1_mjcf_path()
    other = tmp_path / "elsewhere" / "robots" / "g1_description"
    (other / "urdf").mkdir(parents=True)
    (other / "urdf" / installed.name).write_text(installed.read_text())
    (other / "meshes").symlink_to(installed.parents[1] / "meshes")
    monkeypatch.setattr(g1_module, "g1_urdf_path", lambda: other / "urdf" / installed.name)
    second = g1_module.g1_mjcf_path()
    assert second != first and first.is_file()
    assert str(other.resolve()) in second.read_text()
    assert str(other.resolve()) not in first.read_text()
    mujoco.MjModel.from_xml_path(str(second))  # its meshes are there
