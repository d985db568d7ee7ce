# SPDX-License-Identifier: Apache-2.0
"""A push while running (paper Sec. VIII-B): running forward at 6 km/h (0.36 s steps, 80 ms
flights), a 40 N push for 100 ms from behind at 1.14 m once at speed, then back to running in
place, landing and standing. Prints the flights, the landing changes the generator made and
how closely the feet and the CoM followed the plan.

Run:  python examples/push_running.py [--force N] [--duration S] [--out DIR] [--no-plots]
"""

import argparse
import sys
from pathlib import Path

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines, running_lines, walking_lines


def main() -> int:
    parser = argparse.ArgumentParser(description="push-running: 40 N at 6 km/h")
    parser.add_argument("--force", type=float, help="push force (N; default: the scenario's 40)")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 11)")
    parser.add_argument("--out", type=Path, default=Path("runs/push-running"))
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [] if args.duration is None else [f"duration_s={args.duration}"]
    if args.force is not None:
        overrides.append(f"push.force_n={args.force}")
    scenario = apply_overrides(load_scenario("push-running"), overrides)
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
