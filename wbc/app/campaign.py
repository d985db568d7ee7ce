# SPDX-License-Identifier: Apache-2.0
"""Monte Carlo push campaigns: many random pushes on one scenario, run on Dask.

Each sample is one closed-loop run of the scenario with a push drawn at random (force,
direction, start over a whole gait cycle, height) and, with ``vary``, a robot and sensors
that differ from the controller's model (:class:`wbc.sim.ModelErrors`, the IMU's noise and
bias). Sample ``i`` of seed ``s`` is drawn from ``numpy.random.default_rng([s, i])``: the same
sample whatever else runs, so a campaign can grow and resume.

The runs go to a Dask cluster (a ``distributed.LocalCluster`` of one single-threaded worker
process per core by default, or any running scheduler by address), and each finished run's
row goes to ``runs.csv`` in the campaign directory at once: an interrupted campaign loses no
finished run, and a rerun on the same directory runs only the samples it lacks.

A push is *recovered* when the robot does not fall and its upper body comes back within the
scenario's ``recover_below_deg`` of where it was before the push (the inclination's median
over the 0.3 s before it: a robot with model errors may stand a little tilted) within
``recover_within_s`` of the push's end.
"""

from __future__ import annotations

import csv
import json
import logging
import math
import time
import traceback
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wbc.app.capture import DirectionalBound
from wbc.app.cluster import dask_client
from wbc.app.criteria import recovery_time_s
from wbc.app.paths import check_out_dir
from wbc.app.phase_bound import PhaseAwareBound, gait_phase_at
from wbc.app.runner import run_scenario
from wbc.app.scenario import Scenario, apply_overrides, load_scenario
from wbc.errors import ConfigError

__all__ = ["BOUNDS", "COLUMNS", "VARY", "CampaignResult", "band_table", "draw_sample",
           "read_rows", "run_campaign", "run_sample"]

VARY: dict[str, str] = {
    "mass": "each body's mass and inertia within +-10 %",
    "com": "each body's centre of mass within +-2 cm per axis",
    "friction": "friction coefficient 0.4-1.0",
    "imu": "IMU noise (gyro up to 0.003 rad/s, accelerometer up to 0.05 m/s^2 per sample) "
           "and bias (up to 0.005 rad/s, 0.05 m/s^2 per axis)",
    "ft": "six-axis sensor bias, up to 5 N and 0.5 Nm per axis",
    "latency": "control latency of 0-3 ticks",
    "torque": "motor torque limits 0-20 % below the controller's",
}
"""What ``--vary`` can draw (``model`` is all of them)."""

_PUSH_COLUMNS = ("sample", "force_n", "direction_deg", "start_s", "height_m", "phase",
                 "bound0_n", "bound1_n", "bound1_phase_n")
_VARY_COLUMNS = ("sim.mass_error", "sim.com_offset_m", "sim.model_seed", "sim.friction",
                 "sim.imu_gyro_noise_rad_s", "sim.imu_gyro_bias_rad_s",
                 "sim.imu_accel_noise_m_s2", "sim.imu_accel_bias_m_s2", "sim.imu_seed",
                 "sim.ft_force_bias_n", "sim.ft_torque_bias_nm", "sim.latency_ticks",
                 "sim.torque_limit_scale")
_OUTCOME_COLUMNS = ("recovered", "fell", "fall_time_s", "recovery_s", "peak_inclination_deg",
                    "qp_failures", "steps", "step_changes", "max_landing_error_m", "wall_s",
                    "error")
COLUMNS = _PUSH_COLUMNS + _VARY_COLUMNS + _OUTCOME_COLUMNS
"""The columns of ``runs.csv``, one row per run (the sample's draws, then its outcome)."""

_BASELINE_S = 0.3  # the upright reference: the inclination's median over this before the push
_TABLE, _META = "runs.csv", "campaign.json"


def _parse_vary(vary: Iterable[str]) -> tuple[str, ...]:
    chosen = set()
    for item in vary:
        item = item.strip()
        if not item:
            continue
        if item == "model":
            chosen.update(VARY)
        elif item in VARY:
            chosen.add(item)
        else:
            raise ConfigError(f"unknown --vary item {item!r}; valid: model, {', '.join(VARY)}")
    return tuple(k for k in VARY if k in chosen)


