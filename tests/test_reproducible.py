# SPDX-License-Identifier: Apache-2.0
"""A run is repeatable bit for bit: the default solver's answer does not depend on where the
heap puts its memory (ProxSuite's portable build, :mod:`wbc.control.qp.proxsuite_build`), so
two runs of a scenario, in one process or with a viewer beside them, give the same log."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.control.qp.proxsuite_build import PORTABLE_BUILD, loaded_build
from wbc.control.qp.solvers import ProxQpSolver, QpProblem

TIMING_KEYS = ("controller_s",)  # wall-clock times: the only rows two runs may differ in


def _physics_arrays(log: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {k: v for k, v in log.items()
            if k not in TIMING_KEYS and not (k.startswith("time_") and k != "time_s")}


def assert_same_log(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    a, b = _physics_arrays(a), _physics_arrays(b)
    assert a.keys() == b.keys()
    differing = [k for k in a if not np.array_equal(a[k], b[k],
                                                    equal_nan=a[k].dtype.kind in "fc")]
    assert not differing, f"the runs differ in {differing}"


def _importing(code: str, **env: str) -> str:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={**os.environ, **env})
    return out.stdout.strip()


def test_importing_wbc_control_first_makes_proxsuite_load_its_portable_build():
    probe = ("import wbc.control, qpsolvers, proxsuite; "
             "from wbc.control.qp.proxsuite_build import loaded_build; print(loaded_build())")
    assert _importing(probe, WBC_PROXSUITE_SIMD="") == PORTABLE_BUILD
    import proxsuite  # noqa: F401 - in this test process too (the conftest imports wbc first)

    assert loaded_build() == PORTABLE_BUILD


def test_the_opt_out_keeps_proxsuites_own_choice():
    probe = ("import wbc.control, proxsuite, proxsuite.instructionset as i; "
             "from wbc.control.qp.proxsuite_build import loaded_build; "
             "print(loaded_build(), i.has_AVX2())")
    build, has_avx2 = _importing(probe, WBC_PROXSUITE_SIMD="1").split()
    if has_avx2 != "True":
        pytest.skip("this CPU has no AVX2: ProxSuite's own choice is the portable build")
    assert build != PORTABLE_BUILD


@pytest.fixture(scope="module")
def recorded_qps() -> list[QpProblem]:
    """The QPs of 40 ticks of walking in place (one in every 25 over a second)."""
    from wbc.app.runner import GaitDriver, _make_controller
    from wbc.control.robot_model import RobotModel
    from wbc.sim import Simulator

    scenario = load_scenario("walk-in-place")
    spec = scenario.robot_spec()
    robot = RobotModel(spec)
    sim = Simulator(spec, robot.joint_names)
    controller = _make_controller(scenario, robot, sim, None)
    sim.reset(robot.nominal_configuration())
    controller.reset(sim.measure())
    driver = GaitDriver(scenario.gait_schedule)
    problems = []
    for tick in range(1000):
        meas = sim.measure()
        driver.update(controller, meas.time_s)
        command = controller.compute(meas)
        if tick % 25 == 0:
            p = controller.last_problem
            problems.append(QpProblem(*(np.array(getattr(p, k)) for k in
                                        ("H", "g", "A", "b", "C", "l", "u", "lb", "ub"))))
        sim.step(command.torque_nm)
    return problems


def test_a_qp_solves_to_the_same_bits_whatever_the_heap_holds(recorded_qps):
    """Each QP solved by 12 new solvers, each one's workspace elsewhere on the heap (the
    earlier ones kept, allocations of odd sizes between): one answer, bit for bit. With
    ProxSuite's AVX-512 build (``WBC_PROXSUITE_SIMD=1``) 8 of these 40 QPs got two or more."""
    rng = np.random.default_rng(3)
    keep = []
    several = []
    for k, problem in enumerate(recorded_qps):
        answers = set()
        for _ in range(12):
            keep.append([np.empty(int(n)) for n in rng.integers(1, 97, size=rng.integers(1, 9))])
            solver = ProxQpSolver()
            keep.append(solver)
            answers.add(solver.solve(problem).x.tobytes())
        if len(answers) > 1:
            several.append(k)
    assert not several, f"QPs {several} got more than one answer"


@pytest.mark.parametrize("solver", ["proxqp", "daqp"])
def test_a_scenario_run_twice_in_one_process_gives_the_same_log(solver):
    """ProxQP (its portable build, a new workspace per run) and DAQP alike."""
    scenario = apply_overrides(load_scenario("walk-in-place"), ["duration_s=1.2"])
    first = run_scenario(scenario, solver=solver).log
    _ = [np.empty(k) for k in range(1, 300, 7)]  # the heap in another state
    second = run_scenario(scenario, solver=solver).log
    assert_same_log(first, second)


def test_the_planners_process_gives_the_log_of_the_same_searches_run_inline():
    """The step searches in the planner's own process, their answers taken 2 ticks after
    they were asked for, against the same searches solved in the loop's process and taken
    at the same ticks: the same log, bit for bit (a push that changes a step)."""
    base = ["duration_s=4.0", "push.force_n=200", "planner.latency_s=0.002"]
    scenario = load_scenario("push-in-place")
    process = run_scenario(apply_overrides(scenario, [*base, "planner.mode=process"]))
    inline = run_scenario(apply_overrides(scenario, [*base, "planner.mode=inline"]))
    assert process.summary["walking"]["step_changes"], "the push changed no step"
    assert_same_log(process.log, inline.log)


def test_the_kernels_stay_within_their_arrays(tmp_path):
    """The compiled kernels with numba's bounds checks on (they are off for speed): a stand
    pushed hard enough to step out and a run with flights touch every kernel and every branch
    (standing, walking, in the air); an index past an array's end raises instead of writing
    over memory (a SplitPlan written at index 44 of its 31 once corrupted the heap)."""
    code = ("from wbc.app.runner import run_scenario\n"
            "from wbc.app.scenario import apply_overrides, load_scenario\n"
            "for name, extra in (('stand-push', ['push.force_n=280', 'duration_s=2.5']),\n"
            "                    ('run-in-place', ['duration_s=2.5'])):\n"
            "    result = run_scenario(apply_overrides(load_scenario(name), extra))\n"
            "    assert not result.summary['fell'], name\n")
    env = {**os.environ, "NUMBA_BOUNDSCHECK": "1", "NUMBA_CACHE_DIR": str(tmp_path)}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
