# SPDX-License-Identifier: Apache-2.0
"""Walking at 1.0 km/h up a 10 deg ramp, across a platform and down a 10 deg ramp, the slopes
known to the gait: each foothold is where the whole sole rests (gait.terrain.Terrain.
foothold) and the sole is swung and held turned to it. Prints the soles' pitch in the
middle of each ramp (from the logged configuration) and the landings.

Run:  python examples/slope.py [--duration S] [--out DIR] [--no-plots]
"""

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines, walking_lines
from wbc.control.robot_model import RobotModel


def main() -> int:
    parser = argparse.ArgumentParser(description="slope: 10 deg up and down")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 24)")
    parser.add_argument("--out", type=Path, default=Path("runs/slope"))
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("slope"), overrides)
    result = run_scenario(scenario, out_dir=args.out)  # writes log.npz and summary.json

    robot, log = RobotModel(scenario.robot_spec()), result.log
    data = robot.model.createData()
    for ramp in scenario.terrain().ramps:  # the soles as the robot stands mid-ramp
        middle = ramp.start_x_m + 0.5 * ramp.length_m
        i = int(np.argmin(np.abs(log["com_world"][:, 0] - middle)))
        pin.framesForwardKinematics(robot.model, data, log["q"][i])
        pitch = [math.degrees(math.atan2(data.oMf[f.sole_center].rotation[2, 0],
                                         data.oMf[f.sole_center].rotation[0, 0]))
                 for f in robot.feet]
        print(f"ramp {ramp.angle_deg:+.0f} deg at x = {middle:.2f} m (t = {log['time_s'][i]:.1f}"
              f" s): soles pitched {pitch[0]:+.1f} / {pitch[1]:+.1f} deg")
    print(*walking_lines(result.summary), sep="\n")
    print(*criteria_lines(result.summary), sep="\n")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
