# SPDX-License-Identifier: Apache-2.0
"""Simulator harness: MuJoCo physics, sensors and pushes.

It loads the same MJCF file as the controller's Pinocchio model, optionally adds the compliant
sole bush, steps the physics at a fixed timestep, calls a controller at its own rate, applies
external pushes, and hands out measurements as a real controller would see them, with the ground
truth kept apart.
"""

from __future__ import annotations

import math
import numbers
from collections import deque
from dataclasses import dataclass

import mujoco
import numpy as np

from gait.terrain import Terrain
from models import ModelError, ModelFileNotFoundError, RobotSpec, get_robot_spec
from wbc.control.measurement import ForceTorque, GroundTruth, Measurement
from wbc.control.robot_model import RobotModel
from wbc.errors import ConfigError
from wbc.sim.faults import Fault
from wbc.sim.model_errors import ModelErrors, apply_model_errors
from wbc.sim.push import Push
from wbc.sim.state_map import StateMap
from wbc.sim.terrain import add_terrain

__all__ = [
    "ContactSolver", "ImuNoise", "LoadedRobot", "Simulator", "SoleBush", "load_mujoco_model",
    "load_robot", "state_map_for",
]


@dataclass(frozen=True)
class SoleBush:
    """The rubber bush between force sensor and sole: a spring-damper in three directions.

    Attributes:
        vertical_stiffness_n_m, vertical_damping_n_s_m: along the sole normal.
        tilt_stiffness_nm_rad, tilt_damping_nms_rad: about the sole's x and y axes.

    The joints carry a small armature: the sole plate alone is so light that the springs'
    natural frequency would exceed what an explicit spring term integrates stably at 1 ms.
    Under a torque-controlled robot the bush needs a physics step of 0.2 ms (the scenarios
    with a bush set it); at 1 ms the closed loop through the springs goes unstable.
    """

    vertical_stiffness_n_m: float = 2.0e5
    vertical_damping_n_s_m: float = 1.5e3
    tilt_stiffness_nm_rad: float = 3.0e3
    tilt_damping_nms_rad: float = 100.0
    vertical_armature_kg: float = 0.5
    tilt_armature_kgm2: float = 0.005


@dataclass(frozen=True)
class ContactSolver:
    """MuJoCo's contact options, where a scenario changes those of the robot's model file.

    Attributes:
        friction_cone: ``"pyramidal"`` or ``"elliptic"`` (``""``: the model's).
        impratio: the frictional-to-normal impedance ratio (0: the model's).
        noslip_iterations: the no-slip solver's iterations (-1: the model's).

    With the defaults of biped130's model (pyramidal cones, no no-slip) loaded soles creep
    on a slope in MuJoCo's soft contacts: about 1.4 mm downhill a step on a 10 deg ramp,
    which the leg odometry takes for the base's motion (``slope`` sets all three).
    """

    friction_cone: str = ""
    impratio: float = 0.0
    noslip_iterations: int = -1

    def __post_init__(self):
        if self.friction_cone not in ("", "pyramidal", "elliptic"):
            raise ConfigError(f"sim.friction_cone={self.friction_cone!r}: expected "
                              "'pyramidal' or 'elliptic'")
        if not (_is_number(self.impratio) and self.impratio >= 0.0):
            raise ConfigError(f"sim.impratio={self.impratio!r}: expected a number >= 0")
        if isinstance(self.noslip_iterations, bool) or not isinstance(
                self.noslip_iterations, int) or self.noslip_iterations < -1:
            raise ConfigError(f"sim.noslip_iterations={self.noslip_iterations!r}: expected "
                              "an integer >= 0 (or -1: the model's)")

    def apply(self, mj_spec: mujoco.MjSpec) -> None:
        """Set what it changes on ``mj_spec``."""
        if self.friction_cone:
            mj_spec.option.cone = (mujoco.mjtCone.mjCONE_ELLIPTIC if self.friction_cone
                                   == "elliptic" else mujoco.mjtCone.mjCONE_PYRAMIDAL)
        if self.impratio > 0.0:
            mj_spec.option.impratio = self.impratio
        if self.noslip_iterations >= 0:
            mj_spec.option.noslip_iterations = self.noslip_iterations


