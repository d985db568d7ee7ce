# SPDX-License-Identifier: Apache-2.0
"""Climbing four 15 cm risers (25 cm treads) at 1 s steps, the stairs known to the gait
(gait.ground.GroundOverlay puts the flat-floor gait on the treads: the swing foot up clear of
each riser before it moves over it, the CoM up with the support foot). Prints the height
each landing reached and how close it came to the plan.

Run:  python examples/stairs_up.py [--duration S] [--out DIR] [--robot g1] [--no-plots]
"""

import argparse
import sys
from pathlib import Path

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines, walking_lines


def main() -> int:
    parser = argparse.ArgumentParser(description="stairs-up: four risers, known to the gait")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 14)")
    parser.add_argument("--out", type=Path, default=Path("runs/stairs-up"))
    parser.add_argument("--robot", default="biped130", help="biped130 or g1 (10 cm risers)")
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [f"robot={args.robot}"]
    overrides += [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("stairs-up"), overrides)
    result = run_scenario(scenario, out_dir=args.out)  # writes log.npz and summary.json

    s, sole = result.summary, result.log["sole_center_world"]
    time_s = result.log["time_s"]
    for step in s["steps"]:  # each touchdown: the foot's height on the stairs
        k = 0 if step["foot"] == "left" else 1
        tick = min(int(time_s.searchsorted(step["start_s"] + step["single_support_s"])) + 50,
                   time_s.size - 1)
        print(f"{step['foot']:>5} landed at x = {sole[tick, k, 0]:.3f} m, "
              f"z = {1000 * sole[tick, k, 2]:6.1f} mm, {1000 * step['landing_error_m']:.1f} mm "
              "from the plan")
    print(*walking_lines(s), sep="\n")
    print(*criteria_lines(s), sep="\n")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):  # terrain.png: the side view of the climb
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
