# SPDX-License-Identifier: Apache-2.0
"""The controller on the Unitree G1 in MuJoCo, closed loop: a short stand-push with the
scenario's G1 settings (the push scaled to the G1's mass and height)."""

from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario


def test_g1_stands_through_a_push():
    """3 s of `stand-push --robot g1`: 26.7 N for 100 ms at 1.18 m, recovered without a step
    and without a QP failure, the upper body back below 0.2 deg within 2 s, and the ground
    reaction split between the G1's two feet."""
    scenario = apply_overrides(load_scenario("stand-push"), ["robot=g1", "duration_s=3.0"])
    assert scenario.pushes()[0].force_n == 26.7
    result = run_scenario(scenario)
    s = result.summary
    assert result.passed, s["criteria"]
    assert not s["fell"] and s["qp_failures"] == 0 and len(s["steps"]) == 0
    assert s["max_inclination_deg"] > 0.5  # the push did tilt it
    weight = 33.34 * 9.81
    fz = result.log["contact_force_world"][-200:, :, 2].mean(axis=0)
    assert abs(fz.sum() - weight) < 0.05 * weight and min(fz) > 0.3 * weight


def test_g1_walks_slowly_within_its_20_mm():
    """`walk-forward --robot g1` at 0.5 km/h, the speed where the soles crept most: with
    MuJoCo's pyramidal cones the loaded soles crept 1.2 mm forward a support, the leg odometry
    took it for the base's motion, and the landings ended 33.7 mm off the plan; with the G1
    model's elliptic cones and no-slip iterations the whole walk stays within 20 mm."""
    scenario = apply_overrides(load_scenario("walk-forward"), ["robot=g1",
                                                               "gait.speed_kmh=0.5"])
    result = run_scenario(scenario)
    s = result.summary
    assert result.passed, s["criteria"]
    assert s["walking"]["max_landing_error_m"] < 0.02
    assert s["estimate_drift_m"]["final"] < 0.02
