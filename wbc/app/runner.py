# SPDX-License-Identifier: Apache-2.0
"""Runs a scenario: wires the robot model, the simulator and a controller, logs every tick,
and checks the scenario's success criteria. The command line, examples and tests call this."""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from gait.terrain import Terrain
from wbc.app.criteria import check_criteria, recovery_time_s
from wbc.app.jumping import run_jumping_pendulum
from wbc.app.log import TickLog, written_whole
from wbc.app.pacing import WallClockPacer
from wbc.app.paths import check_out_dir
from wbc.app.result import RunInterrupted, RunResult
from wbc.app.scenario import SCHEDULE_KEYS, GaitSchedule, Scenario, flat_keys
from wbc.app.summary import summarize
from wbc.control.joint_pd import JointPdController
from wbc.control.report import report_row
from wbc.control.robot_model import RobotModel
from wbc.errors import ConfigError
from wbc.sim import FailingSolver, ImuNoise, ModelErrors, Simulator, SoleBush, VideoRecorder
from wbc.sim.simulator import ContactSolver
from wbc.sim.model_errors import SIM_KEYS

__all__ = ["GaitDriver", "RunInterrupted", "RunResult", "TickObserver", "check_criteria",
           "check_out_dir", "finish_run", "has_fallen", "recovery_time_s", "run_scenario",
           "tick_row"]

FALL_INCLINATION_DEG = 45.0
FALL_COM_HEIGHT_RATIO = 0.6

_UNITS = {
    "time_s": "s", "com_world": "m", "com_vel_world": "m/s", "inclination_deg": "deg",
    "contact_force_world": "N", "sole_center_world": "m", "push_force_world": "N",
    "q": "pinocchio configuration", "v": "pinocchio velocity", "torque_nm": "Nm",
    "ft_left": "N, Nm (sensor frame)", "ft_right": "N, Nm (sensor frame)",
    "gyro_rad_s": "rad/s", "accel_m_s2": "m/s^2", "controller_s": "s",
}


class TickObserver(Protocol):
    """Something that watches a run (a viewer): it gets every tick's log row."""

    def on_tick(self, row: dict[str, Any]) -> None: ...


class GaitDriver:
    """Gives a controller the walking (or running) commands of a scenario's gait schedule as
    time passes: start at ``start_s``, stop at ``stop_s`` (if set)."""

    def __init__(self, schedule: GaitSchedule | None):
        self.schedule = schedule
        self.started = self.stopped = False

    def update(self, controller, time_s: float) -> None:
        s = self.schedule
        if s is None:
            return
        if not self.started and time_s >= s.start_s - 1e-9:
            if s.run_command is not None:
                controller.start_running(s.run_command, "left" if s.first_swing == "right"
                                         else "right")
            else:
                controller.start_walking(s.command, s.first_swing)
            self.started = True
        if self.started and not self.stopped and s.stop_s and time_s >= s.stop_s - 1e-9:
            controller.stop_walking()
            self.stopped = True


def _make_controller(scenario: Scenario, robot: RobotModel, sim: Simulator, solver: str | None):
    params = scenario.controller_params
    if scenario.controller == "joint-pd":
        q0 = robot.nominal_configuration()
        return JointPdController(
            q0[7:], params["kp_nm_rad"], params["kd_nms_rad"], sim.actuator_torque_limits()
        )
    if scenario.controller == "balance":
        from wbc.control.controller import BalanceController

        gait_options = {k: v for k, v in scenario.gait.items() if k not in SCHEDULE_KEYS}
        terrain = scenario.terrain()  # the controller is told of known terrain only
        return BalanceController(robot, scenario.balance_params(), solver,
                                 sim.control_period_s, gait_options=gait_options,
                                 tasks=scenario.tasks,
                                 terrain=terrain if terrain is not None and terrain.known
                                 else None)
    raise ConfigError(f"unknown controller {scenario.controller!r} in scenario {scenario.name!r}")


def _bush(sim_params: dict[str, Any]) -> SoleBush | None:
    if not sim_params.get("bush", False):
        return None
    fields = {k[len("bush_"):]: float(v) for k, v in sim_params.items()
              if k.startswith("bush_") and k != "bush"}
    return SoleBush(**fields)


_IMU_KEYS = {  # scenario key in [sim] -> ImuNoise field
    "imu_gyro_noise_rad_s": "gyro_noise_rad_s", "imu_gyro_bias_rad_s": "gyro_bias_rad_s",
    "imu_accel_noise_m_s2": "accel_noise_m_s2", "imu_accel_bias_m_s2": "accel_bias_m_s2",
    "imu_seed": "seed",
}


