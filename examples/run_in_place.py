# SPDX-License-Identifier: Apache-2.0
"""Running in place for 10 s, 360 ms steps (300 ms single support and 60 ms flight), from
standing and back (paper Sec. VII-VIII-B: the running generator with flight phases, tracked
by the whole-body QP). Prints the flights measured in the simulator, the peak vertical force,
the upper body's inclination and how closely the feet and the CoM followed the plan.

Run:  python examples/run_in_place.py [--duration S] [--out DIR] [--no-plots]
"""

import argparse
import sys
from pathlib import Path

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines, running_lines, walking_lines


def main() -> int:
    parser = argparse.ArgumentParser(description="run-in-place: 60 ms flights")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 12.5)")
    parser.add_argument("--out", type=Path, default=Path("runs/run-in-place"))
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("run-in-place"), overrides)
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
