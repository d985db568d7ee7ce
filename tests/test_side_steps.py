# SPDX-License-Identifier: Apache-2.0
"""Side pushes: the legs never cross. A push toward the stance foot's side cannot be caught
by the swing foot crossing over: it lands no closer to the stance foot than
``min_width_m`` (its trajectory too), and the step after it, of the other foot, goes outward
-- the inward step done as two steps. In closed loop, a side push's steps keep the feet apart."""

import numpy as np

from gait.generator import PatternParams, WalkingPatternGenerator
from gait.step_plan import MoveCommand
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario

DT = 0.001
PARAMS = PatternParams(total_mass_kg=49.9, foot_mass_kg=1.6, com_height_m=0.743)
FEET = np.array([[0.0, 0.08, 0.0], [0.0, -0.08, 0.0]])


def _lateral_gap(ref, support):
    """The swing foot's lateral distance from the support foot (m), outward positive."""
    side = 1.0 if support == 1 else -1.0  # the swing foot belongs on this side (+y: left)
    return side * (ref.feet_pos_m[1 - support, 1] - ref.feet_pos_m[support, 1])


def test_a_push_toward_the_stance_side_lands_beside_it_and_the_other_foot_steps_out():
    gen = WalkingPatternGenerator(PARAMS, DT, FEET, np.zeros(2))
    gen.start(MoveCommand(step_s=0.5, double_support_s=0.1))
    # on to a step on the right foot, the left one swinging, 20 ms into its single support
    while not (gen.phase.kind == "walk" and gen.phase.index >= 4 and gen.phase.support == 1
               and gen.tick - gen.phase.start_tick == round((gen.phase.ds_s + 0.02) / DT)):
        gen.step()
    pushed = gen.phase.index
    gen.absorb_push(np.zeros(2), np.array([0.0, -0.45]))  # toward its right: the stance side
    assert gen.step_changes, "the push must change the step"
    gaps, next_landing = [], None
    while gen.phase.index <= pushed + 1:
        ref = gen.reference()
        if gen.phase.kind == "walk" and not ref.contact.all():
            gaps.append(_lateral_gap(ref, gen.phase.support))
        if gen.phase.index == pushed + 1 and next_landing is None:
            next_landing = gen.phase.landing[gen.phase.support ^ 1].copy()
            stance_y = gen.phase.feet[gen.phase.support, 1]
        gen.step()
    assert min(gaps) >= PARAMS.min_width_m - 1e-9
    # the pushed step's left foot landed inward, at the limit, not across
    left_y, right_y = gen.phase.feet[0, 1], FEET[1, 1]
    assert left_y - right_y >= PARAMS.min_width_m - 1e-9
    assert left_y - right_y < PARAMS.width_m - 0.02
    # and the right foot then steps out to its right, beyond the nominal width
    assert stance_y - next_landing[1] > PARAMS.width_m


def test_in_closed_loop_side_pushes_keep_the_feet_apart():
    """120 N toward the robot's left and right while walking in place: no fall, and in every
    single support the feet's centres stay ``min_width_m`` apart sideways (5 mm of tracking)."""
    for direction in (90.0, 270.0):
        scenario = apply_overrides(load_scenario("push-in-place"), [
            "duration_s=5.0", "push.force_n=120", f"push.direction_deg={direction}"])
        result = run_scenario(scenario)
        assert not result.summary["fell"], direction
        assert result.summary["walking"]["step_changes"], "the push must move a landing"
        log = result.log
        feet = log["sole_center_world"][:, :, :2]
        contact = log["contact_plan"].astype(bool)
        single = contact.sum(axis=1) == 1
        gap = np.abs(feet[single, 0, 1] - feet[single, 1, 1])
        assert gap.min() >= PARAMS.min_width_m - 0.005, (direction, gap.min())
