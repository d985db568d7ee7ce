# SPDX-License-Identifier: Apache-2.0
"""Standing, a 230 N push from behind at 1.14 m, beyond what the feet and the flywheel hold:
the robot steps out (the step search moves the first landing 0.3 m forward), steps until its
feet stand side by side again, and stands (``wbc run stand-step-out``; README, stepping out of
a stand). ``--no-step-out`` turns stepping off: the same push knocks the robot over.

Run:  python examples/stand_step_out.py [--duration S] [--out DIR] [--no-step-out] [--no-plots]
"""

import argparse
import sys
from pathlib import Path

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines


def main() -> int:
    parser = argparse.ArgumentParser(description="stand-step-out: a standing robot steps")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 4)")
    parser.add_argument("--out", type=Path, default=Path("runs/stand-step-out"))
    parser.add_argument("--no-step-out", action="store_true", help="never step")
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = ["supervisors.step_out=false"] if args.no_step_out else []
    overrides += [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("stand-step-out"), overrides)
    result = run_scenario(scenario, out_dir=args.out)  # writes log.npz and summary.json

    s = result.summary
    print(f"{s['duration_s']:.2f} s, {'fell' if s['fell'] else 'standing'}, peak inclination "
          f"{s['max_inclination_deg']:.2f} deg, {len(s['steps'])} steps")
    for out in s.get("step_outs", []):
        print(f"stepped out at {out['time_s']:.3f} s with the {out['foot']} foot, the divergent "
              f"component {1000 * out['dcm_beyond_m']:+.0f} mm beyond the feet's polygon's edge")
    for step in s["steps"]:
        print(f"step of the {step['foot']} foot at {step['start_s']:.3f} s: "
              f"{1000 * step['length_m']:+.0f} mm long, feet {1000 * step['width_m']:.0f} mm "
              f"apart, landed {1000 * step['landing_error_m']:.1f} mm off its plan")
    print(*criteria_lines(s), sep="\n")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):  # the paper-style figures of the run
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