def _imu_noise(sim_params: dict[str, Any]) -> ImuNoise | None:
    """The IMU error model from the ``[sim]`` table's ``imu_*`` keys (``None`` without any:
    exact sensors). Keys: ``imu_gyro_noise_rad_s`` and ``imu_accel_noise_m_s2`` (standard
    deviation per sample and axis), ``imu_gyro_bias_rad_s`` and ``imu_accel_bias_m_s2``
    (3 numbers, IMU frame), ``imu_seed``; see :class:`wbc.sim.ImuNoise`."""
    given = {k: v for k, v in sim_params.items() if k.startswith("imu_")}
    if not given:
        return None
    unknown = sorted(set(given) - set(_IMU_KEYS))
    if unknown:
        raise ConfigError(f"unknown sim keys {['sim.' + k for k in unknown]}; valid IMU keys: "
                          f"{['sim.' + k for k in _IMU_KEYS]}")
    for key, value in given.items():  # one at a time, so that the error names the key
        try:
            ImuNoise(**{_IMU_KEYS[key]: value})
        except ConfigError as exc:
            expected = str(exc).partition(": ")[2]
            raise ConfigError(f"sim.{key}={value!r}: {expected}") from None
    return ImuNoise(**{_IMU_KEYS[k]: v for k, v in given.items()})


def contact_solver(sim_params: dict[str, Any]) -> ContactSolver | None:
    """MuJoCo's contact options from the ``[sim]`` table's ``friction_cone``, ``impratio``
    and ``noslip_iterations`` (``None`` without any: the model file's)."""
    given = {k: sim_params[k] for k in CONTACT_SOLVER_KEYS if k in sim_params}
    return ContactSolver(**given) if given else None


CONTACT_SOLVER_KEYS = tuple(ContactSolver.__dataclass_fields__)


def _model_errors(sim_params: dict[str, Any]) -> ModelErrors | None:
    """The simulated robot's errors from the ``[sim]`` table's keys of
    :data:`wbc.sim.model_errors.SIM_KEYS` (``None`` without any: the nominal robot)."""
    given = {k: v for k, v in sim_params.items() if k in SIM_KEYS}
    if not given:
        return None
    for key, value in given.items():  # one at a time, so that the error names the key
        try:
            ModelErrors(**{SIM_KEYS[key]: value})
        except ConfigError as exc:
            raise ConfigError(f"sim.{key}={value!r}: {exc}") from None
    return ModelErrors(**{SIM_KEYS[k]: v for k, v in given.items()})


def run_scenario(
    scenario: Scenario,
    out_dir: Path | None = None,
    solver: str | None = None,
    progress: Callable[[float, float], None] | None = None,
    observers: Sequence[TickObserver] = (),
    video: Path | None = None,
    realtime: bool = False,
) -> RunResult:
    """Simulate ``scenario`` closed loop; write ``log.npz`` and ``summary.json`` to ``out_dir``.

    With ``out_dir`` (checked writable before the simulation starts) the log streams to
    disk as the run goes (:class:`TickLog`'s ``spill_dir``), so a long run's memory stays
    flat. Ctrl-C ends the run at the tick it came in: what ran is summarized (``"interrupted":
    true``), written, and :class:`RunInterrupted` raised with it.

    Args:
        solver: QP solver name for controllers that solve QPs (``None``: proxqp).
        progress: called as ``progress(time_s, duration_s)`` once per simulated 0.1 s.
        observers: each gets every tick's log row (a viewer draws from them).
        video: an ``.mp4`` file to render the run into (offscreen, MuJoCo's renderer).
        realtime: hold each tick to its slot of the wall clock (:class:`WallClockPacer`);
            the gait's searches are then used when their answers arrive, and the summary's
            ``realtime`` counts the ticks that missed their slot (``planner.late_plans`` the
            searches that came late).
    """
    if out_dir is not None:
        out_dir = check_out_dir(out_dir)
    if scenario.controller == "jumping-pendulum":  # a reduced model: no robot, no MuJoCo
        return run_jumping_pendulum(scenario, out_dir)
    spec = scenario.robot_spec()
    robot = RobotModel(spec)
    sim_params = scenario.sim
    sim = Simulator(
        spec, robot.joint_names,
        timestep_s=float(sim_params.get("timestep_s", 0.001)),
        control_rate_hz=float(sim_params.get("control_rate_hz", 1000.0)),
        bush=_bush(sim_params),
        pushes=scenario.pushes(),
        imu_noise=_imu_noise(sim_params),
        model_errors=_model_errors(sim_params),
        faults=(fault,) if (fault := scenario.fault()) is not None else (),
        terrain=scenario.terrain(),
        contact_solver=contact_solver(sim_params),
    )
    schedule = scenario.gait_schedule
    controller = _make_controller(scenario, robot, sim, solver)
    pacer = WallClockPacer(sim.control_period_s) if realtime else None
    if pacer is not None and (planner := getattr(controller, "planner", None)) is not None:
        planner.paced = planner.kind == "process"
    if fault is not None and fault.kind == "qp_fail":
        if not hasattr(controller, "solver"):
            raise ConfigError(f"scenario {scenario.name!r}: fault.kind='qp_fail' needs a "
                              "controller that solves QPs")
        controller.solver = FailingSolver(controller.solver, fault, lambda: sim.time_s)
    if schedule is not None and not hasattr(controller, "start_walking"):
        raise ConfigError(f"scenario {scenario.name!r}: controller {scenario.controller!r} "
                          "cannot walk (its gait table needs the balance controller)")
    q0 = robot.nominal_configuration()
    sim.reset(q0)
    com_height0 = sim.truth().com_world[2]
    controller.reset(sim.measure())

    n_ticks = round(scenario.duration_s / sim.control_period_s)
    recorder = VideoRecorder(sim, video) if video is not None else None  # its errors first
    # the process's own stream: two runs into one directory must not share (or delete) it
    log = TickLog(expected_rows=n_ticks, spill_dir=None if out_dir is None
                  else out_dir / f".log-stream-{os.getpid()}")
    log.units.update(_UNITS)
    driver = GaitDriver(schedule)
    try:
        try:
            loop = _loop(scenario, sim, controller, driver, log, n_ticks, com_height0, progress,
                         observers, recorder, pacer)
        finally:
            if recorder is not None:
                recorder.close()
        result = finish_run(scenario, log, loop.fell, out_dir, solver, controller=controller,
                            real_time_factor=loop.real_time_factor,
                            interrupted=loop.interrupted, diverged=loop.diverged,
                            pacer=pacer)
    finally:  # whatever ended the run, the stream does not outlive it
        log.discard_spill()
    if loop.interrupted:
        raise RunInterrupted(result)
    return result


