# SPDX-License-Identifier: Apache-2.0
"""The capability map of a push campaign: the recovered fraction over push force and
direction, per gait phase, under the direction's 0-step and 1-step capture bounds and the
phase-aware 1-step bound (standing and walking in place)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from wbc.app.campaign import read_rows
from wbc.app.capture import DirectionalBound
from wbc.app.phase_bound import GaitPhase, PhaseAwareBound
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.errors import ConfigError

__all__ = ["capability_map_figure", "load_campaign"]

DIRECTION_BINS = 12  # 30 deg sectors
FORCE_BINS = 8
PHASE_BINS = 4  # walking: each step's first and second half


def load_campaign(campaign_dir: Path) -> tuple[dict, list[dict[str, str]]]:
    """The campaign's settings (``campaign.json``) and its runs (``runs.csv``)."""
    meta_path = Path(campaign_dir) / "campaign.json"
    if not meta_path.is_file():
        raise ConfigError(f"{campaign_dir}: not a campaign directory (no campaign.json)")
    meta = json.loads(meta_path.read_text())
    rows = [r for r in read_rows(campaign_dir) if not r["error"]]
    if not rows:
        raise ConfigError(f"{campaign_dir}: the campaign has no finished runs yet")
    return meta, rows


def _phase_bins(rows, first_swing: str, step_s: float = 0.5
                ) -> list[tuple[str, list[dict[str, str]], GaitPhase | None]]:
    """The runs by the gait phase of their push (``phase``: the gait's odd steps, the first
    one among them, swing ``first_swing``, and fill the cycle's second half), each bin with
    the gait phase at its middle (``None`` standing)."""
    if all(r["phase"] == "" for r in rows):
        return [("standing", rows, None)]
    swings = ("left" if first_swing == "right" else "right", first_swing)
    out = []
    for k in range(PHASE_BINS):
        lo, hi = k / PHASE_BINS, (k + 1) / PHASE_BINS
        chosen = [r for r in rows if r["phase"] != "" and lo <= float(r["phase"]) < hi]
        step, half = divmod(k, 2)
        middle = GaitPhase(1 if swings[step] == "left" else 0, (0.25 + 0.5 * half) * step_s)
        out.append((f"{swings[step]} foot swinging, {'first' if half == 0 else 'second'} half "
                    f"of its step", chosen, middle))
    return out


def capability_map_figure(meta: dict, rows: list[dict[str, str]]) -> Figure:
    """Polar panels (the robot seen from above, facing up; a point's angle is where the push
    goes, its radius the force): each cell coloured by the fraction of its runs recovered,
    the 0-step and 1-step capture bounds of the direction drawn over them."""
    scenario = apply_overrides(load_scenario(meta["scenario"]), list(meta.get("set", [])))
    bound = DirectionalBound.for_scenario(scenario)
    schedule = scenario.gait_schedule
    panels = (_phase_bins(rows, "right") if schedule is None
              else _phase_bins(rows, schedule.first_swing, schedule.command.step_s))
    try:
        phased = PhaseAwareBound.for_scenario(scenario)
    except ConfigError:  # a moving gait: not defined
        phased = None
    force = np.array([float(r["force_n"]) for r in rows])
    f_max = float(np.max(force)) * 1.02
    f_edges = np.linspace(0.0, f_max, FORCE_BINS + 1)
    a_edges = np.linspace(0.0, 2 * math.pi, DIRECTION_BINS + 1)
    angles = np.linspace(0.0, 360.0, 181)
    b0 = [bound.force_n(a, 0) for a in angles]
    b1 = [bound.force_n(a, 1) for a in angles]
    cols = min(len(panels), 2)
    nrows = math.ceil(len(panels) / cols)
    fig = Figure(figsize=(6.2 * cols, 5.6 * nrows + 0.8), layout="constrained")
    mesh = None
    for i, (label, chosen, phase) in enumerate(panels):
        ax = fig.add_subplot(nrows, cols, i + 1, projection="polar")
        ax.set_theta_zero_location("N")  # forward (+x) up, the robot's left (+y) to the left
        frac = np.full((DIRECTION_BINS, FORCE_BINS), np.nan)
        count = np.zeros((DIRECTION_BINS, FORCE_BINS), int)
        if chosen:
            a = np.radians([float(r["direction_deg"]) for r in chosen])
            f = np.array([float(r["force_n"]) for r in chosen])
            ok = np.array([r["recovered"] == "True" for r in chosen])
            ia = np.clip(np.digitize(a, a_edges) - 1, 0, DIRECTION_BINS - 1)
            jf = np.clip(np.digitize(f, f_edges) - 1, 0, FORCE_BINS - 1)
            np.add.at(count, (ia, jf), 1)
            hits = np.zeros_like(count)
            np.add.at(hits, (ia, jf), ok.astype(int))
            with np.errstate(invalid="ignore", divide="ignore"):
                frac = np.where(count > 0, hits / np.maximum(count, 1), np.nan)
        mesh = ax.pcolormesh(a_edges, f_edges, frac.T, cmap="RdYlGn", vmin=0.0, vmax=1.0,
                             shading="flat")
        ax.plot(np.radians(angles), b0, color="k", lw=1.6, ls="--")
        ax.plot(np.radians(angles), b1, color="k", lw=1.6)
        top = max(b1)
        if phased is not None:  # at the bin's middle
            bp = [phased.force_n(a, 1, phase) for a in angles]
            ax.plot(np.radians(angles), bp, color="tab:blue", lw=1.6, ls=":")
            top = max(top, max(bp))
        ax.set_ylim(0.0, max(f_max, top * 1.02))
        ax.set_title(f"{label}: {len(chosen)} runs, "
                     f"{sum(r['recovered'] == 'True' for r in chosen)} recovered", fontsize=10)
        ax.tick_params(labelsize=8)
    handles = [Line2D([], [], color="k", ls="--", label="0-step capture bound (LIPM)"),
               Line2D([], [], color="k", label="1-step capture bound")]
    if phased is not None:
        walking = panels[0][2] is not None
        handles.append(Line2D([], [], color="tab:blue", ls=":", label=(
            "phase-aware 1-step bound" + (" (mid-panel)" if walking else ""))))
    fig.legend(handles=handles, loc="outside lower center", ncols=min(len(handles), 2),
               fontsize=9)
    if mesh is not None:
        fig.colorbar(mesh, ax=fig.axes, shrink=0.6, label="recovered fraction")
    vary = ", ".join(meta.get("vary", [])) or "none"
    fig.suptitle(f"{meta['scenario']} on {meta.get('robot', '')}: {len(rows)} random pushes "
                 f"of {bound.push_duration_s * 1000:.0f} ms; model errors: {vary}\n(radius: "
                 "force, N; angle: where the push goes, forward up)", fontsize=11)
    return fig
