# SPDX-License-Identifier: Apache-2.0
"""The controller's model of the robot: a Pinocchio model built from the spec's MJCF file."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from models import ModelError, ModelFileNotFoundError, RobotSpec

__all__ = ["FootFrames", "RobotModel"]


@dataclass(frozen=True)
class FootFrames:
    """Pinocchio frame ids of one foot."""

    side: str
    ankle: int
    sole: int
    sole_center: int
    corners: tuple[int, int, int, int]
    ft_sensor: int


class RobotModel:
    """Pinocchio model and data of a robot, with the spec's frames resolved to ids.

    Attributes:
        spec: the robot spec.
        model, data: Pinocchio model and a data buffer owned by this object.
        feet: (left, right) :class:`FootFrames`.
        upper_body_frame, imu_frame: frame ids of the controlled upper body and of the IMU.
        joint_names: actuated joints in ``q[7:]`` order (the command order of the controller).
        mass_kg: total mass.
    """

    def __init__(self, spec: RobotSpec):
        self.spec = spec
        if not spec.mjcf_path.is_file():
            raise ModelFileNotFoundError(f"model file not found: {spec.mjcf_path}")
        self.model = pin.buildModelFromMJCF(str(spec.mjcf_path))
        self.data = self.model.createData()
        if self.model.njoints < 2 or self.model.joints[1].shortname() != "JointModelFreeFlyer":
            raise ModelError(f"{spec.mjcf_path}: the root body {spec.root_body!r} needs a free "
                             "joint (the floating base)")
        self.joint_names = tuple(self.model.names[j] for j in range(2, self.model.njoints))
        if set(self.joint_names) != set(spec.actuated_joints):
            raise ModelError(
                f"{spec.mjcf_path}: model joints {sorted(self.joint_names)} differ from the spec's "
                f"{sorted(spec.actuated_joints)}"
            )
        self._check_roles()
        self.feet = tuple(self._foot_frames(f) for f in spec.feet)
        self.upper_body_frame = self.frame_id(spec.upper_body)
        self.imu_frame = self.frame_id(spec.imu_site)
        self.mass_kg = float(sum(inertia.mass for inertia in self.model.inertias))
        nominal = dict(spec.nominal_joint_positions_rad)
        self._nominal_joints = np.array([nominal.get(j, 0.0) for j in self.joint_names])

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    def joint_id(self, name: str) -> int:
        """Joint id by name; raises ``ModelError`` naming a joint the model lacks."""
        if not self.model.existJointName(name):
            raise ModelError(f"joint {name!r} not found in {self.spec.mjcf_path}")
        return self.model.getJointId(name)

    def _check_roles(self) -> None:
        """The spec's joint roles exist and fit the model: the waist joint, and each leg a
        chain from the floating base down to its ankle frame's joint holding its pitch joints
        and hip yaw."""
        spec, model = self.spec, self.model
        self.waist_joint = self.joint_id(spec.waist_joint)
        for foot in spec.feet:
            chain = [self.joint_id(j) for j in foot.leg_joints]
            for name in (*foot.pitch_joints, foot.hip_yaw_joint):
                if name not in foot.leg_joints:
                    raise ModelError(f"{spec.name}: {foot.side} leg: joint {name!r} is not one "
                                     f"of its leg_joints {foot.leg_joints}")
            parents = [model.parents[j] for j in chain]
            if parents != [1, *chain[:-1]]:
                raise ModelError(f"{spec.name}: {foot.side} leg_joints {foot.leg_joints} are not "
                                 "a chain from the floating base down")
            if model.frames[self.frame_id(foot.ankle_frame)].parentJoint != chain[-1]:
                raise ModelError(f"{spec.name}: {foot.side} ankle frame {foot.ankle_frame!r} "
                                 f"does not move with the leg's last joint {foot.leg_joints[-1]!r}")
            if len(foot.corner_frames) < 3:
                raise ModelError(f"{spec.name}: {foot.side} foot needs 3 or more corner frames, "
                                 f"got {foot.corner_frames}")

    def leg_velocity_indices(self, foot: int) -> np.ndarray:
        """The velocity indices (into ``v``) of leg ``foot``'s joints, hip down."""
        return np.array([self.model.joints[self.model.getJointId(j)].idx_v
                         for j in self.spec.feet[foot].leg_joints])

    def frame_id(self, name: str) -> int:
        """Frame id by name; raises ``ModelError`` naming a frame the model lacks."""
        if not self.model.existFrame(name):
            raise ModelError(f"frame {name!r} not found in {self.spec.mjcf_path}")
        return self.model.getFrameId(name)

    def _foot_frames(self, foot) -> FootFrames:
        return FootFrames(
            side=foot.side,
            ankle=self.frame_id(foot.ankle_frame),
            sole=self.frame_id(foot.sole_frame),
            sole_center=self.frame_id(foot.sole_center_frame),
            corners=tuple(self.frame_id(c) for c in foot.corner_frames),
            ft_sensor=self.frame_id(foot.ft_site),
        )

    def leg_segments_m(self) -> tuple[float, float]:
        """(thigh, shank) lengths (m) of the left leg: hip pitch to knee and knee to ankle
        pitch axes, from the model's joint placements."""
        data = self.model.createData()
        pin.forwardKinematics(self.model, data, pin.neutral(self.model))
        hip, knee, ankle = (data.oMi[self.model.getJointId(j)].translation
                            for j in self.spec.feet[0].pitch_joints)
        return float(np.linalg.norm(knee - hip)), float(np.linalg.norm(ankle - knee))

    def upper_body_inertia(self, q: np.ndarray) -> np.ndarray:
        """Inertia (kg m^2) of the upper body (the waist joint's subtree) about the waist
        joint, about the world's x and y, at configuration ``q``: the flywheel's (Sec. VI-C)."""
        model = self.model
        data = model.createData()
        pin.crba(model, data, q, pin.Convention.WORLD)
        joint = self.waist_joint
        ycrb = data.oYcrb[joint]
        arm = ycrb.lever - data.oMi[joint].translation
        inertia = ycrb.inertia + ycrb.mass * (arm @ arm * np.eye(3) - np.outer(arm, arm))
        return np.array([inertia[0, 0], inertia[1, 1]])

    def swing_leg_mass(self, q: np.ndarray) -> tuple[float, float]:
        """The part of the left leg's mass that moves with its foot, and that part's height
        above the sole (kg, m), at configuration ``q``: the three-mass model's foot mass.

        Each body below the hip pitch joint counts with the fraction of the foot's horizontal
        motion it follows when the leg swings about the hip, ``a_i = (z_hip - z_i) / (z_hip -
        z_sole)`` clipped to [0, 1] (z_i its CoM height): the foot's own bodies nearly fully,
        the shank by about two thirds, the thigh by a fifth. The rest of the leg moves with
        the pelvis, in the model's pendulum. To first order in a hip pitch rotation, the sum
        of ``m_i dx_i`` over the leg is this mass times the sole's ``dx``, and the sum of
        ``m_i z_i dx_i`` this mass times its height times the sole's ``dx``.
        """
        model, data = self.model, self.model.createData()
        pin.framesForwardKinematics(model, data, q)
        foot = self.spec.feet[0]
        hip_joint = model.getJointId(foot.pitch_joints[0])
        hip_z = data.oMi[hip_joint].translation[2]
        sole_z = data.oMf[self.feet[0].sole_center].translation[2]
        mass = moment = 0.0
        for j in range(hip_joint, model.njoints):
            if hip_joint not in model.supports[j]:
                continue
            com_z = data.oMi[j].act(model.inertias[j].lever)[2]
            share = min(max((hip_z - com_z) / (hip_z - sole_z), 0.0), 1.0)
            mass += share * model.inertias[j].mass
            moment += share * model.inertias[j].mass * (com_z - sole_z)
        return mass, moment / mass

    def swing_leg_momentum_mass(self, q: np.ndarray) -> float:
        """The mass at the left sole whose angular momentum about the whole body's CoM
        equals the left leg's when the leg swings about its hip pitch axis (kg), at
        configuration ``q``: the running model's foot mass (its angular momentum rate is
        what the ground carries in support, :func:`gait.reduced_models.feet_momentum_pivot`).

        The whole body's momentum for a unit hip pitch rate is the centroidal momentum
        map's column of that joint (Pinocchio's ``computeCentroidalMap``); the sole point
        moves at the sole frame's Jacobian column. It is larger than :meth:`swing_leg_mass`
        makes of the leg (which matches its linear momentum): the thigh's and shank's own
        inertia turn with the swing.
        """
        model, data = self.model, self.model.createData()
        centroidal = pin.computeCentroidalMap(model, data, q)  # also the CoM, data.com[0]
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        hip_joint = model.getJointId(self.spec.feet[0].pitch_joints[0])
        column = model.joints[hip_joint].idx_v
        axis = data.oMi[hip_joint].rotation[:, 1]  # the hip pitch joint's axis, world
        sole_id = self.feet[0].sole_center
        sole_vel = pin.getFrameJacobian(model, data, sole_id,
                                        pin.LOCAL_WORLD_ALIGNED)[:3, column]
        per_kg = axis @ np.cross(data.oMf[sole_id].translation - data.com[0], sole_vel)
        return float(axis @ centroidal[3:6, column] / per_kg)

    def joint_vector(self, values_by_name: dict[str, float]) -> np.ndarray:
        """Actuated-joint vector (``q[7:]`` order) from a dict by joint name."""
        return np.array([values_by_name[j] for j in self.joint_names])

    def nominal_configuration(self) -> np.ndarray:
        """Configuration of the nominal standing pose, soles flat on the ground (z = 0),
        the midpoint of the two ankles at the world origin. A pose whose soles the spec's
        angles leave tilted (a hip roll behind a hip pitch) gets each ankle's pitch and roll
        solved to level them."""
        q = pin.neutral(self.model)
        q[7:] = self._nominal_joints
        for k in range(len(self.feet)):
            self._level_sole(q, k)
        pin.framesForwardKinematics(self.model, self.data, q)
        corners = np.array(
            [self.data.oMf[c].translation for foot in self.feet for c in foot.corners]
        )
        centers = np.array([self.data.oMf[f.sole_center].translation for f in self.feet])
        q[0] -= centers[:, 0].mean()
        q[1] -= centers[:, 1].mean()
        q[2] -= corners[:, 2].min()
        return q

    def _level_sole(self, q: np.ndarray, foot: int) -> None:
        """Set the ankle pitch and roll of leg ``foot`` in ``q`` (in place) so that its sole's
        normal is vertical with the base upright (Newton steps on the normal's x and y)."""
        spec = self.spec.feet[foot]
        joints = (spec.pitch_joints[2], spec.leg_joints[-1])  # ankle pitch, ankle roll
        idx = [self.model.joints[self.joint_id(j)].idx_q for j in joints]
        frame = self.feet[foot].sole_center

        def tilt(qq):
            pin.framesForwardKinematics(self.model, self.data, qq)
            return self.data.oMf[frame].rotation[:2, 2].copy()  # the normal's x, y

        for _ in range(20):
            r = tilt(q)
            if np.max(np.abs(r)) < 1e-12:
                return
            jac = np.empty((2, 2))
            for c, i in enumerate(idx):
                dq = q.copy()
                dq[i] += 1e-7
                jac[:, c] = (tilt(dq) - r) / 1e-7
            q[idx] -= np.linalg.solve(jac, r)

    def corner_positions_world(self, q: np.ndarray) -> np.ndarray:
        """Sole corner positions (8 x 3, m, world): left foot's four, then the right foot's."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array([self.data.oMf[c].translation for foot in self.feet for c in foot.corners])

    def sole_centers_world(self, q: np.ndarray) -> np.ndarray:
        """Positions (2 x 3, m, world) of the left and right ``sole_center`` frames: the feet's
        poses the gait plans, under the ankles."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array([self.data.oMf[foot.sole_center].translation for foot in self.feet])

    def com_world(self, q: np.ndarray) -> np.ndarray:
        """Centre of mass (m, world)."""
        return pin.centerOfMass(self.model, self.data, q).copy()

    def sole_heel_toe_m(self) -> tuple[float, float]:
        """How far a sole's corners reach behind and ahead of its centre (m, along the
        sole's x axis)."""
        q = self.nominal_configuration()
        pin.framesForwardKinematics(self.model, self.data, q)
        foot = self.feet[0]
        centre = self.data.oMf[foot.sole_center]
        x = np.array([centre.actInv(self.data.oMf[c]).translation[0] for c in foot.corners])
        return float(-x.min()), float(x.max())

    def sole_size_m(self) -> tuple[float, float]:
        """(length, width) of a sole (m), from its corner frames."""
        q = self.nominal_configuration()
        pin.framesForwardKinematics(self.model, self.data, q)
        foot = self.feet[0]
        sole = self.data.oMf[foot.sole]
        local = np.array([sole.actInv(self.data.oMf[c]).translation for c in foot.corners])
        return (float(np.ptp(local[:, 0])), float(np.ptp(local[:, 1])))
