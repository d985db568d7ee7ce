# SPDX-License-Identifier: Apache-2.0
"""The Unitree G1 (29 joints, 1.32 m, 33.3 kg) from example-robot-data's URDF, as an MJCF file
that MuJoCo and Pinocchio both load.

Nothing of the robot is copied into this repository: the MJCF is built from the installed
package's URDF (``pip install example-robot-data``, BSD-3; its meshes stay where pip put them)
the first time it is asked for, and kept in a cache folder under a name that carries a digest of
the URDF and of this builder, so a new URDF or a new builder makes a new file.

What the build adds to the URDF, for this controller and its simulation:

* a free joint at the pelvis (MuJoCo's URDF import welds the root to the world);
* under each ankle roll link, a massless **sole** body with a six-axis force/torque sensor site
  at the ankle roll axis, a site at the sole's centre under the ankle and four corner sites on
  the contact plane, with the URDF's four sole spheres (radius 5 mm) moved into it as the only
  contacts of the foot. The real G1 has no ankle force/torque sensors: the simulated ones give
  the ground reaction that the paper's ground reaction force control (Sec. V) and the
  touchdown detection use; a G1 without them would have to estimate it from joint torques;
* an IMU site (gyro, accelerometer, and a ground-truth orientation for logging) at the URDF's
  ``imu_in_torso`` link;
* a torque motor per joint, limited by the URDF's effort (the joints' ``actuatorfrcrange``);
* joint armature and damping (the URDF has none), a floor, and the simulation's options
  (elliptic friction cones with no-slip iterations: the soles do not creep, see
  ``_add_simulation``);
* collision: the other links' collision meshes touch only the floor (a fall), not each other.
"""

from __future__ import annotations

import hashlib
import os
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from models import cache_folder

__all__ = ["G1_URDF_RELATIVE", "g1_mjcf_path", "g1_urdf_path", "urdf_joint_limits"]

G1_URDF_RELATIVE = Path("robots/g1_description/urdf/g1_29dof_rev_1_0.urdf")
"""The URDF inside example-robot-data's share folder."""

_PACKAGE_URL = "package://example-robot-data/robots/g1_description/"
_BUILD_VERSION = "2"  # bump when the build below changes

ARMATURE_KG_M2 = 0.01
"""Rotor inertia at each joint (kg m^2): the URDF gives none; of the order of the G1's own
(its motors' rotor inertia times the square of their 10-25:1 gear ratios)."""

DAMPING_NMS_RAD = 0.1
"""Viscous joint damping (Nm s/rad); the controller's model includes it."""

SOLE_HEIGHT_M = 0.035
"""The contact plane below the ankle roll axis (m): the URDF's sole spheres' centres are 30 mm
below it and their radius 5 mm."""

# the URDF's sole spheres (ankle roll link frame, x forward, y left), toe-left, toe-right,
# heel-left, heel-right: a trapezoid 0.17 m long, 0.06 m wide at the toe and 0.05 m at the heel
SOLE_CORNERS_XY_M = ((0.12, 0.03), (0.12, -0.03), (-0.05, 0.025), (-0.05, -0.025))

_CORNER_GEOM = {"type": "sphere", "size": "0.005", "contype": "2", "conaffinity": "1",
                "condim": "3", "friction": "1.0 0.005 0.0001", "solref": "0.004 1",
                "solimp": "0.95 0.99 0.001", "rgba": "0.9 0.2 0.2 1", "density": "0"}


def share_folders() -> list[Path]:
    """The ``cmeel.prefix/share/example-robot-data`` folders on ``sys.path``."""
    out = []
    for entry in sys.path:
        folder = Path(entry) / "cmeel.prefix" / "share" / "example-robot-data"
        if folder.is_dir():
            out.append(folder)
    return out


def g1_urdf_path() -> Path:
    """The installed G1 URDF; raises ``FileNotFoundError`` saying how to install it."""
    for folder in share_folders():
        path = folder / G1_URDF_RELATIVE
        if path.is_file():
            return path
    raise FileNotFoundError(
        f"the Unitree G1 URDF ({G1_URDF_RELATIVE}) was not found under any "
        "cmeel.prefix/share/example-robot-data on sys.path: pip install "
        "'example-robot-data==6.0.0' (or this project's [robots] extra)")


def urdf_joint_limits(urdf_path: Path) -> dict[str, tuple[float, float, float, float]]:
    """Per revolute joint of the URDF: (lower, upper) position (rad), effort (Nm), velocity
    (rad/s), in the URDF's order."""
    out = {}
    for joint in ET.parse(urdf_path).getroot().iter("joint"):
        if joint.get("type") != "revolute":
            continue
        limit = joint.find("limit")
        out[joint.get("name")] = (float(limit.get("lower")), float(limit.get("upper")),
                                  float(limit.get("effort")), float(limit.get("velocity")))
    return out


def g1_mjcf_path() -> Path:
    """The G1's MJCF, built from the installed URDF if the cache does not hold it yet.

    The file names the meshes by their absolute paths in the installation it was built
    from, so its digest covers that installation's folder too: another virtual environment
    (or a reinstall elsewhere) gets a file of its own, not one whose meshes were deleted
    with the environment that built it."""
    urdf_path = g1_urdf_path()
    text = urdf_path.read_text()
    package_root = urdf_path.parents[1].resolve()
    builder = Path(__file__).read_bytes()
    digest = hashlib.sha256(text.encode() + builder + _BUILD_VERSION.encode()
                            + str(package_root).encode()).hexdigest()[:12]
    path = cache_folder() / f"g1_29dof-{digest}.xml"
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(build_g1_mjcf(text, package_root))
        tmp.replace(path)  # atomic: a parallel build writes the same file
    return path


