# SPDX-License-Identifier: Apache-2.0
"""Benchmark of the controller tick, per QP solver, on recorded measurements.

A closed-loop run of a scenario records the measurements the controller saw; each solver then
replays the same measurement sequence in a fresh controller, so every solver is timed on the
same ticks in one process. Reports medians and p99 of the tick's parts (estimation, model
update, QP build, solve...) and the QP's size. Timings on shared cores move between runs:
compare the ratios within one run.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from wbc.app.runner import GaitDriver
from wbc.app.scenario import SCHEDULE_KEYS, GaitSchedule, Scenario
from wbc.app.summary import timing_us
from wbc.control.controller import BalanceController, BalanceParams
from wbc.control.report import TIMING_PARTS
from wbc.control.robot_model import RobotModel
from wbc.sim import Simulator

__all__ = ["Recording", "benchmark_solvers", "format_table", "record_measurements"]

PARTS = TIMING_PARTS


def record_measurements(scenario: Scenario, n_ticks: int, states: bool = False):
    """Measurements of the first ``n_ticks`` of a closed-loop run of ``scenario`` (and, with
    ``states``, the simulator's true ``(q, v)`` at each)."""
    spec = scenario.robot_spec()
    robot = RobotModel(spec)
    sim = Simulator(spec, robot.joint_names, pushes=scenario.pushes(),
                    timestep_s=float(scenario.sim.get("timestep_s", 0.001)),
                    control_rate_hz=float(scenario.sim.get("control_rate_hz", 1000.0)))
    sim.reset(robot.nominal_configuration())
    params = scenario.balance_params()
    gait_options = {k: v for k, v in scenario.gait.items() if k not in SCHEDULE_KEYS}
    ctrl = BalanceController(robot, params, None, sim.control_period_s, gait_options=gait_options)
    ctrl.reset(sim.measure())
    driver = GaitDriver(scenario.gait_schedule)
    out, true_states = [], []
    for _ in range(n_ticks):
        meas = sim.measure()  # a fresh measurement per tick: nothing of it is reused
        out.append(meas)
        if states:
            truth = sim.truth()
            true_states.append((truth.q, truth.v))
        driver.update(ctrl, meas.time_s)
        sim.step(ctrl.compute(meas).torque_nm)
    return Recording(robot, params, sim.control_period_s, out, scenario.gait_schedule,
                     gait_options, true_states)


@dataclass
class Recording:
    """What :func:`record_measurements` returns: the controller's setting and what it saw."""

    robot: RobotModel
    params: BalanceParams
    period_s: float
    measurements: list
    schedule: GaitSchedule | None
    gait_options: dict
    states: list = field(default_factory=list)  # the true (q, v) per tick, if recorded


def benchmark_solvers(rec: Recording, solvers) -> list[dict]:
    """Per solver: median, p99 and max (us) of each part of the tick and of the whole tick
    (the controller's ``compute``, measured by itself: estimate + gait reference and step +
    model + build + solve + torque recovery), the ticks over the control period, replaying
    the recorded measurements (and the gait schedule at the same ticks)."""
    rows = []
    for name in solvers:
        ctrl = BalanceController(rec.robot, rec.params, name, rec.period_s,
                                 gait_options=rec.gait_options)
        ctrl.reset(rec.measurements[0])
        driver = GaitDriver(rec.schedule)
        parts = {k: [] for k in PARTS}
        ticks, iterations = [], []
        failures = 0
        for meas in rec.measurements:
            driver.update(ctrl, meas.time_s)
            ctrl.compute(meas)
            report = ctrl.report
            for k in PARTS:
                parts[k].append(getattr(report, f"time_{k}_s"))
            ticks.append(report.time_tick_s)
            iterations.append(report.qp_iterations)
            failures += int(report.qp_failed)
        p = ctrl.last_problem
        rows.append({
            "solver": name, "n": p.n, "n_eq": p.A.shape[0], "n_in": p.C.shape[0],
            "ticks": len(ticks), "failures": failures,
            "parts_us": {k: timing_us(v) for k, v in parts.items()},
            "whole_tick_us": timing_us(ticks),
            "deadline_misses": int(np.sum(np.asarray(ticks) > rec.period_s)),
            "control_period_us": rec.period_s * 1e6,
            "qp_iterations_median": float(np.nanmedian(iterations)) if name == "proxqp"
            else None,
        })
    return rows


def format_table(rows) -> str:
    """A Markdown table of :func:`benchmark_solvers` rows (median / p99, us; the whole
    tick's max and its ratio to the first row's median)."""
    head = ("| solver | QP size (n, eq, in) | " + " | ".join(PARTS)
            + " | whole tick | max | over period | failures |\n|"
            + "---|" * (len(PARTS) + 6))
    lines = [head]
    base = rows[0]["whole_tick_us"]["median"]
    for r in rows:
        cells = [f"{r['parts_us'][k]['median']:.0f} / {r['parts_us'][k]['p99']:.0f}"
                 for k in PARTS]
        tick = r["whole_tick_us"]
        lines.append(
            f"| {r['solver']} | {r['n']}, {r['n_eq']}, {r['n_in']} | " + " | ".join(cells)
            + f" | {tick['median']:.0f} / {tick['p99']:.0f} ({tick['median'] / base:.2f}x)"
            f" | {tick['max']:.0f} | {r['deadline_misses']} | {r['failures']} |")
    return "\n".join(lines)
