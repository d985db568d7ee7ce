# SPDX-License-Identifier: Apache-2.0
"""A push handed to the walking generator at once (``absorb_push``): with a divergent
component far off its gait the step search answers on that tick -- the double support in
progress ends, the swing foot lifts, the landing moves with the push -- and with a small one
nothing about the step changes (the ZMP within the sole takes it). In closed loop it is the
integrated controller's quicker step, and a push it does not need (100 N) is not handed over."""

from dataclasses import replace

import numpy as np
import pytest

from gait.generator import PatternParams, WalkingPatternGenerator
from gait.step_plan import MoveCommand
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario

DT = 0.001
PARAMS = PatternParams(total_mass_kg=49.9, foot_mass_kg=1.6, com_height_m=0.743)
FEET = np.array([[0.0, 0.08, 0.0], [0.0, -0.08, 0.0]])


def _walking_in_place_at_a_double_support():
    """A generator walking in place, two ticks into a double support (after a few steps)."""
    gen = WalkingPatternGenerator(PARAMS, DT, FEET, np.zeros(2))
    gen.start(MoveCommand(step_s=0.5, double_support_s=0.1))
    while not (gen.phase.index >= 4 and gen.tick - gen.phase.start_tick == 2):
        gen.step()
    return gen


def _push(gen, speed_m_s):
    """Hand over a push from behind that left the CoM moving ``speed_m_s`` faster (m/s)."""
    phase = gen.phase
    before = (phase.ds_s, phase.ss_s, phase.landing.copy())
    gen.absorb_push(np.zeros(2), np.array([speed_m_s, 0.0]))
    return before


def test_a_large_push_cuts_the_double_support_and_moves_the_landing_on_that_tick():
    gen = _walking_in_place_at_a_double_support()
    ds, ss, landing = _push(gen, 0.5)  # 0.14 m of divergent component
    phase, swing = gen.phase, 1 - gen.phase.support
    assert len(gen.step_changes) >= 1 and gen.step_changes[0]["time_s"] == pytest.approx(gen.time_s)
    assert phase.ds_s == pytest.approx(2 * DT)  # the double support ends now
    assert phase.ds_s < ds
    assert phase.ss_s >= PARAMS.min_single_support_s - DT / 2
    assert phase.duration_s < ds + ss  # and the touchdown comes sooner
    assert phase.landing[swing, 0] - landing[swing, 0] > 0.1  # forward, with the push
    # the swing foot is off the ground from the next tick on
    gen.step()
    ref = gen.reference()
    assert not ref.contact[swing] and ref.phase == "single"


def test_a_small_push_leaves_the_step_as_it_was():
    gen = _walking_in_place_at_a_double_support()
    ds, ss, landing = _push(gen, 0.05)  # 14 mm: the ZMP within the sole takes it
    assert gen.step_changes == []
    assert (gen.phase.ds_s, gen.phase.ss_s) == (ds, ss)
    np.testing.assert_array_equal(gen.phase.landing, landing)


def test_the_pushed_model_carries_the_push():
    """The model's CoM moves and its velocity changes by what was handed over (the pendulum
    carries its share of them), the feet's part untouched."""
    gen = _walking_in_place_at_a_double_support()
    before = gen.reference()
    gen.absorb_push(np.array([0.02, 0.01]), np.array([0.3, -0.1]))
    after = gen.reference()
    np.testing.assert_allclose(after.com_vel_m_s[:2] - before.com_vel_m_s[:2], [0.3, -0.1],
                               atol=1e-12)
    np.testing.assert_allclose(after.com_m[:2] - before.com_m[:2], [0.02, 0.01], atol=1e-12)
    np.testing.assert_array_equal(after.feet_pos_m, before.feet_pos_m)


def _pushed_mid_swing(speed_m_s, **params):
    """A generator walking in place pushed from behind in the middle of a single support
    (``params``: PatternParams fields), run to the next step's second tick."""
    gen = WalkingPatternGenerator(replace(PARAMS, **params), DT, FEET, np.zeros(2))
    gen.start(MoveCommand(step_s=0.5, double_support_s=0.1))
    while not (gen.phase.index >= 4 and gen.tick - gen.phase.start_tick == 250):
        gen.step()
    index = gen.phase.index
    gen.absorb_push(np.zeros(2), np.array([speed_m_s, 0.0]))
    while not (gen.phase.index == index + 1 and gen.tick - gen.phase.start_tick == 1):
        gen.step()
    return gen, index


def test_a_step_that_cannot_catch_a_push_is_followed_by_one_without_double_support():
    """Mid-swing the double support is gone; the pushed step lands at its limit and the
    boundary is still missed, so the next step changes at its start and its swing foot lifts
    as soon as the other has landed."""
    gen, index = _pushed_mid_swing(1.0)  # 0.28 m of divergent component
    changes = {c["step_index"]: c for c in gen.step_changes}
    assert changes[index]["double_support_cut"] is False  # mid-swing: nothing to cut
    assert changes[index + 1]["double_support_cut"] is True
    phase = gen.phase
    assert phase.ds_s == pytest.approx(DT)
    assert not gen.reference().contact[1 - phase.support]  # the swing foot is off already
    kept, _ = _pushed_mid_swing(1.0, step_change_cuts_double_support=False)
    assert kept.phase.ds_s == pytest.approx(0.1)
    assert kept.reference().contact.all()  # still in its double support


