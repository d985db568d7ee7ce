# SPDX-License-Identifier: Apache-2.0
"""Timing of the pattern generator alone (numpy + CasADi): replans and per-tick evaluation.

Run through ``wbc bench-gait``; it prints medians and p99 measured in one run (timings on
shared cores are noisy, so nothing asserts on them).
"""

from __future__ import annotations

import math
import time

import numpy as np

from gait.generator import PatternParams, WalkingPatternGenerator
from gait.lipm import natural_frequency
from gait.running_cycle import RunningCycle
from gait.running_generator import RunCommand, RunningParams, RunningPatternGenerator
from gait.step_plan import MoveCommand
from gait.step_search import (StepSearch, TwoStepSearch, double_support_ramp,
                              step_offset_closed_form)

__all__ = ["benchmark_generator", "benchmark_push_replans", "benchmark_running_cycle",
           "benchmark_running_generator", "benchmark_step_search"]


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
    return _samples(gen.replan_log, tick_s)


def _samples(replan_log: list[tuple[str, float]], tick_s: list[float]) -> dict[str, np.ndarray]:
    """A generator's replan times grouped by reason (``replan_<reason>``) and the per-tick
    times (``tick``), in s."""
    by_reason: dict[str, list[float]] = {}
    for reason, seconds in replan_log:
        by_reason.setdefault(reason, []).append(seconds)
    out = {f"replan_{k}": np.array(v) for k, v in by_reason.items()}
    out["tick"] = np.array(tick_s)
    return out


def benchmark_step_search(n_states: int = 200, seed: int = 0, t_db_s: float = 0.1,
                          dt_s: float = 0.001) -> dict[str, np.ndarray]:
    """Solve times (s) of the step position and duration search on ``n_states`` random
    reachable states (each built from a landing change and a single-support time inside the
    limits, pendulum height 0.74 m): ``nlp`` the CasADi program with the duration free;
    ``closed_form`` Eq. 34 (the LIPM's step change for the same initial divergent component,
    no pendulum moment, 0.3 s to the double support), for the cost of the closed form;
    ``two_step`` the two-step search from the same state, its divergent component pushed
    0.1-0.25 m further (past what one step catches, as when it runs), the next step nominally
    in place beside the first."""
    w0 = natural_frequency(0.74)
    rng = np.random.default_rng(seed)
    search = StepSearch(w0, t_db_s, dt_s)
    t_min, t_max = 0.2, 0.6
    dl_min, dl_max = np.array([-0.25, -0.1]), np.array([0.25, 0.1])
    ramp = double_support_ramp(w0, t_db_s, dt_s)
    grow = math.exp(w0 * t_db_s)
    two_step = TwoStepSearch(w0, t_db_s, dt_s)
    nlp, closed, two = [], [], []
    for _ in range(n_states):
        l_nom, p_ss = np.array([0.0, -0.16]), rng.normal(size=2) * 0.01
        a, b_off, q_off = p_ss + np.array([0.04, 0.0]), np.array([-0.04, 0.0]), rng.normal(size=2) * 0.03
        landing = l_nom + rng.uniform(dl_min * 0.8, dl_max * 0.8)
        q_land = (landing + q_off + a * (grow - 1) + (landing + b_off - a) * ramp) / grow
        q0 = p_ss + (q_land - p_ss) * math.exp(-w0 * rng.uniform(t_min, t_max))
        start = time.perf_counter()
        search.solve(q0, p_ss, a, l_nom, b_off, q_off, 0.4, t_min, t_max, dl_min, dl_max)
        nlp.append(time.perf_counter() - start)
        start = time.perf_counter()
        step_offset_closed_form(q0, np.zeros(2), 50.0, w0, dt_s, 300, round(t_db_s / dt_s))
        closed.append(time.perf_counter() - start)
        pushed = q0 + rng.uniform(0.1, 0.25) * _unit(rng.uniform(0.0, 2.0 * math.pi))
        start = time.perf_counter()
        two_step.solve(pushed, p_ss, a, l_nom, b_off, -l_nom, b_off, -q_off, 0.4, (t_min, t_max),
                       0.4, (t_min, t_max), (dl_min, dl_max), (dl_min, dl_max),
                       np.array([0.07, 0.035]))
        two.append(time.perf_counter() - start)
    return {"nlp": np.array(nlp), "closed_form": np.array(closed), "two_step": np.array(two)}


def _unit(angle_rad: float) -> np.ndarray:
    return np.array([math.cos(angle_rad), math.sin(angle_rad)])


