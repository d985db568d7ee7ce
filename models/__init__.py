# SPDX-License-Identifier: Apache-2.0
"""Robot descriptions and their specs: which frames are the feet, where the sole corners are,
which sensors exist and what the limits are.

This package knows files and names; it controls nothing. The simulator and the controller both
load the file named by a :class:`RobotSpec`, so the model the controller believes in is the model
that is simulated.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

__all__ = [
    "FootSpec",
    "JointLimits",
    "ModelError",
    "ModelFileNotFoundError",
    "RobotSpec",
    "UnknownRobotError",
    "available_robots",
    "cache_folder",
    "get_robot_spec",
    "parse_joint_limits",
]

MODELS_DIR = Path(__file__).resolve().parent


def cache_folder() -> Path:
    """Where model files built from installed packages go (the G1's): ``$WBC_MODEL_CACHE``,
    else ``$XDG_CACHE_HOME`` (default ``~/.cache``) ``/wbc-balance/models``."""
    if os.environ.get("WBC_MODEL_CACHE"):
        return Path(os.environ["WBC_MODEL_CACHE"])
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "wbc-balance" / "models"


class ModelError(Exception):
    """Base class of the errors a robot description can raise."""


class UnknownRobotError(ModelError, KeyError):
    """A robot name that no spec is registered for."""

    def __str__(self) -> str:  # KeyError quotes its message; keep it readable
        return str(self.args[0])


class ModelFileNotFoundError(ModelError, FileNotFoundError):
    """The model file a spec points to does not exist."""


@dataclass(frozen=True)
class FootSpec:
    """Names of one foot's frames and sensors.

    Attributes:
        side: "left" or "right".
        ankle_frame: frame of the ankle roll link (the last actuated link of the leg).
        sole_frame: frame of the sole plate body (below the force sensor).
        sole_center_frame: site at the centre of the sole's contact plane, under the ankle.
        corner_frames: sites on the sole's contact plane at its corners (three or more, the
            contact points; four for both robots here: toe-left, toe-right, heel-left,
            heel-right).
        ft_site: site of the six-axis force/torque sensor between ankle and sole.
        force_sensor, torque_sensor: names of the sensor's force (N) and torque (Nm) channels.
        pitch_joints: the leg's hip pitch, knee and ankle pitch joints (the stance's knee
            bend is set on them: :meth:`RobotSpec.with_knee_bend`).
        leg_joints: the leg's joints from the hip down to the ankle (a chain: each one's
            parent joint is the one before it, the first's the floating base).
        hip_yaw_joint: the leg's hip yaw (it keeps a posture pull the other leg joints do
            not: it holds the pelvis's yaw, which the feet and the base do not decide).
    """

    side: str
    ankle_frame: str
    sole_frame: str
    sole_center_frame: str
    corner_frames: tuple[str, ...]
    ft_site: str
    force_sensor: str
    torque_sensor: str
    pitch_joints: tuple[str, str, str]
    leg_joints: tuple[str, ...]
    hip_yaw_joint: str


@dataclass(frozen=True)
class JointLimits:
    """Limits of the actuated joints, in actuated-joint order.

    Attributes:
        position_min_rad, position_max_rad: joint range (rad).
        velocity_max_rad_s: largest joint speed (rad/s).
        torque_max_nm: largest joint torque magnitude (Nm), from the MJCF ``actuatorfrcrange``.
    """

    position_min_rad: tuple[float, ...]
    position_max_rad: tuple[float, ...]
    velocity_max_rad_s: tuple[float, ...]
    torque_max_nm: tuple[float, ...]


@dataclass(frozen=True)
class RobotSpec:
    """Everything the rest of the code needs to know about a robot by name.

    Attributes:
        name: registry key.
        mjcf_path: the single model file both MuJoCo and Pinocchio load.
        root_body: the floating-base body (free joint).
        upper_body: the body whose inclination is controlled (carries the IMU).
        push_body: the body an external push is applied to.
        imu_site, gyro_sensor, accel_sensor: the IMU and its channels (rad/s, m/s^2).
        truth_quat_sensor: ground-truth orientation of the IMU site, for logging only.
        feet: left and right :class:`FootSpec`.
        actuated_joints: joint names in actuated (command) order.
        nominal_joint_positions_rad: the standing pose: knees slightly bent, soles flat.
        velocity_max_rad_s: joint speed limits by joint name (the MJCF has no field for them).
        waist_joint: the joint the upper body turns about as the paper's flywheel (Sec. VI-C):
            its subtree's inertia is the flywheel's.
        zmp_shift_max_m: the largest shift (sole frame x, y; m) of a support's planned ZMP
            that the gait generators make to meet their boundary conditions: within the sole
            with a margin.
        tuning: the robot's own settings of the controller and the gait, as dotted scenario
            keys (``{"stabilizer.wheel_kp": 400.0}``): every scenario run on this robot
            starts from them, under what the scenario itself sets (see
            :func:`wbc.app.scenario.apply_overrides`); empty: the defaults.
    """

    name: str
    mjcf_path: Path
    root_body: str
    upper_body: str
    push_body: str
    imu_site: str
    gyro_sensor: str
    accel_sensor: str
    truth_quat_sensor: str
    feet: tuple[FootSpec, FootSpec]
    actuated_joints: tuple[str, ...]
    nominal_joint_positions_rad: dict[str, float] = field(repr=False)
    velocity_max_rad_s: dict[str, float] = field(repr=False)
    waist_joint: str = ""
    zmp_shift_max_m: tuple[float, float] = (0.07, 0.035)
    tuning: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def left_foot(self) -> FootSpec:
        return self.feet[0]

    @property
    def right_foot(self) -> FootSpec:
        return self.feet[1]

    @property
    def nominal_knee_rad(self) -> float:
        """The standing pose's knee bend (rad; the left knee)."""
        return self.nominal_joint_positions_rad.get(self.feet[0].pitch_joints[1], 0.0)

    def with_knee_bend(self, knee_rad: float) -> RobotSpec:
        """This spec with a standing pose whose knees are bent by ``knee_rad``, the hip and
        ankle pitch each taking half of it back so that the soles stay flat; the hips stay
        above the ankles for a thigh as long as the shank (biped130's: 0.3 m each)."""
        pose = dict(self.nominal_joint_positions_rad)
        for foot in self.feet:
            hip, knee, ankle = foot.pitch_joints
            pose[hip], pose[knee], pose[ankle] = -0.5 * knee_rad, knee_rad, -0.5 * knee_rad
        return replace(self, nominal_joint_positions_rad=pose)

    def nominal_pose(self) -> list[float]:
        """Nominal joint positions (rad) in actuated-joint order."""
        return [self.nominal_joint_positions_rad.get(j, 0.0) for j in self.actuated_joints]

    def joint_limits(self) -> JointLimits:
        """Joint ranges and torque limits read from the model file, speed limits from the spec."""
        ranges, torques = parse_joint_limits(self.mjcf_path)
        missing = [j for j in self.actuated_joints if j not in ranges]
        if missing:
            raise ModelError(f"{self.mjcf_path}: actuated joints {missing} not found in the model")
        return JointLimits(
            position_min_rad=tuple(ranges[j][0] for j in self.actuated_joints),
            position_max_rad=tuple(ranges[j][1] for j in self.actuated_joints),
            velocity_max_rad_s=tuple(self.velocity_max_rad_s[j] for j in self.actuated_joints),
            torque_max_nm=tuple(torques[j] for j in self.actuated_joints),
        )


