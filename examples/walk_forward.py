# SPDX-License-Identifier: Apache-2.0
"""Walking forward at 1.55 km/h, then stopping, with the control loop written out (no paper
figure: the gait generator of Fig. 2(a)-(b), Sec. II, tracked by the whole-body QP). The loop
gives the controller its walking command (a MoveCommand) at the scenario's start time and
stops it at its stop time; it prints the steps taken and how close the feet landed to the plan.

Run:  python examples/walk_forward.py [--duration S] [--out DIR] [--no-plots]
"""

import argparse
import json
import math
import time
from pathlib import Path

from models import get_robot_spec
from wbc.controller import BalanceController
from wbc.log import TickLog
from wbc.plots import write_plots
from wbc.robot_model import RobotModel
from wbc.runner import FALL_INCLINATION_DEG, check_criteria
from wbc.scenario import SCHEDULE_KEYS, apply_overrides, flat_keys, load_scenario
from wbc.sim import Simulator
from wbc.summary import summarize


def main() -> None:
    parser = argparse.ArgumentParser(description="walk-forward, the control loop written out")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 24)")
    parser.add_argument("--out", type=Path, default=Path("runs/walk-forward"))
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("walk-forward"), overrides)
    gait = scenario.gait_schedule  # a MoveCommand, a start and a stop time
    pattern = {k: v for k, v in scenario.gait.items() if k not in SCHEDULE_KEYS}  # swing height

    spec = get_robot_spec(scenario.robot)
    robot = RobotModel(spec)
    sim = Simulator(spec, robot.joint_names)
    dt = sim.control_period_s
    controller = BalanceController.from_params(robot, scenario.controller_params, solver=None,
                                               control_period_s=dt, gait_options=pattern)
    sim.reset(robot.nominal_configuration())
    controller.reset(sim.measure())

    log, fell = TickLog(), False
    for tick in range(round(scenario.duration_s / dt)):
        meas = sim.measure()
        if tick == round(gait.start_s / dt):
            controller.start_walking(gait.command, gait.first_swing)
        elif gait.stop_s and tick == round(gait.stop_s / dt):
            controller.stop_walking()  # slow to walking in place, then stand
        t0 = time.perf_counter()
        command = controller.compute(meas)  # the pattern generator and the QP, one tick
        truth = sim.truth()  # ground truth, for the log only
        incl_deg = math.degrees(truth.upper_body_inclination_rad)
        log.append({"time_s": meas.time_s, "controller_s": time.perf_counter() - t0,
                    "com_world": truth.com_world, "com_vel_world": truth.com_vel_world,
                    "q": truth.q, "inclination_deg": incl_deg,
                    "contact_force_world": truth.contact_force_world,
                    "sole_center_world": truth.sole_center_world, **controller.log_row()})
        if fell := incl_deg > FALL_INCLINATION_DEG:
            break
        sim.step(command.torque_nm)

    arrays = log.arrays()  # summarized and saved as the runner does
    summary = {"scenario": scenario.name, **summarize(arrays, fell, flat_keys(scenario.tree))}
    summary["criteria"] = check_criteria(scenario.criteria, summary, arrays)
    summary["passed"] = not fell and all(c["passed"] for c in summary["criteria"].values())
    log.save(args.out / "log.npz")
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")

    walking = summary.get("walking", {})  # absent if the run ended before the first step
    print(f"{summary['duration_s']:.2f} s, {'fell' if fell else 'upright'}, "
          f"{len(summary['steps'])} steps, CoM {arrays['com_world'][-1, 0]:.2f} m forward")
    print(f"landing error max {walking.get('max_landing_error_m', math.nan) * 1e3:.1f} mm, "
          f"CoM tracking error max {walking.get('com_tracking_max_m', math.nan) * 1e3:.1f} mm")
    for name, c in summary["criteria"].items():
        print(f"{'ok  ' if c['passed'] else 'FAIL'} {name}: {c['value']:.4g} (limit {c['limit']})")
    print(f"criteria {'met' if summary['passed'] else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):  # the paper-style figures of the run
            print(f"plot  {png}")


if __name__ == "__main__":
    main()
