# SPDX-License-Identifier: Apache-2.0
"""A push from the front while walking forward on the full humanoid in MuJoCo (paper Sec.
VIII, Fig. 12): the robot keeps walking and is back on its cyclic gait two steps later."""

from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario


def _run(*overrides):
    return run_scenario(apply_overrides(load_scenario("push-walking"),
                                        ["duration_s=6.5", "criteria.min_steps=8", *overrides]))


def test_the_papers_50_n_push_leaves_the_cyclic_gait_for_at_most_two_steps():
    result = _run()
    assert result.passed, result.summary["criteria"]


def test_a_170_n_push_moves_the_landing_point_and_the_gait_returns_to_the_cyclic_one():
    """From about 150 N the searches move the pushed step's landing back (below it they only
    lengthen its single support to the 700 ms limit). The sum of the step's landing changes
    by push force, measured with the contact wrench QP: 140 N +85 mm, 145 N +38, 150 N -5,
    155 N -128, 160 N -205, 170 N -385 (the corner-force QP before it: +65, +12, -92, -155,
    -246, -422 mm). 170 N is clear of that edge."""
    result = _run("push.force_n=170")
    s = result.summary
    assert result.passed, s["criteria"]
    changes = s["walking"]["step_changes"]
    assert changes and changes[0]["step_index"] >= 8
    backwards = sum(c["landing_change_m"][0] for c in changes)
    assert backwards < -0.05, changes  # pushed from the front: the steps shorten
    assert s["criteria"]["max_dcm_error_after_m"]["passed"], s["criteria"]
