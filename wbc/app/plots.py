# SPDX-License-Identifier: Apache-2.0
"""Figures of a run: PNGs from a run directory's ``log.npz`` and ``summary.json``.

Runs of a robot (the balance controller, or the joint PD) give

* ``balance.png``: the traces of the paper's Fig. 10 and 12 (push, inclination, pendulum,
  flywheel, their moments, the step positions), as far as the log holds them;
* ``moment_split.png``: the split of the stabilizing moment (Eq. 1, 2, 5, 11), balance
  controller only;
* ``footprints.png``: top view of the footsteps, the planned landing points, ZMP and CoM.

A ``jumping-pendulum`` run gives ``jumping_pendulum.png``: Fig. 16, variable gains (Eq. 27)
beside fixed gains (Eq. 28).

Moments are per horizontal axis in the ZMP convention of :mod:`wbc.control.stabilizer`: the "x"
moment shifts the centre of pressure along x (a moment about the world's y axis).
"""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from gait.terrain import Terrain
from wbc.app.log import load_log
from wbc.app.summary import (CONTACT_FZ_N, FLIGHT_PHASE, detect_steps, measured_flights,
                             number_steps, true_runs)
from wbc.errors import ConfigError

__all__ = ["balance_figure", "footprints_figure", "jumping_pendulum_figure",
           "moment_split_figure", "terrain_figure", "terrain_of", "write_plots"]

DPI = 110
MARKER_SIZE_M = 0.02
"""Without the robot's model (a log without configurations), a footprint is a square this
size at the sole centre: where the foot stood, not its outline."""
SAME_PLACE_M = 0.03
"""One foot's footprints whose centres are closer than this (m) share one label."""
AXIS_STYLE = {"x": {"color": "tab:blue"}, "y": {"color": "tab:orange"}}
FOOT_COLOR = {"left": "tab:blue", "right": "tab:red"}
PUSH_COLOR = "tab:red"
FLIGHT_COLOR = "tab:cyan"

_JUMP_SIGNALS = ("x_pend_m", "m_pend_nm", "f_pend_n", "k_x", "k_v")
_JUMP_METHODS = ("variable", "fixed")
JUMPING_KEYS = ("time_s", "fz_over_m", "in_flight",
                *(f"{s}_{m}" for m in _JUMP_METHODS for s in _JUMP_SIGNALS))
SPLIT_KEYS = ("m_stab", "m_cmpl", "m_pend", "m_wheel", "m_model_zmp", "cmpl_lower",
              "cmpl_upper")
FOOTPRINT_KEYS = ("contact_force_world", "sole_center_world")
TERRAIN_KEYS = ("sole_center_world", "com_world", "q", "est_q")
RUNNING_KEYS = ("gait_phase", "contact_force_world", "upper_body_tilt_rad", "m_wheel")


# --- entry point ------------------------------------------------------------------------------

def write_plots(run_dir: Path, out_dir: Path | None = None) -> list[Path]:
    """Write the PNGs for the run in run_dir (into out_dir, default run_dir); return their paths.

    Raises:
        ConfigError: ``run_dir``, its ``log.npz`` or ``summary.json`` is missing or unreadable,
            or the log lacks the keys the figures need; the message names the path.
    """
    run_dir = Path(run_dir)
    out_dir = run_dir if out_dir is None else Path(out_dir)
    if (run_dir / "campaign.json").is_file():  # a push campaign (wbc campaign)
        from wbc.app.campaign_plot import capability_map_figure, load_campaign

        figures = {"capability_map.png": capability_map_figure(*load_campaign(run_dir))}
        return _write_figures(figures, out_dir)
    summary, log = _load_run(run_dir)
    log_path = run_dir / "log.npz"
    if _is_jumping_run(summary, log):
        _require(log, JUMPING_KEYS, log_path)
        figures = {"jumping_pendulum.png": jumping_pendulum_figure(log, summary)}
    else:
        _require(log, ("time_s",), log_path)
        if "inclination_deg" not in log and "upper_body_tilt_rad" not in log:
            raise ConfigError(f"{log_path}: the log has neither 'inclination_deg' nor "
                              "'upper_body_tilt_rad'")
        figures = {"balance.png": balance_figure(log, summary)}
        if all(k in log for k in SPLIT_KEYS):
            figures["moment_split.png"] = moment_split_figure(log, summary)
        if all(k in log for k in FOOTPRINT_KEYS):
            figures["footprints.png"] = footprints_figure(log, summary)
        if all(k in log for k in RUNNING_KEYS) and np.any(log["gait_phase"] == FLIGHT_PHASE):
            figures["running.png"] = running_figure(log, summary)
        terrain = terrain_of(summary)
        if terrain is not None and all(k in log for k in TERRAIN_KEYS):
            figures["terrain.png"] = terrain_figure(log, summary, terrain)
    return _write_figures(figures, out_dir)


