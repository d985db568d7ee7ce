# SPDX-License-Identifier: Apache-2.0
"""The full humanoid runs in place in MuJoCo through the whole-body QP, with flight phases:
a short version of the run-in-place scenario."""

from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario


def test_run_in_place_short_has_flights_and_lands_on_its_plan():
    """4 s: the launch and 8 running steps, each with a flight of at least 50 ms (both
    soles unloaded in the simulator), no fall, no QP failure, the feet within 2 cm of their
    planned landing points and the CoM within 2 cm of the gait's."""
    scenario = apply_overrides(load_scenario("run-in-place"),
                               ["duration_s=4.0", "criteria.min_steps=8"])
    result = run_scenario(scenario)
    s = result.summary
    assert result.passed, s["criteria"]
    assert not s["fell"] and s["qp_failures"] == 0
    running = s["running"]
    assert running["flights"] >= 8
    assert running["flight_s_min"] >= 0.05
    assert running["peak_vertical_force_bw"] > 1.5  # a running gait's, not a walk's
    for step in s["steps"]:
        assert step["landing_error_m"] < 0.02
