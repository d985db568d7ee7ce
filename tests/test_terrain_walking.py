# SPDX-License-Identifier: Apache-2.0
"""Walking off the flat floor: the generator's horizontal swing window, the swing progress it
reports, the touchdown's hold on uneven ground, and the terrain scenarios closed loop on the
full humanoid in MuJoCo (stairs up and down, a slope, an unseen drop with a push after it,
unknown rough ground), each against its musts: no fall, no QP failure, landings within 2 cm."""

from dataclasses import replace

import numpy as np
import pytest
from conftest import balance_loop

from gait.generator import PatternParams, WalkingPatternGenerator
from gait.step_plan import MoveCommand
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.control.measurement import ForceTorque
from wbc.control.supervisors.touchdown import Touchdown

DT = 0.001
PARAMS = PatternParams(total_mass_kg=49.9, foot_mass_kg=1.6, com_height_m=0.743)
FEET = np.array([[0.0, 0.08, 0.0], [0.0, -0.08, 0.0]])
STEPS = MoveCommand(forward_speed_m_s=0.25, step_s=1.0, double_support_s=0.2)


def _swings(params: PatternParams, seconds: float = 3.5):
    """Per tick of a walk: the swinging foot's index, progress, x and z (NaN standing)."""
    gen = WalkingPatternGenerator(params, DT, FEET, np.zeros(2))
    gen.start(STEPS, "left")
    rows = []
    for _ in range(round(seconds / DT)):
        ref = gen.reference()
        swinging = np.flatnonzero(~np.isnan(ref.swing_progress))
        if swinging.size:
            k = int(swinging[0])
            rows.append((k, ref.swing_progress[k], ref.feet_pos_m[k, 0], ref.feet_pos_m[k, 2],
                         ref.contact[k]))
        gen.step()
    return rows


def test_a_swing_moves_horizontally_only_within_its_window():
    rows = _swings(replace(PARAMS, swing_horizontal_window=(0.2, 0.7)))
    default = _swings(PARAMS)
    assert len(rows) == len(default) > 1000
    for (k, s, x, z, contact), (_, s0, x0, z0, _) in zip(rows, default):
        assert s == s0 and not contact  # the progress a swing reports: the same either way
        assert z == pytest.approx(z0)  # the height is the generator's own
    swing = [(s, x) for k, s, x, z, c in rows[:700]]  # the first swing
    start_x, end_x = swing[0][1], swing[-1][1]
    before = [x for s, x in swing if s < 0.2 - 1e-9]
    after = [x for s, x in swing if s > 0.7 + 1e-9]
    assert np.ptp(before) < 1e-9 and np.allclose(after, end_x)  # at rest outside the window
    assert abs(end_x - start_x) > 0.1  # and it did step
    moving = [x for s, x in swing if 0.3 < s < 0.6]
    assert np.all(np.diff(moving) > 0)


def test_swing_progress_runs_from_lift_off_to_touchdown():
    rows = _swings(PARAMS)
    first = [s for k, s, *_ in rows if k == rows[0][0]][:800]
    assert first[0] == pytest.approx(0.0, abs=2e-3) and max(first) == pytest.approx(1.0, abs=2e-3)
    assert np.all(np.diff(first[:700]) > 0)


@pytest.fixture
def uneven(spec, robot):
    """A standing controller told the floor is not flat, its right foot in the air, and the
    plan's tick that puts it down."""
    sim, ctrl = balance_loop(spec, robot, ticks=5)
    td = ctrl.touchdown
    ctrl.touchdown = Touchdown(td.n_feet, td.corner_rows, td.dt, td.touchdown_force_n,
                               td.touchdown_height_m, td.late_touchdown_max_s, flat_floor=False,
                               settle_s=0.03)
    ctrl.touchdown.reset(list(td.holds))
    ctrl.touchdown.contact[1] = False
    ref = replace(ctrl.gait.reference(), contact=np.array([True, True]))
    return ctrl, ref, sim.measure()


def test_off_a_flat_floor_a_landed_foot_is_held_where_it_settles_then_stays(uneven):
    ctrl, ref, meas = uneven
    loaded = replace(meas, ft_right=ForceTorque(np.array([0.0, 0.0, 150.0]), np.zeros(3)))
    pose = [p.copy() for p in ctrl.dynamics.foot_pose]
    td = ctrl.touchdown
    settle_s = td.settle_s
    for tick in range(round(2 * settle_s / DT)):
        pose[1].translation = pose[1].translation + np.array([0.0, 0.0, -0.001])  # sinking
        td.update(ref, loaded, pose)
        held = td.holds[1].translation[2]
        if tick * DT <= settle_s - 1e-9:  # followed while it settles, at its height (not 0)
            assert held == pytest.approx(pose[1].translation[2]) and 1 in td.retaken
        else:  # then held where it settled
            assert held == pytest.approx(pose[1].translation[2] + (tick - settle_s / DT) * 0.001,
                                         abs=1.5e-3) and 1 not in td.retaken
    assert held < -0.02


