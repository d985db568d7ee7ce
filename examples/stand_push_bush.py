# SPDX-License-Identifier: Apache-2.0
"""The stand-push push on compliant soles: rubber bushes under the six-axis force sensors, a
0.2 ms physics step (no paper figure: ground reaction force control of Sec. V with its bush
compensation). ``--no-compensation`` turns the compensation off to compare.

Run:  python examples/stand_push_bush.py [--duration S] [--out DIR] [--no-compensation]
"""

import argparse
import sys
from pathlib import Path

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines


def main() -> int:
    parser = argparse.ArgumentParser(description="stand-push-bush: a push on compliant soles")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 4)")
    parser.add_argument("--out", type=Path, default=Path("runs/stand-push-bush"))
    parser.add_argument("--no-compensation", action="store_true", help="no bush compensation")
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = ["contact.bush_compensation=false"] if args.no_compensation else []
    overrides += [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("stand-push-bush"), overrides)
    result = run_scenario(scenario, out_dir=args.out)  # writes log.npz and summary.json

    s = result.summary
    print(f"{s['duration_s']:.2f} s, {'fell' if s['fell'] else 'standing'}, peak inclination "
          f"{s['max_inclination_deg']:.2f} deg, final {s['final_inclination_deg']:.2f} deg")
    print("ground-reaction moment tracking error (measured - desired), rms x, y: "
          + ", ".join(f"{v:.3f}" for v in s["split"]["cmpl_tracking_rms_nm"]) + " Nm")
    print(*criteria_lines(s), sep="\n")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):  # the paper-style figures of the run
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
