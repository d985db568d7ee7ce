# SPDX-License-Identifier: Apache-2.0
"""Walking in place with slow 810 ms steps, the ground-reaction moment limited to 20 mm of
equivalent ZMP, a 40 N, 100 ms push at 1.14 m (paper Fig. 14): what the feet cannot take goes
to the model's pendulum and the flywheel, both take part. Prints the moment split, the
response order and any step change; ``--force 80`` changes a step.

Run:  python examples/push_slow_steps.py [--duration S] [--out DIR] [--force N] [--no-plots]
"""

import argparse
import sys
from pathlib import Path

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines


def main() -> int:
    parser = argparse.ArgumentParser(description="push-slow-steps: paper Fig. 14")
    parser.add_argument("--duration", type=float, help="simulated s (default: the scenario's 10)")
    parser.add_argument("--out", type=Path, default=Path("runs/push-slow-steps"))
    parser.add_argument("--force", type=float, default=40.0, help="push force (N)")
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [f"push.force_n={args.force}"]
    overrides += [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("push-slow-steps"), overrides)
    result = run_scenario(scenario, out_dir=args.out)  # writes log.npz and summary.json

    s, walking, push = result.summary, result.summary.get("walking", {}), scenario.tree["push"]
    print(f"{s['duration_s']:.2f} s, {'fell' if s['fell'] else 'upright'}, {len(s['steps'])} "
          f"steps, peak inclination {s['max_inclination_deg']:.1f} deg; push {push['force_n']:g} N "
          f"at {push['start_s']:g} s" + (" (after this run's end)" if push["start_s"]
                                         >= scenario.duration_s else ""))
    for name in ("m_stab", "m_cmpl", "m_pend", "m_wheel"):  # M_cmpl held at its limit
        x, y = s["split"][f"peak_{name}_nm"]
        print(f"peak |{name}|  x {x:5.1f} Nm  y {y:5.1f} Nm")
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