def finish_run(scenario: Scenario, log: TickLog, fell: bool, out_dir: Path | None = None,
               solver: str | None = None, *, controller=None,
               real_time_factor: float | None = None, interrupted: bool = False,
               diverged: bool = False, pacer: WallClockPacer | None = None) -> RunResult:
    """Summarize a run's log, check the scenario's criteria and, with ``out_dir``, write
    ``log.npz`` and ``summary.json`` there.

    Args:
        controller: the controller that ran; a balance controller's ``step_changes`` and
            ``landing_changes`` (its gait generators' records) go into the walking and
            running summaries (without them the summary has none), its ``step_outs`` (a
            stand's steps, :meth:`BalanceController._step_out`) and ``pushes_absorbed`` (the
            walking pushes handed to the gait at once) into the summary's keys of those names.
        real_time_factor: simulated seconds per wall-clock second of the closed loop, if
            measured (the summary's ``real_time_factor``).
        interrupted: the run was stopped early (Ctrl-C): the summary says so and it has not
            passed. diverged: the physics went non-finite (counted as a fall).
        pacer: the wall clock that paced the run, if any (the summary's ``realtime``).
    """
    arrays = log.arrays()
    summary = summarize(arrays, fell, flat_keys(scenario.tree),
                        step_changes=getattr(controller, "step_changes", None),
                        landing_changes=getattr(controller, "landing_changes", None))
    summary["scenario"] = scenario.name
    # a standing robot's steps out (wbc.control.step_out), walking pushes handed to the gait
    for key in ("step_outs", "pushes_absorbed"):
        if records := getattr(controller, key, None):
            summary[key] = [dict(r) for r in records]
    # the QP solver that ran (None: a controller without a QP); a wrapper says its inner one's
    summary["solver"] = getattr(getattr(controller, "solver", None), "name", solver)
    if (planner := getattr(controller, "planner", None)) is not None:
        summary["planner"] = planner_summary(planner)
    if real_time_factor is not None:
        summary["real_time_factor"] = real_time_factor
    if pacer is not None:
        summary["realtime"] = pacer.summary()
    if interrupted:
        summary["interrupted"] = True
    if diverged:
        summary["diverged"] = True
    summary["criteria"] = check_criteria(scenario.criteria, summary, arrays,
                                         controller=scenario.controller)
    passed = (not fell and not interrupted
              and all(c["passed"] for c in summary["criteria"].values()))
    summary["passed"] = passed
    if out_dir is not None:
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        log.save(out_dir / "log.npz")
        with written_whole(out_dir / "summary.json") as partial:
            partial.write_text(json.dumps(summary, indent=2) + "\n")
    return RunResult(summary=summary, log=arrays, passed=passed)


