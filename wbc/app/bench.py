# SPDX-License-Identifier: Apache-2.0
"""Benchmark of the controller tick, per QP solver, on recorded measurements.

A closed-loop run of a scenario records the measurements the controller saw; each solver then
replays the same measurement sequence in a fresh controller, so every solver is timed on the
same ticks in one process. Reports medians and p99 of the tick's parts (estimation, model
update, QP build, solve) and the QP's size. Timings on shared cores move between runs:
compare the ratios within one run.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from models import get_robot_spec
from wbc.app.runner import GaitDriver
from wbc.app.scenario import SCHEDULE_KEYS, GaitSchedule, Scenario
from wbc.control.controller import BalanceController, BalanceParams
from wbc.control.robot_model import RobotModel
from wbc.sim import Simulator

__all__ = ["Recording", "benchmark_solvers", "format_table", "record_measurements"]

PARTS = ("time_estimate_s", "time_model_s", "time_build_s", "time_solve_s")


def record_measurements(scenario: Scenario, n_ticks: int):
    """Measurements of the first ``n_ticks`` of a closed-loop run of ``scenario``."""
    spec = get_robot_spec(scenario.robot)
    robot = RobotModel(spec)
    sim = Simulator(spec, robot.joint_names, pushes=scenario.pushes(),
                    timestep_s=float(scenario.sim.get("timestep_s", 0.001)),
                    control_rate_hz=float(scenario.sim.get("control_rate_hz", 1000.0)))
    sim.reset(robot.nominal_configuration())
    params = BalanceParams.from_dict(scenario.controller_params)
    gait_options = {k: v for k, v in scenario.gait.items() if k not in SCHEDULE_KEYS}
    ctrl = BalanceController(robot, params, None, sim.control_period_s, gait_options=gait_options)
    ctrl.reset(sim.measure())
    driver = GaitDriver(scenario.gait_schedule)
    out = []
    for _ in range(n_ticks):
        meas = sim.measure()
        out.append(copy.deepcopy(meas))
        driver.update(ctrl, meas.time_s)
        sim.step(ctrl.compute(meas).torque_nm)
    return Recording(robot, params, sim.control_period_s, out, scenario.gait_schedule,
                     gait_options)


@dataclass
class Recording:
    """What :func:`record_measurements` returns: the controller's setting and what it saw."""

    robot: RobotModel
    params: BalanceParams
    period_s: float
    measurements: list
    schedule: GaitSchedule | None
    gait_options: dict


def benchmark_solvers(rec: Recording, solvers):
    """Per solver: medians and p99 (us) of each tick part and of the whole tick, replaying
    the recorded measurements (and the gait schedule at the same ticks)."""
    rows = []
    for name in solvers:
        ctrl = BalanceController(rec.robot, rec.params, name, rec.period_s,
                                 gait_options=rec.gait_options)
        ctrl.reset(rec.measurements[0])
        driver = GaitDriver(rec.schedule)
        parts = {k: [] for k in PARTS}
        failures = 0
        for meas in rec.measurements:
            driver.update(ctrl, meas.time_s)
            ctrl.compute(copy.deepcopy(meas))
            row = ctrl.log_row()
            for k in PARTS:
                parts[k].append(row[k])
            failures += int(row["qp_failed"])
        p = ctrl.last_problem
        total = np.sum([parts[k] for k in PARTS], axis=0)
        rows.append({
            "solver": name, "n": p.n, "n_eq": p.A.shape[0], "n_in": p.C.shape[0],
            "failures": failures,
            **{k[5:-2]: (float(np.median(v)) * 1e6, float(np.percentile(v, 99)) * 1e6)
               for k, v in parts.items()},
            "tick": (float(np.median(total)) * 1e6, float(np.percentile(total, 99)) * 1e6),
        })
    return rows


def format_table(rows) -> str:
    """A Markdown table of :func:`benchmark_solvers` rows (median / p99, us)."""
    head = ("| solver | QP size (n, eq, in) | estimate | model | build | solve | whole tick | "
            "failures |\n|---|---|---|---|---|---|---|---|")
    lines = [head]
    base = rows[0]["tick"][0]
    for r in rows:
        cells = [f"{r[k][0]:.0f} / {r[k][1]:.0f}" for k in ("estimate", "model", "build", "solve")]
        lines.append(
            f"| {r['solver']} | {r['n']}, {r['n_eq']}, {r['n_in']} | " + " | ".join(cells)
            + f" | {r['tick'][0]:.0f} / {r['tick'][1]:.0f} ({r['tick'][0] / base:.2f}x) | "
            f"{r['failures']} |")
    return "\n".join(lines)
