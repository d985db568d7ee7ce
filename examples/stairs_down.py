# SPDX-License-Identifier: Apache-2.0
"""Walking down four 15 cm risers (25 cm treads) at 1 s steps, the stairs known to the gait:
each swing foot reaches a tread 30 cm below where it lifted off, so the CoM is lowered in
the single support before it lands (gait.ground.STEP_DOWN_LOWERING). Prints the CoM's
height above the support foot through the descent and the landings.

Run:  python examples/stairs_down.py [--duration S] [--out DIR] [--no-plots]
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
    parser = argparse.ArgumentParser(description="stairs-down: four risers, known to the gait")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 14)")
    parser.add_argument("--out", type=Path, default=Path("runs/stairs-down"))
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("stairs-down"), overrides)
    result = run_scenario(scenario, out_dir=args.out)  # writes log.npz and summary.json

    log, s = result.log, result.summary
    lowest_sole = log["sole_center_world"][:, :, 2].min(axis=1)
    above = log["com_world"][:, 2] - lowest_sole  # the CoM over the lower of the two soles
    print(f"CoM above the lower sole: {1000 * above.min():.0f} to {1000 * above.max():.0f} mm; "
          f"soles reached z = {1000 * lowest_sole.min():.0f} mm")
    heights = np.round(1000 * log["sole_center_world"][-1, :, 2])
    print(f"feet at the end: z = {heights[0]:.0f} / {heights[1]:.0f} mm")
    print(*walking_lines(s), sep="\n")
    print(*criteria_lines(s), sep="\n")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
