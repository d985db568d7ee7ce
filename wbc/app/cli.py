# SPDX-License-Identifier: Apache-2.0
"""The ``wbc`` command line: inspect the model, list, run, watch and plot scenarios."""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import json
import math
import os
import shutil
import sys
import threading
import warnings
from pathlib import Path
from typing import Any

from models import ModelError
from wbc.app.summary import criteria_lines, running_lines, walking_lines
from wbc.errors import ConfigError, WbcError

__all__ = ["main"]


def model_facts(robot_name: str = "biped130") -> dict[str, Any]:
    """Mass, height, CoM height, sole size and DoF of a robot in its nominal pose."""
    from models import get_robot_spec
    from wbc.control.robot_model import RobotModel
    from wbc.sim import Simulator

    spec = get_robot_spec(robot_name)
    robot = RobotModel(spec)
    sim = Simulator(spec, robot.joint_names)
    q0 = robot.nominal_configuration()
    sim.reset(q0)
    top = sim.highest_point_m()
    limits = spec.joint_limits()
    return {
        "robot": spec.name,
        "model_file": str(spec.mjcf_path),
        "mass_kg": round(robot.mass_kg, 4),
        "height_m": round(float(top), 4),
        "com_height_m": round(float(robot.com_world(q0)[2]), 4),
        "sole_size_m": [round(x, 4) for x in robot.sole_size_m()],
        "dof": robot.nv,
        "actuated_joints": list(robot.joint_names),
        "torque_limits_nm": dict(zip(spec.actuated_joints, limits.torque_max_nm)),
    }


def _cmd_check_model(args: argparse.Namespace) -> int:
    facts = model_facts(args.robot)
    if args.json:
        _print_json(facts)
        return 0
    print(f"robot           {facts['robot']}  ({facts['model_file']})")
    print(f"mass            {facts['mass_kg']:.2f} kg")
    print(f"height          {facts['height_m']:.3f} m (nominal pose)")
    print(f"CoM height      {facts['com_height_m']:.3f} m")
    length, width = facts["sole_size_m"]
    print(f"sole size       {length:.3f} x {width:.3f} m")
    print(f"DoF             {facts['dof']} (6 floating base + {len(facts['actuated_joints'])} actuated)")
    print("actuated joints (torque limit):")
    width = max(len(name) for name in facts["torque_limits_nm"])
    for name, tau in facts["torque_limits_nm"].items():
        print(f"  {name:{width}s} {tau:6.0f} Nm")
    return 0


def _cmd_bench_peers(args: argparse.Namespace) -> int:
    from wbc.app.peers import bench_peers, format_peers
    from wbc.app.scenario import apply_overrides, load_scenario

    if args.ticks < 1:
        raise ConfigError(f"--ticks must be >= 1, got {args.ticks}")
    scenario = apply_overrides(load_scenario(args.scenario), args.set or [])
    result = bench_peers(scenario, args.ticks)
    if args.json:
        _print_json(result)
    else:
        print(format_peers(result))
    return 0


def _cmd_scenarios(args: argparse.Namespace) -> int:
    from wbc.app.scenario import available_scenarios, flat_keys, load_scenario, settable_keys

    if args.name is None:
        scenarios = available_scenarios()
        width = max(len(n) for n in scenarios)
        for name, description in scenarios.items():
            print(f"{name:{width}s}  {description}")
        return 0
    scenario = load_scenario(args.name)
    keys = settable_keys(scenario)
    own = set(flat_keys(scenario.tree))
    print(f"{scenario.name}: {scenario.description}")
    print(f"the {len(keys)} keys `wbc run {args.name} --set KEY=VALUE` takes, with their values "
          "(* set by the scenario, the others at their defaults; - none):")
    width = max(len(k) for k in keys)
    for key in sorted(keys):
        value = keys[key]
        print(f"{'*' if key in own else ' '} {key:{width}s}  {'-' if value is None else value}")
    return 0


def _cmd_criteria(args: argparse.Namespace) -> int:
    from wbc.app.criteria import CRITERIA, CRITERION_SETTINGS, JUMPING_PENDULUM_CRITERIA

    print("success criteria of a scenario's [criteria] table: a min_ name passes at or above "
          "its limit, the others at or below it")
    width = max(len(k) for k in (*CRITERIA, *CRITERION_SETTINGS, *JUMPING_PENDULUM_CRITERIA))
    for name, criterion in CRITERIA.items():
        print(f"  {name:{width}s}  {criterion.description}")
    print("of the jumping-pendulum scenario (a reduced model):")
    for name, criterion in JUMPING_PENDULUM_CRITERIA.items():
        print(f"  {name:{width}s}  {criterion.description}")
    print("settings of a criterion:")
    for name, description in CRITERION_SETTINGS.items():
        print(f"  {name:{width}s}  {description}")
    return 0


