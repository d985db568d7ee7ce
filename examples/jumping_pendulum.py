# SPDX-License-Identifier: Apache-2.0
"""A reduced model, no robot: an inverted pendulum jumping vertically (0.4 s stance, 0.2 s
flight) from a 100 mm, 500 mm/s error, stabilized by the variable gains of Eq. 27 and by the
fixed gains of Eq. 28 (paper Fig. 16, Sec. VIII-B). The same ``run_scenario`` call runs it;
it prints the two methods side by side.

Run:  python examples/jumping_pendulum.py [--duration S] [--out DIR] [--no-plots]
"""

import argparse
import sys
from pathlib import Path

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import criteria_lines


def main() -> int:
    parser = argparse.ArgumentParser(description="jumping-pendulum: paper Fig. 16")
    parser.add_argument("--duration", type=float, help="simulated s, whole 0.6 s jumps (default 3)")
    parser.add_argument("--out", type=Path, default=Path("runs/jumping-pendulum"))
    parser.add_argument("--no-plots", action="store_true", help="do not write PNGs")
    args = parser.parse_args()
    overrides = [] if args.duration is None else [f"duration_s={args.duration}"]
    scenario = apply_overrides(load_scenario("jumping-pendulum"), overrides)
    result = run_scenario(scenario, out_dir=args.out)  # writes log.npz and summary.json

    s, f = result.summary, result.summary["jumping_pendulum"]
    print(f"{s['duration_s']:.2f} s of jumps      variable (Eq. 27)   fixed (Eq. 28)")
    for label, key, scale in (("final |x_pend|  mm", "final_abs_x_m", 1e3),
                              ("corr(-K_x, g + z'')", "k_x_force_corr", 1.0),
                              ("|K_v| flight/stance", "k_v_flight_over_stance", 1.0),
                              ("M_pend in flight min Nm", "m_pend_flight_min_nm", 1.0),
                              ("M_pend in flight max Nm", "m_pend_flight_max_nm", 1.0)):
        print(f"{label:<24}{f[key + '_variable'] * scale:>12.3f}{f[key + '_fixed'] * scale:>17.3f}")
    print(*criteria_lines(s), sep="\n")
    print(f"criteria {'met' if result.passed else 'not all met'}; wrote {args.out}")
    if not args.no_plots:
        for png in write_plots(args.out):  # the paper-style figures of the run
            print(f"plot  {png}")
    return 0 if result.passed else 1  # as `wbc run`: 1 when a criterion failed or it fell


if __name__ == "__main__":
    sys.exit(main())
