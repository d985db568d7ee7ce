# SPDX-License-Identifier: Apache-2.0
"""Touchdown from the six-axis sensors, early or late: a foot the plan puts down while its
sensor feels nothing keeps swinging down (its corners carry no force) until it is loaded, or
for ``late_touchdown_max_s`` at most; a loaded one is held where it landed."""

from dataclasses import replace

import numpy as np
import pytest
from conftest import balance_loop

from wbc.control.measurement import ForceTorque

AIR = ForceTorque(np.zeros(3), np.zeros(3))
LOADED = ForceTorque(np.array([0.0, 0.0, 150.0]), np.zeros(3))


@pytest.fixture
def planned_down(spec, robot):
    """A standing controller whose right foot is in the air, and the plan's next tick, which
    puts both feet down."""
    sim, ctrl = balance_loop(spec, robot, ticks=5)
    ctrl.touchdown.contact[1] = False
    ref = replace(ctrl.gait.reference(), contact=np.array([True, True]))
    return ctrl, ref, sim.measure()


def _right_corners(ctrl):
    touchdown = ctrl.touchdown
    return touchdown.corner_active[touchdown.corner_rows[1]]


def _contact(ctrl, ref, meas):
    ctrl.touchdown.update(ref, meas, ctrl.dynamics.foot_pose)
    return ctrl.touchdown.contact.copy()


def test_a_late_foot_keeps_swinging_down_until_its_sensor_feels_the_ground(planned_down):
    ctrl, ref, meas = planned_down
    air = replace(meas, ft_right=AIR)
    for _ in range(10):
        contact = _contact(ctrl, ref, air)
        assert contact.tolist() == [True, False]
        assert not _right_corners(ctrl).any()  # no force on a foot in the air
    # its target: below the planned landing, straight down
    touchdown, targets = ctrl.touchdown, ctrl.targets
    targets.write_feet(ctrl.qp, ctrl.dynamics, ref, contact, touchdown.late_s, touchdown.holds)
    assert targets.target_pos[1][2] == pytest.approx(ref.feet_pos_m[1][2]
                                                     - ctrl.p.supervisors.late_touchdown_depth_m)
    np.testing.assert_allclose(targets.target_pos[1][:2], ref.feet_pos_m[1][:2])
    # loaded: down, and held where it is
    contact = _contact(ctrl, ref, replace(meas, ft_right=LOADED))
    assert contact.tolist() == [True, True] and _right_corners(ctrl).all()
    np.testing.assert_allclose(ctrl.foot_targets[1].translation[:2],
                               ctrl.dynamics.foot_pose[1].translation[:2])


def test_a_late_foot_is_taken_as_down_after_the_longest_wait(planned_down):
    ctrl, ref, meas = planned_down
    air = replace(meas, ft_right=AIR)
    ticks = round(ctrl.p.supervisors.late_touchdown_max_s / ctrl.dt)
    states = [_contact(ctrl, ref, air)[1] for _ in range(ticks + 1)]
    assert not any(states[:ticks]) and states[ticks]


def test_a_foot_loaded_at_its_planned_touchdown_is_down_at_once(planned_down):
    ctrl, ref, meas = planned_down
    contact = _contact(ctrl, ref, replace(meas, ft_right=LOADED))
    assert contact.tolist() == [True, True]


def test_without_a_wait_the_plan_is_taken_as_it_is(planned_down):
    ctrl, ref, meas = planned_down
    ctrl.touchdown.late_touchdown_max_s = 0.0
    contact = _contact(ctrl, ref, replace(meas, ft_right=AIR))
    assert contact.tolist() == [True, True]
