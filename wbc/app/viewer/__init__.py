# SPDX-License-Identifier: Apache-2.0
"""Meshcat view of a run, live in a browser or recorded as one self-contained HTML file.

The robot is drawn from its model file's own visual geometry (Pinocchio's
:class:`~pinocchio.visualize.MeshcatVisualizer` on the MJCF: another robot's model file is
drawn the same way, nothing here is specific to ``biped130``), with the run's overlays: the
CoM and its ground projection, the desired and measured ZMP, the support polygon, the push as
an arrow while it acts, the planned landing points and the footprints where the feet actually
landed, on a ground grid; a legend, a clock and the run's timeline stay in the view's corners
(:mod:`wbc.app.viewer.hud`).

The viewer reads the rows the runner logs (one per tick) and draws one in every
``1 / rate_hz`` s of simulated time, so drawing never runs every tick. The Meshcat server runs
as a child process whose output goes to a file: a server left to write into a pipe nobody
reads stops answering after a while.

This package (the scene here, the display in :mod:`wbc.app.viewer.hud`) is the only one that
imports Meshcat.
"""

from __future__ import annotations

import contextlib
import io
import multiprocessing
import queue
import re
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Self

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation
from pinocchio.visualize import MeshcatVisualizer
from scipy.spatial import ConvexHull, QhullError

from gait.terrain import Terrain
from models import RobotSpec
from wbc.app.viewer.hud import LEGEND, Hud, TimedPush
from wbc.control.robot_model import RobotModel
from wbc.control.small_math import yaw_of
from wbc.errors import ConfigError

__all__ = ["CAMERA_POSITION_M", "MeshcatServer", "RunViewer", "SceneDrawer", "ViewerError",
           "place_camera"]

CONTACT_FORCE_N = 5.0  # a foot whose contact force exceeds this is in the support polygon
PUSH_ARROW_M_PER_N = 0.004  # arrow length per newton of push
TERRAIN_COLOUR = 0x8C857A  # the terrain's boxes (the simulator's colour)
GROUND_HALF_M, GROUND_CELL_M = 4.0, 0.25  # the ground grid: +-4 m around the robot
COLOUR = {what: int(colour[1:], 16) for what, _, colour in LEGEND}
POLYGON_EDGES = 8  # the hull of two rectangular soles has at most 8 edges
OVERLAY = "overlays"
CAMERA_POSITION_M = np.array([1.0, -1.5, 0.45])  # from the point looked at (world, m)
LOOK_AT_HEIGHT_M = 0.55  # the camera looks at this height above the ground under the CoM


class ViewerError(ConfigError):
    """The viewer cannot start (no Meshcat server, a bad output path)."""


class MeshcatServer:
    """A ``meshcat-server`` child process, its output in ``log_path``.

    Use as a context manager; :attr:`zmq_url` and :attr:`web_url` are read from its output.
    """

    def __init__(self, log_path: Path, timeout_s: float = 20.0):
        self.log_path = Path(log_path)
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        self._log = open(self.log_path, "w")  # noqa: SIM115 - the child writes it until close()
        self._proc = subprocess.Popen(
            [sys.executable, "-u", "-m", "meshcat.servers.zmqserver"],
            stdout=self._log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        self.zmq_url, self.web_url = self._read_urls(timeout_s)

    def _read_urls(self, timeout_s: float) -> tuple[str, str]:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            text = self.log_path.read_text()
            zmq = re.search(r"zmq_url=(\S+)", text)
            web = re.search(r"web_url=(\S+)", text)
            if zmq and web:
                return zmq.group(1), web.group(1)
            if self._proc.poll() is not None:
                break
            time.sleep(0.05)
        self.close()
        raise ViewerError(f"the Meshcat server did not start within {timeout_s:.0f} s; its "
                          f"output is in {self.log_path}")

    def close(self) -> None:
        if self._proc.poll() is None:
            self._proc.terminate()
            try:
                self._proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                self._proc.kill()
        self._log.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def place_camera(vis: meshcat.Visualizer, position_m: np.ndarray) -> None:
    """Put Meshcat's camera at ``position_m`` from the point it looks at (world, m)."""
    # the camera's own node is y-up: world (x, y, z) is (x, z, -y) there
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(position_m[0]), float(position_m[2]), float(-position_m[1])])


