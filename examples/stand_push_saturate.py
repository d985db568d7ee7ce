# SPDX-License-Identifier: Apache-2.0
"""Standing, a 120 N push: the ground-reaction moment M_cmpl saturates at the support polygon
and the rest of M_stab goes to the model's pendulum and the flywheel, without a step (no paper
figure: the split of Sec. IV-VI). ``--ground-reaction-only`` turns model ZMP control off.

Run:  python examples/stand_push_saturate.py [--duration S] [--out DIR] [--ground-reaction-only]
"""

import argparse
import sys
from pathlib import Path

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines


def main() -> int:
    parser = argparse.ArgumentParser(description="stand-push-saturate: M_cmpl at its bound")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 5)")
    parser.add_argument("--out", type=Path, default=Path("runs/stand-push-saturate"))
    parser.add_argument("--ground-reaction-only", action="store_true", help="no model ZMP")
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = ["stabilizer.model_zmp=false"] if args.ground_reaction_only else []
    overrides += [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("stand-push-saturate"), overrides)
    result = run_scenario(scenario, out_dir=args.out)  # writes log.npz and summary.json

    s, split = result.summary, result.summary["split"]
    print(f"{s['duration_s']:.2f} s, {'fell' if s['fell'] else 'standing'}, peak inclination "
          f"{s['max_inclination_deg']:.2f} deg, {len(s['steps'])} steps")
    print(f"M_cmpl at {split['peak_cmpl_saturation'] * 100:.0f} % of the split's planned bound; the "
          f"ground reaction's centre of pressure {split['peak_cop_edge_fraction'] * 100:.0f} % "
          "of the way to the support polygon's edge")
    for name in ("m_stab", "m_cmpl", "m_pend", "m_wheel"):
        x, y = split[f"peak_{name}_nm"]
        print(f"peak |{name}|  x {x:5.1f} Nm  y {y:5.1f} Nm")
    print(*criteria_lines(s), sep="\n")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):  # the paper-style figures of the run
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
