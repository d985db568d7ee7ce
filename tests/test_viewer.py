# SPDX-License-Identifier: Apache-2.0
"""The Meshcat viewer: a recording is one self-contained HTML file with the run's frames, and a
real browser (headless Chromium) draws the robot, live and from the recording."""

from __future__ import annotations

import base64
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import umsgpack
from PIL import Image

import wbc.sim.video as video_module
from models import get_robot_spec
from wbc.app.cli import main
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.viewer import MeshcatServer, RunViewer, SceneDrawer, ViewerError
from wbc.app.viewer.hud import HUD_PATH, Hud, TimedPush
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


PUSH = TimedPush(0.2, 0.3, 40.0)


@pytest.fixture(scope="module")
def recorded(server, tmp_path_factory):
    """A short stand-push run drawn live and recorded; returns (viewer, html path)."""
    robot = RobotModel(get_robot_spec("biped130"))
    viewer = RunViewer(robot, server.zmq_url, live=True, record=True, rate_hz=RATE_HZ,
                       title="stand-push", duration_s=RUN_S, pushes=(PUSH,))
    scenario = apply_overrides(load_scenario("stand-push"), [
        f"duration_s={RUN_S}", "push.start_s=0.2", "push.duration_s=0.3"])
    run_scenario(scenario, observers=[viewer])
    viewer.close()
    html = tmp_path_factory.mktemp("rec") / "run.html"
    viewer.save_html(html)
    return viewer, html


def _scene_without(frames, hidden: str, folder: Path) -> tuple[Path, Path]:
    """The recorded run's last frame drawn live on a server of its own, and the whole run
    recorded, both with the node ``hidden`` (the robot, or the display) hidden: screenshots
    of the reference scenes, to tell what that node adds to the picture."""
    with MeshcatServer(folder / "server.log") as other:
        drawer = SceneDrawer(get_robot_spec("biped130"), other.zmq_url, title="stand-push",
                             duration_s=RUN_S, pushes=(PUSH,))
        drawer.draw(frames[-1])
        drawer.vis[hidden].set_property("visible", False)
        live = screenshot(other.web_url, folder / "live.png")
    with MeshcatServer(folder / "server2.log") as other:
        drawer = SceneDrawer(get_robot_spec("biped130"), other.zmq_url, title="stand-push",
                             duration_s=RUN_S, pushes=(PUSH,))
        drawer.vis.set_animation(drawer.animation(frames, RATE_HZ), play=True, repetitions=1)
        drawer.vis[hidden].set_property("visible", False)
        html = folder / "recorded.html"
        html.write_text(drawer.vis.static_html())
        recorded = screenshot(html.as_uri(), folder / "recorded.png")
    return live, recorded


@pytest.fixture(scope="module")
def without_robot(recorded, tmp_path_factory) -> tuple[Path, Path]:
    _browser_or_skip()
    return _scene_without(recorded[0].frames, "/meshcat/robot",
                          tmp_path_factory.mktemp("no-robot"))


@pytest.fixture(scope="module")
def without_display(recorded, tmp_path_factory) -> tuple[Path, Path]:
    _browser_or_skip()
    return _scene_without(recorded[0].frames, HUD_PATH, tmp_path_factory.mktemp("no-hud"))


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


def _digit_shown(clips, n_frames: int) -> dict[int, list[int | None]]:
    """From a recording's clips: per clock place, the digit shown at each frame (the keys of
    each digit's visibility, held until the next)."""
    shown: dict[int, list[int | None]] = {}
    for clip in clips:
        match = re.search(r"/hud/clock/(\d)/(\d)$", clip["path"])
        if not match:
            continue
        place, digit = int(match[1]), int(match[2])
        track = next(t for t in clip["clip"]["tracks"] if t["name"] == ".visible")
        on = [False] * n_frames
        keys = sorted((round(k["time"]), k["value"]) for k in track["keys"])
        for (frame, value), nxt in zip(keys, [k[0] for k in keys[1:]] + [n_frames]):
            on[frame:nxt] = [value] * (nxt - frame)
        column = shown.setdefault(place, [None] * n_frames)
        for f in range(n_frames):
            if on[f]:
                assert column[f] is None, "two digits shown at one place"
                column[f] = digit
    return shown


