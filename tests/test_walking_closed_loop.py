# SPDX-License-Identifier: Apache-2.0
"""The full humanoid walks in MuJoCo through the whole-body QP, following the CasADi gait
generator: short versions of the walking scenarios."""

import numpy as np
import pytest

from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario


def _run(name, *overrides):
    return run_scenario(apply_overrides(load_scenario(name), list(overrides)))


def test_walk_in_place_short():
    result = _run("walk-in-place", "duration_s=4.0", "criteria.min_steps=6")
    s = result.summary
    assert result.passed, s["criteria"]
    assert not s["fell"] and s["qp_failures"] == 0
    assert len(s["steps"]) >= 6
    for step in s["steps"]:
        assert step["width_m"] == pytest.approx(0.16, abs=0.01)
        assert abs(step["length_m"]) < 0.01
        assert step["landing_error_m"] < 0.02
    assert s["walking"]["com_tracking_max_m"] < 0.02


def test_walk_forward_at_the_papers_speed_then_stop():
    """1.55 km/h: 0.215 m steps once the speed has ramped up; then it slows down and stands
    with the feet side by side."""
    result = _run("walk-forward", "duration_s=6.5", "gait.stop_s=3.2", "criteria.min_steps=8")
    s, log = result.summary, result.log
    assert result.passed, s["criteria"]
    lengths = [step["length_m"] for step in s["steps"]]
    assert max(lengths) == pytest.approx(1.55 / 3.6 * 0.5, abs=0.01)
    assert log["gait_phase"][-1] == 0  # standing again
    feet = log["sole_center_world"][-1]
    assert abs(feet[0, 0] - feet[1, 0]) < 0.01
    assert np.linalg.norm(log["com_vel_world"][-1, :2]) < 0.05
    assert s["walking"]["max_landing_error_m"] < 0.02
    assert s["walking"]["com_tracking_max_m"] < 0.02


def test_a_standing_model_pendulum_is_handed_to_the_gait_when_walking_starts(spec, robot):
    """Pushed while standing, the controller's model pendulum is displaced (Eq. 3); walking
    hands that displacement to the gait generator (whose pendulum M_virtual moves from then
    on): the CoM reference stays where it was and the controller's pendulum is at zero."""
    from conftest import balance_loop

    from gait.step_plan import MoveCommand
    from wbc.sim.push import Push

    sim, ctrl = balance_loop(spec, robot, (Push(force_n=120.0, start_s=0.1, duration_s=0.1),),
                             300)
    displaced = ctrl.pendulum.x.copy()
    assert np.linalg.norm(displaced) > 1e-3, "the push displaced the model pendulum"
    before = ctrl.com_ref[:2].copy()
    ctrl.start_walking(MoveCommand(step_s=0.5, double_support_s=0.1))
    sim.step(ctrl.compute(sim.measure()).torque_nm)
    np.testing.assert_allclose(ctrl.pendulum.x, 0.0)
    # one tick later the reference has moved by at most that tick's motion
    assert np.linalg.norm(ctrl.com_ref[:2] - before) < 1e-3


def test_walk_forward_at_3_kmh_then_stop():
    """3.0 km/h (the issue's walking speed): 0.30 m steps of 0.36 s once the speed has
    ramped up, feet and CoM within 2 cm of the plan, then a stop with the feet side by side."""
    result = _run("walk-forward", "gait.speed_kmh=3.0", "duration_s=8.5", "gait.stop_s=5.0",
                  "criteria.min_steps=12")
    s, log = result.summary, result.log
    assert result.passed, s["criteria"]
    assert not s["fell"] and s["qp_failures"] == 0
    lengths = [step["length_m"] for step in s["steps"]]
    assert max(lengths) == pytest.approx(0.30, abs=0.01)
    assert log["gait_phase"][-1] == 0  # standing again


def test_walk_turn_turns_at_the_commanded_rate():
    """``walk-turn`` shortened to 7 s: 0.8 km/h turning at 15 deg/s; the base's heading turns
    at that rate once walking (from the simulator's true orientation)."""
    from scipy.spatial.transform import Rotation

    result = _run("walk-turn", "duration_s=7.0", "criteria.min_steps=10")
    s, log = result.summary, result.log
    assert result.passed, s["criteria"]
    yaw = np.unwrap(Rotation.from_quat(log["q"][:, 3:7]).as_euler("xyz")[:, 2])
    t = log["time_s"]
    i, j = np.searchsorted(t, 2.0), t.size - 1
    rate = np.degrees(yaw[j] - yaw[i]) / (t[j] - t[i])
    assert rate == pytest.approx(15.0, rel=0.05)
    assert s["walking"]["max_landing_error_m"] < 0.02
