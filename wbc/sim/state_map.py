# SPDX-License-Identifier: Apache-2.0
"""The one place that maps MuJoCo ``qpos/qvel`` to Pinocchio ``q/v`` and back.

Conventions (free-floating base first, then the actuated joints):

===========  ===========================  =============================================
quantity     MuJoCo                       Pinocchio
===========  ===========================  =============================================
base pos     qpos[0:3], world             q[0:3], world
base quat    qpos[3:7] = (w, x, y, z)     q[3:7] = (x, y, z, w)
base lin vel qvel[0:3], world frame       v[0:3], base (local) frame: R^T qvel[0:3]
base ang vel qvel[3:6], base frame        v[3:6], base frame (same numbers)
joints       by qpos/dof address          by Pinocchio joint index (matched by name)
===========  ===========================  =============================================

Pinocchio's free-flyer acceleration is the time derivative of the local velocity components,
so ``a_lin = R^T (qacc_lin - omega_world x qvel_lin)``.

This module imports neither library: it is built from plain tables so that it can be tested
and reused on a real robot whose encoders come in another order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wbc.control.small_math import quat_wxyz_to_matrix

__all__ = ["StateMap"]


@dataclass(frozen=True)
class StateMap:
    """Index maps between the two libraries' state vectors.

    Attributes:
        joint_names: actuated joints in the order of Pinocchio's ``q[7:]`` (and of ``v[6:]``).
        mj_qpos_index: for each entry of ``q[7:]``, its index in MuJoCo ``qpos``.
        mj_dof_index: for each entry of ``v[6:]``, its index in MuJoCo ``qvel``.
        mj_nq, mj_nv: sizes of MuJoCo's vectors (they may hold more than the robot, e.g. the
            passive sole-bush joints, which Pinocchio does not see).
    """

    joint_names: tuple[str, ...]
    mj_qpos_index: np.ndarray
    mj_dof_index: np.ndarray
    mj_nq: int
    mj_nv: int

    @classmethod
    def from_tables(
        cls,
        pin_joint_names: list[str],
        mj_joint_qpos_adr: dict[str, int],
        mj_joint_dof_adr: dict[str, int],
        mj_nq: int,
        mj_nv: int,
    ) -> StateMap:
        """Build the map from Pinocchio's 1-DoF joint names (in ``q`` order) and MuJoCo's
        per-joint addresses. Raises ``KeyError`` naming a joint MuJoCo does not have."""
        missing = [n for n in pin_joint_names if n not in mj_joint_qpos_adr]
        if missing:
            raise KeyError(f"joints {missing} of the Pinocchio model are not in the MuJoCo model")
        return cls(
            joint_names=tuple(pin_joint_names),
            mj_qpos_index=np.array([mj_joint_qpos_adr[n] for n in pin_joint_names], dtype=int),
            mj_dof_index=np.array([mj_joint_dof_adr[n] for n in pin_joint_names], dtype=int),
            mj_nq=mj_nq,
            mj_nv=mj_nv,
        )

    @property
    def nq(self) -> int:
        return 7 + len(self.joint_names)

    @property
    def nv(self) -> int:
        return 6 + len(self.joint_names)

    def q_from_qpos(self, qpos: np.ndarray) -> np.ndarray:
        """Pinocchio configuration from MuJoCo ``qpos``."""
        q = np.empty(self.nq)
        q[0:3] = qpos[0:3]
        q[3:6] = qpos[4:7]
        q[6] = qpos[3]
        q[7:] = qpos[self.mj_qpos_index]
        return q

    def v_from_qvel(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """Pinocchio velocity from MuJoCo ``qvel`` (needs the base orientation in ``qpos``)."""
        rot = quat_wxyz_to_matrix(qpos[3:7])
        v = np.empty(self.nv)
        v[0:3] = rot.T @ qvel[0:3]
        v[3:6] = qvel[3:6]
        v[6:] = qvel[self.mj_dof_index]
        return v

    def a_from_qacc(self, qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray) -> np.ndarray:
        """Pinocchio acceleration (derivative of ``v``) from MuJoCo ``qacc``."""
        rot = quat_wxyz_to_matrix(qpos[3:7])
        omega_world = rot @ qvel[3:6]
        a = np.empty(self.nv)
        a[0:3] = rot.T @ (qacc[0:3] - np.cross(omega_world, qvel[0:3]))
        a[3:6] = qacc[3:6]
        a[6:] = qacc[self.mj_dof_index]
        return a

    def qpos_from_q(self, q: np.ndarray, qpos: np.ndarray | None = None) -> np.ndarray:
        """MuJoCo ``qpos`` from a Pinocchio configuration; entries Pinocchio does not know
        are taken from ``qpos`` (or zero)."""
        out = np.zeros(self.mj_nq) if qpos is None else np.array(qpos, dtype=float)
        out[0:3] = q[0:3]
        out[3] = q[6]
        out[4:7] = q[3:6]
        out[self.mj_qpos_index] = q[7:]
        return out

    def qvel_from_v(self, q: np.ndarray, v: np.ndarray, qvel: np.ndarray | None = None) -> np.ndarray:
        """MuJoCo ``qvel`` from a Pinocchio velocity at configuration ``q``."""
        rot = quat_wxyz_to_matrix((q[6], q[3], q[4], q[5]))
        out = np.zeros(self.mj_nv) if qvel is None else np.array(qvel, dtype=float)
        out[0:3] = rot @ v[0:3]
        out[3:6] = v[3:6]
        out[self.mj_dof_index] = v[6:]
        return out

    def velocity_jacobian(self, q: np.ndarray) -> np.ndarray:
        """The matrix T (mj_nv x nv) with ``qvel = T v``; MuJoCo's mass matrix maps to
        Pinocchio's as ``M_pin = T^T M_mj T``."""
        rot = quat_wxyz_to_matrix((q[6], q[3], q[4], q[5]))
        t = np.zeros((self.mj_nv, self.nv))
        t[0:3, 0:3] = rot
        t[3:6, 3:6] = np.eye(3)
        t[self.mj_dof_index, np.arange(6, self.nv)] = 1.0
        return t