def _write_figures(figures: dict[str, Figure], out_dir: Path) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in figures.items():
        path = out_dir / name
        FigureCanvasAgg(fig).print_png(str(path))
        paths.append(path)
    return paths


def _load_run(run_dir: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The summary and the log arrays of ``run_dir``; ConfigError naming what is missing."""
    if not run_dir.is_dir():
        raise ConfigError(f"run directory not found: {run_dir}")
    summary_path, log_path = run_dir / "summary.json", run_dir / "log.npz"
    for path in (summary_path, log_path):
        if not path.is_file():
            raise ConfigError(f"{path} not found (write it with `wbc run NAME --out {run_dir}`)")
    try:
        summary = json.loads(summary_path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"{summary_path}: cannot read it: {exc}") from None
    if not isinstance(summary, dict):
        raise ConfigError(f"{summary_path}: expected a JSON object")
    try:
        log, _units = load_log(log_path)
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise ConfigError(f"{log_path}: cannot read it: {exc}") from None
    if "time_s" in log and log["time_s"].size == 0:
        raise ConfigError(f"{log_path}: the log has no samples")
    return summary, log


def _require(log: dict[str, np.ndarray], keys: tuple[str, ...], path: Path) -> None:
    missing = [k for k in keys if k not in log]
    if missing:
        raise ConfigError(f"{path}: the log lacks the keys {missing}")


def _params(summary: dict[str, Any]) -> dict[str, Any]:
    """The summary's flat dict of dotted scenario keys as run (empty if it has none)."""
    params = summary.get("params")
    return params if isinstance(params, dict) else {}


def _is_jumping_run(summary: dict[str, Any], log: dict[str, np.ndarray]) -> bool:
    return (_params(summary).get("controller") == "jumping-pendulum"
            or "jumping_pendulum" in summary or "x_pend_m_variable" in log)


# --- titles and shared decorations ------------------------------------------------------------

def _number(params: dict[str, Any], key: str) -> float | None:
    """``params[key]`` if it is a finite number, else ``None``."""
    value = params.get(key)
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    return float(value) if ok else None


def _title(summary: dict[str, Any], what: str) -> str:
    """Two lines: scenario (controller) and figure, then the main parameters as run: push force,
    direction, length, start and height, step time, walking speed, turn rate."""
    p = _params(summary)
    name = summary.get("scenario") or p.get("name") or "run"
    controller = p.get("controller")
    head = f"{name} ({controller} controller): {what}" if controller else f"{name}: {what}"
    parts = []
    force = _number(p, "push.force_n")
    if force:
        push = f"push {force:g} N"
        if direction := _number(p, "push.direction_deg"):
            push += f" at {direction:g} deg"
        if (length := _number(p, "push.duration_s")) is not None:
            push += f" for {1000 * length:g} ms"
        if (start := _number(p, "push.start_s")) is not None:
            push += f" from t = {start:g} s"
        if (height := _number(p, "push.height_m")) is not None:
            push += f", {height:g} m high"
        parts.append(push)
    elif force is not None:
        parts.append("no push")
    if (step := _number(p, "gait.step_s")) is not None:
        double = _number(p, "gait.double_support_s")
        flight = _number(p, "gait.flight_s") if p.get("gait.mode") == "run" else None
        if flight is not None:  # running (walking below gait.walk_run_kmh, if set)
            detail = f" ({1000 * flight:g} ms flight)"
            if walk := _number(p, "gait.walk_run_kmh"):
                detail += f", walking below {walk:g} km/h"
        else:
            detail = f" ({1000 * double:g} ms double support)" if double is not None else ""
        parts.append(f"step {step:g} s" + detail)
        if (speed := _number(p, "gait.speed_kmh")) is not None:
            parts.append(f"speed {speed:g} km/h")
        if turn := _number(p, "gait.turn_deg_s"):
            parts.append(f"turn {turn:g} deg/s")
    elif force is not None:
        parts.append("standing")
    if summary.get("fell"):
        parts.append("FELL")
    return head + ("\n" + ", ".join(parts) if parts else "")


def _push_intervals(log: dict[str, np.ndarray]) -> list[tuple[float, float]]:
    """(start, end) times (s) during which the push force is not zero."""
    if "push_force_world" not in log:
        return []
    return _intervals(log["time_s"], np.linalg.norm(log["push_force_world"], axis=1) > 0.0)


def _intervals(time_s: np.ndarray, on: np.ndarray) -> list[tuple[float, float]]:
    """(start, end) times of the runs of True in ``on``; a run ends one sample later."""
    return _times(time_s, true_runs(on))


def _times(time_s: np.ndarray, runs: list[tuple[int, int]]) -> list[tuple[float, float]]:
    """(start, end) times of tick runs (end exclusive); a run ends one sample later."""
    dt = float(time_s[1] - time_s[0]) if time_s.size > 1 else 0.0
    return [(float(time_s[a]), float(time_s[b - 1]) + dt) for a, b in runs]


def _shade(axes, intervals: list[tuple[float, float]], color: str, label: str | None) -> None:
    """Shade ``intervals`` on every axes; the first shading of the first axes gets ``label``."""
    for i, ax in enumerate(axes):
        for j, (a, b) in enumerate(intervals):
            ax.axvspan(a, b, color=color, alpha=0.15, lw=0,
                       label=label if i == 0 and j == 0 else None)


def _sym(name: str) -> str:
    """``"M_pend"`` as mathtext, the paper's notation: $M_\\mathrm{pend}$."""
    base, _, sub = name.partition("_")
    sub = sub.replace("_", r"\_")
    return f"${base}_{{\\mathrm{{{sub}}}}}$" if sub else f"${base}$"


def _xy(ax: Axes, time_s: np.ndarray, values: np.ndarray, name: str, scale: float = 1.0,
        **style) -> None:
    """Plot the x and y columns of ``values`` (T, 2) times ``scale``, colours by axis."""
    for k, axis in enumerate("xy"):
        ax.plot(time_s, scale * values[:, k], label=f"{_sym(name)} {axis}",
                **{"lw": 1.2, **AXIS_STYLE[axis], **style})


def _finish(ax: Axes, ylabel: str, legend: bool = True) -> None:
    """Label, grid, zero line; the legend right of the axes, where it hides no data."""
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.axhline(0.0, color="0.5", lw=0.6)
    if legend:
        ax.legend(loc="center left", bbox_to_anchor=(1.005, 0.5), fontsize="small",
                  frameon=False)


# --- balance.png (Fig. 10, 12) ----------------------------------------------------------------

def _plot_push_force(ax: Axes, log: dict[str, np.ndarray]) -> None:
    """External push on the upper body, world x and y (N)."""
    f = log["push_force_world"]
    _xy(ax, log["time_s"], f[:, :2], "F_push")
    _finish(ax, "push force\n(N)")


def _plot_inclination(ax: Axes, log: dict[str, np.ndarray]) -> None:
    """Upper-body inclination from upright (deg): the simulator's truth and the controller's
    estimate (from its tilt vector, the sine of the angle), Fig. 10's theta_incl^err."""
    t = log["time_s"]
    if "inclination_deg" in log:
        ax.plot(t, log["inclination_deg"], color="k", lw=1.2, label=r"$|\theta|$ true")
    if "upper_body_tilt_rad" in log:
        sine = np.clip(np.linalg.norm(log["upper_body_tilt_rad"], axis=1), 0.0, 1.0)
        ax.plot(t, np.degrees(np.arcsin(sine)), color="tab:purple", lw=1.0, ls="--",
                label=r"$|\theta|$ estimated")
    _finish(ax, "inclination\n(deg)")


def _plot_pendulum_displacement(ax: Axes, log: dict[str, np.ndarray]) -> None:
    """Inverted pendulum displacement (mm): the robot's CoM error from its reference x_err
    (Eq. 1) and the model pendulum's x_pend (Eq. 3), which moves the reference."""
    t = log["time_s"]
    if "x_err" in log:
        _xy(ax, t, log["x_err"], "x_err", 1000.0)
    if "x_pend" in log:
        _xy(ax, t, log["x_pend"], "x_pend", 1000.0, ls="--", lw=1.6)
    _finish(ax, "pendulum\ndispl. (mm)")


def _wheel_angle_deg(tilt: np.ndarray) -> np.ndarray:
    """The flywheel's angle (deg, per moment axis) of a tilt (roll, pitch): the pitch for
    the x moment, minus the roll for the y moment."""
    return np.degrees(np.arcsin(np.clip(np.c_[tilt[:, 1], -tilt[:, 0]], -1.0, 1.0)))


def _plot_flywheel_angle(ax: Axes, log: dict[str, np.ndarray]) -> None:
    """Flywheel angle (deg): the upper body is the flywheel; its angle for the x moment is the
    upper body's pitch, for the y moment minus its roll (the controller's tilt estimate);
    dashed, the desired one (the running model's flywheel), when the log has it."""
    _xy(ax, log["time_s"], _wheel_angle_deg(log["upper_body_tilt_rad"]), "wheel")
    ax.lines[-2].set_label("x: pitch")
    ax.lines[-1].set_label("y: -roll")
    if "upper_body_tilt_des_rad" in log:
        _xy(ax, log["time_s"], _wheel_angle_deg(log["upper_body_tilt_des_rad"]), "wheel",
            ls="--", lw=1.4)
        ax.lines[-2].set_label("x: desired")
        ax.lines[-1].set_label("y: desired")
    _finish(ax, "flywheel\nangle (deg)")


def _plot_desired_error(ax: Axes, log: dict[str, np.ndarray]) -> None:
    """Fig. 15's upper-body angle error (deg): the estimated tilt against the desired one,
    per flywheel axis (without a desired tilt in the log: against upright), and the true
    inclination from upright."""
    t = log["time_s"]
    desired = log.get("upper_body_tilt_des_rad", np.zeros_like(log["upper_body_tilt_rad"]))
    error = _wheel_angle_deg(log["upper_body_tilt_rad"]) - _wheel_angle_deg(desired)
    _xy(ax, t, error, "theta_err")
    ax.lines[-2].set_label(r"$\theta^{err}$ x")
    ax.lines[-1].set_label(r"$\theta^{err}$ y")
    if "inclination_deg" in log:
        ax.plot(t, log["inclination_deg"], color="k", lw=0.8, label=r"$|\theta|$ true")
    _finish(ax, "upper body\nerror (deg)")


def _plot_pendulum_moment(ax: Axes, log: dict[str, np.ndarray]) -> None:
    """Stabilizing moment given to the inverted pendulum M_pend (Nm, Eq. 5)."""
    _xy(ax, log["time_s"], log["m_pend"], "M_pend")
    _finish(ax, f"{_sym('M_pend')}\n(Nm)")


def _plot_wheel_moment(ax: Axes, log: dict[str, np.ndarray]) -> None:
    """Stabilizing moment given to the flywheel M_wheel (Nm, Eq. 11, 12)."""
    _xy(ax, log["time_s"], log["m_wheel"], "M_wheel")
    _finish(ax, f"{_sym('M_wheel')}\n(Nm)")


def _plot_step_positions(ax: Axes, log: dict[str, np.ndarray], k: int) -> None:
    """Step positions of the current gait along axis ``k`` (m, controller's world): where each
    foot stands or will land; a step change moves them while the step is under way."""
    t, plan = log["time_s"], log["landing_plan"]
    for j, foot in enumerate(("left", "right")):
        ax.plot(t, plan[:, j, k], color=FOOT_COLOR[foot], lw=1.4, label=foot)
    _finish(ax, f"landing {'xy'[k]}\n(m)")


def _plot_step_x(ax: Axes, log: dict[str, np.ndarray]) -> None:
    """Fig. 10's modified step position: landing x of each foot (m)."""
    _plot_step_positions(ax, log, 0)


def _plot_step_y(ax: Axes, log: dict[str, np.ndarray]) -> None:
    """Landing y of each foot (m)."""
    _plot_step_positions(ax, log, 1)


def _balance_rows(log: dict[str, np.ndarray]) -> list:
    """The rows of ``balance.png`` the log has data for, top to bottom (Fig. 10's order)."""
    rows = []
    if "push_force_world" in log:
        rows.append(_plot_push_force)
    rows.append(_plot_inclination)  # write_plots checked it has one of its keys
    if "x_err" in log or "x_pend" in log:
        rows.append(_plot_pendulum_displacement)
    if "upper_body_tilt_rad" in log:
        rows.append(_plot_flywheel_angle)
    if "m_pend" in log:
        rows.append(_plot_pendulum_moment)
    if "m_wheel" in log:
        rows.append(_plot_wheel_moment)
    if "landing_plan" in log:
        rows += [_plot_step_x, _plot_step_y]
    return rows


def balance_figure(log: dict[str, np.ndarray], summary: dict[str, Any]) -> Figure:
    """The traces of Fig. 10 (push while walking in place) and Fig. 12 (push while walking)
    over time (s), stacked: push force (N), inclination (deg), pendulum displacement (mm),
    flywheel angle (deg), M_pend and M_wheel (Nm), step positions x and y (m); the push is
    shaded. Rows whose keys the log lacks (a joint-PD run) are left out."""
    rows = _balance_rows(log)
    fig = Figure(figsize=(11, 1.45 * len(rows) + 1.2), dpi=DPI, layout="constrained")
    axes = fig.subplots(len(rows), 1, sharex=True, squeeze=False)[:, 0]
    for ax, row in zip(axes, rows):
        row(ax, log)
    pushes = _push_intervals(log)
    _shade(axes, pushes, PUSH_COLOR, None)
    axes[-1].set_xlabel("time (s)")
    axes[-1].set_xlim(log["time_s"][0], log["time_s"][-1])
    what = "balance (paper Fig. 10, 12)" + ("; push shaded" if pushes else "")
    fig.suptitle(_title(summary, what))
    return fig


# --- running.png (Fig. 15) ----------------------------------------------------------------------

def _plot_flywheel_moments(ax: Axes, log: dict[str, np.ndarray]) -> None:
    """Fig. 15's moment into the flywheel (Nm): what the split puts into it, model ZMP
    control's share and the return to upright (``m_wheel_ref``, dashed), and what the QP
    realized, the robot's angular momentum rate beyond the gait model's (``M_wheel``)."""
    t = log["time_s"]
    _xy(ax, t, log["m_wheel"], "M_wheel", lw=0.9)
    if "m_wheel_ref" in log:
        _xy(ax, t, log["m_wheel_ref"], "M_wheel,ref", ls="--", lw=1.4)
    _finish(ax, "flywheel\nmoment (Nm)")


def _plot_vertical_force(ax: Axes, log: dict[str, np.ndarray]) -> None:
    """The feet's vertical force over the weight (the first 0.3 s, standing, give it)."""
    fz = log["contact_force_world"][:, :, 2].sum(axis=1)
    dt = float(np.median(np.diff(log["time_s"])))
    weight = float(np.median(fz[:max(round(0.3 / dt), 1)]))
    ax.plot(log["time_s"], fz / weight, color="k", lw=0.9, label=r"$F_z$ / weight")
    _finish(ax, "vertical\nforce (bw)", legend=False)


def _plot_speed(ax: Axes, log: dict[str, np.ndarray]) -> None:
    """The true CoM's forward speed (km/h)."""
    ax.plot(log["time_s"], 3.6 * log["com_vel_world"][:, 0], color="k", lw=0.9,
            label="CoM forward")
    _finish(ax, "speed\n(km/h)", legend=False)


def running_figure(log: dict[str, np.ndarray], summary: dict[str, Any]) -> Figure:
    """Fig. 15's traces of a run with flight phases, over time (s): the upper body's angle
    error against the desired one (deg, :func:`_plot_desired_error`), the flywheel angle
    (deg, the upper body's pitch and minus its roll, and the desired one) and the moment
    into the flywheel (Nm, :func:`_plot_flywheel_moments`), and under them the vertical
    force (body weights) and the forward speed (km/h); the measured flights
    (:func:`wbc.app.summary.measured_flights`) shaded."""
    rows = (_plot_desired_error, _plot_flywheel_angle, _plot_flywheel_moments,
            _plot_vertical_force)
    if "com_vel_world" in log:
        rows += (_plot_speed,)
    fig = Figure(figsize=(11, 1.6 * len(rows) + 1.2), dpi=DPI, layout="constrained")
    axes = fig.subplots(len(rows), 1, sharex=True, squeeze=False)[:, 0]
    for ax, row in zip(axes, rows):
        row(ax, log)
    _shade(axes, _times(log["time_s"], measured_flights(log)[0]), FLIGHT_COLOR, "flight")
    axes[0].legend(loc="center left", bbox_to_anchor=(1.005, 0.5), fontsize="small",
                   frameon=False)
    axes[-1].set_xlabel("time (s)")
    axes[-1].set_xlim(log["time_s"][0], log["time_s"][-1])
    fig.suptitle(_title(summary, "running (paper Fig. 15); flights shaded"))
    return fig


# --- terrain.png ---------------------------------------------------------------------------------

def terrain_of(summary: dict[str, Any]) -> Terrain | None:
    """The terrain a run walked on, rebuilt from its summary's ``terrain.*`` keys (``None``
    without, or if they do not make one)."""
    table: dict[str, Any] = {}
    for key, value in _params(summary).items():
        if key.startswith("terrain."):
            *parents, leaf = key.split(".")[1:]
            node = table
            for part in parents:
                node = node.setdefault(part, {})
            node[leaf] = value
    if not table:
        return None
    try:
        return Terrain.from_table(table)
    except ValueError:
        return None


def terrain_figure(log: dict[str, np.ndarray], summary: dict[str, Any],
                   terrain: Terrain) -> Figure:
    """A run off the flat floor: a side view (x against z, m) of the ground under the walk
    (at the feet's mean y), the soles' and the CoM's paths (truth) and the CoM's reference;
    under it the base height's estimate against the truth over time (mm), and whether the
    controller was told of the terrain."""
    fig = Figure(figsize=(11, 6.4), dpi=DPI, layout="constrained")
    side, error = fig.subplots(2, 1, height_ratios=(2.2, 1.0))
    sole, com = log["sole_center_world"], log["com_world"]
    y = float(np.mean(sole[:, :, 1]))
    x = np.linspace(min(sole[:, :, 0].min(), com[:, 0].min()) - 0.3,
                    max(sole[:, :, 0].max(), com[:, 0].max()) + 0.3, 600)
    ground = np.array([terrain.height_at(float(v), y) for v in x])
    side.fill_between(x, ground, terrain.floor_m - 0.05, color="0.8", step=None,
                      label=f"ground at y = {y:+.2f} m")
    side.plot(x, ground, color="0.35", lw=1.0)
    for k, (name, color) in enumerate((("left sole", "tab:blue"), ("right sole", "tab:red"))):
        side.plot(sole[:, k, 0], sole[:, k, 2], color=color, lw=1.0, label=name)
    side.plot(com[:, 0], com[:, 2], color="tab:green", lw=1.3, label="CoM")
    if "com_ref" in log:
        side.plot(log["com_ref"][:, 0], log["com_ref"][:, 2], color="tab:green", lw=0.8,
                  ls="--", label="CoM reference")
    side.set_xlabel("x (m)")
    side.set_ylabel("z (m)")
    side.set_aspect("equal", adjustable="datalim")
    side.legend(loc="center left", bbox_to_anchor=(1.005, 0.5), fontsize="small", frameon=False)
    t = log["time_s"]
    error.plot(t, 1000 * (log["est_q"][:, 2] - log["q"][:, 2]), color="tab:purple", lw=1.0,
               label="estimated - true base height")
    error.axhline(0.0, color="0.6", lw=0.6)
    error.set_xlabel("time (s)")
    error.set_xlim(t[0], t[-1])
    _finish(error, "mm")
    told = "known to the gait" if terrain.known else "not known to the controller"
    fig.suptitle(_title(summary, f"off the flat floor (terrain {told})"))
    return fig


# --- moment_split.png (Eq. 1, 2, 5, 11) ---------------------------------------------------------

def _plot_split_axis(ax: Axes, log: dict[str, np.ndarray], k: int) -> None:
    """One axis of the split (Nm): M_stab (Eq. 1) = M_cmpl (ground reaction force control,
    bounded by the support polygon: the band) + M_model_zmp (Eq. 2), which the model gives to
    the pendulum and the flywheel, M_pend + M_wheel (Eq. 5, 11)."""
    t = log["time_s"]
    ax.fill_between(t, log["cmpl_lower"][:, k], log["cmpl_upper"][:, k], color="tab:green",
                    alpha=0.12, lw=0, label=f"bound of {_sym('M_cmpl')} (support polygon)")
    styles = {
        "m_stab": {"color": "k", "lw": 1.8},
        "m_cmpl": {"color": "tab:green", "lw": 1.4},
        "m_model_zmp": {"color": "tab:purple", "lw": 1.4, "ls": "--"},
        "m_pend": {"color": "tab:blue", "lw": 1.1},
        "m_wheel": {"color": "tab:orange", "lw": 1.1},
    }
    for key, style in styles.items():
        label = _sym(key.replace("m_", "M_", 1))
        ax.plot(t, log[key][:, k], label=label, **style)
    # the band is often far wider than the moments: scale to the moments, the band fills
    values = np.abs(np.stack([log[key][:, k] for key in styles]))
    limit = 1.25 * max(float(np.max(values, where=np.isfinite(values), initial=0.0)), 1.0)
    ax.set_ylim(-limit, limit)
    _finish(ax, f"{'xy'[k]} moment (Nm)", legend=False)


def moment_split_figure(log: dict[str, np.ndarray], summary: dict[str, Any]) -> Figure:
    """The split of the stabilizing moment over time (s), one panel per axis: M_stab,
    M_cmpl and its bound band, M_model_zmp, M_pend, M_wheel (Nm); the push is shaded."""
    fig = Figure(figsize=(10, 6.5), dpi=DPI, layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    for k, ax in enumerate(axes):
        _plot_split_axis(ax, log, k)
        ax.set_title(f"{'xy'[k]} (centre of pressure shift along world {'xy'[k]})",
                     fontsize="medium")
    _shade(axes, _push_intervals(log), PUSH_COLOR, "push")
    axes[-1].set_xlabel("time (s)")
    axes[-1].set_xlim(log["time_s"][0], log["time_s"][-1])
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=7,
               frameon=False)
    fig.suptitle(_title(summary, "moment split (Eq. 1, 2, 5, 11)"))
    return fig


# --- footprints.png -----------------------------------------------------------------------------

def _footholds(log: dict[str, np.ndarray], settle_s: float = 0.05) -> list[tuple[str, int, int]]:
    """(foot, step number, tick) of each footprint: where each foot first bears load (number
    0), then each touchdown of :func:`wbc.app.summary.detect_steps`, numbered as the summary
    numbers them (:func:`wbc.app.summary.number_steps`); sampled ``settle_s`` after the
    touchdown."""
    t = log["time_s"]
    fz = log["contact_force_world"][:, :, 2]
    settle = max(0, round(settle_s / (t[1] - t[0]))) if t.size > 1 else 0
    out = []
    for k, foot in enumerate(("left", "right")):
        loaded = np.flatnonzero(fz[:, k] > CONTACT_FZ_N)
        if loaded.size:
            out.append((foot, 0, min(int(loaded[0]) + settle, t.size - 1)))
    for step in number_steps(detect_steps(t, fz, log["sole_center_world"]), log):
        touchdown = int(np.searchsorted(t, step["start_s"] + step["single_support_s"] - 1e-9))
        out.append((step["foot"], step["number"], min(touchdown + settle, t.size - 1)))
    return out


class _SoleOutline:
    """Sole outlines (x, y corners, m, world): from the robot model's corner frames at the
    logged configuration, else a square of :data:`MARKER_SIZE_M` at the sole centre."""

    def __init__(self, robot_name: str | None, has_q: bool):
        self.robot = None
        if robot_name and has_q:
            try:
                from models import ModelError, get_robot_spec
                from wbc.control.robot_model import RobotModel

                self.robot = RobotModel(get_robot_spec(robot_name))
            except (ModelError, ImportError):
                self.robot = None

    def corners(self, log: dict[str, np.ndarray], foot: str, tick: int) -> np.ndarray:
        k = ("left", "right").index(foot)
        if self.robot is not None and log["q"].shape[1] == self.robot.nq:
            first = sum(len(f.corners) for f in self.robot.feet[:k])
            pts = self.robot.corner_positions_world(log["q"][tick])[
                first:first + len(self.robot.feet[k].corners), :2]
            centre = pts.mean(axis=0)
            order = np.argsort(np.arctan2(pts[:, 1] - centre[1], pts[:, 0] - centre[0]))
            return pts[order]
        box = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * (MARKER_SIZE_M / 2)
        return log["sole_center_world"][tick, k, :2] + box


def _plot_footprints(ax: Axes, log: dict[str, np.ndarray], robot_name: str | None) -> None:
    """Sole outlines of the actual footsteps (ground truth), numbered as the summary numbers
    the steps (0: standing at the start); the numbers of one foot's footprints within
    :data:`SAME_PLACE_M` of each other are written together, just below the first one's
    centre (one label over another would hide it, and so would the landing plan's marker)."""
    outline = _SoleOutline(robot_name, "q" in log)
    labelled = set()
    places: list[tuple[str, np.ndarray, list[str]]] = []  # (foot, centre, step numbers)
    for foot, number, tick in _footholds(log):
        corners = outline.corners(log, foot, tick)
        label = f"{foot} footprint" if foot not in labelled else None
        labelled.add(foot)
        ax.add_patch(Polygon(corners, closed=True, facecolor=FOOT_COLOR[foot], alpha=0.06,
                             edgecolor=FOOT_COLOR[foot], lw=1.0, label=label))
        centre = corners.mean(axis=0)
        place = next((p for p in places if p[0] == foot
                      and np.linalg.norm(p[1] - centre) < SAME_PLACE_M), None)
        if place is None:
            places.append((foot, centre, [str(number)]))
        else:
            place[2].append(str(number))
    for foot, centre, nums in places:
        # below the centre, where the landing plan's marker sits, and drawn over it
        ax.annotate(", ".join(nums), centre, xytext=(0, -11), textcoords="offset points",
                    ha="center", va="center", fontsize=8, color=FOOT_COLOR[foot], zorder=6,
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none",
                          "alpha": 0.8})


