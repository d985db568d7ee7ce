# SPDX-License-Identifier: Apache-2.0
"""Standing still under the whole-body QP balance controller for 30 s (no paper figure: the
controller of Fig. 2 at rest). Prints the CoM drift, the peak inclination and the cost of a
controller tick.

Run:  python examples/stand.py [--duration S] [--out DIR] [--no-plots]
"""

import argparse
import sys
from pathlib import Path

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines


def main() -> int:
    parser = argparse.ArgumentParser(description="stand: 30 s under the balance controller")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 30)")
    parser.add_argument("--out", type=Path, default=Path("runs/stand"))
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("stand"), overrides)
    result = run_scenario(scenario, out_dir=args.out)  # writes log.npz and summary.json

    s = result.summary
    print(f"{s['duration_s']:.2f} s, {'fell' if s['fell'] else 'standing'}: CoM drift "
          f"{s['com_drift_m'] * 1e3:.2f} mm, peak inclination {s['max_inclination_deg']:.3f} deg, "
          f"{s['qp_failures']} QP failures")
    tick = s["tick_us"]  # the controller's compute(), per tick
    print(f"controller tick {tick['median']:.0f} us median, {tick['p99']:.0f} us p99")
    print(*criteria_lines(s), sep="\n")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):  # the paper-style figures of the run
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
