# SPDX-License-Identifier: Apache-2.0
"""Walking at 1.8 km/h off a 3 cm drop the controller is not told of, pushed 100 N from
behind as the first foot lands below it. The foot the plan puts down on the floor it knows
feels nothing and goes on down (a late touchdown, the six-axis sensors), is held where it
landed, and the plan goes on 3 cm lower. Prints that touchdown and the push's recovery.

Run:  python examples/step_down.py [--duration S] [--out DIR] [--force N] [--no-plots]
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
    parser = argparse.ArgumentParser(description="step-down: an unseen 3 cm drop, then a push")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 12)")
    parser.add_argument("--out", type=Path, default=Path("runs/step-down"))
    parser.add_argument("--force", type=float, default=100.0, help="the push (N)")
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [f"push.force_n={args.force}"]
    overrides += [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("step-down"), overrides)
    result = run_scenario(scenario, out_dir=args.out)  # writes log.npz and summary.json

    log, s = result.log, result.summary
    below = np.flatnonzero(log["sole_center_world"][:, :, 2].min(axis=1) < -0.02)
    if below.size:  # the first foot down the drop: when the plan and the foot touched down
        k = int(np.argmin(log["sole_center_world"][below[0], :, 2]))
        planned = np.flatnonzero(log["contact_plan"][:below[0], k] == 0)
        planned_s = log["time_s"][planned[-1] + 1] if planned.size else float("nan")
        loaded = below[0] + int(np.argmax(log["contact_force_world"][below[0]:, k, 2] > 50.0))
        print(f"{('left', 'right')[k]} foot: planned down at {planned_s:.3f} s, felt the "
              f"floor 3 cm lower at {log['time_s'][loaded]:.3f} s")
    print(f"max inclination {s['max_inclination_deg']:.2f} deg, base height estimate off by at "
          f"most {1000 * np.abs(log['est_q'][:, 2] - log['q'][:, 2]).max():.1f} mm")
    print(*walking_lines(s), sep="\n")
    print(*criteria_lines(s), sep="\n")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