def planner_summary(planner) -> dict[str, Any]:
    """Where the gait's searches ran (gait.planner) and how many answers the loop solved
    itself: ``late_plans`` (the planner's process had not answered when the answer was due)
    and ``process_failures`` (the process had died or failed the job)."""
    return {"kind": planner.kind,
            "latency_ticks": planner.latency_ticks,
            "late_plans": planner.late_plans,
            "process_failures": planner.process_failures}


def tick_row(sim: Simulator, meas, command, controller, controller_s: float) -> dict[str, Any]:
    """The log row of one tick: the simulator's ground truth and sensors, the command, the
    controller's time (s) and its own row (references, the moment split, QP status)."""
    truth = sim.truth()
    row = {
        "time_s": meas.time_s,
        "com_world": truth.com_world,
        "com_vel_world": truth.com_vel_world,
        "inclination_deg": math.degrees(truth.upper_body_inclination_rad),
        "contact_force_world": truth.contact_force_world,
        "sole_center_world": truth.sole_center_world,
        "push_force_world": sim.push_force_world(),
        "q": truth.q,
        "v": truth.v,
        "torque_nm": command.torque_nm,
        "ft_left": np.concatenate((meas.ft_left.force_n, meas.ft_left.torque_nm)),
        "ft_right": np.concatenate((meas.ft_right.force_n, meas.ft_right.torque_nm)),
        "gyro_rad_s": meas.gyro_rad_s,
        "accel_m_s2": meas.accel_m_s2,
        "controller_s": controller_s,
    }
    row.update(report_row(getattr(controller, "report", None)))
    return row


def has_fallen(row: dict[str, Any], com_height0_m: float, terrain: Terrain | None = None
               ) -> bool:
    """The upper body tilted past 45 deg, or the CoM sank below 60 % of its standing height
    above the ground under it (``terrain``'s; the floor at 0 without), or the simulated state
    is not finite (the physics diverged: the robot is lost)."""
    inclination, com = row["inclination_deg"], row["com_world"]
    if not (math.isfinite(inclination) and np.isfinite(com).all()):
        return True
    ground = 0.0 if terrain is None else terrain.height_at(float(com[0]), float(com[1]))
    return (inclination > FALL_INCLINATION_DEG
            or com[2] - ground < FALL_COM_HEIGHT_RATIO * com_height0_m)


@dataclass(frozen=True)
class _LoopResult:
    fell: bool
    wall_s: float  # wall-clock time from the first tick's start to the last tick's end
    simulated_s: float  # simulated time over the same ticks
    interrupted: bool = False  # Ctrl-C ended it
    diverged: bool = False  # the physics went non-finite

    @property
    def real_time_factor(self) -> float | None:
        """Simulated seconds per wall-clock second (``None`` if no tick ran)."""
        return self.simulated_s / self.wall_s if self.wall_s > 0 else None


def _loop(scenario: Scenario, sim: Simulator, controller, driver: GaitDriver, log: TickLog,
          n_ticks: int, com_height0: float, progress, observers: Sequence[TickObserver],
          recorder: VideoRecorder | None, pacer: WallClockPacer | None = None) -> _LoopResult:
    """The closed loop, tick by tick: whether the robot fell, and how long the loop took
    against the time it simulated (the ticks only: start-up and the summary excluded)."""
    report_every = max(1, round(0.1 / sim.control_period_s))
    clock = time.perf_counter
    sim_start = sim.time_s
    start = clock()
    if pacer is not None:
        pacer.start()
    try:
        fell = _ticks(scenario, sim, controller, driver, log.append, n_ticks, com_height0,
                      progress, observers, recorder, report_every, pacer)
    except KeyboardInterrupt:
        return _LoopResult(False, clock() - start, sim.time_s - sim_start, interrupted=True)
    return _LoopResult(fell, clock() - start, sim.time_s - sim_start, diverged=sim.diverged)


def _ticks(scenario, sim, controller, driver, append, n_ticks, com_height0, progress,
           observers, recorder, report_every, pacer) -> bool:
    """Run the ticks; whether the robot fell (the loop's last tick, then)."""
    clock = time.perf_counter
    for tick in range(n_ticks):
        meas = sim.measure()
        driver.update(controller, meas.time_s)
        t0 = clock()
        command = controller.compute(meas)
        row = tick_row(sim, meas, command, controller, clock() - t0)
        append(row)
        for observer in observers:
            observer.on_tick(row)
        if recorder is not None:
            recorder.capture()
        if has_fallen(row, com_height0, sim.terrain) or sim.diverged:
            return True  # the tick that fell is not stepped: it simulated nothing
        sim.step(command.torque_nm)
        if progress is not None and tick % report_every == 0:
            progress(sim.time_s, scenario.duration_s)
        if pacer is not None:
            pacer.end_tick()
    return False
