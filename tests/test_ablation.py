# SPDX-License-Identifier: Apache-2.0
"""The ablation's force search and the N-step capture bound."""

import math

import pytest

from wbc.app.ablation import (
    VARIANTS,
    capture_bound,
    largest_recovered_force,
    run_variant,
)
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.errors import ConfigError


def test_capture_bound_matches_the_recursion_of_koolen_et_al():
    """d_0 = r_max, d_N = (l_max + d_{N-1} - r_max) e^{-w t_min} + r_max (IJRR 2012, Eq. 26),
    and the closed-form limit."""
    r, l, t, h = 0.11, 0.3, 0.35, 0.74
    bound = capture_bound(50.0, h, r, l, t, 0.1, n_max=6)
    w = math.sqrt(9.81 / h)
    d = r
    for n in range(7):
        assert bound.d_m[n] == pytest.approx(d, rel=1e-12)
        d = (l + d - r) * math.exp(-w * t) + r
    d_inf = d
    for _ in range(200):
        d_inf = (l + d_inf - r) * math.exp(-w * t) + r
    assert bound.d_m[-1] == pytest.approx(d_inf, rel=1e-12)
    assert bound.impulse_ns[1] == pytest.approx(50.0 * w * bound.d_m[1])
    assert bound.force_n[1] == pytest.approx(bound.impulse_ns[1] / 0.1)


@pytest.mark.parametrize("steps", [1, 2, 3])
def test_capture_bound_with_a_slower_first_step_matches_a_simulated_pendulum(steps):
    """The first step slower than the later ones (standing: the weight shift before it): the
    capture point integrated step by step (the centre of pressure at the sole's front edge,
    each step as long and as quick as allowed) ends within the last sole's reach when it
    started just inside ``d_N`` and beyond it when it started just outside."""
    r, l, h, t1, t2 = 0.11, 0.3, 0.74, 0.30, 0.25
    bound = capture_bound(50.0, h, r, l, t1, 0.1, t_next_s=t2)
    w = math.sqrt(9.81 / h)

    def end_beyond_reach(d0, dt=1e-5):
        xi, ankle = d0, 0.0
        for t in [t1] + [t2] * (steps - 1):
            for _ in range(round(t / dt)):  # xi' = w (xi - cop), midpoint rule
                half = xi + 0.5 * dt * w * (xi - ankle - r)
                xi += dt * w * (half - ankle - r)
            ankle += l
        return xi - ankle - r

    d = bound.d_m[steps]
    assert end_beyond_reach(d - 1e-4) < 0 < end_beyond_reach(d + 1e-4)
    assert bound.d_m[steps] < capture_bound(50.0, h, r, l, t2, 0.1).d_m[steps]


def test_capture_bound_rejects_a_zero_step_time():
    with pytest.raises(ConfigError, match="0.0"):
        capture_bound(50.0, 0.74, 0.11, 0.3, 0.0, 0.1)


def test_force_search_brackets_a_threshold():
    search = largest_recovered_force(lambda f: f <= 137.0, step_n=25.0, tolerance_n=2.0)
    assert 135.0 <= search.largest_recovered_n <= 137.0 < search.first_failed_n
    assert search.first_failed_n - search.largest_recovered_n <= 2.0


def test_force_search_stops_at_the_first_failure_of_a_non_monotonic_outcome():
    """Passing again above a failure (say, once a step change sets in) is not counted."""
    search = largest_recovered_force(lambda f: f < 60.0 or f > 120.0, step_n=25.0,
                                     tolerance_n=1.0)
    assert search.largest_recovered_n < 60.0 <= search.first_failed_n
    assert all(f < 100.0 for f, _ in search.runs)


def test_force_search_never_failing_reports_no_failure():
    search = largest_recovered_force(lambda f: True, step_n=100.0, max_n=300.0)
    assert search.largest_recovered_n == 300.0 and math.isinf(search.first_failed_n)