@dataclass
class _Frame:
    """What one drawn frame shows (world frame, m, N)."""

    time_s: float
    q: np.ndarray
    com: np.ndarray
    zmp_des: np.ndarray | None
    zmp_meas: np.ndarray | None
    polygon: np.ndarray  # (k, 2) hull vertices, counter-clockwise
    push_force: np.ndarray
    push_point: np.ndarray
    landing: np.ndarray | None  # (2, 3) planned landing points of the feet
    footprints: list = field(default_factory=list)  # (x, y, yaw, z) of the touchdowns so far
    ground_z: float = 0.0  # the supporting soles' mean height: the markers drawn on it


def _segment_transform(p0: np.ndarray, p1: np.ndarray) -> tuple[np.ndarray, float]:
    """Pose (4x4) at the midpoint of p0-p1 whose x axis points from p0 to p1, and the length."""
    d = p1 - p0
    length = float(np.linalg.norm(d))
    T = np.eye(4)
    T[:3, 3] = 0.5 * (p0 + p1)
    if length > 1e-9:
        T[:3, :3] = pin.Quaternion.FromTwoVectors(np.array([1.0, 0.0, 0.0]), d / length
                                                  ).toRotationMatrix()
    return T, length


def _translation(p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


class SceneDrawer:
    """The Meshcat scene of a run: the robot from its model's visual geometry and the
    overlays; :meth:`draw` places one :class:`_Frame` on the live scene or on an animation
    frame.

    Args:
        spec: the robot (its model file is read again here, so that a drawing process can
            build its own).
        zmq_url: the Meshcat server's ZMQ address.
    """

    def __init__(self, spec: RobotSpec, zmq_url: str, title: str = "",
                 duration_s: float | None = None, pushes: tuple[TimedPush, ...] = (),
                 terrain: Terrain | None = None):
        robot = RobotModel(spec)
        with contextlib.redirect_stdout(io.StringIO()):  # it prints the URL: the CLI does
            self.vis = meshcat.Visualizer(zmq_url=zmq_url)
        model = robot.model
        visual = pin.buildGeomFromMJCF(model, str(spec.mjcf_path), pin.GeometryType.VISUAL)
        for obj in list(visual.geometryObjects):  # the floor: Meshcat draws its own grid
            if type(obj.geometry).__name__ in ("Halfspace", "Plane"):
                visual.removeGeometryObject(obj.name)
        self.viz = MeshcatVisualizer(model, visual, visual)
        self.viz.initViewer(viewer=self.vis)
        self.viz.loadViewerModel(rootNodeName="robot")
        self.sole_size_m = robot.sole_size_m()
        place_camera(self.vis, CAMERA_POSITION_M)
        self._create_overlays()
        self.floor_z = 0.0
        if terrain is not None:
            self._draw_terrain(terrain)
        self.hud = Hud(self.vis, title or spec.name, duration_s, pushes)
        self.footprints_drawn = 0

    def _create_overlays(self) -> None:
        o = self.vis[OVERLAY]
        def on_top(color: int, opacity: float = 0.95):
            # drawn after the robot and without the depth test: visible through the soles
            # and the trunk, as markers should be
            return mg.MeshLambertMaterial(color=color, opacity=opacity, transparent=True,
                                          depthTest=False)
        c = COLOUR
        # big enough to see from the default camera 2.4 m away; the desired ZMP a wide thin
        # disc, the measured one a smaller, higher one: both show where they coincide
        o["com"].set_object(mg.Sphere(0.04), on_top(c["centre of mass and its ground point"]))
        o["com_ground"].set_object(mg.Cylinder(0.004, 0.035),
                                   on_top(c["centre of mass and its ground point"]))
        o["zmp_des"].set_object(mg.Cylinder(0.006, 0.03), on_top(c["desired ZMP"]))
        o["zmp_meas"].set_object(mg.Cylinder(0.008, 0.018),
                                 on_top(c["measured ZMP (six-axis sensors)"]))
        edge = mg.Box([1.0, 0.015, 0.002])
        for i in range(POLYGON_EDGES):
            o[f"polygon/{i}"].set_object(edge, on_top(c["support polygon"]))
        arrow = mg.MeshLambertMaterial(color=c["push, while it acts"])
        o["push/shaft"].set_object(mg.Cylinder(1.0, 0.02), arrow)
        o["push/head"].set_object(mg.Cylinder(0.1, radiusTop=0.0, radiusBottom=0.05), arrow)
        length, width = self.sole_size_m
        for k in range(2):
            o[f"landing/{k}"].set_object(mg.Box([length, width, 0.002]),
                                         on_top(c["planned landing"], 0.5))
        for node in ("push/shaft", "push/head"):
            o[node].set_property("visible", False)
        # Meshcat's own grid is drawn as 20 m lines, which a browser drops where they pass
        # behind the camera (the grid then stops short of the robot): this one is made of
        # cell-long segments, and moves with the robot a metre at a time
        self.vis["/Grid"].set_property("visible", False)
        o["ground"].set_object(mg.LineSegments(mg.PointsGeometry(_grid_segments()),
                                               mg.LineBasicMaterial(color=0x8A8A8A)))

    def _draw_terrain(self, terrain: Terrain) -> None:
        """The terrain's blocks and ramps as boxes (the simulator's own,
        :meth:`gait.terrain.Terrain.boxes`), the ground grid at its floor."""
        material = mg.MeshLambertMaterial(color=TERRAIN_COLOUR)
        for name, centre, half, pitch in terrain.boxes():
            node = self.vis["terrain"][name]
            node.set_object(mg.Box([2.0 * h for h in half]), material)
            T = _translation(np.asarray(centre, float))
            T[:3, :3] = pin.rpy.rpyToMatrix(0.0, pitch, 0.0)
            node.set_transform(T)
        self.floor_z = terrain.floor_m

    def footprint(self, index: int, pose_xyyaw: np.ndarray) -> None:
        """A footprint (sole outline) at (x, y, yaw[, z]) (m, rad)."""
        length, width = self.sole_size_m
        node = self.vis[OVERLAY]["footprints"][str(index)]
        node.set_object(mg.Box([length, width, 0.003]),
                        mg.MeshLambertMaterial(color=COLOUR["where a foot landed"], opacity=0.35,
                                               transparent=True, depthTest=False))
        x, y, yaw = pose_xyyaw[:3]
        z = float(pose_xyyaw[3]) if len(pose_xyyaw) > 3 else 0.0
        T = _translation(np.array([x, y, z + 0.0015]))
        T[:3, :3] = pin.rpy.rpyToMatrix(0.0, 0.0, yaw)
        node.set_transform(T)

    def draw(self, f: _Frame, vis=None, animated: bool = False) -> None:
        """Place the robot and the overlays of frame ``f`` on ``vis`` (the live scene or an
        animation frame, which keys transforms and properties instead of setting them)."""
        vis = self.vis if vis is None else vis
        for i in range(self.footprints_drawn, len(f.footprints)):
            self.footprint(i, f.footprints[i])
        self.footprints_drawn = max(self.footprints_drawn, len(f.footprints))
        self.viz.viewer = vis
        try:
            self.viz.display(f.q)
        finally:
            self.viz.viewer = self.vis
        # the view follows the robot: the world (robot, overlays, grid) moves under the camera,
        # which keeps looking at Meshcat's origin (its orbit target cannot be moved)
        # (and up or down the terrain with the soles it stands on)
        follow = _translation(np.r_[-f.com[:2], -LOOK_AT_HEIGHT_M - f.ground_z])
        for node in (vis, vis["/Axes"]):
            node.set_transform(follow)
        o = vis[OVERLAY]
        o["ground"].set_transform(_translation(np.r_[np.round(f.com[:2]), self.floor_z]))
        o["com"].set_transform(_translation(f.com))
        g = f.ground_z  # the markers on the supporting soles' level
        o["com_ground"].set_transform(_ground_disc(f.com[:2], g + 0.002))
        for name, zmp, z in (("zmp_des", f.zmp_des, 0.003), ("zmp_meas", f.zmp_meas, 0.004)):
            _visible(o[name], zmp is not None, animated)
            if zmp is not None:
                o[name].set_transform(_ground_disc(zmp, g + z))
        n = len(f.polygon)
        for i in range(POLYGON_EDGES):
            node = o[f"polygon/{i}"]
            if i < n:
                p0 = np.r_[f.polygon[i], g + 0.002]
                p1 = np.r_[f.polygon[(i + 1) % n], g + 0.002]
                T, length = _segment_transform(p0, p1)
                _place_scaled(node, T, np.array([length, 1.0, 1.0]), animated)
            _visible(node, i < n, animated)
        force = float(np.linalg.norm(f.push_force))
        acting = force > 1e-6
        for part in ("push/shaft", "push/head"):
            _visible(o[part], acting, animated)
        if acting:
            direction = f.push_force / force
            tail = f.push_point - direction * PUSH_ARROW_M_PER_N * force
            head_base = f.push_point - direction * 0.06
            T, length = _segment_transform(tail, head_base)
            # meshcat's cylinders run along y: turn x (the segment) onto y
            T[:3, :3] = T[:3, :3] @ _X_TO_Y
            _place_scaled(o["push/shaft"], T, np.array([1.0, length, 1.0]), animated)
            Th, _ = _segment_transform(head_base, f.push_point)
            Th[:3, :3] = Th[:3, :3] @ _X_TO_Y
            o["push/head"].set_transform(Th)
        if f.landing is not None:
            for k in range(2):
                yaw_T = _translation(np.r_[f.landing[k][:2], g + 0.001])
                o[f"landing/{k}"].set_transform(yaw_T)
        if animated:  # every footprint exists from the start; each shows from its touchdown
            for i in range(self.footprints_drawn):
                _visible(o["footprints"][str(i)], i < len(f.footprints), animated)
        self.hud.show(f.time_s, None if vis is self.vis else vis, animated)

    def animation(self, frames: list[_Frame], rate_hz: float) -> Animation:
        """``frames`` as a Meshcat animation at ``rate_hz`` frames per second."""
        anim = Animation(default_framerate=rate_hz)
        self.hud.reset_animation()
        if frames:
            for i, pose in enumerate(frames[-1].footprints):
                self.footprint(i, pose)
            self.footprints_drawn = len(frames[-1].footprints)
        for i, frame in enumerate(frames):
            with anim.at_frame(self.vis, i) as target:
                self.draw(frame, target, animated=True)
        return anim


def _draw_live(spec: RobotSpec, zmq_url: str, scene: dict, frames, ready) -> None:
    """The drawing process: draws each frame it receives until it receives ``None``."""
    try:
        drawer = SceneDrawer(spec, zmq_url, **scene)
    finally:
        ready.set()
    while (frame := frames.get()) is not None:
        drawer.draw(frame)


class RunViewer:
    """Watches a run (:class:`wbc.app.runner.TickObserver`): live in Meshcat and/or recorded.

    Live drawing waits on the Meshcat server's replies for every object; a process of its
    own does it, so the control loop only hands over the newest frame (and drops it when the
    drawing lags behind) and is not slowed.

    Args:
        robot: the model whose visual geometry is drawn.
        zmq_url: the Meshcat server's ZMQ address.
        live: update the scene while the run goes on (someone watches in a browser).
        record: keep the drawn frames; :meth:`save_html` writes them as an animation.
        rate_hz: frames per second of simulated time (30-60 Hz is smooth).
        push_height_m: height of the push's point of application (m).
        title: the legend's first line (the scenario's name; default the robot's).
        duration_s: the run's duration, for the timeline (none without it).
        pushes: the run's pushes, shaded on the timeline.
        terrain: the ground off the flat floor, drawn as the simulator builds it.
    """

    def __init__(self, robot: RobotModel, zmq_url: str, live: bool = True, record: bool = False,
                 rate_hz: float = 30.0, push_height_m: float = 1.14, title: str = "",
                 duration_s: float | None = None, pushes: tuple[TimedPush, ...] = (),
                 terrain: Terrain | None = None):
        if not 1.0 <= rate_hz <= 120.0:
            raise ViewerError(f"viewer rate_hz must be within 1-120, got {rate_hz!r}")
        self.robot, self.zmq_url = robot, zmq_url
        self.live, self.record = live, record
        self.period_s = 1.0 / rate_hz
        self.rate_hz = rate_hz
        self.push_height_m = push_height_m
        self._scene = {"title": title, "duration_s": duration_s, "pushes": tuple(pushes),
                       "terrain": terrain}
        self._data = robot.model.createData()
        self._corner_frames = [list(foot.corners) for foot in robot.feet]
        self._push_frame = robot.frame_id(robot.spec.push_body)
        self.frames: list[_Frame] = []
        self.footprints: list[np.ndarray] = []  # (x, y, yaw) of each touchdown
        self._in_contact: np.ndarray | None = None
        self._start_s: float | None = None
        self.frames_drawn = 0
        self.frames_dropped = 0  # live frames skipped because the drawing lagged behind
        self._process = None
        if live:
            ctx = multiprocessing.get_context("spawn")
            self._queue = ctx.Queue(maxsize=2)
            ready = ctx.Event()
            self._process = ctx.Process(target=_draw_live, daemon=True,
                                        args=(robot.spec, zmq_url, self._scene, self._queue,
                                              ready))
            self._process.start()
            if not ready.wait(timeout=60.0) or not self._process.is_alive():
                self.close()
                raise ViewerError("the live viewer's drawing process did not start")

    # -- per tick --------------------------------------------------------------------------

    def on_tick(self, row: dict) -> None:
        """Take one logged tick; draws it if a frame is due."""
        contact = row["contact_force_world"][:, 2] > CONTACT_FORCE_N
        if self._in_contact is not None:
            for k in np.flatnonzero(contact & ~self._in_contact):
                self._touchdown(row, k)
        self._in_contact = contact
        t = float(row["time_s"])
        if self._start_s is None:
            self._start_s = t
        # frame k is due at k periods from the start (not a period after the last tick drawn):
        # the frames keep the rate exactly, as the animation's frame rate assumes
        if t + 1e-9 < self._start_s + self.frames_drawn * self.period_s:
            return
        frame = self._frame(row, contact)
        if self._process is not None:
            try:
                self._queue.put_nowait(frame)
            except queue.Full:
                self.frames_dropped += 1
        if self.record:
            self.frames.append(frame)
        self.frames_drawn += 1

    def _touchdown(self, row: dict, k: int) -> None:
        pos = row["sole_center_world"][k]
        q = row["q"]
        pin.framesForwardKinematics(self.robot.model, self._data, q)
        rot = self._data.oMf[self.robot.feet[k].sole_center].rotation
        pose = np.array([pos[0], pos[1], yaw_of(rot), pos[2]])
        self.footprints.append(pose)

    def _frame(self, row: dict, contact: np.ndarray) -> _Frame:
        q = np.asarray(row["q"], float).copy()
        pin.framesForwardKinematics(self.robot.model, self._data, q)
        corners = [self._data.oMf[c].translation for k, frames in
                   enumerate(self._corner_frames) if contact[k] for c in frames]
        polygon = np.zeros((0, 2))
        ground_z = float(np.mean([c[2] for c in corners])) if corners else 0.0
        if len(corners) >= 3:
            pts = np.array(corners)[:, :2]
            try:
                polygon = pts[ConvexHull(pts).vertices]
            except QhullError:  # degenerate (a foot on its edge)
                polygon = np.zeros((0, 2))
        top = self._data.oMf[self._push_frame].translation
        def get(key):
            value = row.get(key)
            return None if value is None or not np.all(np.isfinite(value)) else np.asarray(value)
        return _Frame(
            time_s=float(row["time_s"]), q=q, com=np.asarray(row["com_world"], float).copy(),
            zmp_des=get("zmp_des"), zmp_meas=get("zmp_meas"), polygon=polygon,
            push_force=np.asarray(row["push_force_world"], float).copy(),
            push_point=np.array([top[0], top[1], self.push_height_m]),
            landing=None if get("landing_plan") is None else get("landing_plan").copy(),
            footprints=list(self.footprints), ground_z=ground_z)

    # -- the end ---------------------------------------------------------------------------

    def close(self) -> None:
        """Stop the live drawing (after the frames in hand)."""
        if self._process is None:
            return
        if self._process.is_alive():
            with contextlib.suppress(queue.Full):
                self._queue.put(None, timeout=10.0)
            self._process.join(timeout=20.0)
        if self._process.is_alive():
            self._process.terminate()
        self._process = None

    def save_html(self, path: Path) -> int:
        """Write the recorded frames as one self-contained HTML file (a Meshcat animation that
        plays once); return its size in bytes."""
        if not self.record:
            raise ViewerError("this viewer does not record: create it with record=True")
        path = Path(path)
        if path.suffix.lower() not in (".html", ".htm"):
            raise ViewerError(f"a recording is an HTML file: {str(path)!r} does not end in .html")
        self.close()
        drawer = SceneDrawer(self.robot.spec, self.zmq_url, **self._scene)
        drawer.vis.set_animation(drawer.animation(self.frames, self.rate_hz), play=True,
                                 repetitions=1)
        html = drawer.vis.static_html()
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(html)
        return path.stat().st_size


_X_TO_Y = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # maps y onto x
_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # cylinder axis y -> z


def _grid_segments(half_m: float = GROUND_HALF_M, cell_m: float = GROUND_CELL_M) -> np.ndarray:
    """(3, 2 n) end points of the ground grid's segments, one per cell edge (m)."""
    ticks = np.arange(-half_m, half_m + 1e-9, cell_m)
    a, b = ticks[:-1], ticks[1:]
    points = []
    for t in ticks:
        for lo, hi in zip(a, b):
            points += [(t, lo, 0.0), (t, hi, 0.0), (lo, t, 0.0), (hi, t, 0.0)]
    return np.array(points, dtype=np.float32).T


def _ground_disc(xy: np.ndarray, z: float) -> np.ndarray:
    T = _translation(np.array([xy[0], xy[1], z]))
    T[:3, :3] = _Y_UP
    return T


def _visible(node, visible: bool, animated: bool) -> None:
    """Show or hide a node (an animation frame's ``set_property`` also takes a type)."""
    if animated:
        node.set_property("visible", "boolean", bool(visible))
    else:
        node.set_property("visible", bool(visible))


def _place_scaled(node, T: np.ndarray, scale: np.ndarray, animated: bool) -> None:
    """Set a pose and a per-axis scale: in one matrix live, as two keyed tracks when animated
    (an animation keys position and rotation only)."""
    if animated:
        node.set_transform(T)
        node.set_property("scale", "vector3", scale.tolist())
    else:
        S = T.copy()
        S[:3, :3] = T[:3, :3] * scale
        node.set_transform(S)
