# SPDX-License-Identifier: Apache-2.0
"""Walking 10 m at 1.55 km/h over 0.3 m patches of random height (+-2 cm, seeded) that the
controller is not told of: each landing is planned at the support foot's height, met early
or late (the six-axis sensors), held where the sole settled, and the plan goes on from there.
Prints, for every landing, the ground's height under it against the plan's and where the
foot met it.

Run:  python examples/rough_ground.py [--duration S] [--out DIR] [--seed N] [--no-plots]
"""

import argparse
import sys
from pathlib import Path

import numpy as np

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines, walking_lines


def main() -> int:
    parser = argparse.ArgumentParser(description="rough-ground: unknown heights within +-2 cm")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 30)")
    parser.add_argument("--out", type=Path, default=Path("runs/rough-ground"))
    parser.add_argument("--seed", type=int, default=1, help="the patches' heights")
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [f"terrain.rough.seed={args.seed}"]
    overrides += [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("rough-ground"), overrides)
    result = run_scenario(scenario, out_dir=args.out)  # writes log.npz and summary.json

    log, s = result.log, result.summary
    sole, time_s = log["sole_center_world"], log["time_s"]
    surprises = []
    for step in s["steps"]:  # the ground met against the height the plan landed it at
        k = 0 if step["foot"] == "left" else 1
        lift = int(time_s.searchsorted(step["start_s"]))
        down = int(time_s.searchsorted(step["start_s"] + step["single_support_s"]))
        surprises.append(sole[min(down + 50, time_s.size - 1), k, 2] - sole[lift, 1 - k, 2])
    if surprises:
        surprises = 1000 * np.array(surprises)
        print(f"{len(surprises)} landings on ground {surprises.min():+.0f} to "
              f"{surprises.max():+.0f} mm from the support foot's height (where each was "
              f"planned); estimate of the base height off by at most "
              f"{1000 * np.abs(log['est_q'][:, 2] - log['q'][:, 2]).max():.1f} mm")
    print(*walking_lines(s), sep="\n")
    print(*criteria_lines(s), sep="\n")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
