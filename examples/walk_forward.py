# SPDX-License-Identifier: Apache-2.0
"""Walking forward at 1.55 km/h, then stopping, with the control loop written out (no paper
figure: the gait generator of Fig. 2(a)-(b), Sec. II, tracked by the whole-body QP). The loop
gives the controller its walking command (a MoveCommand) at the scenario's start time and
stops it at its stop time; it prints the steps taken and how close the feet landed to the plan.

Run:  python examples/walk_forward.py [--duration S] [--out DIR] [--no-plots]
"""

import argparse
import sys
import time
from pathlib import Path

from wbc.app.log import TickLog
from wbc.app.plots import write_plots
from wbc.app.runner import finish_run, has_fallen, tick_row
from wbc.app.scenario import SCHEDULE_KEYS, apply_overrides, load_scenario
from wbc.control.controller import BalanceController
from wbc.control.robot_model import RobotModel
from wbc.sim import Simulator


def main() -> int:
    parser = argparse.ArgumentParser(description="walk-forward, the control loop written out")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 24)")
    parser.add_argument("--out", type=Path, default=Path("runs/walk-forward"))
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("walk-forward"), overrides)
    gait = scenario.gait_schedule  # a MoveCommand, a start and a stop time
    pattern = {k: v for k, v in scenario.gait.items() if k not in SCHEDULE_KEYS}  # swing height

    spec = scenario.robot_spec()
    robot = RobotModel(spec)
    sim = Simulator(spec, robot.joint_names)
    dt = sim.control_period_s
    controller = BalanceController(robot, scenario.balance_params(), solver=None,
                                   control_period_s=dt, gait_options=pattern)
    sim.reset(robot.nominal_configuration())
    controller.reset(sim.measure())

    log, fell, com_height0 = TickLog(), False, sim.truth().com_world[2]
    for tick in range(round(scenario.duration_s / dt)):
        meas = sim.measure()
        if tick == round(gait.start_s / dt):
            controller.start_walking(gait.command, gait.first_swing)
        elif gait.stop_s and tick == round(gait.stop_s / dt):
            controller.stop_walking()  # slow to walking in place, then stand
        t0 = time.perf_counter()
        command = controller.compute(meas)  # the pattern generator and the QP, one tick
        row = tick_row(sim, meas, command, controller, time.perf_counter() - t0)
        log.append(row)
        if fell := has_fallen(row, com_height0):
            break
        sim.step(command.torque_nm)
    result = finish_run(scenario, log, fell, args.out,  # summary, criteria, log.npz, summary.json
                        controller=controller)  # its gait generator records the step changes

    walking = result.summary.get("walking", {})  # absent if the run ended before the first step
    print(f"{len(result.summary['steps'])} steps, {'fell' if fell else 'upright'}, CoM "
          f"{result.log['com_world'][-1, 0]:.2f} m forward; landing error max "
          f"{walking.get('max_landing_error_m', float('nan')) * 1e3:.1f} mm")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):  # the paper-style figures of the run
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
