# SPDX-License-Identifier: Apache-2.0
"""Walking in place (500 ms steps), a 100 N, 100 ms push at 1.14 m at the start of a double
support (paper Fig. 10). Prints the order in which the integrated balance control responded
(flywheel, pendulum, step change), the steps whose landing point and duration changed, and the
recovery. At 100 N the ZMP within the sole suffices; ``--force 200`` makes the step change.

Run:  python examples/push_in_place.py [--duration S] [--out DIR] [--force N] [--no-plots]
"""

import argparse
import sys
from pathlib import Path

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines


def main() -> int:
    parser = argparse.ArgumentParser(description="push-in-place: paper Fig. 10")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 8)")
    parser.add_argument("--out", type=Path, default=Path("runs/push-in-place"))
    parser.add_argument("--force", type=float, default=100.0, help="push force (N)")
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [f"push.force_n={args.force}"]
    overrides += [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("push-in-place"), overrides)
    result = run_scenario(scenario, out_dir=args.out)  # writes log.npz and summary.json

    s, walking, push = result.summary, result.summary.get("walking", {}), scenario.tree["push"]
    print(f"{s['duration_s']:.2f} s, {'fell' if s['fell'] else 'upright'}, {len(s['steps'])} "
          f"steps, peak inclination {s['max_inclination_deg']:.1f} deg; push {push['force_n']:g} N "
          f"at {push['start_s']:g} s" + (" (after this run's end)" if push["start_s"]
                                         >= scenario.duration_s else ""))
    if walking.get("response_order_s"):
        print("responded: " + ", then ".join(f"{name} {t * 1e3:.0f} ms" for name, t in
                                             walking["response_order_s"]) + " after the push")
    for c in walking.get("step_changes", []):
        dx, dy = c["landing_change_m"]
        print(f"step {c['step_index']} ({c['foot']}) changed at {c['time_s']:.3f} s: landing "
              f"{dx * 1e3:+.0f}, {dy * 1e3:+.0f} mm, single support "
              f"{c['single_support_s'] * 1e3:.0f} ms")
    print(*criteria_lines(s), sep="\n")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):  # the paper-style figures of the run
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