def _print_jumping_summary(summary: dict[str, Any]) -> None:
    f = summary["jumping_pendulum"]
    print(f"scenario        {summary['scenario']} (reduced model, {summary['duration_s']:.1f} s)")
    print(f"result          {'PASSED' if summary['passed'] else 'FAILED'}")
    print("                        variable (Eq. 27)  fixed (Eq. 28)")
    rows = (("final |x_pend|  mm", "final_abs_x_m", 1e3), ("peak |M_pend|   Nm", "peak_abs_m_pend_nm", 1),
            ("corr(-K_x, g+z'')", "k_x_force_corr", 1),
            ("|K_v| flight/stance", "k_v_flight_over_stance", 1),
            ("M_pend in flight min Nm", "m_pend_flight_min_nm", 1),
            ("M_pend in flight max Nm", "m_pend_flight_max_nm", 1))
    for label, key, scale in rows:
        print(f"{label:<24}{f[key + '_variable'] * scale:>12.3f}{f[key + '_fixed'] * scale:>16.3f}")
    for line in criteria_lines(summary):
        print(f"  {line}")


def _print_summary(summary: dict[str, Any]) -> None:
    if "jumping_pendulum" in summary:
        _print_jumping_summary(summary)
        return
    interrupted = summary.get("interrupted", False)
    print(f"scenario        {summary['scenario']}")
    verdict = ("interrupted (not judged)" if interrupted
               else "PASSED" if summary["passed"] else "FAILED")
    print(f"result          {verdict}{' (fell)' if summary['fell'] else ''}")
    print(f"duration        {summary['duration_s']:.2f} s{' simulated' if interrupted else ''}")
    if summary.get("solver"):
        print(f"QP solver       {summary['solver']}")
    print(f"max inclination {summary['max_inclination_deg']:.3f} deg")
    print(f"CoM drift       {summary['com_drift_m'] * 1000:.2f} mm")
    print(f"QP failures     {summary['qp_failures']}")
    tick = summary["tick_us"]
    print(f"controller tick {tick['median']:.0f} us median, {tick['p99']:.0f} us p99")
    print(f"real time       {summary.get('real_time_factor', float('nan')):.2f}x (simulated s per wall s)")
    if paced := summary.get("realtime"):
        print(f"paced           {paced['ticks']} ticks of {paced['period_ms']:g} ms on the wall "
              f"clock: {paced['deadline_misses']} missed their slot (worst by "
              f"{paced['worst_overrun_ms']:.2f} ms)")
    if planner := summary.get("planner"):
        print(f"gait planner    {planner['kind']}, answers taken {planner['latency_ticks']} "
              f"ticks after asked; {planner['late_plans']} late and "
              f"{planner['process_failures']} failed in its process (solved in the loop)")
    print(f"steps           {len(summary['steps'])}")
    split = summary.get("split")
    if split:
        print("moment split    peak |M| (x, y) Nm:  "
              + "  ".join(f"{k[5:-3]} {v[0]:.1f},{v[1]:.1f}" for k, v in split.items()
                          if k.startswith("peak_m_")))
        print(f"M_cmpl          peak {split['peak_cmpl_saturation'] * 100:.0f} % of the split's "
              "planned bound (weight x distance to the edge, less the margin); tracking error "
              f"rms {max(split['cmpl_tracking_rms_nm']):.3f} Nm")
        if math.isfinite(split.get("peak_cop_edge_fraction", math.nan)):
            print(f"ground reaction centre of pressure at most "
                  f"{split['peak_cop_edge_fraction'] * 100:.0f} % of the way from the desired "
                  "ZMP to the support polygon's edge")
    walking = summary.get("walking")
    if walking:
        print(f"walking         {walking_lines(summary)[0]}")
        for change in walking.get("step_changes", []):
            dx, dy = change["landing_change_m"]
            print(f"step change     step {change['step_index']} ({change['foot']}) at "
                  f"{change['time_s']:.3f} s: landing moved {dx * 1000:+.0f}, {dy * 1000:+.0f} mm, "
                  f"single support {change['single_support_s'] * 1000:.0f} ms")
        if walking.get("response_order_s"):
            print("responded       " + ", then ".join(
                f"{name} {t * 1000:.0f} ms" for name, t in walking["response_order_s"])
                  + " after the push")
    for k, line in enumerate(running_lines(summary)):
        print(f"{'running' if k == 0 else '':16s}{line}")
    if interrupted:  # what did not run is not judged
        return
    for line in criteria_lines(summary):
        print(f"  {line}")