def parse_joint_limits(mjcf_path: Path) -> tuple[dict[str, tuple[float, float]], dict[str, float]]:
    """Read hinge ranges (rad) and actuator force ranges (Nm) from an MJCF file.

    Returns:
        (ranges, torque_max) keyed by joint name.
    """
    root = ET.parse(mjcf_path).getroot()
    ranges: dict[str, tuple[float, float]] = {}
    torques: dict[str, float] = {}
    for joint in root.iter("joint"):
        name = joint.get("name")
        if name is None:
            continue
        if "range" in joint.attrib:
            lo, hi = (float(x) for x in joint.get("range", "").split())
            ranges[name] = (lo, hi)
        if "actuatorfrcrange" in joint.attrib:
            lo, hi = (float(x) for x in joint.get("actuatorfrcrange", "").split())
            torques[name] = min(-lo, hi)
    return ranges, torques


def _foot(prefix: str, side: str) -> FootSpec:
    return FootSpec(
        side=side,
        ankle_frame=f"{prefix}_foot",
        sole_frame=f"{prefix}_sole",
        sole_center_frame=f"{prefix}_sole_center",
        corner_frames=(
            f"{prefix}_toe_left",
            f"{prefix}_toe_right",
            f"{prefix}_heel_left",
            f"{prefix}_heel_right",
        ),
        ft_site=f"{prefix}_ft_sensor",
        force_sensor=f"{prefix}_ft_force",
        torque_sensor=f"{prefix}_ft_torque",
        pitch_joints=(f"{prefix}_hip_pitch", f"{prefix}_knee", f"{prefix}_ankle_pitch"),
        leg_joints=tuple(f"{prefix}_{j}" for j in _LEG),
        hip_yaw_joint=f"{prefix}_hip_yaw",
    )