def test_the_recordings_clock_shows_each_frames_time_and_the_timeline_its_push(recorded):
    viewer, html_path = recorded
    messages = _messages(html_path.read_text())
    clips = next(m for m in messages if m.get("type") == "set_animation")["animations"]
    n = len(viewer.frames)
    shown = _digit_shown(clips, n)
    hud = Hud.__new__(Hud)  # only its digit rule, without a scene
    for f, frame in enumerate(viewer.frames):
        assert [shown[p][f] for p in range(4)] == Hud.digits(hud, frame.time_s)
    # the display's static parts are in the recording, under the camera
    paths = {m.get("path", "") for m in messages if m.get("type") == "set_object"}
    for part in ("legend", "clock/frame", "timeline", "timeline/cursor"):
        assert f"{HUD_PATH}/{part}" in paths
    cursor = next(c for c in clips if c["path"].endswith("/hud/timeline/cursor"))
    x = [k["value"][0] for t in cursor["clip"]["tracks"] if t["name"] == ".position"
         for k in t["keys"]]
    assert len(x) == n and np.all(np.diff(x) > 0)  # it moves on with the time


def test_the_clock_digits_leave_leading_places_blank():
    hud = Hud.__new__(Hud)
    assert Hud.digits(hud, 3.24) == [None, None, 3, 2]
    assert Hud.digits(hud, 0.0) == [None, None, 0, 0]
    assert Hud.digits(hud, 12.96) == [None, 1, 3, 0]
    assert Hud.digits(hud, 105.04) == [1, 0, 5, 0]


def test_the_ground_grid_is_made_of_cell_long_segments_and_meshcats_own_is_hidden(recorded):
    """A browser drops a line whose end lies behind the camera: Meshcat's 20 m grid lines
    then stopped short of the robot's feet."""
    from wbc.app.viewer import GROUND_CELL_M, GROUND_HALF_M, _grid_segments

    points = _grid_segments().T
    lengths = np.linalg.norm(points[1::2] - points[::2], axis=1)
    assert np.allclose(lengths, GROUND_CELL_M)
    assert np.abs(points[:, :2]).max() == pytest.approx(GROUND_HALF_M)
    _, html_path = recorded
    messages = _messages(html_path.read_text())
    assert any(m.get("type") == "set_property" and m.get("path") == "/Grid"
               and m.get("property") == "visible" and m.get("value") is False
               for m in messages)


def test_live_viewer_draws_the_robot_in_a_browser(recorded, server, without_robot, tmp_path):
    shot = screenshot(server.web_url, tmp_path / "live.png")
    drawn = _drawn_fraction(shot, without_robot[0])
    print(f"live: the robot is {drawn:.3%} of the pixels")
    assert 0.01 < drawn < 0.3  # the robot, on the same page


def test_recorded_html_draws_the_robot_offline(recorded, without_robot, tmp_path):
    _, html = recorded
    shot = screenshot(html.as_uri(), tmp_path / "recorded.png")
    drawn = _drawn_fraction(shot, without_robot[1])
    print(f"recorded: the robot is {drawn:.3%} of the pixels")
    assert 0.01 < drawn < 0.3


def test_the_legend_and_the_clock_are_in_the_top_corners_of_the_view(recorded, server,
                                                                     without_display, tmp_path):
    shot = screenshot(server.web_url, tmp_path / "live.png")
    a = np.asarray(Image.open(shot).convert("RGB"), dtype=int)
    b = np.asarray(Image.open(without_display[0]).convert("RGB"), dtype=int)
    changed = np.abs(a - b).max(axis=2) > 40
    h, w = changed.shape
    quadrant = {"top left": changed[:h // 2, :w // 2].mean(), "top right":
                changed[:h // 2, w // 2:].mean(), "bottom": changed[h // 2:].mean()}
    print({k: f"{v:.2%}" for k, v in quadrant.items()})
    assert quadrant["top left"] > 0.05 and quadrant["top right"] > 0.01  # legend; clock
    assert quadrant["bottom"] < 0.001  # and nothing over the robot's feet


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