class _RobotAction(argparse.Action):
    """``--robot NAME``: the same as ``--set robot=NAME``, first of the assignments."""

    def __call__(self, parser, namespace, value, option_string=None):
        namespace.set = [f"robot={value}", *(namespace.set or [])]


def _robot_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", action=_RobotAction, metavar="NAME",
                   help="the robot to run on (biped130, g1; the same as --set robot=NAME)")


def _cmd_run(args: argparse.Namespace) -> int:
    from wbc.app.paths import removed_if_unused
    from wbc.app.scenario import apply_overrides, load_scenario

    _import_task_modules(args)  # before the scenario: its tables may name their kinds
    scenario = apply_overrides(load_scenario(args.name), args.set or [])
    if args.solver is not None:
        from wbc.control.qp.solvers import check_solver_name

        args.solver = check_solver_name(args.solver)
    _check_output_paths(args, scenario)
    with removed_if_unused(Path(args.out) if args.out else Path("runs") / scenario.name) as out:
        return _run_into(args, scenario, out)


def _cmd_check_terms(args: argparse.Namespace) -> int:
    """Every QP term of a scenario against finite differences (:func:`wbc.control.term_check.
    check_term`): 0 if all keep their contract, 1 if one does not."""
    from wbc.app.scenario import apply_overrides, load_scenario
    from wbc.control.qp.formulation import QpWeights
    from wbc.control.robot_model import RobotModel
    from wbc.control.term_check import check_term
    from wbc.control.terms import default_terms

    _import_task_modules(args)
    scenario = apply_overrides(load_scenario(args.name), args.set or [])
    robot = RobotModel(scenario.robot_spec())
    terms = default_terms(robot, scenario.balance_params().qp, QpWeights(), scenario.tasks)
    checks = [check_term(term, robot) for term in terms]
    if args.json:
        _print_json([{**vars(c), "ok": c.ok()} for c in checks])
    else:
        print(f"{len(checks)} terms of {scenario.name!r} on {robot.spec.name} (errors relative "
              "to finite differences; ok: Jacobian <= 1e-5, drift <= 1e-4)")
        for check in checks:
            print(" ", check)
    return 0 if all(c.ok() for c in checks) else 1


def _task_module_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--task-module", action="append", metavar="FILE.py",
                   help="a Python file that registers task kinds for the scenario's "
                   "[tasks.NAME] tables (repeatable; see the README's extend section)")


def _import_task_modules(args: argparse.Namespace) -> None:
    """Run each ``--task-module`` file: it registers task kinds
    (:func:`wbc.control.terms.register_term`), e.g. ``examples/extend/hand_position.py``."""
    import importlib.util

    for path in args.task_module or []:
        file = Path(path)
        if not file.is_file() or file.suffix != ".py":
            raise ConfigError(f"--task-module {path!r}: not a Python file")
        spec = importlib.util.spec_from_file_location(file.stem, file)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)


def _run_into(args: argparse.Namespace, scenario, out_dir: Path) -> int:
    """``wbc run`` once its inputs and output paths are checked: the run, its viewer, its
    summary."""
    from wbc.app.runner import RunInterrupted, run_scenario

    server = viewer = None
    try:
        if args.viewer == "meshcat" or args.record:
            server, viewer = _start_viewer(args, scenario, out_dir)
        try:
            with _progress_bar(args, scenario) as progress:
                result = run_scenario(scenario, out_dir=out_dir, solver=args.solver,
                                      progress=progress, observers=[viewer] if viewer else [],
                                      video=Path(args.video) if args.video else None,
                                      realtime=args.realtime)
        except RunInterrupted as stop:
            summary = stop.result.summary
            if args.json:
                _print_json(summary)
            else:
                _print_summary(summary)
            print(f"interrupted at t = {summary.get('duration_s', 0.0):.3f} s: wrote the run so "
                  f"far to {out_dir / 'log.npz'} and {out_dir / 'summary.json'}",
                  file=sys.stderr)
            return 130
        if viewer is not None:
            viewer.close()
            if viewer.live:
                print(f"viewer: {viewer.frames_drawn} frames at {viewer.rate_hz:g} Hz of "
                      f"simulated time, {viewer.frames_dropped} skipped while the drawing lagged",
                      file=sys.stderr if args.json else sys.stdout)
            if args.record:
                size = viewer.save_html(Path(args.record))
                print(f"wrote {args.record} ({size / 1e6:.1f} MB, {len(viewer.frames)} frames "
                      f"at {viewer.rate_hz:g} Hz)", file=sys.stderr if args.json else sys.stdout)
        if args.json:
            _print_json(result.summary)
        else:
            _print_summary(result.summary)
            print(f"wrote {out_dir / 'log.npz'} and {out_dir / 'summary.json'}")
            if args.video:
                print(f"wrote {args.video}")
        if viewer is not None and viewer.live and args.viewer_hold:
            _hold(server.web_url)
    finally:
        if viewer is not None:
            viewer.close()
        if server is not None:
            server.close()
    return 0 if result.passed else 1


