# SPDX-License-Identifier: Apache-2.0
"""Running forward (paper Sec. VIII-B, Fig. 15): from standing, walking up to 2.5 km/h, then
running on from a walking step and accelerating by 0.15 m/s a step to the scenario's speed
(default 10 km/h, the paper's), 10 s at that speed, slowing to 2.5 km/h, walking on from a
running step and slowing to a stand, driven by the speed command alone. Prints the speed the CoM
reached, the flights measured in the simulator, the peak vertical force and the upper body's
inclination, and how closely the feet and the CoM followed the plan.

Run:  python examples/run_forward.py [--speed KMH] [--duration S] [--out DIR] [--no-plots]
"""

import argparse
import sys
from pathlib import Path

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines, running_lines, walking_lines


def main() -> int:
    parser = argparse.ArgumentParser(description="run-forward: running at a speed")
    parser.add_argument("--speed", type=float, help="km/h (default: the scenario's 10)")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 26)")
    parser.add_argument("--out", type=Path, default=Path("runs/run-forward"))
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [] if args.duration is None else [f"duration_s={args.duration}"]
    if args.speed is not None:
        overrides.append(f"gait.speed_kmh={args.speed}")
    scenario = apply_overrides(load_scenario("run-forward"), overrides)
    result = run_scenario(scenario, out_dir=args.out)  # writes log.npz and summary.json

    s = result.summary
    print(f"{s['duration_s']:.2f} s, {'fell' if s['fell'] else 'upright'}, {len(s['steps'])} steps")
    print(*running_lines(s), sep="\n")  # flights, speed, force, inclination
    print(*walking_lines(s), sep="\n")  # landing and CoM tracking errors
    print(*criteria_lines(s), sep="\n")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):  # the paper-style figures of the run
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