def _plot_landing_plan(ax: Axes, log: dict[str, np.ndarray]) -> None:
    """The distinct landing points the gait planned for each foot (x, y, m, controller's
    world); a step change shows as a streak of points."""
    for k, foot in enumerate(("left", "right")):
        points = np.unique(np.round(log["landing_plan"][:, k, :2], 3), axis=0)
        ax.plot(points[:, 0], points[:, 1], "x", color=FOOT_COLOR[foot], ms=8, mew=1.8,
                label=f"{foot} landing plan", zorder=5)


def _plot_paths(ax: Axes, log: dict[str, np.ndarray]) -> None:
    """Paths of the desired and measured ZMP (the latter only with the feet loaded) and of
    the true centre of mass (m)."""
    if "zmp_meas" in log:
        zmp = log["zmp_meas"].copy()
        if "contact_force_world" in log:
            zmp[log["contact_force_world"][:, :, 2].sum(axis=1) < CONTACT_FZ_N] = np.nan
        ax.plot(zmp[:, 0], zmp[:, 1], color="0.45", lw=0.6, alpha=0.8, label="ZMP measured")
    if "zmp_des" in log:
        ax.plot(log["zmp_des"][:, 0], log["zmp_des"][:, 1], color="k", lw=1.0, ls="--",
                label="ZMP desired")
    if "com_world" in log:
        com = log["com_world"]
        ax.plot(com[:, 0], com[:, 1], color="tab:green", lw=1.6, label="CoM")
        ax.plot(*com[0, :2], "o", color="tab:green", ms=4)