def build_g1_mjcf(urdf_text: str, package_root: Path) -> str:
    """The MJCF text of the G1 from its URDF text (see the module docstring)."""
    import mujoco

    urdf = urdf_text.replace(_PACKAGE_URL, f"{package_root.resolve()}/")
    head_end = urdf.index(">", urdf.index("<robot")) + 1
    urdf = (urdf[:head_end] + '<mujoco><compiler fusestatic="false" discardvisual="false" '
            'balanceinertia="true" strippath="false"/></mujoco>' + urdf[head_end:])
    spec = mujoco.MjSpec.from_string(urdf)
    spec.worldbody.first_body().add_freejoint()
    root = ET.fromstring(spec.to_xml())
    _add_simulation(root)
    joints = []
    for body in root.iter("body"):
        for joint in body.findall("joint"):
            if joint.get("type", "hinge") == "hinge":
                joint.set("armature", f"{ARMATURE_KG_M2}")
                joint.set("damping", f"{DAMPING_NMS_RAD}")
                joints.append(joint.get("name"))
        for geom in body.findall("geom"):
            if geom.get("contype") != "0":  # a collision geom: the floor only
                geom.set("contype", "4")
                geom.set("conaffinity", "0")
    for side in ("left", "right"):
        _add_sole(_body(root, f"{side}_ankle_roll_link"), side)
    ET.SubElement(_body(root, "imu_in_torso"), "site", name="imu", size="0.005")
    actuator = ET.SubElement(root, "actuator")
    for name in joints:
        ET.SubElement(actuator, "motor", name=name, joint=name)
    sensor = ET.SubElement(root, "sensor")
    for side in ("left", "right"):
        ET.SubElement(sensor, "force", name=f"{side}_ft_force", site=f"{side}_ft_sensor")
        ET.SubElement(sensor, "torque", name=f"{side}_ft_torque", site=f"{side}_ft_sensor")
    ET.SubElement(sensor, "gyro", name="imu_gyro", site="imu")
    ET.SubElement(sensor, "accelerometer", name="imu_accel", site="imu")
    ET.SubElement(sensor, "framequat", name="imu_quat_truth", objtype="site", objname="imu")
    ET.indent(root)
    return ("<!-- Built by models/g1.py from example-robot-data's g1_29dof_rev_1_0.urdf "
            "(BSD-3); do not edit -->\n" + ET.tostring(root, encoding="unicode"))


def _body(root: ET.Element, name: str) -> ET.Element:
    for body in root.iter("body"):
        if body.get("name") == name:
            return body
    raise ValueError(f"the G1 URDF has no link {name!r}")


def _add_simulation(root: ET.Element) -> None:
    # elliptic friction cones, impratio 10 and 10 noslip iterations: with MuJoCo's defaults
    # (pyramidal cones, no noslip) the loaded soles crept 1.2 mm forward in every support
    # at 0.5 km/h (the four sole spheres alike, tangential forces below 0.2 of the normal),
    # the leg odometry took the creep for the base's motion, and walk-forward failed its
    # 20 mm at 0.5 and 1.0 km/h (33.7 / 32.4 mm); with these, 13.4 / 10.7 mm. (Each alone,
    # at the G1's first, wider stance, slid more; elliptic with impratio 10 alone: 26.4 mm,
    # with 100: 20.4 mm, at 0.5 km/h.)
    option = ET.Element("option", timestep="0.001", integrator="implicitfast",
                        cone="elliptic", impratio="10", noslip_iterations="10")
    root.insert(1, option)
    asset = root.find("asset")
    ET.SubElement(asset, "texture", name="grid", type="2d", builtin="checker", width="512",
                  height="512", rgb1="0.25 0.26 0.28", rgb2="0.32 0.33 0.35")
    ET.SubElement(asset, "material", name="grid", texture="grid", texrepeat="8 8",
                  reflectance="0")
    world = root.find("worldbody")
    world.insert(0, ET.Element("light", name="sun", pos="0 0 4", dir="0 0 -1",
                               directional="true"))
    world.insert(1, ET.Element("geom", name="floor", type="plane", size="20 20 0.1",
                               material="grid", contype="1", conaffinity="5",
                               friction="1.0 0.005 0.0001"))


def _add_sole(ankle: ET.Element, side: str) -> None:
    """The sole body under the ankle roll link: the force/torque sensor site at the ankle roll
    axis, the sole centre and corner sites on the contact plane, the sole spheres."""
    for geom in list(ankle.findall("geom")):
        if geom.get("size") == "0.005":  # the URDF's sole spheres move into the sole
            ankle.remove(geom)
    sole = ET.SubElement(ankle, "body", name=f"{side}_sole", pos="0 0 0")
    ET.SubElement(sole, "site", name=f"{side}_ft_sensor", pos="0 0 0", size="0.005")
    z = -SOLE_HEIGHT_M
    ET.SubElement(sole, "site", name=f"{side}_sole_center", pos=f"0 0 {z}", size="0.005")
    for corner, (x, y) in zip(("toe_left", "toe_right", "heel_left", "heel_right"),
                              SOLE_CORNERS_XY_M):
        ET.SubElement(sole, "site", name=f"{side}_{corner}", pos=f"{x} {y} {z}", size="0.005")
        ET.SubElement(sole, "geom", pos=f"{x} {y} {z + 0.005}", **_CORNER_GEOM)