def _is_number(value) -> bool:
    """A finite real number (numpy's included), not a boolean."""
    return (isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))
            and math.isfinite(value))


def _vector3(name: str, value) -> tuple[float, float, float]:
    if not (isinstance(value, (list, tuple, np.ndarray)) and len(value) == 3
            and all(map(_is_number, value))):
        raise ConfigError(f"ImuNoise.{name}={value!r}: expected a list of 3 finite numbers")
    return tuple(float(x) for x in value)


@dataclass(frozen=True)
class ImuNoise:
    """Errors of the IMU's two sensors, added to MuJoCo's exact readings in the IMU frame.

    Each reading is ``exact + bias + std * n`` with ``n`` a fresh standard normal draw per
    axis and per :meth:`Simulator.measure` call (one sample per control tick).

    Attributes:
        gyro_noise_rad_s: standard deviation of each gyro sample, per axis (rad/s). From a
            datasheet's rate noise density N (rad/s/sqrt(Hz)) at sample period dt (s):
            ``N / sqrt(dt)``.
        gyro_bias_rad_s: constant gyro offset, x, y, z (rad/s).
        accel_noise_m_s2: standard deviation of each accelerometer sample, per axis (m/s^2);
            from a noise density N (m/s^2/sqrt(Hz)): ``N / sqrt(dt)``.
        accel_bias_m_s2: constant accelerometer offset, x, y, z (m/s^2).
        seed: seed of the noise generator (re-seeded at every :meth:`Simulator.reset`).
    """

    gyro_noise_rad_s: float = 0.0
    gyro_bias_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    accel_noise_m_s2: float = 0.0
    accel_bias_m_s2: tuple[float, float, float] = (0.0, 0.0, 0.0)
    seed: int = 0

    def __post_init__(self):
        for name in ("gyro_noise_rad_s", "accel_noise_m_s2"):
            value = getattr(self, name)
            if not (_is_number(value) and value >= 0.0):
                raise ConfigError(f"ImuNoise.{name}={value!r}: expected a finite number >= 0")
            object.__setattr__(self, name, float(value))
        for name in ("gyro_bias_rad_s", "accel_bias_m_s2"):
            object.__setattr__(self, name, _vector3(name, getattr(self, name)))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"ImuNoise.seed={self.seed!r}: expected an integer >= 0")


def mj_id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    """MuJoCo's id of the ``kind`` element named ``name``; raises ``ModelError`` naming it
    where ``mj_name2id`` would return -1 (which indexes the last element without a word)."""
    index = mujoco.mj_name2id(model, kind, name)
    if index < 0:
        label = kind.name.removeprefix("mjOBJ_").lower()
        raise ModelError(f"the MuJoCo model has no {label} named {name!r}")
    return index