def draw_sample(scenario: Scenario, bound: DirectionalBound, index: int, seed: int,
                vary: Sequence[str] = (), max_bound_ratio: float = 1.0) -> dict[str, Any]:
    """Sample ``index`` of a campaign: the push and, for each ``vary`` item, the model or
    sensor error, as scenario keys (``push.*``, ``sim.*``) plus ``sample`` and the
    direction's capture bounds ``bound0_n``, ``bound1_n``. (The run measures where in the
    gait cycle the push came: :func:`run_sample`'s ``phase``.)

    The force is uniform up to ``max_bound_ratio`` times the direction's 1-step bound, the
    direction uniform over the circle, the height uniform over 0.79-1.05 of the scenario's
    push height (0.9-1.2 m on biped130), and the start, walking, uniform over the whole gait
    cycle (two steps) before the scenario's push start; standing, the scenario's start.
    """
    rng = np.random.default_rng([seed, index])
    push = scenario.tree["push"]
    direction = float(rng.uniform(0.0, 360.0))
    b0, b1 = bound.force_n(direction, 0), bound.force_n(direction, 1)
    force = float(rng.uniform(0.0, max_bound_ratio * b1))
    height = float(push["height_m"]) * float(rng.uniform(0.79, 1.05))
    schedule = scenario.gait_schedule
    if schedule is not None:
        cycle = 2.0 * schedule.command.step_s
        start = float(push["start_s"]) - float(rng.uniform(0.0, cycle))
    else:
        start = float(push["start_s"])
    row: dict[str, Any] = {"sample": index, "push.force_n": force, "push.direction_deg": direction,
                           "push.start_s": start, "push.height_m": height,
                           "bound0_n": b0, "bound1_n": b1}
    if "mass" in vary or "com" in vary:
        row["sim.model_seed"] = int(rng.integers(0, 2**31))
    if "mass" in vary:
        row["sim.mass_error"] = 0.1
    if "com" in vary:
        row["sim.com_offset_m"] = 0.02
    if "friction" in vary:
        row["sim.friction"] = float(rng.uniform(0.4, 1.0))
    if "imu" in vary:
        row["sim.imu_gyro_noise_rad_s"] = float(rng.uniform(0.0, 0.003))
        row["sim.imu_gyro_bias_rad_s"] = rng.uniform(-0.005, 0.005, 3).tolist()
        row["sim.imu_accel_noise_m_s2"] = float(rng.uniform(0.0, 0.05))
        row["sim.imu_accel_bias_m_s2"] = rng.uniform(-0.05, 0.05, 3).tolist()
        row["sim.imu_seed"] = int(rng.integers(0, 2**31))
    if "ft" in vary:
        row["sim.ft_force_bias_n"] = rng.uniform(-5.0, 5.0, 3).tolist()
        row["sim.ft_torque_bias_nm"] = rng.uniform(-0.5, 0.5, 3).tolist()
    if "latency" in vary:
        row["sim.latency_ticks"] = int(rng.integers(0, 4))
    if "torque" in vary:
        row["sim.torque_limit_scale"] = float(rng.uniform(0.8, 1.0))
    return row


def _assignments(sample: dict[str, Any]) -> list[str]:
    out = []
    for key, value in sample.items():
        if "." not in key:
            continue
        text = ("[" + ",".join(repr(float(x)) for x in value) + "]"
                if isinstance(value, list) else repr(value))
        out.append(f"{key}={text}")
    return out


def _recovery(log: dict[str, np.ndarray], push_start_s: float, push_end_s: float,
              threshold_deg: float) -> float:
    """Seconds after ``push_end_s`` from which the inclination stays within
    ``threshold_deg`` of its median over the 0.3 s before the push (inf if it never does)."""
    t, incl = log["time_s"], log["inclination_deg"]
    before = (t >= push_start_s - _BASELINE_S) & (t < push_start_s)
    baseline = float(np.median(incl[before])) if before.any() else 0.0
    off_baseline = {"time_s": t, "inclination_deg": np.abs(incl - baseline)}
    return recovery_time_s(off_baseline, threshold_deg, push_end_s)


def _gait_phase(log: dict[str, np.ndarray], at_s: float, step_s: float) -> float | str:
    """Where in the gait cycle (two steps) the robot was at ``at_s``: ``(k mod 2 + tau /
    step_s) / 2`` for step ``k`` begun ``tau`` before (empty if it had not started walking)."""
    t, step = log["time_s"], log["gait_step"]
    i = min(int(np.searchsorted(t, at_s)), t.size - 1)
    k = step[i]
    if not np.isfinite(k) or k < 0:
        return ""
    began = t[np.flatnonzero(step == k)[0]]
    return float((k % 2 + min((t[i] - began) / step_s, 0.999)) / 2.0)


def _phase_aware_bound_n(scenario: Scenario, log: dict[str, np.ndarray], push_start_s: float
                         ) -> float | str:
    """The push's phase-aware 1-step bound (N, :class:`wbc.app.phase_bound.PhaseAwareBound`)
    at the gait's phase when it came (standing: the standing one); empty for a moving gait,
    for which it is not defined."""
    try:
        bound = PhaseAwareBound.for_scenario(scenario)
    except ConfigError:
        return ""
    phase = (gait_phase_at(log, push_start_s) if scenario.gait_schedule is not None
             else None)
    return bound.force_n(float(scenario.tree["push"]["direction_deg"]), 1, phase)


