# SPDX-License-Identifier: Apache-2.0
"""Pushes while walking in place on the full humanoid in MuJoCo (paper Sec. VIII, Fig. 10):
the ground, then the pendulum (model ZMP control), then a changed step take the push. The
paper's flywheel comes first; here, measured along the push, it does not (a strict xfail)."""

import pytest

from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario


def _run(*overrides):
    return run_scenario(apply_overrides(load_scenario("push-in-place"),
                                        ["criteria.min_steps=6", *overrides]))


def test_the_papers_100_n_push_is_absorbed_while_walking_on():
    result = _run("duration_s=5.0")
    assert result.passed, result.summary["criteria"]
    # as in the paper at 100 N: the ZMP within the sole and the pendulum take it, no step
    # changes (README)
    assert result.summary["walking"]["step_changes"] == []


@pytest.fixture(scope="module")
def pushed_200_n():
    return _run("duration_s=5.0", "push.force_n=200")


def test_a_200_n_push_is_caught_by_a_step_forward_that_lifts_at_once(pushed_200_n):
    """The push (3.2-3.3 s, the double support before a 0.4 s single support) is handed to
    the gait at once: the swing foot lifts before the double support's planned end and lands
    forward, its single support within the step search's range."""
    s = pushed_200_n.summary
    assert pushed_200_n.passed, s["criteria"]
    change = s["walking"]["step_changes"][0]
    assert change["landing_change_m"][0] > 0.1
    assert s["pushes_absorbed"] and 3.2 < s["pushes_absorbed"][0]["time_s"] < 3.3
    step = next(st for st in s["steps"] if st["start_s"] > 3.2)
    assert step["foot"] == change["foot"]
    assert step["start_s"] < 3.3  # the double support cut short
    assert step["single_support_s"] <= 0.7 + 0.01  # gait.max_single_support_s
    order = [name for name, _ in s["walking"]["response_order_s"]]
    assert order.index("pendulum") < order.index("step change")


@pytest.mark.xfail(strict=True, reason="measured along the push, the flywheel's moment grows "
                   "after the pendulum's: the push tilts the upper body forward and its return "
                   "to upright, added to the flywheel's reference, opposes the recovery")
def test_the_flywheel_responds_first_as_in_the_paper(pushed_200_n):
    order = [name for name, _ in pushed_200_n.summary["walking"]["response_order_s"]]
    assert order[0] == "flywheel"


def test_without_step_changes_the_same_push_fells_the_robot():
    without = _run("duration_s=5.0", "push.force_n=200", "gait.step_changes=false")
    assert without.summary["fell"]
    assert not without.summary["walking"]["step_changes"]


def test_with_the_feet_limited_as_in_fig_14_the_papers_100_n_push_changes_the_step():
    """The paper's force, with the ground-reaction moment cut to 20 mm of equivalent ZMP (the
    paper's Fig. 14 setting): model ZMP control takes the rest, the model's pendulum diverges
    and the step position moves forward (the paper: "the step position is changed"), the
    pendulum before the step."""
    limited = _run("duration_s=5.0", "stabilizer.cmpl_limit_m=0.02")
    s = limited.summary
    assert limited.passed, s["criteria"]
    change = s["walking"]["step_changes"][0]
    assert change["landing_change_m"][0] > 0.05
    order = [name for name, _ in s["walking"]["response_order_s"]]
    assert order.index("pendulum") < order.index("step change")


def test_at_200_n_with_the_moment_limit_the_step_is_taken_sooner_and_further():
    """Fig. 10's step change at the 20 mm moment limit: the push of 200 N is answered by a
    step that lands more than 50 mm further and sooner than the nominal 400 ms single support
    (the QP stays feasible after that landing, where the desired ZMP is still outside the
    new support)."""
    limited = _run("duration_s=5.0", "stabilizer.cmpl_limit_m=0.02", "push.force_n=200")
    s = limited.summary
    assert limited.passed and s["qp_failures"] == 0, s["criteria"]
    change = s["walking"]["step_changes"][0]
    assert change["landing_change_m"][0] > 0.05
    assert change["single_support_s"] < 0.39


def test_a_push_near_the_one_step_bound_is_caught():
    """400, 410 and 420 N from behind, 88-92 % of the one-step capture bound (455 N): the
    recovery steps swing the feet up to 0.6 m in a quarter of a second, and the robot
    recovers with every landing within 2 cm."""
    for force in (400, 410, 420):
        pushed = _run("duration_s=5.2", f"push.force_n={force}")
        assert pushed.passed, (force, pushed.summary["criteria"])