def test_a_step_that_caught_its_push_leaves_the_next_double_support():
    gen, index = _pushed_mid_swing(0.15)
    assert {c["step_index"] for c in gen.step_changes} == {index}
    assert gen.phase.ds_s == pytest.approx(0.1)


def _stopping_at_a_double_support():
    """A generator walking in place told to stop: two ticks into the step that is to end
    the walk (it puts the feet side by side)."""
    gen = _walking_in_place_at_a_double_support()
    gen.stop()
    index = gen.phase.index
    while not (gen.phase.index == index + 1 and gen.tick - gen.phase.start_tick == 2):
        gen.step()
    assert gen.phase.kind == "walk" and gen.phase.ends_walk
    return gen


def _walk_to_the_stand(gen):
    kinds = [gen.phase.kind]
    while gen.phase.kind != "stand":
        gen.step()
        if gen.phase.kind != kinds[-1] or gen.tick == gen.phase.start_tick:
            kinds.append(gen.phase.kind)
    return kinds, gen.phase.feet


def test_a_push_on_the_last_step_of_a_walk_adds_a_step_that_puts_the_feet_side_by_side():
    gen = _stopping_at_a_double_support()
    _push(gen, 0.5)
    swing = 1 - gen.phase.support
    assert gen.phase.landing[swing, 0] - gen.phase.feet[gen.phase.support, 0] > 0.2
    assert not gen.phase.ends_walk  # the caught step no longer ends the walk
    kinds, feet = _walk_to_the_stand(gen)
    assert kinds[:3] == ["walk", "walk", "terminal"]
    assert abs(feet[0, 0] - feet[1, 0]) < 0.01  # side by side, the nominal width apart
    assert abs(feet[0, 1] - feet[1, 1]) == pytest.approx(PARAMS.width_m, abs=0.01)


@pytest.mark.parametrize("two_step_search", [False, True])
def test_a_last_step_that_changes_at_its_start_adds_a_step_too(two_step_search):
    """Told to stop, pushed mid-swing of the step before the last one: that step lands at
    its limit, the last one changes at its start (its double support cut) by more than
    ``last_step_change_m``, and the walk goes on one more step to put the feet side by side
    (the start's second boundary solve must not make it the last step again). With the
    two-step search the last step starts from its plan instead, well ahead of the support
    foot, and changes from there."""
    gen = WalkingPatternGenerator(replace(PARAMS, two_step_search=two_step_search), DT, FEET,
                                  np.zeros(2))
    gen.start(MoveCommand(step_s=0.5, double_support_s=0.1))
    while not (gen.phase.index >= 4 and gen.tick - gen.phase.start_tick == 250):
        gen.step()
    gen.stop()
    index = gen.phase.index
    gen.absorb_push(np.zeros(2), np.array([1.0, 0.0]))
    while gen.phase.index == index:
        gen.step()
    changes = {c["step_index"]: c for c in gen.step_changes}
    assert changes[index + 1]["double_support_cut"]
    if two_step_search:
        assert changes[index]["steps_ahead"] == 2
        support = gen.phase.support
        assert (gen.phase.landing[1 - support, 0] - gen.phase.feet[support, 0]
                > PARAMS.last_step_change_m)
    else:
        assert (np.linalg.norm(changes[index + 1]["landing_change_m"])
                > PARAMS.last_step_change_m)
    assert not gen.phase.ends_walk and gen.phase.walks_on
    kinds, feet = _walk_to_the_stand(gen)
    assert kinds[:3] == ["walk", "walk", "terminal"]
    assert abs(feet[0, 0] - feet[1, 0]) < 0.01
    assert abs(feet[0, 1] - feet[1, 1]) == pytest.approx(PARAMS.width_m, abs=0.01)


def test_a_stop_on_the_tick_a_step_changed_at_its_start_still_adds_a_step():
    """Pushed mid-swing, not yet stopping: the next step changes at its start (its landing
    moved by more than ``last_step_change_m``), and a stop asked for on that same tick (the
    standing step-out asks for it as the walk's steps begin to catch the push) does not make
    that step the last one: the feet would end a step length apart (``stand-step-out`` at
    320 N ended its walk with them 0.3 m apart). The walk goes on and ends with the feet side
    by side."""
    gen = WalkingPatternGenerator(PARAMS, DT, FEET, np.zeros(2))
    gen.start(MoveCommand(step_s=0.5, double_support_s=0.1))
    while not (gen.phase.index >= 4 and gen.tick - gen.phase.start_tick == 250):
        gen.step()
    index = gen.phase.index
    gen.absorb_push(np.zeros(2), np.array([1.2, 0.0]))
    while gen.phase.index == index:  # to the next step's first tick
        gen.step()
    assert gen.tick == gen.phase.start_tick
    changes = {c["step_index"]: c for c in gen.step_changes}
    assert np.linalg.norm(changes[gen.phase.index]["landing_change_m"]) > PARAMS.last_step_change_m
    gen.stop()
    assert not gen.phase.ends_walk
    kinds, feet = _walk_to_the_stand(gen)
    assert kinds[:2] == ["walk", "walk"] and "terminal" in kinds  # a step more, at least
    assert abs(feet[0, 0] - feet[1, 0]) < 0.01
    assert abs(feet[0, 1] - feet[1, 1]) == pytest.approx(PARAMS.width_m, abs=0.01)


