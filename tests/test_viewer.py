# SPDX-License-Identifier: Apache-2.0
"""The Meshcat viewer: a recording is one self-contained HTML file with the run's frames, and a
real browser (headless Chromium) draws the robot, live and from the recording."""

from __future__ import annotations

import base64
import re
import subprocess
import sys
from pathlib import Path

import meshcat
import meshcat.transformations as tf
import numpy as np
import pytest
import umsgpack
from PIL import Image

import wbc.sim.video as video_module
from models import get_robot_spec
from wbc.app.cli import main
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.viewer import (
    CAMERA_POSITION_M,
    LOOK_AT_HEIGHT_M,
    MeshcatServer,
    RunViewer,
    ViewerError,
    place_camera,
)
from wbc.control.robot_model import RobotModel
from wbc.sim import Simulator, VideoError, VideoRecorder

sys.path.insert(0, str(Path(__file__).parent))
from chromium import INSTALL_HINT, chromium_path, screenshot
from system_packages import missing_ffmpeg, missing_offscreen_gl, require_or_skip

RUN_S = 0.6
RATE_HZ = 30.0


def _browser_or_skip() -> None:
    """Skip where Chromium is missing, except in CI (``WBC_REQUIRE_BROWSER=1``): there the
    browser tests must run."""
    require_or_skip(None if chromium_path() else f"chromium not found; {INSTALL_HINT}",
                    "WBC_REQUIRE_BROWSER")


def _video_tools_or_skip() -> None:
    """Skip where ffmpeg or offscreen GL is missing, except in CI (``WBC_REQUIRE_VIDEO=1``)."""
    require_or_skip(missing_ffmpeg() or missing_offscreen_gl(), "WBC_REQUIRE_VIDEO")


def _drawn_fraction(image: Path, empty: Path) -> float:
    """Fraction of pixels that differ clearly (> 40 of 255 in a channel) from the empty scene."""
    a = np.asarray(Image.open(image).convert("RGB"), dtype=int)
    b = np.asarray(Image.open(empty).convert("RGB"), dtype=int)
    assert a.shape == b.shape
    return float(np.mean(np.abs(a - b).max(axis=2) > 40))


def _messages(html: str) -> list[dict]:
    """The scene commands a recorded page replays (msgpack, base64 in data URLs)."""
    return [umsgpack.unpackb(base64.b64decode(blob))
            for blob in re.findall(r"base64,([A-Za-z0-9+/=]+)\"", html)]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    with MeshcatServer(tmp_path_factory.mktemp("meshcat") / "server.log") as srv:
        yield srv


@pytest.fixture(scope="module")
def empty_scene(server, tmp_path_factory) -> Path:
    """A screenshot of the viewer page with nothing drawn (a second server), seen from the
    viewer's camera."""
    _browser_or_skip()
    folder = tmp_path_factory.mktemp("empty")
    with MeshcatServer(folder / "server.log") as empty:
        vis = meshcat.Visualizer(zmq_url=empty.zmq_url)
        place_camera(vis, CAMERA_POSITION_M)
        for node in ("/Grid", "/Axes"):  # where the viewer puts them under a standing robot
            vis[node].set_transform(tf.translation_matrix([0.0, 0.0, -LOOK_AT_HEIGHT_M]))
        return screenshot(empty.web_url, folder / "empty.png")


@pytest.fixture(scope="module")
def recorded(server, tmp_path_factory):
    """A short stand-push run drawn live and recorded; returns (viewer, html path)."""
    robot = RobotModel(get_robot_spec("biped130"))
    viewer = RunViewer(robot, server.zmq_url, live=True, record=True, rate_hz=RATE_HZ)
    scenario = apply_overrides(load_scenario("stand-push"), [
        f"duration_s={RUN_S}", "push.start_s=0.2", "push.duration_s=0.3"])
    run_scenario(scenario, observers=[viewer])
    viewer.close()
    html = tmp_path_factory.mktemp("rec") / "run.html"
    viewer.save_html(html)
    return viewer, html


def test_recording_is_self_contained_and_holds_every_frame(recorded):
    viewer, html_path = recorded
    html = html_path.read_text()
    # nothing is fetched from elsewhere: the only URLs are XML namespace names
    assert set(re.findall(r"https?://[^\s\"'<>)]+", html)) <= {"http://www.w3.org/1999/xhtml"}
    assert "<script src" not in html and "<link" not in html
    n_frames = round(RUN_S * RATE_HZ)
    assert len(viewer.frames) == n_frames
    # frame k shows the tick at k / rate (the first tick after it: within one 1 ms tick)
    times = np.array([f.time_s for f in viewer.frames])
    assert np.all((times - np.arange(n_frames) / RATE_HZ >= -1e-9)
                  & (times - np.arange(n_frames) / RATE_HZ < 1e-3 + 1e-9))
    animations = [m for m in _messages(html) if m.get("type") == "set_animation"]
    assert len(animations) == 1
    clips = animations[0]["animations"]
    robot_clips = [c for c in clips if "/robot/" in c["path"]]
    assert robot_clips, "the robot's links are animated"
    for clip in robot_clips:
        for track in clip["clip"]["tracks"]:
            assert len(track["keys"]) == n_frames
    # the push arrow shows while the push acts and only then
    arrow = next(c for c in clips if c["path"].endswith("push/shaft"))
    visible = next(t for t in arrow["clip"]["tracks"] if t["name"] == ".visible")
    shown = [k["time"] / RATE_HZ for k in visible["keys"] if k["value"]]
    assert shown and 0.2 - 1e-6 <= min(shown) and max(shown) < 0.5 + 1 / RATE_HZ