def _plot_push_arrows(ax: Axes, log: dict[str, np.ndarray]) -> None:
    """An arrow at the CoM where each push starts, along the push (0.1 m per 100 N)."""
    t = log["time_s"]
    for start, _end in _push_intervals(log):
        i = int(np.searchsorted(t, start))
        f, c = log["push_force_world"][i, :2], log["com_world"][i, :2]
        d = 0.1 * f / 100.0
        ax.annotate("", xy=c + d, xytext=c,
                    arrowprops={"arrowstyle": "->", "color": PUSH_COLOR, "lw": 1.8})
        ax.annotate(f"push {np.linalg.norm(f):.0f} N", c + d, color=PUSH_COLOR,
                    fontsize=8, xytext=(4, 4), textcoords="offset points")


def footprints_figure(log: dict[str, np.ndarray], summary: dict[str, Any]) -> Figure:
    """Top view (x, y, m, equal aspect): the actual footprints (sole outlines at each touchdown,
    ground truth), the planned landing points, the desired and measured ZMP and the CoM paths.
    Plan and desired ZMP are in the controller's world, which leg odometry lets drift by a few
    mm from the true one."""
    fig = Figure(figsize=(9, 7), dpi=DPI, layout="constrained")
    ax = fig.subplots()
    _plot_footprints(ax, log, _params(summary).get("robot"))
    if "landing_plan" in log:
        _plot_landing_plan(ax, log)
    _plot_paths(ax, log)
    if "push_force_world" in log and "com_world" in log:
        _plot_push_arrows(ax, log)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.margins(0.08)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small", framealpha=0.8)
    shown = ["footprints", "landing plan" if "landing_plan" in log else "",
             "ZMP" if "zmp_des" in log or "zmp_meas" in log else "",
             "CoM" if "com_world" in log else ""]
    fig.suptitle(_title(summary, f"top view: {', '.join(s for s in shown if s)}"))
    return fig


