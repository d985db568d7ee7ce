# SPDX-License-Identifier: Apache-2.0
"""A stiff joint PD holding the nominal pose, no balance control: the harness check (no paper
figure). ``--push 400`` shows what a push does to a robot without balance control.

Run:  python examples/pd_stand.py [--duration S] [--out DIR] [--push N] [--no-plots]
"""

import argparse
import sys
from pathlib import Path

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines


def main() -> int:
    parser = argparse.ArgumentParser(description="pd-stand: joint PD, no balance control")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 5)")
    parser.add_argument("--out", type=Path, default=Path("runs/pd-stand"))
    parser.add_argument("--push", type=float, default=0.0, help="push at 1 s for 0.1 s (N)")
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [f"push.force_n={args.push}"]  # dotted keys, as `wbc run --set` takes them
    overrides += [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("pd-stand"), overrides)
    result = run_scenario(scenario, out_dir=args.out)  # writes log.npz and summary.json

    s = result.summary
    print(f"{s['duration_s']:.2f} s, {'fell' if s['fell'] else 'standing'}, peak inclination "
          f"{s['max_inclination_deg']:.3f} deg, CoM drift {s['com_drift_m'] * 1e3:.2f} mm")
    print(*criteria_lines(s), sep="\n")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):  # the paper-style figures of the run
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
