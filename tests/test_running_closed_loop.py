# SPDX-License-Identifier: Apache-2.0
"""The full humanoid runs in place in MuJoCo through the whole-body QP, with flight phases:
a short version of the run-in-place scenario."""

import numpy as np
from conftest import balance_loop

from gait.running_generator import RunCommand
from gait.step_plan import MoveCommand
from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario


def test_run_in_place_short_has_flights_and_lands_on_its_plan(tmp_path):
    """4 s: the launch and 8 running steps, each with a flight of at least 50 ms (both
    soles unloaded in the simulator), no fall, no QP failure, the feet within 2 cm of their
    planned landing points and the CoM within 2 cm of the gait's."""
    scenario = apply_overrides(load_scenario("run-in-place"),
                               ["duration_s=4.0", "criteria.min_steps=8"])
    result = run_scenario(scenario, out_dir=tmp_path)
    s = result.summary
    assert result.passed, s["criteria"]
    assert not s["fell"] and s["qp_failures"] == 0
    running = s["running"]
    assert running["flights"] >= 8
    assert running["flight_s_min"] >= 0.05
    assert running["peak_vertical_force_bw"] > 1.5  # a running gait's, not a walk's
    for step in s["steps"]:
        assert step["landing_error_m"] < 0.02
    # Fig. 15's traces: written for a run with flights
    assert tmp_path / "running.png" in write_plots(tmp_path)


def test_variable_gains_in_the_loop_drop_k_v_in_flight():
    """With ``gains = variable`` (Eq. 27 from the running gait's vertical acceleration) the
    controller's |K_v| in flight is below half its value in support, as in Fig. 16, and the
    robot runs on; with ``fixed`` (Eq. 28) K_v stays constant and K_x drops in flight."""
    logs = {}
    for design in ("variable", "fixed"):
        scenario = apply_overrides(load_scenario("run-in-place"),
                                   ["duration_s=2.2", f"stabilizer.gains={design}"])
        result = run_scenario(scenario)
        assert not result.summary["fell"] and result.summary["qp_failures"] == 0
        logs[design] = result.log
    for design, log in logs.items():
        running = log["time_s"] > 1.6  # past the launch
        flight = running & (log["gait_phase"] == 4)
        support = running & (log["gait_phase"] == 2)
        assert flight.sum() >= 50 and support.sum() >= 250
        k_v = np.abs(log["stab_k_v"])
        if design == "variable":
            assert k_v[flight].mean() < 0.6 * k_v[support].mean()
        else:
            np.testing.assert_allclose(k_v[flight], k_v[support].mean(), rtol=1e-9)
            assert log["stab_k_x"][flight].mean() < 0.7 * log["stab_k_x"][support].mean()


def test_run_then_walk_from_where_the_run_came_to_stand(spec, robot):
    """Running in place, stopped: the run lands and stands, and walking starts from there
    (a new walking generator on the feet as they are held): two runs of steps on the full
    robot, no fall, no QP failure, and walking steps after the running ones."""
    sim, controller = balance_loop(spec, robot)
    run_started = walk_started = False
    stood_s = None
    lowest_com = float("inf")
    for _ in range(round(5.5 / sim.control_period_s)):
        t = sim.time_s
        if not run_started and t >= 0.3:
            controller.start_running(RunCommand(0.0, 0.36, 0.06))
            run_started = True
        elif run_started and not walk_started and t >= 1.5 and controller.gait.running:
            controller.stop_walking()  # lands after the step in progress
        if run_started and not walk_started and t > 1.5 and not controller.gait.running:
            stood_s = stood_s if stood_s is not None else t
            if t >= stood_s + 0.3:
                controller.start_walking(MoveCommand(step_s=0.5, double_support_s=0.1))
                walk_started = True
        sim.step(controller.compute(sim.measure()).torque_nm)
        lowest_com = min(lowest_com, sim.truth().com_world[2])
    assert walk_started and controller.qp_failures == 0
    assert type(controller.gait).__name__ == "WalkingPatternGenerator"
    assert controller.gait.phase.index >= 4  # it walked several steps
    assert sim.truth().upper_body_inclination_rad < 0.1
    assert lowest_com > 0.8 * robot.com_world(robot.nominal_configuration())[2]


def test_walk_run_walk_driven_by_the_speed_command(tmp_path):
    """`run-forward` short, at 3.5 km/h: the robot walks from standing up to the walk-run
    speed (2.5 km/h), runs on from a walking step without standing, runs with flights,
    slows when stopped, walks on from a running step and comes to a stand: no fall, no QP
    failure, no stand between the walk and the run or the run and the walk, the step count
    going on through both handovers, the landings of the walking steps after the run within
    2 cm of their plan."""
    scenario = apply_overrides(load_scenario("run-forward"), [
        "gait.speed_kmh=3.5", "gait.stop_s=4.0", "duration_s=8.0", "criteria.min_steps=12"])
    result = run_scenario(scenario, out_dir=tmp_path)
    s, log = result.summary, result.log
    assert result.passed, s["criteria"]
    assert not s["fell"] and s["qp_failures"] == 0
    phase = log["gait_phase"]
    flight = np.flatnonzero(phase == 4)
    first_flight, last_flight = flight[0], flight[-1]
    walking = np.flatnonzero(phase == 1)  # double supports
    assert walking[0] < first_flight and walking[-1] > last_flight
    moving = slice(walking[0], walking[-1])
    assert not np.any(phase[moving] == 0), "stood between walking and running"
    assert phase[-1] == 0  # stands at the end
    # the step count goes on through the handovers, one step at a time
    assert set(np.diff(log["gait_step"]).tolist()) <= {0.0, 1.0}
    assert s["running"]["flights"] >= 5 and s["running"]["flight_s_min"] >= 0.05
    t_last = log["time_s"][last_flight]
    after = [step for step in s["steps"] if step["start_s"] > t_last]
    assert len(after) >= 4
    assert all(step["landing_error_m"] < 0.02 for step in after)
