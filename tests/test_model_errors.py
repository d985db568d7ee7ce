# SPDX-License-Identifier: Apache-2.0
"""The simulated robot's errors (masses, CoMs, friction, torque limits, six-axis bias,
latency) and a diverging simulation counted as a fall."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from models import get_robot_spec
from wbc.app.runner import has_fallen
from wbc.control.robot_model import RobotModel
from wbc.errors import ConfigError
from wbc.sim import ModelErrors, Simulator


@pytest.fixture(scope="module")
def robot():
    spec = get_robot_spec("biped130")
    return spec, RobotModel(spec)


def _sim(robot, **errors):
    spec, model = robot
    sim = Simulator(spec, model.joint_names, model_errors=ModelErrors(**errors))
    sim.reset(model.nominal_configuration())
    return sim


def test_body_masses_and_coms_are_drawn_within_their_bounds(robot):
    nominal = _sim(robot).model
    changed = _sim(robot, mass_error=0.1, com_offset_m=0.02, seed=4).model
    ratio = changed.body_mass[1:] / nominal.body_mass[1:]
    assert ratio.min() >= 0.9 and ratio.max() <= 1.1 and np.ptp(ratio) > 0.1
    np.testing.assert_allclose(changed.body_inertia[1:] / nominal.body_inertia[1:],
                               np.repeat(ratio[:, None], 3, axis=1), rtol=1e-12)
    offset = changed.body_ipos[1:] - nominal.body_ipos[1:]
    assert np.abs(offset).max() <= 0.02 and np.abs(offset).max() > 0.015
    # the derived constants follow: the whole robot's mass
    assert changed.body_subtreemass[1] == pytest.approx(changed.body_mass[1:].sum())
    again = _sim(robot, mass_error=0.1, com_offset_m=0.02, seed=4).model
    np.testing.assert_array_equal(again.body_mass, changed.body_mass)


def test_friction_and_torque_limits_change_in_the_simulated_robot_only(robot):
    sim = _sim(robot, friction=0.45, torque_limit_scale=0.8)
    assert np.all(sim.model.geom_friction[:, 0] == 0.45)
    nominal = _sim(robot)
    np.testing.assert_allclose(sim.actuator_torque_limits(),
                               0.8 * nominal.actuator_torque_limits())
    # the simulator holds a torque above the lowered limit at the limit
    torque = 0.95 * nominal.actuator_torque_limits()
    sim.step(torque)
    np.testing.assert_allclose(sim.data.qfrc_actuator[sim.state_map.mj_dof_index],
                               0.8 * nominal.actuator_torque_limits(), rtol=1e-9)


def test_the_six_axis_bias_is_added_to_both_sensors(robot):
    nominal, biased = _sim(robot), _sim(robot, ft_force_bias_n=(1, -2, 3),
                                        ft_torque_bias_nm=(0.1, 0.2, -0.3))
    a, b = nominal.measure(), biased.measure()
    for side in ("ft_left", "ft_right"):
        np.testing.assert_allclose(getattr(b, side).force_n - getattr(a, side).force_n,
                                   [1, -2, 3], atol=1e-9)
        np.testing.assert_allclose(getattr(b, side).torque_nm - getattr(a, side).torque_nm,
                                   [0.1, 0.2, -0.3], atol=1e-9)


def test_latency_sends_each_torque_k_ticks_late(robot):
    sim = _sim(robot, latency_ticks=2)
    index = sim._actuator_dof
    sent = []
    for k in range(6):
        sim.step(np.full(len(index), float(k + 1)))
        sent.append(float(sim.data.ctrl[index[0]]))
    assert sent == [1.0, 1.0, 1.0, 2.0, 3.0, 4.0]  # the first until the queue fills


@pytest.mark.parametrize("bad", [{"mass_error": 1.5}, {"friction": -0.1},
                                 {"latency_ticks": -1}, {"torque_limit_scale": 0.0},
                                 {"ft_force_bias_n": (1.0, 2.0)}])
def test_bad_errors_are_refused_naming_the_field(bad):
    with pytest.raises(ConfigError, match=next(iter(bad))):
        ModelErrors(**bad)


def test_a_diverging_simulation_is_flagged_and_a_non_finite_state_is_a_fall(robot):
    sim = _sim(robot)
    sim.data.qvel[:] = 1e30  # MuJoCo resets a simulation whose accelerations blow up
    sim.step(np.zeros(len(sim._actuator_dof)))
    assert sim.diverged
    assert sim.data.warning[mujoco.mjtWarning.mjWARN_BADQVEL].number > 0
    row = {"inclination_deg": math.nan, "com_world": np.array([0.0, 0.0, 0.7])}
    assert has_fallen(row, 0.7)
    row = {"inclination_deg": 1.0, "com_world": np.array([0.0, math.nan, 0.7])}
    assert has_fallen(row, 0.7)
    assert not has_fallen({"inclination_deg": 1.0, "com_world": np.array([0, 0, 0.7])}, 0.7)