def run_sample(name: str, assignments: Sequence[str], sample: dict[str, Any]) -> dict[str, Any]:
    """One run of a campaign (what a Dask worker executes): the scenario ``name`` with the
    campaign's ``assignments`` and the sample's keys, simulated until ``recover_within_s``
    plus 0.3 s after the push's end (or the scenario's own end, if sooner). Returns the
    sample's row with its outcome; an exception is caught and recorded in ``error``."""
    # a run's QP failures and fallbacks are counted in its row, not printed by the worker
    logging.getLogger("wbc").setLevel(logging.ERROR)
    t0 = time.perf_counter()
    row = {k: sample.get(k, "") for k in COLUMNS}
    row.update({k.partition(".")[2]: v for k, v in sample.items() if k.startswith("push.")})
    row.update({k: v for k, v in sample.items() if k.startswith("sim.")})
    try:
        scenario = apply_overrides(load_scenario(name), [*assignments, *_assignments(sample)])
        criteria = scenario.criteria
        within = float(criteria["recover_within_s"])
        threshold = float(criteria.get("recover_below_deg", 0.2))
        push = scenario.tree["push"]
        start, end = float(push["start_s"]), float(push["start_s"]) + float(push["duration_s"])
        duration = min(float(scenario.duration_s), end + within + 0.3)
        scenario = apply_overrides(scenario, [f"duration_s={duration}"])
        result = run_scenario(scenario)
        summary, log = result.summary, result.log
        fell = bool(summary["fell"])
        recovery = _recovery(log, start, end, threshold) if not fell else math.inf
        walking = summary.get("walking", {})
        if scenario.gait_schedule is not None and "gait_step" in log:
            row["phase"] = _gait_phase(log, start, scenario.gait_schedule.command.step_s)
        row["bound1_phase_n"] = _phase_aware_bound_n(scenario, log, start)
        row.update({
            "recovered": (not fell) and recovery <= within,
            "fell": fell,
            "fall_time_s": float(log["time_s"][-1]) if fell else "",
            "recovery_s": recovery,
            "peak_inclination_deg": float(summary["max_inclination_deg"]),
            "qp_failures": int(summary["qp_failures"]),
            "steps": len(summary["steps"]),
            "step_changes": len(walking.get("step_changes", [])),
            "max_landing_error_m": walking.get("max_landing_error_m", ""),
        })
    except Exception as exc:  # noqa: BLE001 - a run that raises is recorded, the campaign goes on
        last = traceback.extract_tb(exc.__traceback__)[-1]
        row["error"] = f"{type(exc).__name__}: {exc} ({Path(last.filename).name}:{last.lineno})"
    row["wall_s"] = time.perf_counter() - t0
    return row


def read_rows(out_dir: Path) -> list[dict[str, str]]:
    """The rows of a campaign directory's ``runs.csv`` (complete rows only; none if absent)."""
    path = Path(out_dir) / _TABLE
    if not path.is_file():
        return []
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    return [r for r in rows if r.get("sample", "").isdigit() and None not in r.values()
            and None not in r]


@dataclass
class CampaignResult:
    """What :func:`run_campaign` did: the campaign's rows (old and new) and how many ran."""

    out_dir: Path
    rows: list[dict[str, str]]
    ran: int
    reused: int
    interrupted: bool = False
    meta: dict[str, Any] = field(default_factory=dict)

    def counts(self) -> dict[str, int]:
        """``samples``, ``recovered``, ``fell``, ``errors``, ``ran``, ``reused``."""
        rows = self.rows
        return {"samples": len(rows),
                "recovered": sum(r["recovered"] == "True" for r in rows),
                "fell": sum(r["fell"] == "True" for r in rows),
                "errors": sum(bool(r["error"]) for r in rows),
                "ran": self.ran, "reused": self.reused}


def _check_meta(out_dir: Path, meta: dict[str, Any]) -> None:
    path = out_dir / _META
    if path.is_file():
        old = json.loads(path.read_text())
        differ = sorted(k for k in meta if k != "samples" and old.get(k) != meta[k])
        if differ:
            raise ConfigError(
                f"{out_dir} holds another campaign (its {', '.join(differ)} differ: "
                + "; ".join(f"{k} {old.get(k)!r} there, {meta[k]!r} now" for k in differ)
                + "): use another --out")
    path.write_text(json.dumps(meta, indent=2) + "\n")


