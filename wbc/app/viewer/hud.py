# SPDX-License-Identifier: Apache-2.0
"""The viewer's heads-up display: a legend, a clock and a timeline, fixed to Meshcat's camera.

Meshcat draws no text; these are pictures (matplotlib renders them to PNG) on planes that are
children of the camera object, so they stay in the corner of the view however the user turns
or zooms it. The clock shows the simulated time to 0.1 s: a plane per digit and place, shown
or hidden, so that a recorded animation can key it like any other property (a texture cannot
be keyed). The timeline is the run's duration with its pushes shaded and a cursor at now.

Used by :class:`wbc.app.viewer.SceneDrawer`.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from dataclasses import dataclass

import meshcat.geometry as mg
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyArrow, FancyBboxPatch, Rectangle

__all__ = ["HUD_PATH", "LEGEND", "Hud", "Plane", "TimedPush"]

HUD_PATH = "/Cameras/default/rotated/<object>/hud"
"""Where the display hangs: under Meshcat's camera object, in its frame (x right, y up, the
view along -z; m at :data:`HUD_DISTANCE_M` in front of the eye)."""
HUD_DISTANCE_M = 1.0
# at 1 m the view (Meshcat's 75 deg vertical field) is 1.53 m high, and at least 2.04 m wide in
# a window 4:3 or wider: the corners below keep the display within it
LEGEND_M = (0.52, 0.32)
LEGEND_CENTRE_M = (-0.74, 0.56)
CLOCK_M = (0.25, 0.055)
CLOCK_CENTRE_M = (0.83, 0.62)
TIMELINE_M = (0.50, 0.08)
TIMELINE_CENTRE_M = (0.705, 0.53)
DIGIT_M = (0.026, 0.042)
PANEL_DPI = 200
INCHES_PER_M = 10.0  # a panel's figure is 10 inches per metre of plane: 1 pt is 1.4 mm
LEGEND = (  # (what, how it is drawn, colour)
    ("centre of mass and its ground point", "sphere", "#F2C230"),
    ("desired ZMP", "disc", "#D7263D"),
    ("measured ZMP (six-axis sensors)", "disc", "#1B998B"),
    ("support polygon", "outline", "#2E86AB"),
    ("planned landing", "sole", "#7768AE"),
    ("where a foot landed", "sole", "#555555"),
    ("push, while it acts", "arrow", "#E4572E"),
)
"""The overlays the viewer draws, as the legend names them."""


@dataclass(frozen=True)
class TimedPush:
    """When a push acts (s) and how hard (N): what the timeline shades."""

    start_s: float
    duration_s: float
    force_n: float


class Plane(mg.Geometry):
    """A flat rectangle in its x-y plane, facing +z (three.js ``PlaneGeometry``; Meshcat's Python
    side has none), width along x and height along y (m)."""

    def __init__(self, width_m: float, height_m: float):
        super().__init__()
        self.width_m, self.height_m = width_m, height_m

    def lower(self, object_data):
        return {"uuid": self.uuid, "type": "PlaneGeometry", "width": self.width_m,
                "height": self.height_m}


def _png(fig: Figure) -> bytes:
    buf = io.BytesIO()
    FigureCanvasAgg(fig).print_png(buf)
    return buf.getvalue()


def _panel(width_m: float, height_m: float) -> tuple[Figure, object]:
    """A transparent figure of the plane's size (:data:`INCHES_PER_M`) and one axes over all
    of it, in plane metres (x right, y up)."""
    fig = Figure(figsize=(width_m * INCHES_PER_M, height_m * INCHES_PER_M), dpi=PANEL_DPI)
    fig.patch.set_alpha(0.0)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, width_m)
    ax.set_ylim(0, height_m)
    ax.axis("off")
    return fig, ax


def _backing(ax, width_m: float, height_m: float) -> None:
    ax.add_patch(FancyBboxPatch((0.003, 0.003), width_m - 0.006, height_m - 0.006,
                                boxstyle="round,pad=0,rounding_size=0.01", fc="white",
                                ec="0.6", lw=0.8, alpha=0.85))


def legend_png(title: str) -> bytes:
    """The legend: ``title`` (the scenario) and one line per overlay of :data:`LEGEND`."""
    width, height = LEGEND_M
    fig, ax = _panel(width, height)
    _backing(ax, width, height)
    pitch = (height - 0.02) / (len(LEGEND) + 1)
    row_y = [height - 0.01 - (i + 0.5) * pitch for i in range(len(LEGEND) + 1)]
    ax.text(0.015, row_y[0], title, fontsize=15, weight="bold", va="center", ha="left",
            color="0.15")
    x = 0.032
    for y, (label, shape, colour) in zip(row_y[1:], LEGEND):
        if shape in ("sphere", "disc"):
            ax.add_patch(Circle((x, y), 0.011 if shape == "sphere" else 0.009, color=colour))
        elif shape == "outline":
            ax.add_patch(Rectangle((x - 0.016, y - 0.009), 0.032, 0.018, fill=False, ec=colour,
                                   lw=2.0))
        elif shape == "sole":
            ax.add_patch(Rectangle((x - 0.016, y - 0.008), 0.032, 0.016, color=colour,
                                   alpha=0.55))
        elif shape == "arrow":
            ax.add_patch(FancyArrow(x - 0.018, y, 0.036, 0.0, width=0.005, head_width=0.015,
                                    head_length=0.012, length_includes_head=True,
                                    color=colour))
        ax.text(0.06, y, label, fontsize=14, va="center", ha="left", color="0.1")
    return _png(fig)


def glyph_png(text: str, width_m: float, height_m: float, backed: bool = False,
              fontsize: float = 24.0) -> bytes:
    """``text`` centred on a transparent plane (a digit of the clock)."""
    fig, ax = _panel(width_m, height_m)
    if backed:
        _backing(ax, width_m, height_m)
    ax.text(width_m / 2, height_m / 2, text, fontsize=fontsize, family="DejaVu Sans Mono",
            va="center", ha="center", color="0.1")
    return _png(fig)


class _ClockLayout:
    """Where the clock's parts sit (x of their centres, m, in the display's frame): ``t =``,
    three digits, the point, the tenths, ``s``."""

    def __init__(self):
        left = CLOCK_CENTRE_M[0] - CLOCK_M[0] / 2
        dw = DIGIT_M[0]
        start = left + 0.085
        self.digits = [start + dw * (i + 0.5) for i in range(3)] + [start + dw * 3.5 + 0.013]
        self.point = start + 3 * dw + 0.0065
        self.label_t = left + 0.045  # "t =" on the frame
        self.label_s = start + 4 * dw + 0.013 + 0.014  # "s" on the frame

    def frame_png(self) -> bytes:
        width, height = CLOCK_M
        fig, ax = _panel(width, height)
        _backing(ax, width, height)
        left = CLOCK_CENTRE_M[0] - width / 2
        for x, text in ((self.label_t, "t ="), (self.label_s, "s")):
            ax.text(x - left, height / 2, text, fontsize=24, family="DejaVu Sans Mono",
                    va="center", ha="center", color="0.1")
        return _png(fig)


def timeline_png(duration_s: float, pushes: Sequence[TimedPush],
                 bar: tuple[float, float]) -> bytes:
    """The run's time axis from 0 to ``duration_s`` over ``bar`` (its x extent on the plane,
    m), each push shaded and labelled with its force."""
    width, height = TIMELINE_M
    fig, ax = _panel(width, height)
    _backing(ax, width, height)
    x0, x1 = bar
    y = 0.55 * height
    ax.add_patch(Rectangle((x0, y - 0.004), x1 - x0, 0.008, color="0.6"))
    scale = (x1 - x0) / max(duration_s, 1e-9)
    push_colour = LEGEND[-1][2]
    for p in pushes:
        start = x0 + scale * min(p.start_s, duration_s)
        span = max(scale * p.duration_s, 0.004)
        ax.add_patch(Rectangle((start, y - 0.01), span, 0.02, color=push_colour))
        ax.text(start + span / 2, y + 0.013, f"push {p.force_n:.0f} N", fontsize=13,
                ha="center", va="bottom", color=push_colour)
    for t, align in ((0.0, "left"), (duration_s, "right")):
        ax.text(x0 + scale * t, y - 0.012, f"{t:g} s", fontsize=12, ha=align, va="top",
                color="0.25")
    return _png(fig)


def _basic(png: bytes) -> mg.MeshBasicMaterial:
    # without the depth test, after the scene's opaque objects: always on top of them
    return mg.MeshBasicMaterial(map=mg.ImageTexture(image=mg.PngImage(png)), transparent=True,
                                depthTest=False)


def _pose(x: float, y: float, nearer_m: float = 0.0) -> np.ndarray:
    """A pose on the display; ``nearer_m`` towards the eye, so that three.js, which draws
    transparent objects far to near, draws it over the panel behind it."""
    T = np.eye(4)
    T[:3, 3] = (x, y, -HUD_DISTANCE_M + nearer_m)
    return T


class Hud:
    """The display on ``vis`` (a :class:`meshcat.Visualizer`): created once, then
    :meth:`show` per frame, live or on an animation frame.

    Args:
        title: the legend's first line (the scenario's name).
        duration_s: the run's duration (the timeline's length; no timeline without it).
        pushes: the pushes the timeline shades.
    """

    PLACES = (100.0, 10.0, 1.0, 0.1)  # the clock's digits: hundreds of s down to tenths

    def __init__(self, vis, title: str, duration_s: float | None = None,
                 pushes: Sequence[TimedPush] = ()):
        self.root = vis[HUD_PATH]
        self.duration_s = duration_s
        self.root["legend"].set_object(Plane(*LEGEND_M), _basic(legend_png(title)))
        self.root["legend"].set_transform(_pose(*LEGEND_CENTRE_M))
        layout = _ClockLayout()
        self.root["clock/frame"].set_object(Plane(*CLOCK_M), _basic(layout.frame_png()))
        self.root["clock/frame"].set_transform(_pose(*CLOCK_CENTRE_M))
        dw, dh = DIGIT_M
        glyphs = [_basic(glyph_png(str(d), dw, dh)) for d in range(10)]
        for place, x in enumerate(layout.digits):
            for digit in range(10):
                node = self.root[f"clock/{place}/{digit}"]
                node.set_object(Plane(dw, dh), glyphs[digit])
                node.set_transform(_pose(x, CLOCK_CENTRE_M[1], nearer_m=0.002))
                node.set_property("visible", False)
        self.root["clock/point"].set_object(Plane(0.5 * dw, dh),
                                            _basic(glyph_png(".", 0.5 * dw, dh)))
        self.root["clock/point"].set_transform(_pose(layout.point, CLOCK_CENTRE_M[1], 0.002))
        self._bar = None
        if duration_s:
            self._bar = (0.03, TIMELINE_M[0] - 0.03)
            self.root["timeline"].set_object(
                Plane(*TIMELINE_M), _basic(timeline_png(duration_s, pushes, self._bar)))
            self.root["timeline"].set_transform(_pose(*TIMELINE_CENTRE_M))
            self.root["timeline/cursor"].set_object(
                Plane(0.005, 0.034), mg.MeshBasicMaterial(color=0x222222, transparent=True,
                                                          depthTest=False))
        self._shown: dict[str, dict[str, bool]] = {"live": {}, "animated": {}}

    def digits(self, time_s: float) -> list[int | None]:
        """The clock's digit per place of :attr:`PLACES` (``None``: a leading blank)."""
        tenths = max(0, min(int(round(time_s * 10.0)), 9999))
        out: list[int | None] = []
        for place in self.PLACES:
            digit = tenths // round(place * 10) % 10
            leading = all(d is None for d in out)
            out.append(None if digit == 0 and leading and place > 1.0 else digit)
        return out

    def reset_animation(self) -> None:
        """A new animation: its first frame keys every part of the display."""
        self._shown["animated"] = {}

    def show(self, time_s: float, vis=None, animated: bool = False) -> None:
        """The clock and the timeline's cursor at ``time_s`` (s), on ``vis`` (default the
        live scene; an animation frame keys them). Only what changed is sent."""
        target = self.root if vis is None else vis[HUD_PATH]
        shown = self._shown["animated" if animated else "live"]
        for place, digit in enumerate(self.digits(time_s)):
            for d in range(10):
                key = f"clock/{place}/{d}"
                visible = d == digit
                if shown.get(key) != visible:
                    shown[key] = visible
                    _visible(target[key], visible, animated)
        if self._bar is not None:
            x0, x1 = self._bar
            frac = min(max(time_s / self.duration_s, 0.0), 1.0)
            # the cursor is the timeline's child: in its frame, from its centre
            x = x0 + frac * (x1 - x0) - TIMELINE_M[0] / 2
            T = np.eye(4)
            T[:3, 3] = (x, 0.05 * TIMELINE_M[1], 0.002)
            target["timeline/cursor"].set_transform(T)


def _visible(node, visible: bool, animated: bool) -> None:
    """Show or hide a node (an animation frame's ``set_property`` also takes a type)."""
    if animated:
        node.set_property("visible", "boolean", bool(visible))
    else:
        node.set_property("visible", bool(visible))
