# SPDX-License-Identifier: Apache-2.0
"""Walking forward at 1.55 km/h, a 50 N, 110 ms push from the front at 1.14 m at the start of a
double support (paper Fig. 12). Prints the response order, any step changes and how far the
robot's divergent component is from the cyclic gait's at the step ends after the push. 50 N
needs no step change on this robot; ``--force 150`` changes the step position and duration.

Run:  python examples/push_walking.py [--duration S] [--out DIR] [--force N] [--no-plots]
"""

import argparse
import sys
from pathlib import Path

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines


def main() -> int:
    parser = argparse.ArgumentParser(description="push-walking: paper Fig. 12")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 8)")
    parser.add_argument("--out", type=Path, default=Path("runs/push-walking"))
    parser.add_argument("--force", type=float, default=50.0, help="push force (N)")
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [f"push.force_n={args.force}"]
    overrides += [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("push-walking"), overrides)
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
    after = [e["dcm_error_m"] * 1e3 for e in walking.get("dcm_errors", [])
             if e["time_s"] > push["start_s"]]
    if after:
        print("distance from the cyclic gait at the step ends after the push (mm): "
              + " ".join(f"{e:.1f}" for e in after))
    print(*criteria_lines(s), sep="\n")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):  # the paper-style figures of the run
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
