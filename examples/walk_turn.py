# SPDX-License-Identifier: Apache-2.0
"""Walking forward at 0.8 km/h while turning at 15 deg/s for 12 s, then stopping (no paper
figure: the gait generator of Fig. 2(a)-(b), Sec. II). Prints the steps, the heading the robot
turned through (from the logged base orientation) and how closely the feet followed the plan.

Run:  python examples/walk_turn.py [--duration S] [--out DIR] [--turn DEG_S] [--no-plots]
"""

import argparse
import sys
import math
from pathlib import Path

import numpy as np

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines, walking_lines


def main() -> int:
    parser = argparse.ArgumentParser(description="walk-turn: walking on a circle")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 16)")
    parser.add_argument("--out", type=Path, default=Path("runs/walk-turn"))
    parser.add_argument("--turn", type=float, default=15.0, help="turn rate (deg/s)")
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [f"gait.turn_deg_s={args.turn}"]
    overrides += [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("walk-turn"), overrides)
    result = run_scenario(scenario, out_dir=args.out)  # writes log.npz and summary.json

    s = result.summary  # no walking table before the first step
    qx, qy, qz, qw = result.log["q"][:, 3:7].T  # base orientation (Pinocchio order: x y z w)
    yaw = np.unwrap(np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz)))
    print(f"{s['duration_s']:.2f} s, {'fell' if s['fell'] else 'upright'}, {len(s['steps'])} "
          f"steps, turned {math.degrees(yaw[-1] - yaw[0]):+.0f} deg")
    print(*walking_lines(s), sep="\n")  # landing and CoM tracking errors
    print(*criteria_lines(s), sep="\n")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):  # the paper-style figures of the run
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