# --- jumping_pendulum.png (Fig. 16, Eq. 27, 28) -------------------------------------------------

_JUMP_ROWS = (  # (log signal, scale, y label)
    ("x_pend_m", 1000.0, f"{_sym('x_pend')} (mm)"),
    ("m_pend_nm", 1.0, f"{_sym('M_pend')} (Nm)"),
    ("f_pend_n", 1.0, f"{_sym('F_pend')} (N)"),
    ("k_x", 1.0, "$K_x$ (N)"),
    ("k_v", 1.0, "$K_v$ (N s)"),
)
_METHOD_TITLE = {"variable": "variable gains (Eq. 27)", "fixed": "fixed gains (Eq. 28)"}


def _plot_jump_column(axes, log: dict[str, np.ndarray], method: str) -> None:
    """One method's column of Fig. 16: x_pend (mm), M_pend (Nm), F_pend = m x'' (N),
    K_x (N), K_v (N s) of Eq. 15's convention, and the vertical force over the mass g + z''
    (m/s^2), over time (s); flight phases shaded."""
    t = log["time_s"]
    for ax, (signal, scale, ylabel) in zip(axes, _JUMP_ROWS):
        ax.plot(t, scale * log[f"{signal}_{method}"], color="k", lw=1.2)
        _finish(ax, ylabel, legend=False)
    ax = axes[len(_JUMP_ROWS)]
    ax.plot(t, log["fz_over_m"], color="tab:brown", lw=1.2)
    _finish(ax, r"$g + \ddot{z}$ (m/s$^2$)", legend=False)
    axes[0].set_title(_METHOD_TITLE[method])
    _shade(axes, _intervals(t, log["in_flight"]), FLIGHT_COLOR, "flight")