_LEG = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
_ARM = ("shoulder_pitch", "shoulder_roll", "elbow")

# Knees bent by 2 * 15 deg; hip and ankle pitch undo it so the soles stay flat.
_KNEE_BEND_RAD = math.radians(15.0)
_BIPED130_NOMINAL = {
    "l_hip_pitch": -_KNEE_BEND_RAD,
    "l_knee": 2 * _KNEE_BEND_RAD,
    "l_ankle_pitch": -_KNEE_BEND_RAD,
    "r_hip_pitch": -_KNEE_BEND_RAD,
    "r_knee": 2 * _KNEE_BEND_RAD,
    "r_ankle_pitch": -_KNEE_BEND_RAD,
    "l_shoulder_roll": 0.15,
    "r_shoulder_roll": -0.15,
    "l_elbow": -0.3,
    "r_elbow": -0.3,
}
# Joint speed limits (rad/s) of electric joints of a robot this size.
_SPEED_RAD_S = {"waist_yaw": 6.0, **{a: 8.0 for a in _ARM}, "hip_yaw": 8.0, "hip_roll": 8.0,
                "hip_pitch": 10.0, "knee": 12.0, "ankle_pitch": 10.0, "ankle_roll": 8.0}


def _biped130() -> RobotSpec:
    joints = ("waist_yaw",) + tuple(f"{s}_{j}" for s in "lr" for j in _ARM) + tuple(
        f"{s}_{j}" for s in "lr" for j in _LEG
    )
    speed = {j: _SPEED_RAD_S[j.split("_", 1)[1] if j[1] == "_" else j] for j in joints}
    return RobotSpec(
        name="biped130",
        mjcf_path=MODELS_DIR / "biped130.xml",
        root_body="pelvis",
        upper_body="torso",
        push_body="torso",
        imu_site="imu",
        gyro_sensor="imu_gyro",
        accel_sensor="imu_accel",
        truth_quat_sensor="imu_quat_truth",
        feet=(_foot("l", "left"), _foot("r", "right")),
        actuated_joints=joints,
        nominal_joint_positions_rad=dict(_BIPED130_NOMINAL),
        velocity_max_rad_s=speed,
        waist_joint="waist_yaw",
        zmp_shift_max_m=(0.07, 0.035),  # the 0.22 x 0.12 m sole, 0.13 ahead of the ankle
    )


# the G1's standing pose: knees bent 0.6 rad, the hip and ankle pitch taking half each back
# (thigh 0.34 m, shank 0.30 m: the CoM stands 27 mm ahead of the ankles, inside the sole);
# the legs rolled 0.12 rad inward at the hips (and back at the ankles, soles flat): the feet
# 0.11 m apart instead of the hips' 0.24 m (5 cm between the soles' edges). At 0.24 m
# walking in place swayed the CoM so far that the soles slid in MuJoCo under the lateral
# ground force (walk-in-place, 12 s: landing error 26.9 mm; feet 0.18 m apart: 22.9 mm;
# 0.13 m: 9.4 mm, and 20.2 mm over 30 s; 0.11 m: 5.3 mm over 30 s);
# arms a little away from the body, elbows bent
_G1_NOMINAL = {
    **{f"{s}_hip_pitch_joint": -0.3 for s in ("left", "right")},
    **{f"{s}_knee_joint": 0.6 for s in ("left", "right")},
    **{f"{s}_ankle_pitch_joint": -0.3 for s in ("left", "right")},
    "left_hip_roll_joint": -0.12, "left_ankle_roll_joint": 0.12,
    "right_hip_roll_joint": 0.12, "right_ankle_roll_joint": -0.12,
    "left_shoulder_roll_joint": 0.2, "right_shoulder_roll_joint": -0.2,
    "left_elbow_joint": 0.6, "right_elbow_joint": 0.6,
}