def _check_output_paths(args: argparse.Namespace, scenario) -> None:
    """Refuse viewer and video options that cannot work, before the run starts."""
    from wbc.app.paths import check_writable_file

    if args.record and Path(args.record).suffix.lower() not in (".html", ".htm"):
        raise ConfigError(f"--record writes an HTML file: {args.record!r} does not end in .html")
    if args.video and Path(args.video).suffix.lower() != ".mp4":
        raise ConfigError(f"--video writes an mp4 file: {args.video!r} does not end in .mp4")
    if args.video and shutil.which("ffmpeg") is None:
        raise ConfigError("--video needs ffmpeg on the PATH (Debian: apt-get install ffmpeg)")
    for option, path in (("--record", args.record), ("--video", args.video)):
        if path:
            check_writable_file(Path(path), option)
    if args.viewer_hold and args.viewer != "meshcat":
        raise ConfigError("--viewer-hold keeps the live viewer open: add --viewer meshcat")
    if scenario.controller == "jumping-pendulum" and (args.viewer == "meshcat" or args.record
                                                       or args.video):
        raise ConfigError(f"scenario {scenario.name!r} is a reduced model without a robot to "
                          "draw: use `wbc plot` on its run directory")


def _start_viewer(args: argparse.Namespace, scenario, out_dir: Path):
    """A Meshcat server (a child process, its output in ``out_dir``) and a viewer on it."""
    from wbc.app.viewer import MeshcatServer, RunViewer
    from wbc.app.viewer.hud import TimedPush
    from wbc.control.robot_model import RobotModel

    server = MeshcatServer(out_dir / "meshcat-server.log")
    try:
        live = args.viewer == "meshcat"
        if live:
            print(f"Meshcat viewer: {server.web_url}  (server output: {server.log_path})",
                  file=sys.stderr if args.json else sys.stdout, flush=True)
        pushes = scenario.pushes()
        viewer = RunViewer(RobotModel(scenario.robot_spec()), server.zmq_url,
                           live=live, record=bool(args.record), rate_hz=args.viewer_rate,
                           push_height_m=pushes[0].height_m if pushes else 1.14,
                           title=scenario.name, duration_s=scenario.duration_s,
                           pushes=tuple(TimedPush(p.start_s, p.duration_s, p.force_n)
                                        for p in pushes),
                           terrain=scenario.terrain())
    except BaseException:
        server.close()
        raise
    return server, viewer


@contextlib.contextmanager
def _progress_bar(args: argparse.Namespace, scenario):
    """A progress callback for runs longer than a few seconds on a terminal (else ``None``)."""
    if args.json or not sys.stdout.isatty() or scenario.duration_s < 3.0:
        yield None
        return
    from tqdm import tqdm

    with tqdm(total=scenario.duration_s, unit="s", desc=scenario.name, leave=False,
              bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s simulated "
                         "[{elapsed}<{remaining}]") as bar:
        def update(time_s: float, duration_s: float) -> None:
            bar.update(min(time_s, duration_s) - bar.n)
        yield update


def _hold(url: str) -> None:
    """Keep the live viewer up until the user is done."""
    print(f"the viewer stays at {url}; press Enter (or Ctrl-C) to exit", flush=True)
    try:
        if sys.stdin is not None and sys.stdin.isatty():
            input()
        else:
            threading.Event().wait()
    except (EOFError, KeyboardInterrupt):
        pass


def _cmd_plot(args: argparse.Namespace) -> int:
    from wbc.app.plots import write_plots

    for path in write_plots(Path(args.dir), Path(args.out) if args.out else None):
        print(f"wrote {path}")
    return 0