def run_campaign(name: str, samples: int, seed: int, out_dir: Path, *,
                 assignments: Sequence[str] = (), vary: Iterable[str] = (),
                 workers: int | None = None, scheduler: str | None = None,
                 max_bound_ratio: float = 1.0,
                 progress: Callable[[int], Any] | None = None) -> CampaignResult:
    """Run the samples ``0 .. samples-1`` of a campaign that ``out_dir`` does not hold yet.

    Args:
        name: the scenario (it needs a push and the ``recover_within_s`` criterion).
        assignments: ``key=value`` settings for every run (``--set``).
        vary: what else to draw per run (:data:`VARY` keys, or ``model`` for all).
        workers: LocalCluster worker processes (default: one per core); ``scheduler``: the
            address of a running Dask scheduler to use instead.
        max_bound_ratio: forces drawn up to this times the direction's 1-step bound.
        progress: called with the number of runs finished so far, after each.
    """
    if samples < 1:
        raise ConfigError(f"--samples {samples}: expected at least 1")
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers {workers}: expected at least 1")
    if not (max_bound_ratio > 0 and math.isfinite(max_bound_ratio)):
        raise ConfigError(f"max_bound_ratio={max_bound_ratio!r}: expected > 0")
    chosen = _parse_vary(vary)
    scenario = apply_overrides(load_scenario(name), list(assignments))
    if "push" not in scenario.tree or "recover_within_s" not in scenario.criteria:
        raise ConfigError(f"scenario {name!r} cannot be a push campaign: it needs a [push] "
                          "table and the recover_within_s criterion")
    out_dir = check_out_dir(out_dir)
    meta = {"scenario": name, "robot": scenario.robot, "set": list(assignments), "seed": seed,
            "vary": list(chosen), "max_bound_ratio": max_bound_ratio, "samples": samples}
    _check_meta(out_dir, meta)
    bound = DirectionalBound.for_scenario(scenario)
    rows = read_rows(out_dir)
    done = {int(r["sample"]) for r in rows}
    todo = [draw_sample(scenario, bound, i, seed, chosen, max_bound_ratio)
            for i in range(samples) if i not in done]
    path = out_dir / _TABLE
    with path.open("w", newline="") as f:  # the complete rows only, then each new one
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    reused, ran, interrupted = len(rows), 0, False
    if todo:
        with path.open("a", newline="") as f, dask_client(workers, scheduler) as client:
            from distributed import as_completed

            writer = csv.DictWriter(f, fieldnames=COLUMNS)
            futures = client.map(run_sample, [name] * len(todo),
                                 [list(assignments)] * len(todo), todo, pure=False)
            by_future = dict(zip(futures, todo))
            try:
                for future in as_completed(futures):
                    try:
                        row = future.result()
                    except Exception as exc:  # noqa: BLE001 - a worker lost (killed) mid-run
                        row = {k: by_future[future].get(k, "") for k in COLUMNS}
                        row["error"] = f"{type(exc).__name__}: {exc}"
                    writer.writerow({k: _cell(row.get(k, "")) for k in COLUMNS})
                    f.flush()
                    ran += 1
                    if progress is not None:
                        progress(ran)
            except KeyboardInterrupt:
                interrupted = True
                client.cancel(futures)
    return CampaignResult(out_dir, read_rows(out_dir), ran, reused, interrupted, meta)


def _cell(value: Any) -> Any:
    if isinstance(value, list):
        return json.dumps(value)
    return value


BOUNDS = {"bound0_n": "0-step", "bound1_n": "1-step",
          "bound1_phase_n": "phase-aware 1-step"}
"""The capture bounds a campaign's row holds (its columns) and their names."""


def band_table(rows: Sequence[dict[str, str]], bound: str = "bound0_n",
               edges: Sequence[float] = (0.8, 1.0)) -> list[dict[str, Any]]:
    """Recovered fraction per band of push force over a capture bound (a column of
    :data:`BOUNDS`): below ``edges[0]``, between, above ``edges[-1]`` (runs with an error or
    without a positive bound in that column left out)."""
    if bound not in BOUNDS:
        raise ConfigError(f"unknown bound {bound!r}; valid: {sorted(BOUNDS)}")
    key = bound
    ratios, recovered = [], []
    for r in rows:
        if r["error"] or not r.get(key) or not float(r[key]) > 0.0:
            continue
        ratios.append(float(r["force_n"]) / float(r[key]))
        recovered.append(r["recovered"] == "True")
    ratios, recovered = np.array(ratios), np.array(recovered, dtype=bool)
    bounds = [0.0, *edges, math.inf]
    out = []
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        inside = (ratios >= lo) & (ratios < hi)
        n = int(inside.sum())
        out.append({"from": lo, "to": hi, "runs": n, "recovered": int(recovered[inside].sum()),
                    "fraction": float(recovered[inside].mean()) if n else math.nan})
    return out