def load_mujoco_model(
    spec: RobotSpec, *, bush: SoleBush | None = None, timestep_s: float = 0.001,
    terrain: Terrain | None = None, contact_solver: ContactSolver | None = None,
) -> mujoco.MjModel:
    """Compile the spec's MJCF file; with ``bush`` the two soles get passive spring-damper
    joints (slide along z, hinges about x and y) under the force sensors; with ``terrain``
    its blocks and ramps stand on the floor (:func:`wbc.sim.terrain.add_terrain`); with
    ``contact_solver`` MuJoCo's contact options changed (:class:`ContactSolver`)."""
    if not spec.mjcf_path.is_file():
        raise ModelFileNotFoundError(f"model file not found: {spec.mjcf_path}")
    try:
        mj_spec = mujoco.MjSpec.from_file(str(spec.mjcf_path))
    except ValueError as exc:
        raise ModelError(f"MuJoCo cannot load {spec.mjcf_path}: {exc}") from None
    mj_spec.option.timestep = timestep_s
    if terrain is not None:
        add_terrain(mj_spec, terrain)
    if contact_solver is not None:
        contact_solver.apply(mj_spec)
    if bush is not None:
        for foot in spec.feet:
            sole = mj_spec.body(foot.sole_frame)
            slide, hinge = mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE
            axes = (
                ("z", slide, [0, 0, 1], bush.vertical_stiffness_n_m,
                 bush.vertical_damping_n_s_m, bush.vertical_armature_kg),
                ("x", hinge, [1, 0, 0], bush.tilt_stiffness_nm_rad,
                 bush.tilt_damping_nms_rad, bush.tilt_armature_kgm2),
                ("y", hinge, [0, 1, 0], bush.tilt_stiffness_nm_rad,
                 bush.tilt_damping_nms_rad, bush.tilt_armature_kgm2),
            )
            for axis_name, kind, axis, stiffness, damping, armature in axes:
                sole.add_joint(
                    name=f"{foot.sole_frame}_bush_{axis_name}", type=kind, axis=axis,
                    stiffness=[stiffness, 0, 0], damping=[damping, 0, 0], armature=armature,
                )
    try:
        return mj_spec.compile()
    except ValueError as exc:
        raise ModelError(f"MuJoCo cannot compile {spec.mjcf_path}: {exc}") from None


@dataclass(frozen=True)
class LoadedRobot:
    """Both models of one robot, built from its one MJCF file, and the map between them."""

    spec: RobotSpec
    pinocchio: RobotModel
    mujoco: mujoco.MjModel
    state_map: StateMap


def load_robot(name: str = "biped130", *, bush: SoleBush | None = None,
               timestep_s: float = 0.001) -> LoadedRobot:
    """The one loader: the robot's spec, its Pinocchio model (the controller's) and its MuJoCo
    model (the simulated robot, optionally on compliant soles), from the same file."""
    spec = get_robot_spec(name)
    robot = RobotModel(spec)
    mj_model = load_mujoco_model(spec, bush=bush, timestep_s=timestep_s)
    return LoadedRobot(spec, robot, mj_model, state_map_for(mj_model, robot.joint_names))


def state_map_for(mj_model: mujoco.MjModel, joint_names: tuple[str, ...]) -> StateMap:
    """The :class:`StateMap` between this MuJoCo model and a Pinocchio model whose
    actuated joints are ``joint_names`` (in ``q[7:]`` order)."""
    qpos_adr, dof_adr = {}, {}
    for j in range(mj_model.njnt):
        name = mujoco.mj_id2name(mj_model, mujoco.mjtObj.mjOBJ_JOINT, j)
        qpos_adr[name] = int(mj_model.jnt_qposadr[j])
        dof_adr[name] = int(mj_model.jnt_dofadr[j])
    return StateMap.from_tables(list(joint_names), qpos_adr, dof_adr, mj_model.nq, mj_model.nv)