def _cmd_bench_qp(args: argparse.Namespace) -> int:
    from wbc.app.bench import benchmark_solvers, format_table, record_measurements
    from wbc.app.scenario import apply_overrides, load_scenario
    from wbc.control.qp.solvers import available_solvers, check_solver_name

    scenario = apply_overrides(load_scenario(args.scenario), args.set or [])
    solvers = args.solvers.split(",") if args.solvers else available_solvers()
    solvers = [check_solver_name(name) for name in solvers]
    solvers = sorted(solvers, key=lambda s: s != "proxqp")  # the default first: ratios to it
    recording = record_measurements(scenario, args.ticks)
    rows = benchmark_solvers(recording, solvers)
    if args.json:
        _print_json({"scenario": scenario.name, "ticks": args.ticks, "solvers": rows},
                    indent=2)
        return 0
    print(f"{args.ticks} ticks of {scenario.name!r} replayed per solver; median / p99 in us; "
          f"'over period': ticks longer than the {recording.period_s * 1e6:.0f} us period")
    print(format_table(rows))
    return 0


def _cmd_bench_gait(args: argparse.Namespace) -> int:
    import numpy as np

    from gait.bench import (benchmark_generator, benchmark_push_replans,
                            benchmark_running_cycle, benchmark_running_generator,
                            benchmark_step_search)

    def row(name: str, samples: np.ndarray, goal_us: float) -> str:
        median, p99 = np.median(samples) * 1e6, np.percentile(samples, 99) * 1e6
        return (f"| {name} | {samples.size} | {median:.0f} | {p99:.0f} | {goal_us:.0f} | "
                f"{median / goal_us:.2f}x |")

    print(f"gait generator alone: {args.walk_s:g} s of walking at 1.55 km/h with a command "
          "change every fourth step, then a stop (us)")
    print("| what | samples | median | p99 | goal | median / goal |")
    print("|---|---|---|---|---|---|")
    for memo, label in ((True, "cyclic gait memoized"), (False, "cold")):
        result = benchmark_generator(args.walk_s, memoize_cyclic=memo)
        print(row(f"replan at a step change ({label})", result["replan_step"], 1000.0))
        print(row(f"replan on a command change ({label})", result["replan_command"], 1000.0))
        if memo:
            print(row("reference + step, per tick", result["tick"], 30.0))
    search = benchmark_step_search()
    print(row("step position and duration search (CasADi NLP)", search["nlp"], 200.0))
    print(row("step position change, closed form (Eq. 34)", search["closed_form"], 200.0))
    print(row("two-step search (positions exact, durations on the 1 ms lattice)",
              search["two_step"], 1000.0))
    pushes = benchmark_push_replans()
    print(row("walking in place, replan on a push's tick (two-step search on)",
              pushes["replan_push"], 1000.0))
    print(row("walking in place, replan under M_virtual after a push",
              pushes["replan_virtual"], 1000.0))
    print(f"(of {pushes['caught'].size} pushes of 0.3-0.9 m/s the model caught "
          f"{pushes['caught'].sum():.0f}; the two-step search ran on the push's tick of "
          f"{pushes['two_step'].sum():.0f} of them)")
    running = benchmark_running_cycle()
    print(row("running: cyclic gait for a new speed (replan)", running["cycle"], 1000.0))
    print(row("running: two-step boundary condition", running["boundary"], 200.0))
    generator = benchmark_running_generator()
    print(row("running generator: replan at a step", generator["replan_step"], 1000.0))
    print(row("running generator: replan under M_virtual", generator["replan_virtual"], 1000.0))
    print(row("running generator: reference + step, per tick", generator["tick"], 30.0))
    return 0


