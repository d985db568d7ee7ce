# SPDX-License-Identifier: Apache-2.0
"""Standing, pushed, with the control loop written out (no paper figure: the moment split of
Fig. 2, Sec. IV-VI). Builds what ``wbc run stand-push`` wires for you - robot spec, Pinocchio
model, MuJoCo simulator with the 40 N, 100 ms push at 1.14 m, balance controller - runs the loop
measure -> compute -> step, and prints how M_stab was split between the feet (M_cmpl), the
model's pendulum and the flywheel.

Run:  python examples/stand_push.py [--duration S] [--out DIR] [--no-plots]
"""

import argparse
import sys
import time
from pathlib import Path

from wbc.app.log import TickLog
from wbc.app.plots import write_plots
from wbc.app.runner import finish_run, has_fallen, tick_row
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.control.controller import BalanceController
from wbc.control.robot_model import RobotModel
from wbc.sim import Simulator


def main() -> int:
    parser = argparse.ArgumentParser(description="stand-push, the control loop written out")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 4)")
    parser.add_argument("--out", type=Path, default=Path("runs/stand-push"))
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("stand-push"), overrides)

    spec = scenario.robot_spec()  # biped130: one MJCF file for MuJoCo and Pinocchio
    robot = RobotModel(spec)  # the controller's model
    sim = Simulator(spec, robot.joint_names, pushes=scenario.pushes())  # 1 ms physics and ticks
    controller = BalanceController(robot, scenario.balance_params(), solver=None,
                                   control_period_s=sim.control_period_s)
    sim.reset(robot.nominal_configuration())
    controller.reset(sim.measure())

    log, fell, com_height0 = TickLog(), False, sim.truth().com_world[2]
    for _ in range(round(scenario.duration_s / sim.control_period_s)):
        meas = sim.measure()  # encoders, IMU, six-axis force sensors: what a real robot gives
        t0 = time.perf_counter()
        command = controller.compute(meas)  # estimate, split M_stab, solve the whole-body QP
        row = tick_row(sim, meas, command, controller, time.perf_counter() - t0)
        log.append(row)  # with the ground truth, which the controller never sees
        if fell := has_fallen(row, com_height0):
            break
        sim.step(command.torque_nm)  # the QP's joint torques
    result = finish_run(scenario, log, fell, args.out,  # summary, criteria, log.npz, summary.json
                        controller=controller)  # the controller keeps the gait's records

    summary = result.summary
    print(f"{summary['duration_s']:.2f} s, {'fell' if fell else 'standing'}, peak inclination "
          f"{summary['max_inclination_deg']:.2f} deg")
    for name in ("m_stab", "m_cmpl", "m_pend", "m_wheel"):
        x, y = summary["split"][f"peak_{name}_nm"]
        print(f"peak |{name}|  x {x:5.1f} Nm  y {y:5.1f} Nm")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):  # the paper-style figures of the run
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