def benchmark_push_replans(n_pushes: int = 24, seed: int = 0, dt_s: float = 0.001,
                           two_step_search: bool = True) -> dict[str, np.ndarray]:
    """Walking in place, pushes handed to the generator at once (``absorb_push``, as the
    integrated controller does): 0.3-0.9 m/s from a random direction at a random point of
    the step, each on a generator of its own (1-1.5 s into the walk, then 1.5 s on), so
    that a push the model does not catch (its divergent component runs away, no controller
    resetting it) does not carry into the next. Returns, over the pushes caught (the
    divergent component within 0.3 m of the feet's midpoint at the end), the samples (s) of
    the replans on the push's tick (``replan_push``), of the periodic ones while the virtual
    moment acts (``replan_virtual``) and at the steps (``replan_step``); ``two_step`` (1 or
    0) whether each caught push's tick ran the two-step search; ``caught`` (1 or 0) per push.
    ``two_step_search`` on by default, as its cost is what this measures (the generator's
    default is off)."""
    params = PatternParams(total_mass_kg=49.9, foot_mass_kg=1.6, com_height_m=0.743,
                           two_step_search=two_step_search)
    feet = np.array([[0.0, 0.08, 0.0], [0.0, -0.08, 0.0]])
    rng = np.random.default_rng(seed)
    log: list[tuple[str, float]] = []
    used_two, caught = [], []
    for _ in range(n_pushes):
        gen = WalkingPatternGenerator(params, dt_s, feet, np.zeros(2))
        gen.start(MoveCommand(step_s=0.5, double_support_s=0.1))
        push_tick = round(1.0 / dt_s) + int(rng.integers(0, 500))
        direction = _unit(rng.uniform(0.0, 2.0 * math.pi))
        speed = rng.uniform(0.3, 0.9)
        for tick in range(push_tick):
            gen.reference()
            gen.step()
        gen.replan_log.clear()  # the walk's start is not what this measures
        changes = len(gen.step_changes)
        gen.absorb_push(np.zeros(2), speed * direction)
        two = float(any(c["steps_ahead"] == 2 for c in gen.step_changes[changes:]))
        moment = 5.0 * direction  # the model ZMP control's virtual moment (Nm, Eq. 3), 100 ms
        for tick in range(round(1.5 / dt_s)):
            ref = gen.reference()
            gen.step(moment if tick < round(0.1 / dt_s) else None)
        ok = float(np.linalg.norm(ref.dcm_m - ref.feet_pos_m[:, :2].mean(axis=0)) < 0.3)
        caught.append(ok)
        if ok:
            log += gen.replan_log
            used_two.append(two)
    out = _samples(log, [])
    del out["tick"]
    out["two_step"], out["caught"] = np.array(used_two), np.array(caught)
    return out


def benchmark_running_cycle(n_speeds: int = 40, seed: int = 0) -> dict[str, np.ndarray]:
    """Times (s) of the running gait's replan: ``cycle`` builds the cyclic gait for a speed
    (3-10 km/h, 0.26 s support, 0.1 s flight: the transition matrices, Eq. 17-18 and the
    ZMP's response) as a speed change would; ``boundary`` the two-step boundary condition
    from a perturbed state on it (:meth:`gait.running_cycle.RunningCycle.boundary_shift`)."""
    rng = np.random.default_rng(seed)
    cycle_s, boundary_s = [], []
    for speed_kmh in rng.uniform(3.0, 10.0, n_speeds):
        start = time.perf_counter()
        cycle = RunningCycle(speed_m_s=speed_kmh / 3.6, support_s=0.26, flight_s=0.1,
                             width_m=0.16, touchdown_height_m=0.70, mass_kg=49.9)
        cycle.boundary_shift(cycle.cyclic_start)
        cycle_s.append(time.perf_counter() - start)
        for _ in range(5):
            state = cycle.cyclic_start + rng.normal(size=(2, 2)) * 0.01
            start = time.perf_counter()
            cycle.boundary_shift(state)
            boundary_s.append(time.perf_counter() - start)
    return {"cycle": np.array(cycle_s), "boundary": np.array(boundary_s)}


def benchmark_running_generator(run_s: float = 12.0, dt_s: float = 0.001
                                ) -> dict[str, np.ndarray]:
    """Run forward with the running generator (0.36 s steps, 80 ms flights), accelerating
    to 6 km/h, with a virtual moment of 30 Nm for 100 ms every 2 s (a push, which replans
    every 20 ms), then stop and land; return the samples (s) of its replans at a step
    (``replan_step``: the next segment planned, its cyclic gait for a new speed included,
    and its boundary condition), under the virtual moment (``replan_virtual``) and of the
    per-tick work (``reference()`` then ``step()``) on the ticks without a replan."""
    params = RunningParams(total_mass_kg=49.9, com_height_m=0.743, max_length_m=1.0,
                           max_speed_change_m_s=0.15)
    feet = np.array([[0.0, 0.08, 0.0], [0.0, -0.08, 0.0]])
    gen = RunningPatternGenerator(params, dt_s, feet, np.zeros(2))
    gen.start(RunCommand(6.0 / 3.6, 0.36, 0.08))
    tick_s = []
    n_run, push = int(run_s / dt_s), np.array([30.0, 0.0])
    for tick in range(n_run + int(6.0 / dt_s)):
        if tick == n_run:
            gen.stop()
        moment = push if tick % 2000 < 100 else None
        replans = len(gen.replan_log)
        start = time.perf_counter()
        gen.reference()
        gen.step(moment)
        elapsed = time.perf_counter() - start
        if len(gen.replan_log) == replans:
            tick_s.append(elapsed)
    return _samples(gen.replan_log, tick_s)