def _cmd_ablation(args: argparse.Namespace) -> int:
    from wbc.app.ablation import VARIANTS, run_variant, search_variant
    from wbc.app.capture import DirectionalBound, scenario_capture_bound
    from wbc.app.scenario import apply_overrides, load_scenario

    scenario = apply_overrides(load_scenario(args.name), args.set or [])
    if "push" not in scenario.tree:
        raise WbcError(f"scenario {scenario.name!r} has no push to vary")
    variants = args.variants.split(",") if args.variants else list(VARIANTS)
    if args.directions:
        return _ablation_by_direction(args, variants)
    force = float(scenario.tree["push"]["force_n"])
    duration = float(scenario.tree["push"]["duration_s"])
    rows = []
    for variant in variants:
        at = run_variant(scenario, variant)
        row = {"variant": variant, "force_n": force, "recovered": at["recovered"],
               "passed": at["passed"], "fell": at["fell"]}
        if not args.no_search:
            found = search_variant(scenario, variant, step_n=args.step, max_n=args.max,
                                   tolerance_n=args.tol, known={force: at["recovered"]})
            row |= {"largest_recovered_n": found.largest_recovered_n,
                    "first_failed_n": found.first_failed_n, "runs": found.runs}
        rows.append(row)
        if not args.json:
            verdict = ("falls" if at["fell"] else "recovers" if at["recovered"]
                       else "does not recover in time")
            print(f"{variant:<16} at {force:g} N: {verdict}, "
                  f"{'all criteria met' if at['passed'] else 'criteria not all met'}"
                  + (f"; largest force recovered {row['largest_recovered_n']:.0f} N "
                     f"({row['largest_recovered_n'] * duration:.1f} Ns), fails at "
                     f"{row['first_failed_n']:.0f} N after {len(row['runs'])} runs"
                     if "runs" in row else ""), flush=True)
    bound, l_max, (t_first, t_next) = scenario_capture_bound(scenario)
    if args.json:
        _print_json({"scenario": scenario.name, "variants": rows,
                     "capture_bound": {"steps": bound.steps, "d_m": bound.d_m,
                                       "impulse_ns": bound.impulse_ns,
                                       "force_n": bound.force_n}})
        return 0
    print(f"N-step capture bound (LIPM, w = {bound.omega_rad_s:.2f} rad/s, r_max = "
          f"{bound.d_m[0]:.3f} m the toe ahead of the capture point at rest, "
          f"l_max = {l_max:g} m, shortest steps {t_first:g} s then {t_next:g} s), "
          "a robot at rest:")
    print("| N | d_N (m) | impulse m w d_N (Ns) | force over the push's duration (N) |")
    print("|---|---|---|---|")
    for n, d, j, f in zip(bound.steps, bound.d_m, bound.impulse_ns, bound.force_n):
        print(f"| {n} | {d:.3f} | {j:.1f} | {f:.0f} |")
    direction = float(scenario.tree["push"].get("direction_deg", 0.0))
    directional = DirectionalBound.for_scenario(scenario)
    print(f"toward {direction:g} deg ({'both feet' if not scenario.gait else 'one sole'}, "
          "wbc/app/capture.py): 0-, 1-, 2-step bounds "
          + ", ".join(f"{directional.force_n(direction, n):.0f}" for n in (0, 1, 2)) + " N")
    return 0


def _ablation_by_direction(args: argparse.Namespace, variants: list[str]) -> int:
    from wbc.app.ablation_directions import ablation_by_direction, direction_table

    try:
        directions = [float(d) for d in args.directions.split(",")]
    except ValueError:
        raise WbcError(f"--directions {args.directions!r}: expected degrees such as "
                       "0,45,90") from None
    from tqdm import tqdm

    with tqdm(total=len(directions) * len(variants), desc=f"ablation {args.name}",
              unit="search", file=sys.stderr) as bar:
        rows = ablation_by_direction(
            args.name, directions, assignments=args.set or [], variants=variants,
            step_n=args.step, max_n=args.max, tolerance_n=args.tol, workers=args.workers,
            scheduler=args.scheduler, progress=lambda r: bar.update(1))
    if args.json:
        _print_json({"scenario": args.name, "directions": rows})
    else:
        print("\n".join(direction_table(rows)))
    failed = [f"{row['direction_deg']:g} deg {variant}: {entry['error']}" for row in rows
              for variant, entry in row["variants"].items() if "error" in entry]
    if failed:
        print(f"{len(failed)} search(es) raised: " + "; ".join(failed), file=sys.stderr)
        return 1
    return 0