def test_without_a_push_the_last_step_ends_the_walk():
    gen = _stopping_at_a_double_support()
    kinds, feet = _walk_to_the_stand(gen)
    assert kinds[:2] == ["walk", "terminal"]
    assert abs(feet[0, 0] - feet[1, 0]) < 0.01


def test_the_controller_hands_over_a_push_and_not_a_one_tick_spike():
    """A push's error grows a few millimetres a tick and is handed to the gait on the first
    tick beyond ``step_at_once_dcm_error_m``; a divergent component 0.12 m off for one tick (a
    bouncing stance foot's impact put such a spike into the estimated velocity) rose faster
    than ``step_at_once_max_rise_m`` and is not; a jump that stays is, once it has lasted
    ``step_at_once_glitch_ticks`` (3) ticks more."""
    from types import SimpleNamespace

    from wbc.control.balance_params import SupervisorParams
    from wbc.control.supervisors import StepAtOnce

    gen = _walking_in_place_at_a_double_support()
    omega = gen.omega
    p = SupervisorParams()
    host = StepAtOnce(True, p.step_at_once_dcm_error_m, p.step_at_once_max_rise_m,
                      p.step_at_once_glitch_ticks, omega)
    host.reset()
    host._last_error_m = 0.0
    gaits = SimpleNamespace(walking=gen)

    def tick(k, error_y_m):
        host.update(SimpleNamespace(time_s=k * DT), np.zeros(2),
                    np.array([0.0, error_y_m * omega]), gaits)
        return len(host.records)

    assert [tick(k, e) for k, e in enumerate([0.01, 0.12, 0.01, 0.01])] == [0, 0, 0, 0]
    # a push: 15 mm a tick, handed over on the first tick beyond 60 mm
    assert [tick(k, e) for k, e in enumerate([0.025, 0.04, 0.055, 0.07], 4)] == [0, 0, 0, 1]
    assert host.records[0]["dcm_error_m"][1] == pytest.approx(0.07)
    # a jump that stays: handed over three ticks after it
    assert [tick(k, e) for k, e in enumerate([0.0, 0.12, 0.12, 0.12, 0.12], 8)] == [1, 1, 1, 1, 2]
    assert host.records[1]["time_s"] == pytest.approx(12 * DT)


def test_a_push_already_beyond_the_threshold_on_the_first_walking_tick_is_handed_over():
    """Off a walk (standing) the step at once keeps no last error: on the first walking tick
    there is no rise to judge, and an error already beyond ``step_at_once_dcm_error_m`` goes
    to the gait on that tick instead of waiting as a glitch."""
    from types import SimpleNamespace

    from wbc.control.balance_params import SupervisorParams
    from wbc.control.supervisors import StepAtOnce

    standing = WalkingPatternGenerator(PARAMS, DT, FEET, np.zeros(2))
    assert standing.phase.kind == "stand"
    gen = _walking_in_place_at_a_double_support()
    p = SupervisorParams()
    host = StepAtOnce(True, p.step_at_once_dcm_error_m, p.step_at_once_max_rise_m,
                      p.step_at_once_glitch_ticks, gen.omega)
    host._last_error_m = 0.07  # an error that grew smoothly: walking, it would be handed over
    x_err, xdot_err = np.zeros(2), np.array([0.07 * gen.omega, 0.0])
    host.update(SimpleNamespace(time_s=0.0), x_err, xdot_err, SimpleNamespace(walking=standing))
    assert host.records == []  # standing: the step-out's, not the step at once's
    host.update(SimpleNamespace(time_s=DT), x_err, xdot_err, SimpleNamespace(walking=gen))
    assert len(host.records) == 1


def _push_in_place(force_n, *overrides):
    scenario = apply_overrides(load_scenario("push-in-place"),
                               ["duration_s=5.2", f"push.force_n={force_n}", *overrides])
    return run_scenario(scenario)


def test_in_closed_loop_the_step_changes_sooner_and_a_small_push_is_not_handed_over():
    """280 N from behind at the start of a double support: handed over, the step changes
    within 70 ms of the push (148 ms without: the README's ablation), and the robot recovers;
    100 N is not handed over."""
    now = _push_in_place(280.0)
    s = now.summary
    assert not s["fell"] and s["criteria"]["recover_within_s"]["passed"], s["criteria"]
    first = s["walking"]["step_changes"][0]
    assert first["time_s"] - 3.2 < 0.07
    late = _push_in_place(280.0, "supervisors.step_at_once=false")
    assert late.summary["walking"]["step_changes"][0]["time_s"] - 3.2 > 0.1
    calm = _push_in_place(100.0)
    assert not calm.summary["walking"].get("step_changes")