def jumping_pendulum_figure(log: dict[str, np.ndarray], summary: dict[str, Any]) -> Figure:
    """Fig. 16: the jumping inverted pendulum stabilized by the variable gains of Eq. 27 (left)
    and by the fixed gains of Eq. 28 (right), the same y scale per row; flight shaded."""
    n_rows = len(_JUMP_ROWS) + 1
    fig = Figure(figsize=(12, 1.5 * n_rows + 1.2), dpi=DPI, layout="constrained")
    axes = fig.subplots(n_rows, 2, sharex=True, sharey="row")
    for col, method in enumerate(_JUMP_METHODS):
        _plot_jump_column(axes[:, col], log, method)
        axes[-1, col].set_xlabel("time (s)")
    axes[0, 0].legend(loc="upper right", fontsize="small")
    axes[-1, 0].set_xlim(log["time_s"][0], log["time_s"][-1])
    fig.suptitle(_jump_title(summary))
    return fig


def _jump_title(summary: dict[str, Any]) -> str:
    """Scenario and its parameters: stance and flight time, initial error, height, mass and
    the convergence rate of Eq. 27."""
    p = _params(summary)
    fields = (  # (controller_params key, scale, format of the scaled value)
        ("stance_s", 1000, "stance {:g} ms"), ("flight_s", 1000, "flight {:g} ms"),
        ("x0_m", 1000, "initial x_pend {:g} mm"), ("xdot0_m_s", 1000, "{:g} mm/s"),
        ("height_m", 1, "h = {:g} m"), ("mass_kg", 1, "m = {:g} kg"),
        ("convergence_rate_rad_s", 1, "lambda = {:g} rad/s"),
    )
    parts = [fmt.format(scale * value) for key, scale, fmt in fields
             if (value := _number(p, f"controller_params.{key}")) is not None]
    name = summary.get("scenario") or p.get("name") or "jumping-pendulum"
    head = f"{name}: jumping pendulum, variable vs fixed gains (paper Fig. 16)"
    return head + ("\n" + ", ".join(parts) if parts else "")