_G1_TUNING = {
    # a gentler first weight shift: with the default 0.3 s start double support a 30 s walk
    # in place ended at 19.4 mm landing and 20.5 mm CoM error (limits 20), with 0.6 s at 15.9
    # and 16.9 mm (the soles' slip in the first steps stays in the leg odometry); walking
    # forward 23.1 / 25.0 mm against 16.0 / 13.3 mm
    "gait.start_double_support_s": 0.6,
    # the upper body's return to upright critically damped at 20 rad/s (the default 25 / 10:
    # 5 rad/s): standing, a 26.7 N push peaked at 9.9 deg and came back below 0.2 deg in
    # 1.99 s of the 2 s allowed with the default, at 2.3 deg in 0.18 s with this
    "stabilizer.wheel_kp": 400.0,
    "stabilizer.wheel_kd": 40.0,
}
"""The G1's own settings (:attr:`RobotSpec.tuning`), each measured on its scenarios."""


def _g1_foot(side: str) -> FootSpec:
    return FootSpec(
        side=side,
        ankle_frame=f"{side}_ankle_roll_link",
        sole_frame=f"{side}_sole",
        sole_center_frame=f"{side}_sole_center",
        corner_frames=tuple(f"{side}_{c}" for c in ("toe_left", "toe_right", "heel_left",
                                                     "heel_right")),
        ft_site=f"{side}_ft_sensor",
        force_sensor=f"{side}_ft_force",
        torque_sensor=f"{side}_ft_torque",
        pitch_joints=tuple(f"{side}_{j}_joint" for j in ("hip_pitch", "knee", "ankle_pitch")),
        leg_joints=tuple(f"{side}_{j}_joint" for j in ("hip_pitch", "hip_roll", "hip_yaw", "knee",
                                                        "ankle_pitch", "ankle_roll")),
        hip_yaw_joint=f"{side}_hip_yaw_joint",
    )


def _g1() -> RobotSpec:
    """The Unitree G1 of example-robot-data (``models/g1.py`` builds its MJCF)."""
    from models.g1 import g1_mjcf_path, g1_urdf_path, urdf_joint_limits

    try:
        path = g1_mjcf_path()
    except FileNotFoundError as exc:
        raise ModelFileNotFoundError(str(exc)) from None
    limits = urdf_joint_limits(g1_urdf_path())
    return RobotSpec(
        name="g1",
        mjcf_path=path,
        root_body="pelvis",
        upper_body="torso_link",
        push_body="torso_link",
        imu_site="imu",
        gyro_sensor="imu_gyro",
        accel_sensor="imu_accel",
        truth_quat_sensor="imu_quat_truth",
        feet=(_g1_foot("left"), _g1_foot("right")),
        actuated_joints=tuple(limits),
        nominal_joint_positions_rad=dict(_G1_NOMINAL),
        velocity_max_rad_s={name: lim[3] for name, lim in limits.items()},
        waist_joint="waist_yaw_joint",
        # the 0.17 m sole runs from 0.05 behind the ankle to 0.12 ahead, 0.05-0.06 m wide:
        # biped130's margins in proportion (0.78 of the shorter half-length, 0.58 of the
        # half-width)
        zmp_shift_max_m=(0.039, 0.0145),
        tuning=dict(_G1_TUNING),
    )


_REGISTRY = {"biped130": _biped130, "g1": _g1}


def available_robots() -> list[str]:
    """Names accepted by :func:`get_robot_spec`."""
    return sorted(_REGISTRY)


def get_robot_spec(name: str = "biped130") -> RobotSpec:
    """Spec of a registered robot.

    Raises:
        UnknownRobotError: the name is not registered (the message lists the valid names).
        ModelFileNotFoundError: the spec's model file is missing.
    """
    try:
        spec = _REGISTRY[name]()
    except KeyError:
        raise UnknownRobotError(
            f"unknown robot {name!r}; available robots: {', '.join(available_robots())}"
        ) from None
    if not spec.mjcf_path.is_file():
        raise ModelFileNotFoundError(f"model file of robot {name!r} not found: {spec.mjcf_path}")
    return spec
