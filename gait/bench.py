# SPDX-License-Identifier: Apache-2.0
"""Timing of the pattern generator alone (numpy + CasADi): replans and per-tick evaluation.

Run through ``wbc bench-gait``; it prints medians and p99 measured in one run (timings on
shared cores are noisy, so nothing asserts on them).
"""

from __future__ import annotations

import time

import numpy as np

from gait.generator import PatternParams, WalkingPatternGenerator
from gait.step_plan import MoveCommand

__all__ = ["benchmark_generator"]


def benchmark_generator(walk_s: float = 20.0, dt_s: float = 0.001, memoize_cyclic: bool = True
                        ) -> dict[str, np.ndarray]:
    """Walk forward at 1.55 km/h for ``walk_s``, changing the command in the middle of every
    fourth step, then stop; return the samples (s) of each kind of replan (``replan_step``
    at a step change, ``replan_command`` on a command change) and of the per-tick work
    (``reference()`` then ``step()``) on the ticks without a replan."""
    params = PatternParams(total_mass_kg=49.9, foot_mass_kg=1.6, com_height_m=0.743)
    feet = np.array([[0.0, 0.08, 0.0], [0.0, -0.08, 0.0]])
    commands = (MoveCommand(forward_speed_m_s=0.3, turn_rate_rad_s=0.2),
                MoveCommand(forward_speed_m_s=1.55 / 3.6))
    gen = WalkingPatternGenerator(params, dt_s, feet, np.zeros(2), memoize_cyclic=memoize_cyclic)
    gen.start(commands[1])
    tick_s = []
    n_walk = int(walk_s / dt_s)
    for tick in range(n_walk + int(4.0 / dt_s)):
        if tick == n_walk:
            gen.stop()
        phase = gen.phase
        if (tick < n_walk and phase.kind == "walk" and phase.index % 4 == 3
                and tick - phase.start_tick == phase.n_ticks // 2):
            gen.set_command(commands[(phase.index // 4) % 2])
        replans = len(gen.replan_log)
        start = time.perf_counter()
        gen.reference()
        gen.step()
        elapsed = time.perf_counter() - start
        if len(gen.replan_log) == replans:
            tick_s.append(elapsed)
    by_reason: dict[str, list[float]] = {}
    for reason, seconds in gen.replan_log:
        by_reason.setdefault(reason, []).append(seconds)
    out = {f"replan_{k}": np.array(v) for k, v in by_reason.items()}
    out["tick"] = np.array(tick_s)
    return out