def test_live_viewer_draws_the_robot_in_a_browser(recorded, server, empty_scene, tmp_path):
    shot = screenshot(server.web_url, tmp_path / "live.png")
    drawn = _drawn_fraction(shot, empty_scene)
    print(f"live: {drawn:.3%} of the pixels differ from the empty scene")
    assert 0.01 < drawn < 0.3  # the robot, on the same page


def test_recorded_html_draws_the_robot_offline(recorded, empty_scene, tmp_path):
    _, html = recorded
    shot = screenshot(html.as_uri(), tmp_path / "recorded.png")
    drawn = _drawn_fraction(shot, empty_scene)
    print(f"recorded: {drawn:.3%} of the pixels differ from the empty scene")
    assert 0.01 < drawn < 0.3


def test_viewer_options_are_checked_before_the_run(capsys):
    assert main(["run", "stand", "--record", "out.txt"]) == 2
    assert "'out.txt' does not end in .html" in capsys.readouterr().err
    assert main(["run", "stand", "--viewer-hold"]) == 2
    assert "--viewer meshcat" in capsys.readouterr().err
    assert main(["run", "jumping-pendulum", "--viewer", "meshcat"]) == 2
    assert "reduced model" in capsys.readouterr().err
    with pytest.raises(ViewerError, match="rate_hz"):
        RunViewer(RobotModel(get_robot_spec("biped130")), "tcp://127.0.0.1:1", rate_hz=500.0)


def test_video_is_rendered_offscreen_into_an_mp4(tmp_path, capsys):
    _video_tools_or_skip()
    video = tmp_path / "stand.mp4"
    rc = main(["run", "stand", "--set", "duration_s=0.5", "--out", str(tmp_path / "run"),
               "--video", str(video)])
    assert rc == 0
    frames = subprocess.run(
        ["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
         "stream=nb_read_frames", "-of", "csv=p=0", str(video)],
        capture_output=True, text=True, check=True).stdout
    assert int(frames) == 15  # 0.5 s at 30 frames per simulated second
    assert f"wrote {video}" in capsys.readouterr().out
    assert main(["run", "stand", "--video", str(tmp_path / "stand.avi")]) == 2
    assert "does not end in .mp4" in capsys.readouterr().err


def test_cli_plot_writes_the_figures_of_a_run(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["run", "stand", "--set", "duration_s=0.3", "--out", str(run)]) == 0
    assert main(["plot", str(run), "--out", str(tmp_path / "png")]) == 0
    written = sorted(p.name for p in (tmp_path / "png").glob("*.png"))
    assert written == ["balance.png", "footprints.png", "moment_split.png"]
    assert main(["plot", str(tmp_path / "nothing-here")]) == 2
    assert "nothing-here" in capsys.readouterr().err


class _FakeRenderer:
    """Stands in for ``mujoco.Renderer`` where a test needs GL to be there."""

    def __init__(self, *args, **kwargs):
        pass

    def close(self):
        pass


def _no_gl(*args, **kwargs):
    raise RuntimeError("no OpenGL context")


def test_video_error_names_offscreen_gl_when_only_gl_is_missing(tmp_path, monkeypatch):
    spec = get_robot_spec("biped130")
    sim = Simulator(spec, RobotModel(spec).joint_names)
    monkeypatch.setattr(video_module.shutil, "which", lambda name: f"/usr/bin/{name}")
    monkeypatch.setattr(video_module.mujoco, "Renderer", _no_gl)
    monkeypatch.setattr(video_module.subprocess, "Popen", _never_started)
    with pytest.raises(VideoError, match="offscreen rendering is unavailable.*MUJOCO_GL"):
        VideoRecorder(sim, tmp_path / "b.mp4")
    assert not (tmp_path / "b.mp4").exists()


def test_video_error_names_ffmpeg_when_only_ffmpeg_is_missing(tmp_path, monkeypatch):
    spec = get_robot_spec("biped130")
    sim = Simulator(spec, RobotModel(spec).joint_names)
    monkeypatch.setattr(video_module.shutil, "which", lambda name: None)
    monkeypatch.setattr(video_module.mujoco, "Renderer", _FakeRenderer)
    monkeypatch.setattr(video_module.subprocess, "Popen", _never_started)
    with pytest.raises(VideoError, match="needs ffmpeg on the PATH.*apt-get install ffmpeg"):
        VideoRecorder(sim, tmp_path / "a.mp4")
    assert not (tmp_path / "a.mp4").exists()


def _never_started(*args, **kwargs):
    raise AssertionError("no encoder is started when a piece is missing")


def test_watching_or_recording_a_run_does_not_change_it(tmp_path, capsys):
    """The live viewer (its server, its drawing process) and a recording leave the run as it
    is: the same log, bit for bit, as a run without them."""
    from test_reproducible import assert_same_log

    run = ["run", "walk-in-place", "--set", "duration_s=1.5", "--set", "criteria.min_steps=1"]
    assert main([*run, "--out", str(tmp_path / "plain")]) == 0
    assert main([*run, "--out", str(tmp_path / "live"), "--viewer", "meshcat"]) == 0
    assert main([*run, "--out", str(tmp_path / "rec"), "--record", str(tmp_path / "r.html")]) == 0
    capsys.readouterr()
    plain = dict(np.load(tmp_path / "plain" / "log.npz"))
    for other in ("live", "rec"):
        assert_same_log(plain, dict(np.load(tmp_path / other / "log.npz")))
