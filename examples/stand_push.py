# SPDX-License-Identifier: Apache-2.0
"""Standing, pushed, with the control loop written out (no paper figure: the moment split of
Fig. 2, Sec. IV-VI). Builds what ``wbc run stand-push`` wires for you - robot spec, Pinocchio
model, MuJoCo simulator with the 40 N, 100 ms push at 1.14 m, balance controller - runs the loop
measure -> compute -> step, and prints how M_stab was split between the feet (M_cmpl), the
model's pendulum and the flywheel.

Run:  python examples/stand_push.py [--duration S] [--out DIR] [--no-plots]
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
from wbc.scenario import apply_overrides, flat_keys, load_scenario
from wbc.sim import Simulator
from wbc.summary import summarize


def main() -> None:
    parser = argparse.ArgumentParser(description="stand-push, the control loop written out")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 4)")
    parser.add_argument("--out", type=Path, default=Path("runs/stand-push"))
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("stand-push"), overrides)

    spec = get_robot_spec(scenario.robot)  # biped130: one MJCF file for MuJoCo and Pinocchio
    robot = RobotModel(spec)  # the controller's model
    sim = Simulator(spec, robot.joint_names, pushes=scenario.pushes())  # 1 ms physics and ticks
    controller = BalanceController.from_params(robot, scenario.controller_params, solver=None,
                                               control_period_s=sim.control_period_s)
    sim.reset(robot.nominal_configuration())
    controller.reset(sim.measure())

    log, fell = TickLog(), False
    for _ in range(round(scenario.duration_s / sim.control_period_s)):
        meas = sim.measure()  # encoders, IMU, six-axis force sensors: what a real robot gives
        t0 = time.perf_counter()
        command = controller.compute(meas)  # estimate, split M_stab, solve the whole-body QP
        truth = sim.truth()  # ground truth: for the log only, the controller never sees it
        incl_deg = math.degrees(truth.upper_body_inclination_rad)
        log.append({"time_s": meas.time_s, "controller_s": time.perf_counter() - t0,
                    "com_world": truth.com_world, "inclination_deg": incl_deg,
                    "push_force_world": sim.push_force_world(),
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

    print(f"{summary['duration_s']:.2f} s, {'fell' if fell else 'standing'}, peak inclination "
          f"{summary['max_inclination_deg']:.2f} deg, {len(summary['steps'])} steps")
    for name in ("m_stab", "m_cmpl", "m_pend", "m_wheel"):
        x, y = summary["split"][f"peak_{name}_nm"]
        print(f"peak |{name}|  x {x:5.1f} Nm  y {y:5.1f} Nm")
    for name, c in summary["criteria"].items():
        print(f"{'ok  ' if c['passed'] else 'FAIL'} {name}: {c['value']:.4g} (limit {c['limit']})")
    print(f"criteria {'met' if summary['passed'] else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):  # the paper-style figures of the run
            print(f"plot  {png}")


if __name__ == "__main__":
    main()