def test_unknown_variant_is_named():
    with pytest.raises(ConfigError, match="no-feet"):
        run_variant(load_scenario("push-in-place"), "no-feet")
    assert set(VARIANTS) == {"integrated", "model-zmp", "ground-reaction"}


def test_force_search_reuses_forces_already_run():
    calls = []

    def passes(force):
        calls.append(force)
        return force <= 60.0

    search = largest_recovered_force(passes, step_n=25.0, tolerance_n=5.0, known={25.0: True})
    assert 25.0 not in calls and 50.0 in calls
    assert 55.0 <= search.largest_recovered_n <= 60.0 < search.first_failed_n


def test_a_standing_scenario_runs_every_variant():
    """Standing, no step ever changes: the variants without step changes need no gait keys
    (the standing scenarios have no gait table), and ground reaction only still differs."""
    scenario = apply_overrides(load_scenario("stand-push-saturate"), ["duration_s=0.3"])
    for variant in ("model-zmp", "ground-reaction"):
        out = run_variant(scenario, variant)
        assert not out["fell"]
    assert out["summary"]["params"]["stabilizer.model_zmp"] is False


def test_the_ablation_by_direction_runs_each_search_on_a_cluster_beside_its_bounds():
    """Two directions x two variants on a 2-worker LocalCluster, one force each (a 40 N push
    on stand-push: recovered within its 2 s), beside the directional bounds."""
    from wbc.app.ablation_directions import ablation_by_direction, direction_table
    from wbc.app.capture import DirectionalBound
    from wbc.app.phase_bound import PhaseAwareBound

    rows = ablation_by_direction("stand-push", [0.0, 90.0], assignments=["duration_s=3.2"],
                                 variants=["integrated", "ground-reaction"], step_n=40.0,
                                 max_n=40.0, workers=2)
    bound = DirectionalBound.for_scenario(load_scenario("stand-push"))
    phased = PhaseAwareBound.for_scenario(load_scenario("stand-push"))
    assert [r["direction_deg"] for r in rows] == [0.0, 90.0]
    for row in rows:
        assert row["bound_n"] == pytest.approx([bound.force_n(row["direction_deg"], n)
                                                for n in (0, 1, 2)])
        assert row["bound_n"][0] <= row["bound_n"][1] <= row["bound_n"][2]
        assert row["phase_bound_n"] == pytest.approx(phased.force_n(row["direction_deg"], 1))
        for variant in ("integrated", "ground-reaction"):
            found = row["variants"][variant]
            assert found["runs"] == [(40.0, True)] and found["largest_recovered_n"] == 40.0
    table = direction_table(rows)
    assert len(table) == 4 and table[2].startswith("| 0 |") and table[3].startswith("| 90 |")
    assert "phase-aware 1-step" in table[0]
    assert table[2].rstrip().endswith("| 1.00 |")  # 40 N both: the ratio of the variants
    with pytest.raises(ConfigError, match="unknown variants"):
        ablation_by_direction("stand-push", [0.0], variants=["flywheel-only"])


def test_a_search_that_raises_is_recorded_and_the_table_marks_its_cell():
    """One (direction, variant) search raising on its worker costs only its own cell."""
    from wbc.app.ablation_directions import _search_result, direction_table

    class Raising:
        def result(self):
            raise RuntimeError("worker lost")

    class Done:
        def result(self):
            return {"direction_deg": 0.0, "variant": "integrated", "largest_recovered_n": 200.0,
                    "first_failed_n": 225.0, "runs": [(200.0, True), (225.0, False)]}

    failed = _search_result(Raising(), 0.0, "ground-reaction")
    assert failed["error"] == "RuntimeError: worker lost" and failed["runs"] == []
    assert failed["largest_recovered_n"] is None
    assert _search_result(Done(), 0.0, "integrated")["largest_recovered_n"] == 200.0
    row = {"direction_deg": 0.0, "bound_n": [200.0, 352.0, 395.0],
           "variants": {"integrated": Done().result(), "ground-reaction": failed}}
    line = direction_table([row])[2]
    assert "| 200 (57 %) | error | - |" in line
