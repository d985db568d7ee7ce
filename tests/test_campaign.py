# SPDX-License-Identifier: Apache-2.0
"""Push campaigns: the draws, the directional capture bound, and campaigns run on Dask (a
LocalCluster, and a scheduler started here and joined by address), resumed and with errors."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from wbc.app.ablation import capture_bound
from wbc.app.campaign import COLUMNS, band_table, draw_sample, read_rows, run_campaign, run_sample
from wbc.app.capture import DirectionalBound
from wbc.app.phase_bound import PhaseAwareBound
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.control.step_out import ray_distance
from wbc.errors import ConfigError

# stand-push made short: the push at 0.3 s (runs of 2.7 s)
SHORT_STAND = ["push.start_s=0.3"]


@pytest.fixture(scope="module")
def walking():
    scenario = load_scenario("push-in-place")
    return scenario, DirectionalBound.for_scenario(scenario)


def test_a_sample_depends_only_on_the_seed_and_its_index(walking):
    scenario, bound = walking
    a = draw_sample(scenario, bound, 7, seed=3, vary=("mass", "latency"))
    assert a == draw_sample(scenario, bound, 7, seed=3, vary=("mass", "latency"))
    assert a != draw_sample(scenario, bound, 8, seed=3, vary=("mass", "latency"))
    assert a != draw_sample(scenario, bound, 7, seed=4, vary=("mass", "latency"))
    assert {"sim.mass_error", "sim.model_seed", "sim.latency_ticks"} <= set(a)
    assert not any(k.startswith("sim.") for k in draw_sample(scenario, bound, 7, seed=3))


def test_draws_cover_the_stated_ranges(walking):
    scenario, bound = walking
    every = ("mass", "com", "friction", "imu", "ft", "latency", "torque")
    rows = [draw_sample(scenario, bound, i, seed=0, vary=every) for i in range(300)]
    ratio = np.array([r["push.force_n"] / r["bound1_n"] for r in rows])
    assert ratio.min() >= 0.0 and ratio.max() <= 1.0
    assert ratio.min() < 0.05 and ratio.max() > 0.95
    direction = np.array([r["push.direction_deg"] for r in rows])
    assert direction.min() < 20 and direction.max() > 340
    push = scenario.tree["push"]
    start = np.array([r["push.start_s"] for r in rows])
    cycle = 2 * scenario.gait_schedule.command.step_s  # a whole gait cycle before the push
    assert np.all((start <= push["start_s"]) & (start >= push["start_s"] - cycle))
    assert start.max() - start.min() > 0.9 * cycle
    height = np.array([r["push.height_m"] for r in rows]) / push["height_m"]
    assert height.min() >= 0.79 and height.max() <= 1.05 and np.ptp(height) > 0.2
    friction = np.array([r["sim.friction"] for r in rows])
    assert friction.min() >= 0.4 and friction.max() <= 1.0
    assert {r["sim.latency_ticks"] for r in rows} == {0, 1, 2, 3}
    scale = np.array([r["sim.torque_limit_scale"] for r in rows])
    assert scale.min() >= 0.8 and scale.max() <= 1.0


def test_ray_distance_is_how_far_the_ray_stays_in_the_hull():
    rng = np.random.default_rng(0)
    corners = np.array([[0.1, 0.05], [0.1, -0.05], [-0.08, 0.05], [-0.08, -0.05]])
    # brute force: points filling the rectangle, the farthest lying on the ray (within 1 mm)
    fill = rng.uniform([-0.08, -0.05], [0.1, 0.05], (200_000, 2))
    for a in np.radians([0, 30, 45, 90, 135, 200, 270]):
        u = np.array([math.cos(a), math.sin(a)])
        along = fill @ u
        on_ray = np.abs(fill @ np.array([-u[1], u[0]])) < 1e-3
        assert ray_distance(corners, np.zeros(2), a) == pytest.approx(
            np.max(along[on_ray & (along > 0)]), abs=3e-3)
    # on a diagonal, short of the support function (the corner is off the ray)
    assert ray_distance(corners, np.zeros(2), math.radians(45)) == pytest.approx(
        0.05 * math.sqrt(2), rel=1e-12)
    with pytest.raises(ValueError, match="outside"):
        ray_distance(corners, np.array([0.2, 0.0]), 0.0)


@pytest.mark.parametrize("direction_deg", [0.0, 30.0, 45.0, 90.0, 135.0, 180.0, 250.0])
def test_the_one_step_bound_is_what_a_simulated_pendulum_catches(walking, direction_deg):
    """The LIPM simulated from the push (the CoM at rest over the foot's frame, its
    velocity the push's impulse over the mass) with the centre of pressure held anywhere in
    the sole until the shortest touchdown, then the landing anywhere within the step limits:
    the farthest capture point caught along the push (bisection) is ``distance_m(u, 1)``,
    within the grids' resolution."""
    _, bound = walking
    w = bound.omega_rad_s
    t1 = -math.log(bound.step_decay) / w
    u = np.array([math.cos(math.radians(direction_deg)), math.sin(math.radians(direction_deg))])
    lo, hi = bound.sole_xy.min(axis=0), bound.sole_xy.max(axis=0)
    cops = np.stack(np.meshgrid(*(np.linspace(lo[k], hi[k], 11) for k in range(2)),
                                indexing="ij"), axis=-1).reshape(-1, 2)
    reach = np.asarray(bound.step_reach_m)
    landings = np.stack(np.meshgrid(*(np.linspace(-reach[k], reach[k], 61) for k in range(2)),
                                    indexing="ij"), axis=-1).reshape(-1, 2)

    def caught(d: float) -> bool:
        x, v = np.zeros_like(cops), np.tile(d * w * u, (cops.shape[0], 1))
        dt = 1e-4
        for _ in range(round(t1 / dt)):  # semi-implicit Euler of x'' = w^2 (x - p)
            v = v + dt * w**2 * (x - cops)
            x = x + dt * v
        capture = x + v / w  # at touchdown, for each centre of pressure held
        rel = capture[:, None, :] - landings[None, :, :]  # about each landing's sole centre
        return bool(np.any(np.all((rel >= lo) & (rel <= hi), axis=-1)))

    expected = bound.distance_m(direction_deg, 1)
    assert caught(0.97 * expected) and not caught(1.03 * expected)


def test_the_directional_bound_from_behind_is_the_ablations_bound(walking):
    scenario, bound = walking
    from wbc.app.capture import scenario_capture_bound

    ablation, _, _ = scenario_capture_bound(scenario)
    assert bound.force_n(0.0, 0) == pytest.approx(ablation.force_n[0], rel=1e-6)
    assert bound.force_n(0.0, 1) == pytest.approx(ablation.force_n[1], rel=1e-6)
    assert bound.force_n(0.0, 2) == pytest.approx(ablation.force_n[2], rel=1e-6)
    # sideways: the sole's half-width, and the lateral step beyond the nominal width
    length, width = bound.sole_xy.max(axis=0) - bound.sole_xy.min(axis=0)
    side = capture_bound(bound.mass_kg, 9.81 / bound.omega_rad_s**2, width / 2,
                         bound.step_reach_m[1], -math.log(bound.step_decay) / bound.omega_rad_s,
                         bound.push_duration_s,
                         t_next_s=-math.log(bound.next_step_decay) / bound.omega_rad_s)
    assert bound.force_n(90.0, 0) == pytest.approx(side.force_n[0], rel=1e-3)
    assert bound.force_n(90.0, 1) == pytest.approx(side.force_n[1], rel=1e-3)
    assert bound.force_n(90.0, 2) == pytest.approx(side.force_n[2], rel=1e-3)
    with pytest.raises(ValueError, match="steps=3"):
        bound.distance_m(0.0, 3)


def test_walking_the_sole_reaches_as_far_from_the_ankle_as_the_model_says(walking):
    """The sole about the gait's foot frame: its corner frames seen from the sole_center
    frame in Pinocchio (0.13 m ahead of the ankle, 0.09 m behind on biped130), so the
    bound from behind is larger than from the front by what the toe reaches farther."""
    import pinocchio as pin

    from wbc.control.robot_model import RobotModel

    scenario, bound = walking
    robot = RobotModel(scenario.robot_spec())
    q0 = robot.nominal_configuration()
    pin.framesForwardKinematics(robot.model, robot.data, q0)
    foot = robot.feet[0]
    frame = robot.data.oMf[foot.sole_center]
    local = np.array([frame.actInv(robot.data.oMf[c]).translation[:2] for c in foot.corners])
    np.testing.assert_allclose(np.sort(bound.sole_xy, axis=0), np.sort(local, axis=0),
                               atol=1e-9)
    assert bound.distance_m(0.0, 0) == pytest.approx(local[:, 0].max())
    assert bound.distance_m(180.0, 0) == pytest.approx(-local[:, 0].min())
    ahead = local[:, 0].max() + local[:, 0].min()  # toe beyond heel (m)
    assert ahead > 0.03
    for steps in (1, 2):
        assert bound.distance_m(0.0, steps) - bound.distance_m(180.0, steps) == (
            pytest.approx(ahead))


def test_standing_the_zero_step_bound_is_the_two_feet_polygon():
    scenario = load_scenario("stand-push")
    bound = DirectionalBound.for_scenario(scenario)
    walking = DirectionalBound.for_scenario(load_scenario("push-in-place"))
    # sideways both feet reach much farther than one sole's half-width
    assert bound.distance_m(90.0, 0) > 2 * walking.distance_m(90.0, 0)
    assert bound.distance_m(90.0, 1) >= bound.distance_m(90.0, 0)


def test_a_run_that_raises_is_recorded_with_its_error():
    scenario = load_scenario("stand-push")
    bound = DirectionalBound.for_scenario(scenario)
    sample = draw_sample(scenario, bound, 0, seed=0) | {"sim.friction": -1.0}
    row = run_sample("stand-push", SHORT_STAND, sample)
    assert "friction" in row["error"] and row["recovered"] == ""
    assert set(row) == set(COLUMNS)


def test_a_bad_campaign_is_refused_before_anything_runs(tmp_path):
    with pytest.raises(ConfigError, match="walk-forward"):
        run_campaign("walk-forward", 2, 0, tmp_path / "c")
    with pytest.raises(ConfigError, match="ffoo"):
        run_campaign("stand-push", 2, 0, tmp_path / "c", vary=["ffoo"])
    with pytest.raises(ConfigError, match="/proc/nope"):
        run_campaign("stand-push", 2, 0, "/proc/nope")


def test_a_campaign_on_a_local_cluster_resumes_where_it_stopped(tmp_path):
    out = tmp_path / "stand"
    options = {"assignments": SHORT_STAND, "workers": 2, "vary": ["latency", "ft"],
               "max_bound_ratio": 0.4}
    first = run_campaign("stand-push", 5, 11, out, **options)
    assert (first.ran, first.reused) == (5, 0)
    assert first.counts()["errors"] == 0
    rows = read_rows(out)
    assert sorted(int(r["sample"]) for r in rows) == list(range(5))
    for r in rows:  # the outcome agrees with itself
        assert (r["fell"] == "True") == (r["fall_time_s"] != "")
        if r["fell"] == "True":
            assert float(r["peak_inclination_deg"]) >= 45.0 and r["recovered"] == "False"
        else:
            assert (r["recovered"] == "True") == (float(r["recovery_s"]) <= 2.0)
    lightest = min(rows, key=lambda r: float(r["force_n"]))
    assert lightest["recovered"] == "True", lightest
    again = run_campaign("stand-push", 8, 11, out, **options)
    assert (again.ran, again.reused) == (3, 5)
    rows = read_rows(out)
    assert sorted(int(r["sample"]) for r in rows) == list(range(8))
    # the same samples as a campaign run in one go would have drawn
    scenario = apply_overrides(load_scenario("stand-push"), SHORT_STAND)
    bound = DirectionalBound.for_scenario(scenario)
    for r in rows:
        drawn = draw_sample(scenario, bound, int(r["sample"]), 11, ("ft", "latency"), 0.4)
        assert float(r["force_n"]) == pytest.approx(drawn["push.force_n"])
        assert int(r["sim.latency_ticks"]) == drawn["sim.latency_ticks"]
    bands = band_table(rows, "bound0_n")
    assert sum(b["runs"] for b in bands) == 8
    # standing, each run's phase-aware bound is the direction's standing one
    phased = PhaseAwareBound.for_scenario(scenario)
    for r in rows:
        assert float(r["bound1_phase_n"]) == pytest.approx(
            phased.force_n(float(r["direction_deg"]), 1))
    assert sum(b["runs"] for b in band_table(rows, "bound1_phase_n")) == 8
    with pytest.raises(ConfigError, match="seed"):  # another campaign's directory
        run_campaign("stand-push", 8, 12, out, **options)


def test_the_campaign_command_joins_a_scheduler_by_address(tmp_path):
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster:
        cmd = [sys.executable, "-m", "wbc.app.cli", "campaign", "stand-push", "--samples", "2",
               "--seed", "5", "--scheduler", cluster.scheduler_address, "--out",
               str(tmp_path / "c"), "--json"]
        for item in SHORT_STAND:
            cmd += ["--set", item]
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    counts = json.loads(done.stdout)
    assert counts["samples"] == 2 and counts["ran"] == 2 and counts["reused"] == 0
    assert counts["errors"] == 0
    assert counts["recovered"] + counts["fell"] <= 2


def test_recovery_is_measured_from_the_inclination_before_the_push():
    from wbc.app.campaign import _recovery

    t = np.arange(0.0, 3.0, 0.001)
    # standing tilted by 2 deg (a robot unlike its model), pushed at 1.0-1.1 s, back by 1.6 s
    incl = 2.0 + np.where((t >= 1.0) & (t < 1.6), 5.0 * np.sin(np.pi * (t - 1.0) / 0.6), 0.0)
    log = {"time_s": t, "inclination_deg": incl}
    expected = 1.6 - 1.1 - 0.6 / np.pi * np.arcsin(0.2 / 5.0)  # within 0.2 deg of 2 deg
    assert _recovery(log, 1.0, 1.1, 0.2) == pytest.approx(expected, abs=2e-3)
    # measured from zero, the same run would never count as upright again
    assert _recovery({"time_s": t, "inclination_deg": incl}, 0.0, 1.1, 0.2) == math.inf


def test_the_bands_leave_out_runs_without_a_positive_bound():
    """A row whose bound is empty (a moving gait's phase-aware bound) or zero is not
    counted (a zero once ended `wbc campaign` with a ZeroDivisionError after its runs)."""
    base = {k: "" for k in COLUMNS}
    rows = [{**base, "force_n": "100", "bound0_n": "200", "bound1_phase_n": value,
             "recovered": "True"} for value in ("", "0.0", "250")]
    bands = band_table(rows, "bound1_phase_n")
    assert sum(b["runs"] for b in bands) == 1 and bands[0]["recovered"] == 1
    assert sum(b["runs"] for b in band_table(rows, "bound0_n")) == 3
