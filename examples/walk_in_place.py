# SPDX-License-Identifier: Apache-2.0
"""Walking in place for 30 s, 500 ms steps (100 ms double and 400 ms single support) (no paper
figure: the gait generator of Fig. 2(a)-(b), Sec. II, tracked by the whole-body QP). Prints
the steps taken and how closely the feet and the CoM followed the plan.

Run:  python examples/walk_in_place.py [--duration S] [--out DIR] [--no-plots]
"""

import argparse
import sys
from pathlib import Path

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines, walking_lines


def main() -> int:
    parser = argparse.ArgumentParser(description="walk-in-place: 500 ms steps")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 30)")
    parser.add_argument("--out", type=Path, default=Path("runs/walk-in-place"))
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("walk-in-place"), overrides)
    result = run_scenario(scenario, out_dir=args.out)  # writes log.npz and summary.json

    s = result.summary  # no walking table before the first step
    print(f"{s['duration_s']:.2f} s, {'fell' if s['fell'] else 'upright'}, {len(s['steps'])} steps")
    print(*walking_lines(s), sep="\n")  # landing and CoM tracking errors
    print(*criteria_lines(s), sep="\n")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):  # the paper-style figures of the run
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