class Simulator:
    """A MuJoCo simulation of one robot, with pushes and a controller loop.

    Args:
        spec: the robot.
        joint_names: the controller's joint order (Pinocchio ``q[7:]`` order).
        timestep_s: physics timestep (s).
        control_rate_hz: rate at which :meth:`run` calls the controller; must divide the
            physics rate.
        bush: compliant sole layer, or ``None`` for rigid soles.
        pushes: external pushes.
        gravity: set to ``False`` for zero-gravity tests.
        imu_noise: errors added to the gyro and accelerometer readings, or ``None`` for the
            exact readings MuJoCo computes.
        model_errors: how the simulated robot differs from the nominal one the controller
            knows (masses, friction, torque limits, six-axis sensor bias, latency).
        faults: sensor faults to inject into the measurements (:class:`wbc.sim.faults.Fault`).
        terrain: the ground off the flat floor (:class:`gait.terrain.Terrain`), or ``None``.
        contact_solver: MuJoCo's contact options where they differ from the model file's.
    """

    def __init__(
        self,
        spec: RobotSpec,
        joint_names: tuple[str, ...],
        *,
        timestep_s: float = 0.001,
        control_rate_hz: float = 1000.0,
        bush: SoleBush | None = None,
        pushes: tuple[Push, ...] = (),
        gravity: bool = True,
        imu_noise: ImuNoise | None = None,
        model_errors: ModelErrors | None = None,
        faults: tuple[Fault, ...] = (),
        terrain: Terrain | None = None,
        contact_solver: ContactSolver | None = None,
    ):
        self.spec = spec
        self.terrain = terrain
        self.imu_noise = imu_noise
        self._imu_rng = None if imu_noise is None else np.random.default_rng(imu_noise.seed)
        self.model = load_mujoco_model(spec, bush=bush, timestep_s=timestep_s,
                                       terrain=terrain, contact_solver=contact_solver)
        self.model_errors = model_errors or ModelErrors()
        if self.model_errors.changes_model:
            apply_model_errors(self.model, self.model_errors)
        self._ft_bias = (np.array(self.model_errors.ft_force_bias_n),
                         np.array(self.model_errors.ft_torque_bias_nm))
        self._pending_torques: deque[np.ndarray] = deque()  # the latency's queue
        self.diverged = False  # the physics went non-finite (see step)
        self.faults = tuple(faults)
        if not gravity:
            self.model.opt.gravity[:] = 0.0
        self.data = mujoco.MjData(self.model)
        self.state_map = state_map_for(self.model, joint_names)
        self.pushes = tuple(pushes)
        steps = 1.0 / (timestep_s * control_rate_hz)
        if steps < 1 or abs(steps - round(steps)) > 1e-9:
            raise ConfigError(
                f"control_rate_hz={control_rate_hz} must divide the physics rate {1 / timestep_s} Hz"
            )
        self.steps_per_tick = round(steps)
        self.control_period_s = self.steps_per_tick * timestep_s
        self._actuator_dof = self._actuator_order(joint_names)
        self._id = self._resolve_ids()
        self._wrenches = np.zeros((0, 6))
        self.mass_kg = float(self.model.body_subtreemass[self._id["root"]])

    def _actuator_order(self, joint_names: tuple[str, ...]) -> np.ndarray:
        """Actuator index for each controller joint."""
        by_joint = {}
        for a in range(self.model.nu):
            joint = int(self.model.actuator_trnid[a, 0])
            by_joint[mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_JOINT, joint)] = a
        missing = [j for j in joint_names if j not in by_joint]
        if missing:
            raise ModelError(f"the MuJoCo model has no actuator for the joints {missing}")
        return np.array([by_joint[j] for j in joint_names], dtype=int)

    def _resolve_ids(self) -> dict[str, int]:
        m, spec = self.model, self.spec

        def sensor_adr(name: str) -> int:
            return int(m.sensor_adr[mj_id(m, mujoco.mjtObj.mjOBJ_SENSOR, name)])

        body, site = mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_SITE
        ids = {
            "root": mj_id(m, body, spec.root_body),
            "upper_body": mj_id(m, body, spec.upper_body),
            "push_body": mj_id(m, body, spec.push_body),
            "gyro": sensor_adr(spec.gyro_sensor),
            "accel": sensor_adr(spec.accel_sensor),
            "truth_quat": sensor_adr(spec.truth_quat_sensor),
        }
        for foot in spec.feet:
            ids[f"{foot.side}_force"] = sensor_adr(foot.force_sensor)
            ids[f"{foot.side}_torque"] = sensor_adr(foot.torque_sensor)
            ids[f"{foot.side}_sole"] = mj_id(m, body, foot.sole_frame)
            ids[f"{foot.side}_center"] = mj_id(m, site, foot.sole_center_frame)
            mj_id(m, site, foot.ft_site)
            for corner in foot.corner_frames:
                mj_id(m, site, corner)
        mj_id(m, site, spec.imu_site)
        return ids

    # -- state ---------------------------------------------------------------------------

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def reset(self, q: np.ndarray, v: np.ndarray | None = None) -> None:
        """Put the robot in Pinocchio configuration ``q`` (velocity ``v``, default zero)."""
        mujoco.mj_resetData(self.model, self.data)
        self._pending_torques.clear()
        self.diverged = False
        if self.imu_noise is not None:
            self._imu_rng = np.random.default_rng(self.imu_noise.seed)
        self.data.qpos[:] = self.state_map.qpos_from_q(q, self.data.qpos)
        if v is not None:
            self.data.qvel[:] = self.state_map.qvel_from_v(q, v, self.data.qvel)
        mujoco.mj_forward(self.model, self.data)

    def measure(self) -> Measurement:
        """Sensor readings at the current state (after ``mj_forward`` or a step), with the
        IMU errors of ``imu_noise`` if set (a new noise sample at every call)."""
        d, ids, sm = self.data, self._id, self.state_map
        s = d.sensordata
        gyro = s[ids["gyro"] : ids["gyro"] + 3].copy()
        accel = s[ids["accel"] : ids["accel"] + 3].copy()
        if self.imu_noise is not None:
            noise, draw = self.imu_noise, self._imu_rng.standard_normal(6)
            gyro += np.asarray(noise.gyro_bias_rad_s) + noise.gyro_noise_rad_s * draw[:3]
            accel += np.asarray(noise.accel_bias_m_s2) + noise.accel_noise_m_s2 * draw[3:]

        def ft(side: str) -> ForceTorque:
            # MuJoCo reports the force the sole exerts on its parent; the ground reaction
            # felt by the foot is its negative.
            f, t = ids[f"{side}_force"], ids[f"{side}_torque"]
            return ForceTorque(force_n=self._ft_bias[0] - s[f : f + 3],
                               torque_nm=self._ft_bias[1] - s[t : t + 3])

        measurement = Measurement(
            time_s=float(d.time),
            joint_pos_rad=d.qpos[sm.mj_qpos_index].copy(),
            joint_vel_rad_s=d.qvel[sm.mj_dof_index].copy(),
            gyro_rad_s=gyro,
            accel_m_s2=accel,
            ft_left=ft("left"),
            ft_right=ft("right"),
        )
        for fault in self.faults:
            measurement = fault.corrupt(measurement)
        return measurement

    def truth(self) -> GroundTruth:
        """Ground-truth state, for logging and checks only."""
        d, ids, sm = self.data, self._id, self.state_map
        root = ids["root"]
        com = d.subtree_com[root].copy()
        # subtree linear momentum / mass = CoM velocity (needs mj_subtreeVel)
        mujoco.mj_subtreeVel(self.model, d)
        com_vel = d.subtree_linvel[root].copy()
        xmat = d.xmat[ids["upper_body"]].reshape(3, 3)
        inclination = math.acos(max(-1.0, min(1.0, xmat[2, 2])))
        q = ids["truth_quat"]
        return GroundTruth(
            q=sm.q_from_qpos(d.qpos),
            v=sm.v_from_qvel(d.qpos, d.qvel),
            com_world=com,
            com_vel_world=com_vel,
            imu_quat_wxyz=d.sensordata[q : q + 4].copy(),
            upper_body_inclination_rad=inclination,
            contact_force_world=self.contact_forces_world(),
            sole_center_world=d.site_xpos[[ids["left_center"], ids["right_center"]]].copy(),
        )

    def contact_forces_world(self) -> np.ndarray:
        """Summed contact force (N, world) on each sole, (2, 3): left, right."""
        m, d = self.model, self.data
        out = np.zeros((2, 3))
        n = d.ncon
        if n == 0:
            return out
        contacts = d.contact
        body1, body2 = m.geom_bodyid[contacts.geom1], m.geom_bodyid[contacts.geom2]
        wrenches = self._wrenches if self._wrenches.shape[0] >= n else np.zeros((n, 6))
        self._wrenches = wrenches
        for i in range(n):
            mujoco.mj_contactForce(m, d, i, wrenches[i])
        # rows of each contact frame: the normal and the tangents, world
        forces = np.einsum("nji,nj->ni", contacts.frame.reshape(n, 3, 3), wrenches[:n, :3])
        for k, sole in enumerate((self._id["left_sole"], self._id["right_sole"])):
            # the contact force acts on geom2's body from geom1's; flip for geom1
            sign = (body2 == sole).astype(float) - (body1 == sole)
            out[k] = sign @ forces
        return out

    # -- stepping ------------------------------------------------------------------------

    def _apply_pushes(self) -> None:
        d = self.data
        body = self._id["push_body"]
        d.xfrc_applied[body] = 0.0
        t = float(d.time)
        for push in self.pushes:
            force = push.force_world(t)
            if not force.any():
                continue
            com = d.xipos[body]
            point = np.array([com[0], com[1], push.height_m])
            d.xfrc_applied[body, 0:3] += force
            d.xfrc_applied[body, 3:6] += np.cross(point - com, force)

    def highest_point_m(self) -> float:
        """Height (m) of the robot's highest geometry point at the current state (spheres,
        capsules and boxes exactly, other shapes by their bounding sphere)."""
        m, d = self.model, self.data
        top = -np.inf
        for g in range(m.ngeom):
            if m.geom_bodyid[g] == 0:
                continue
            pos, rot, size = d.geom_xpos[g], d.geom_xmat[g].reshape(3, 3), m.geom_size[g]
            kind = m.geom_type[g]
            if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
                z = pos[2] + size[0]
            elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
                z = pos[2] + abs(rot[2, 2]) * size[1] + size[0]
            elif kind == mujoco.mjtGeom.mjGEOM_BOX:
                z = pos[2] + np.abs(rot[2]) @ size
            else:
                z = pos[2] + m.geom_rbound[g]
            top = max(top, float(z))
        return top

    def push_force_world(self) -> np.ndarray:
        """Total push force (N, world) acting now."""
        t = float(self.data.time)
        return sum((p.force_world(t) for p in self.pushes), np.zeros(3))

    def step(self, torque_nm: np.ndarray, n_steps: int | None = None) -> None:
        """Hold ``torque_nm`` (controller joint order) for one control period (or ``n_steps``
        physics steps). Non-finite torques are never sent: they are replaced by zero. With a
        latency of k ticks (:class:`ModelErrors`) the torque sent is the one given k calls
        earlier (the first one until then)."""
        ctrl = np.zeros(self.model.nu)
        torque = np.where(np.isfinite(torque_nm), torque_nm, 0.0)
        if latency := self.model_errors.latency_ticks:
            queue = self._pending_torques
            while len(queue) < latency:
                queue.append(torque)
            queue.append(torque)
            torque = queue.popleft()
        ctrl[self._actuator_dof] = torque
        self.data.ctrl[:] = ctrl
        bad = self._instability_warnings()
        for _ in range(self.steps_per_tick if n_steps is None else n_steps):
            self._apply_pushes()
            mujoco.mj_step(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)  # sensors at the new state
        # MuJoCo resets a simulation whose state went non-finite or huge (and says so only
        # in warning counters): the state after such a step is not the robot's
        if self._instability_warnings() != bad or not np.isfinite(self.data.qpos).all():
            self.diverged = True

    _INSTABILITY = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                    mujoco.mjtWarning.mjWARN_BADQACC)

    def _instability_warnings(self) -> int:
        return sum(int(self.data.warning[w].number) for w in self._INSTABILITY)

    def actuator_torque_limits(self) -> np.ndarray:
        """Torque limit (Nm) per controller joint, as the simulator enforces it."""
        joint_ids = self.model.actuator_trnid[self._actuator_dof, 0]
        return np.abs(self.model.jnt_actfrcrange[joint_ids, 1])