def test_off_a_flat_floor_an_early_landing_is_judged_from_the_planned_foothold(uneven):
    ctrl, ref, meas = uneven
    td = ctrl.touchdown
    loaded = replace(meas, ft_right=ForceTorque(np.array([0.0, 0.0, 150.0]), np.zeros(3)))
    swinging = replace(ref, contact=np.array([True, False]),
                       feet_pos_m=ref.feet_pos_m + np.array([0.0, 0.0, 0.155]),
                       feet_vel_m_s=ref.feet_vel_m_s - np.array([0.0, 0.0, 0.2]),
                       landing_z_m=np.array([0.0, 0.15]))  # 5 mm above a 15 cm tread
    td.update(swinging, loaded, ctrl.dynamics.foot_pose)
    assert td.contact[1]  # within touchdown_height_m of the tread: it landed
    high = replace(swinging, landing_z_m=np.array([0.0, 0.0]))  # planned on the floor
    td.contact[1] = False
    td._early[1] = False
    td.update(high, loaded, ctrl.dynamics.foot_pose)
    assert not td.contact[1]  # 15.5 cm above its foothold: not landing yet


MUSTS = {  # scenario -> (criteria that must hold besides no fall and no QP failure)
    "stairs-up": ("max_landing_error_m",),
    "stairs-down": ("max_landing_error_m",),
    "slope": ("max_landing_error_m", "min_distance_m"),
    "step-down": ("max_landing_error_m", "max_height_estimate_error_m"),
    "rough-ground": ("max_landing_error_m", "min_distance_m", "max_height_estimate_error_m"),
}


@pytest.mark.parametrize("name", sorted(MUSTS))
def test_the_terrain_scenarios_pass_closed_loop(name):
    result = run_scenario(load_scenario(name))
    s = result.summary
    assert not s["fell"], name
    assert s["criteria"]["max_qp_failures"]["value"] == 0
    for criterion in MUSTS[name]:
        assert s["criteria"][criterion]["passed"], (criterion, s["criteria"][criterion])
    assert s["criteria"]["max_landing_error_m"]["limit"] == 0.02
    feet_z = result.log["sole_center_world"][-1, :, 2]
    terrain = load_scenario(name).terrain()
    for k in range(2 if name != "rough-ground" else 0):  # the feet end on the ground there
        x, y = result.log["sole_center_world"][-1, k, :2]  # (rough: a sole may rest across
        assert feet_z[k] == pytest.approx(terrain.height_at(x, y), abs=3e-3)  # two patches)
    if name == "stairs-up":
        assert feet_z.min() == pytest.approx(0.6, abs=3e-3)  # four risers up
    if name == "stairs-down":
        assert feet_z.max() == pytest.approx(-0.6, abs=3e-3)


def test_rough_ground_of_another_seed_passes_too():
    scenario = apply_overrides(load_scenario("rough-ground"), ["terrain.rough.seed=3"])
    result = run_scenario(scenario)
    assert result.passed, result.summary["criteria"]


def test_terrain_given_to_a_controller_that_assumes_a_flat_floor_is_refused(robot):
    from wbc.control.controller import BalanceController, BalanceParams
    from wbc.errors import ConfigError

    terrain = load_scenario("stairs-up").terrain()
    with pytest.raises(ConfigError, match="contact.flat_floor = false"):
        BalanceController(robot, BalanceParams(), None, DT, terrain=terrain)


def test_a_changed_landing_stays_within_the_ground_its_sole_rests_on():
    """The generator's virtual push that moves a step forward by more than 5 cm (its own test,
    tests/test_gait_generator.py), with the landing allowed 1 cm forward (a tread's edge): the
    step changes by at most that much along its heading."""
    import test_gait_generator as tg

    params = PatternParams(total_mass_kg=49.9, foot_mass_kg=1.6, com_height_m=0.743)
    for run, most in ((None, None), ((0.02, 0.01), 0.01)):
        gen = WalkingPatternGenerator(params, DT, tg.FEET, np.zeros(2))
        gen.landing_run = None if run is None else (lambda pose, lateral, run=run: run)
        gen.start(MoveCommand(step_s=0.5, double_support_s=0.1))
        moment = np.array([200.0 * params.pendulum_height_m, 0.0])
        for _ in range(4500):
            gen.step(moment if 3.2 <= gen.time_s < 3.3 else None)
        forward = max(c["landing_change_m"][0] for c in gen.step_changes)
        if most is None:
            assert forward > 0.05  # free: the push moves the step well forward
        else:
            assert forward <= most + 1e-6


def test_a_push_on_the_stairs_is_caught_without_a_step_across_an_edge():
    """200 N from behind for 100 ms on the first tread: the step search moved the landing
    +50 mm onto the next riser's edge and the robot fell, before its changes were kept on the
    tread the sole rests on."""
    scenario = apply_overrides(load_scenario("stairs-up"), [
        "push.force_n=200", "push.start_s=3.4", "push.duration_s=0.1"])
    result = run_scenario(scenario)
    assert result.passed, result.summary["criteria"]
    assert result.summary["walking"]["step_changes"]  # it did change a step, within the tread
