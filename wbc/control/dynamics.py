# SPDX-License-Identifier: Apache-2.0
"""The rigid-body quantities of one control tick, from one Pinocchio pass.

:meth:`RobotDynamics.update` calls ``pinocchio.computeAllTerms`` once (forward kinematics with
the joint accelerations at zero, the mass matrix, the nonlinear effects, the joint Jacobians,
the centre of mass and the centroidal map with its time variation) and reads everything the
whole-body QP needs from it: no second model, no second pass.

Frames and units: world frame, frame quantities ``LOCAL_WORLD_ALIGNED`` (at the frame's origin,
world axes), SI units. The attributes are valid until the next update: some are Pinocchio's
own buffers (the mass matrix, the centroidal map, the CoM, the poses), some arrays written in
place: copy what you keep.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numba import njit

from wbc.control.robot_model import RobotModel
from wbc.control.small_math import cross3

__all__ = ["RobotDynamics"]

_LWA = pin.LOCAL_WORLD_ALIGNED


@njit(cache=True)
def _corner_points_into(foot_position, foot_rotation, offsets, foot_of_corner, out):
    """Each sole corner's world position ``p + R o`` from its foot's pose and its offset."""
    for c in range(offsets.shape[0]):
        k = foot_of_corner[c]
        for i in range(3):
            out[c, i] = (foot_position[k, i] + foot_rotation[k, i, 0] * offsets[c, 0]
                         + foot_rotation[k, i, 1] * offsets[c, 1]
                         + foot_rotation[k, i, 2] * offsets[c, 2])


class RobotDynamics:
    """See the module docstring.

    Args:
        robot: the controller's model.
        joint_damping: viscous damping per actuated joint (Nms/rad), added to the bias
            forces as the simulated (or real) joints have it.

    Attributes (after :meth:`update`; ``nv`` velocities, ``k`` sole corners, ``n`` feet):
        mass_matrix: (nv, nv) M(q), symmetric.
        bias: (nv,) h = C(q, v) v + g(q) + joint damping.
        centroidal_map: (6, nv) A_g, [linear; angular] momentum about the CoM.
        centroidal_drift: (6,) the rate of the centroidal momentum at zero joint acceleration.
        com, com_vel: (3,) centre of mass (m) and its velocity (m/s).
        corner_points: (k, 3) sole corner positions, foot by foot (m): the support polygon.
        sole_corners: per foot, (k_f, 3) its corners in its sole frame (constant).
        foot_pose: the sole centres' placements (``pin.SE3``, one per foot).
        foot_position, foot_rotation: (n, 3) and (n, 3, 3) the sole centres' positions and
            orientations.
        foot_jacobian, foot_drift, foot_velocity: (6n, nv), (6n,), (6n,) the sole centres'
            Jacobians, classical accelerations at zero joint acceleration and velocities,
            [linear; angular] per foot.
        ft_sensor_pose: the six-axis sensors' placements (``pin.SE3``, one per foot).
        upper_body_rotation: (3, 3) the upper body's orientation.
        upper_body_jacobian, upper_body_drift, upper_body_rate: (3, nv), (3,), (3,) its
            angular Jacobian, angular acceleration at zero joint acceleration, angular velocity.
    """

    def __init__(self, robot: RobotModel, joint_damping: np.ndarray):
        self.robot = robot
        self.model = model = robot.model
        self.data = model.createData()
        self.mass_kg = robot.mass_kg
        self._damping = np.asarray(joint_damping, float)
        self._gravity_up = -np.asarray(model.gravity.linear)  # (0, 0, g)
        self._sole_centers = [f.sole_center for f in robot.feet]
        self._sensors = [f.ft_sensor for f in robot.feet]
        self._frames = sorted({robot.upper_body_frame, *self._sole_centers, *self._sensors})
        # the corners are fixed points of their sole: offsets in the sole-centre frame
        data = self.data
        pin.framesForwardKinematics(model, data, pin.neutral(model))
        self._corner_offsets = [
            np.array([data.oMf[fid].actInv(data.oMf[c]).translation for c in foot.corners])
            for fid, foot in zip(self._sole_centers, robot.feet)]
        self._offsets_stacked = np.vstack(self._corner_offsets)
        self._foot_of_corner = np.concatenate([np.full(len(o), k) for k, o in
                                               enumerate(self._corner_offsets)])
        self._corner_rows = []
        start = 0
        for offsets in self._corner_offsets:
            self._corner_rows.append(slice(start, start + offsets.shape[0]))
            start += offsets.shape[0]
        # each leg (the spec's chain, checked by RobotModel): its joints' velocity indices and
        # its topmost joint (the hip)
        self._leg_top = [robot.joint_id(foot.leg_joints[0]) for foot in robot.spec.feet]
        self._leg_v = [robot.leg_velocity_indices(k) for k in range(len(robot.feet))]
        nv, n_feet, k = model.nv, len(robot.feet), start
        self.corner_points = np.zeros((k, 3))
        self.foot_jacobian = np.zeros((6 * n_feet, nv))
        self.foot_drift = np.zeros(6 * n_feet)
        self.foot_velocity = np.zeros(6 * n_feet)
        self.foot_pose: list[pin.SE3] = [pin.SE3.Identity() for _ in range(n_feet)]
        self.foot_position = np.zeros((n_feet, 3))
        self.foot_rotation = np.zeros((n_feet, 3, 3))
        self.ft_sensor_pose: list[pin.SE3] = [pin.SE3.Identity() for _ in range(n_feet)]
        self.bias = np.zeros(nv)
        self.centroidal_drift = np.zeros(6)
        self.com_vel = np.zeros(3)
        # Pinocchio's buffers and the frame quantities it returns are bound by update()
        self.mass_matrix = self.centroidal_map = self.com = None
        self.upper_body_rotation = self.upper_body_jacobian = None
        self.upper_body_drift = self.upper_body_rate = None

    @property
    def sole_corners(self) -> list[np.ndarray]:
        """Per foot, its sole's corners in its sole frame (m)."""
        return self._corner_offsets

    @property
    def corner_rows(self) -> list[slice]:
        """Each foot's rows in :attr:`corner_points` (its corners)."""
        return self._corner_rows

    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        """All quantities at configuration ``q`` and velocity ``v`` (Pinocchio conventions)."""
        model, data = self.model, self.data
        pin.computeAllTerms(model, data, q, v)
        for frame in self._frames:
            pin.updateFramePlacement(model, data, frame)
        self.mass_matrix = data.M  # computeAllTerms fills both triangles (unlike crba)
        np.copyto(self.bias, data.nle)
        self.bias[6:] += self._damping * v[6:]
        self.centroidal_map = data.Ag
        np.matmul(data.dAg, v, out=self.centroidal_drift)
        self.com = data.com[0]
        np.divide(data.hg.linear, self.mass_kg, out=self.com_vel)
        for k, (fid, sensor) in enumerate(zip(self._sole_centers, self._sensors)):
            pose = data.oMf[fid]
            self.foot_pose[k] = pose
            self.foot_position[k] = pose.translation
            self.foot_rotation[k] = pose.rotation
            self.ft_sensor_pose[k] = data.oMf[sensor]
            jac = pin.getFrameJacobian(model, data, fid, _LWA)
            rows = slice(6 * k, 6 * k + 6)
            self.foot_jacobian[rows] = jac
            self.foot_drift[rows] = pin.getFrameClassicalAcceleration(model, data, fid, _LWA).vector
            self.foot_velocity[rows] = pin.getFrameVelocity(model, data, fid, _LWA).vector

        _corner_points_into(self.foot_position, self.foot_rotation, self._offsets_stacked,
                            self._foot_of_corner, self.corner_points)  # p_i = p + R o_i
        ub = self.robot.upper_body_frame
        self.upper_body_rotation = data.oMf[ub].rotation
        self.upper_body_jacobian = pin.getFrameJacobian(model, data, ub, _LWA)[3:]
        self.upper_body_drift = pin.getFrameClassicalAcceleration(model, data, ub, _LWA).angular
        self.upper_body_rate = pin.getFrameVelocity(model, data, ub, _LWA).angular

    def flywheel_without_legs(self, legs) -> tuple[np.ndarray, np.ndarray]:
        """The centroidal angular momentum of the body less the legs ``legs`` (indices into
        the robot's feet), about the whole body's CoM: its map (3, nv) and its rate at zero
        joint acceleration (3,), world frame.

        Exact and without a second model: the rest's momentum does not depend on the leg's
        joint velocities (their columns are zero), and the base's columns lose the leg's
        composite inertia. The leg's momentum ``h_L`` and its rate at zero acceleration come
        from the same pass (Pinocchio's subtree sums of the nonlinear-effects recursion, less
        gravity); about the moving CoM ``c`` the leg's part of the rate is
        ``dL_L/dt - c' x p_L - c x dp_L/dt`` (world origin quantities).
        """
        if not legs:
            return self.centroidal_map[3:6], self.centroidal_drift[3:6]
        data = self.data
        com, com_vel = self.com, self.com_vel
        fly_map = self.centroidal_map[3:6].copy()
        fly_drift = self.centroidal_drift[3:6].copy()
        for leg in legs:
            top = self._leg_top[leg]
            fly_map[:, self._leg_v[leg]] = 0.0
            inertia = data.oYcrb[top]  # the leg's composite inertia (world)
            leg_base = inertia.matrix() @ data.J[:, :6]  # its momentum per base velocity
            fly_map[:, :6] -= leg_base[3:6] - pin.skew(com) @ leg_base[0:3]  # about c
            place = data.oMi[top]
            momentum = place.act(data.h[top])
            rate = place.act(data.f[top]).vector  # includes the leg's weight
            weight = inertia.mass * self._gravity_up
            rate_lin = rate[:3] - weight
            rate_ang = rate[3:] - cross3(inertia.lever, weight)
            fly_drift -= rate_ang - cross3(com_vel, momentum.linear) - cross3(com, rate_lin)
        return fly_map, fly_drift