def _cmd_campaign(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from wbc.app.campaign import BOUNDS, band_table, run_campaign

    out_dir = Path(args.out) if args.out else Path("campaigns") / args.name
    vary = args.vary.split(",") if args.vary else []
    with tqdm(total=args.samples, desc=f"campaign {args.name}", unit="run",
              disable=args.json or None, file=sys.stderr) as bar:
        result = run_campaign(args.name, args.samples, args.seed, out_dir,
                              assignments=args.set or [], vary=vary, workers=args.workers,
                              scheduler=args.scheduler, max_bound_ratio=args.max_bound_ratio,
                              progress=lambda n: bar.update(1))
    counts = result.counts()
    if args.json:
        _print_json({**counts, "interrupted": result.interrupted,
                     "out": str(result.out_dir),
                     "bands_0_step": band_table(result.rows, "bound0_n"),
                     "bands_1_step": band_table(result.rows, "bound1_n"),
                     "bands_phase_1_step": band_table(result.rows, "bound1_phase_n")})
    else:
        print(f"{counts['samples']} runs in {result.out_dir / 'runs.csv'} ({counts['ran']} "
              f"run now, {counts['reused']} reused): {counts['recovered']} recovered, "
              f"{counts['fell']} fell, {counts['errors']} raised")
        for column, bound_name in BOUNDS.items():
            print(f"recovered by push force over the direction's {bound_name} capture bound:")
            for band in band_table(result.rows, column):
                print(f"  {band['from']:.1f}-{band['to']:.1f}: {band['recovered']} of "
                      f"{band['runs']} ({100 * band['fraction']:.1f} %)" if band["runs"] else
                      f"  {band['from']:.1f}-{band['to']:.1f}: no runs")
    if result.interrupted:
        print(f"interrupted: {counts['samples']} of {args.samples} runs kept; run the same "
              "command again to finish", file=sys.stderr)
        return 130
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="wbc", description="Integrated balance control of a biped.")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("check-model", help="print the robot model's mass, height, sole, DoF")
    p.add_argument("--robot", default="biped130")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.set_defaults(func=_cmd_check_model)

    p = sub.add_parser("scenarios", help="list the scenarios, or the keys one takes")
    p.add_argument("name", nargs="?", help="a scenario (or a .toml file): list the keys --set "
                   "takes for it, with their values")
    p.set_defaults(func=_cmd_scenarios)

    p = sub.add_parser("criteria", help="list the success criteria a scenario may set")
    p.set_defaults(func=_cmd_criteria)

    p = sub.add_parser("run", help="run a scenario in simulation")
    p.add_argument("name")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a scenario value, e.g. push.force_n=40 (repeatable)")
    _robot_option(p)
    p.add_argument("--out", help="output directory (default runs/NAME)")
    p.add_argument("--solver", help="QP solver name (default: proxqp)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON only")
    p.add_argument("--viewer", choices=("none", "meshcat"), default="none",
                   help="watch the run live in Meshcat (prints the URL to open)")
    p.add_argument("--viewer-hold", action="store_true",
                   help="keep the live viewer open after the run until Enter or Ctrl-C")
    p.add_argument("--viewer-rate", type=float, default=30.0, metavar="HZ",
                   help="viewer frames per simulated second (default 30)")
    p.add_argument("--record", metavar="FILE.html",
                   help="save the run as one self-contained Meshcat HTML animation")
    p.add_argument("--video", metavar="FILE.mp4",
                   help="render the run offscreen with MuJoCo into an mp4 (needs ffmpeg)")
    _task_module_option(p)
    p.add_argument("--realtime", action="store_true",
                   help="pace the loop at the control rate in wall-clock time, as on a robot: "
                   "the gait's searches are used when they arrive, and the summary counts "
                   "deadline misses and late plans")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("check-terms", help="check a scenario's QP terms (its [tasks.NAME] "
                       "tables too) against finite differences")
    p.add_argument("name", help="a scenario (or a .toml file)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="as for wbc run")
    _robot_option(p)
    _task_module_option(p)
    p.add_argument("--json", action="store_true", help="one JSON list on stdout")
    p.set_defaults(func=_cmd_check_terms)

    p = sub.add_parser("plot", help="write the paper-style figures (PNG) of a run")
    p.add_argument("dir", help="a run directory (log.npz and summary.json), e.g. "
                   "runs/push-in-place, or a campaign directory (its capability map)")
    p.add_argument("--out", help="where to write the PNGs (default: the run directory)")
    p.set_defaults(func=_cmd_plot)

    p = sub.add_parser("bench-qp", help="time the controller tick for each QP solver")
    p.add_argument("--scenario", default="stand-push")
    p.add_argument("--set", action="append", metavar="KEY=VALUE")
    _robot_option(p)
    p.add_argument("--ticks", type=int, default=1500, help="recorded ticks (default 1500)")
    p.add_argument("--solvers", help="comma-separated names (default: all installed)")
    p.add_argument("--json", action="store_true",
                   help="print per solver whole_tick_us {median, p99, max}, parts_us, "
                        "deadline_misses")
    p.set_defaults(func=_cmd_bench_qp)

    p = sub.add_parser("bench-peers", help="time the controller's tick against PlaCo's on the "
                       "same robot and states")
    p.add_argument("--scenario", default="stand-push")
    p.add_argument("--set", action="append", metavar="KEY=VALUE")
    _robot_option(p)
    p.add_argument("--ticks", type=int, default=1500, help="recorded ticks (default 1500)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.set_defaults(func=_cmd_bench_peers)

    p = sub.add_parser("bench-gait", help="time the gait generator's replans and per-tick work")
    p.add_argument("--walk-s", type=float, default=20.0, help="seconds of walking (default 20)")
    p.set_defaults(func=_cmd_bench_gait)

    p = sub.add_parser("ablation", help="which variant of the balance control catches which push")
    p.add_argument("name", help="a push scenario, e.g. push-in-place")
    p.add_argument("--set", action="append", metavar="KEY=VALUE")
    _robot_option(p)
    p.add_argument("--variants", help="comma-separated (default: all): integrated, model-zmp, "
                   "ground-reaction")
    p.add_argument("--step", type=float, default=25.0, help="force scan step (N, default 25)")
    p.add_argument("--max", type=float, default=400.0, help="largest force tried (N)")
    p.add_argument("--tol", type=float, default=5.0, help="bisection tolerance (N, default 5)")
    p.add_argument("--no-search", action="store_true", help="only the scenario's own force")
    p.add_argument("--directions", metavar="DEGREES",
                   help="search in each of these push directions (comma-separated, e.g. "
                   "0,45,90,135,180,225,270,315) on a Dask cluster, and print one table")
    cluster = p.add_mutually_exclusive_group()
    cluster.add_argument("--workers", type=int, help="with --directions: LocalCluster "
                         "worker processes (default: one per core)")
    cluster.add_argument("--scheduler", metavar="ADDRESS",
                         help="with --directions: a running Dask scheduler")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.set_defaults(func=_cmd_ablation)

    p = sub.add_parser("campaign", help="many random pushes on a scenario, on a Dask cluster")
    p.add_argument("name", help="a push scenario, e.g. push-in-place or stand-push")
    p.add_argument("--samples", type=int, required=True, help="runs in the campaign")
    p.add_argument("--seed", type=int, default=0, help="the draws' seed (default 0)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="a scenario setting for every run (repeatable)")
    _robot_option(p)
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="LocalCluster worker processes "
                       "(default: one per core)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="a running Dask scheduler, e.g. tcp://10.0.0.2:8786")
    p.add_argument("--vary", metavar="LIST", help="also draw model and sensor errors: "
                   "comma-separated of mass, com, friction, imu, ft, latency, torque, or model "
                   "(all)")
    p.add_argument("--max-bound-ratio", type=float, default=1.0, metavar="R",
                   help="forces drawn up to R times the direction's 1-step capture bound "
                        "(default 1)")
    p.add_argument("--out", help="campaign directory (default campaigns/NAME); a rerun on it "
                   "runs only what is missing")
    p.add_argument("--json", action="store_true", help="print the counts as one JSON object")
    p.set_defaults(func=_cmd_campaign)
    return parser


def _flush_c_stdio() -> None:
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no C library to ask: nothing buffered there
        pass


_JSON_OUT = None  # where --json's JSON goes: the process's stdout, kept apart (below)


def _print_json(obj, **dumps_options) -> None:
    """Print ``obj`` as JSON on stdout (with ``--json`` the only thing printed there)."""
    print(json.dumps(obj, **dumps_options), file=_JSON_OUT or sys.stdout, flush=True)


@contextlib.contextmanager
def _stdout_for_json_only(enabled: bool):
    """With ``--json``, stdout carries the JSON alone: what else is printed meanwhile, by
    Python or by compiled libraries (OSQP's polishing notes), goes to stderr."""
    global _JSON_OUT
    if not enabled:
        yield
        return
    previous = sys.stdout
    previous.flush()
    try:
        on_fd_1 = previous.fileno() == 1
    except (AttributeError, OSError, ValueError):  # a stream of Python's own (a test's capture)
        on_fd_1 = False
    saved = os.dup(1)
    _JSON_OUT = os.fdopen(os.dup(1), "w") if on_fd_1 else previous
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    try:
        yield
    finally:
        _flush_c_stdio()  # C's buffered prints, to stderr still
        sys.stdout = previous
        os.dup2(saved, 1)
        os.close(saved)
        if on_fd_1:
            _JSON_OUT.close()
        _JSON_OUT = None


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning as the command line says it: one line on stderr, without Python's source."""
    print(f"wbc: warning: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        with _stdout_for_json_only(getattr(args, "json", False)), warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return args.func(args)
    except (WbcError, ModelError) as exc:
        print(f"wbc: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # before a run started or after it ended: nothing to keep
        print("wbc: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of stdout went away (wbc scenarios NAME | head)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
